"""The ``lelib`` command line.

    lelib coefficients MODEL [--json]      (per link, with its zero patterns; m332 = m323 (symmetry))
    lelib evaluate MODEL --q Q... [--qd ...] [--qdd ...] [--set NAME=VALUE ...] [--json]
                   (vectors as spaces or commas: --q -0.5,0.2,0.1 or --q -0.5 0.2 0.1)
    lelib export MODEL --urdf [-o FILE] [--set NAME=VALUE ...]
    lelib models

MODEL is a built-in name (``lelib models``), a model file (YAML/JSON) or a URDF file
(``--tip LINK`` chooses its chain's last link).  Bad input
exits with code 2 and one line on stderr saying what is wrong.

Everything it says — its help, argparse's own words (usage, options, its errors), every
command's progress lines, listings and summaries, and the errors of bad input (a system error
such as a missing file too) — is said in the language of :mod:`lelib.i18n` (``LELIB_LANG=ru``);
what it writes to files (reports, grade CSVs, kept logs) is data and stays English.

Other modules add their own subcommands through ``register(subparsers)`` functions
listed in ``_PLUGINS`` (``reproduce``, ``grade``, ``solutions`` …).
"""
from __future__ import annotations

import argparse
import contextlib
import errno
import json
import os
import sys
import warnings

import numpy as np

from .expressions import parse_number
from .i18n import N_, gettext as _, language, ngettext, translation
from .notation import coefficient_name, link_name, pairs, parse_name

__all__ = ["main", "UsageError"]



class UsageError(Exception):
    """Bad input from the command line: printed as one line, exit code 2."""


#: options that take a vector: their values may begin with a minus sign (``--q -0.5,0.2``)
_VECTOR_OPTIONS = ("--q", "--qd", "--qdd")
_VECTOR_HINT = N_("write n numbers after it, e.g. {opt} -0.5,0.2,0.1 or {opt} -0.5 0.2 0.1")

#: argparse's own words that a user of ``lelib`` reads (usage, help, its errors), in lelib's catalog:
#: argparse looks them up with the ``gettext`` it imported (the process's default domain), which
#: :func:`_argparse_speaks` points at lelib's catalog while ``lelib`` runs
ARGPARSE_MESSAGES = (
    N_("usage: "), N_("positional arguments"), N_("options"), N_("show this help message and exit"),
    N_("the following arguments are required: %s"), N_("unrecognized arguments: %s"),
    N_("argument %(argument_name)s: %(message)s"), N_("expected one argument"),
    N_("expected at most one argument"), N_("expected at least one argument"),
    N_("invalid choice: %(value)r (choose from %(choices)s)"), N_("invalid %(type)s value: %(value)r"),
    N_("ambiguous option: %(option)s could match %(matches)s"), N_("not allowed with argument %s"),
    N_("one of the arguments %s is required"), N_("ignored explicit argument %r"),
    N_("%(prog)s: error: %(message)s\n"),
)


@contextlib.contextmanager
def _argparse_speaks(lang):
    """argparse's words in ``lang`` inside the block (it imported ``gettext`` and ``ngettext``
    from the stdlib; lelib's catalog holds its messages, :data:`ARGPARSE_MESSAGES`)."""
    before = argparse._, argparse.ngettext
    t = translation(lang)
    argparse._, argparse.ngettext = t.gettext, t.ngettext
    try:
        yield
    finally:
        argparse._, argparse.ngettext = before


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2 (argparse's own convention)
        for opt in _VECTOR_OPTIONS:
            expected = _("argument %(argument_name)s: %(message)s") % {
                "argument_name": opt, "message": _("expected at least one argument")}
            if message == expected:
                message += f"; {_(_VECTOR_HINT).format(opt=opt)}"
        self.exit(2, _("{prog}: error: {message}").format(prog=self.prog, message=message) + "\n")


def _is_option(token):
    """An option, not a value: ``--json``, ``-h`` — but ``-0.5``, ``-.5,0.2`` are numbers."""
    return token.startswith("-") and len(token) > 1 and not (token[1].isdigit() or token[1] == ".")


def _vectors_joined(argv):
    """``--q -0.5,0.2,0.1`` (or ``--q -0.5 0.2 0.1``) as ``--q=-0.5,0.2,0.1`` (or ``--q=-0.5 0.2 0.1``).

    argparse reads a token that begins with a minus and is not one plain negative number
    (``-0.5,0.2,0.1``) as an unknown option and reports "expected at least one argument";
    joined to its option with ``=`` it is a value.  Every token up to the next option is
    one of the vector's values (``_floats`` names any that is not a number).
    """
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        j = i + 1
        if tok in _VECTOR_OPTIONS:
            while j < len(argv) and not _is_option(argv[j]):
                j += 1
        if j > i + 1:
            out.append(f"{tok}={' '.join(argv[i + 1:j])}")
        else:
            out.append(tok)
        i = j
    return out


def _model(spec, sets=(), tip=None):
    from .models import load_model
    with warnings.catch_warnings(record=True) as caught:     # a URDF's locked branches: one line
        warnings.simplefilter("always")
        m = load_model(spec, tip=tip)
    for w in caught:
        print(_("lelib: warning: {message}").format(message=w.message), file=sys.stderr)
    if sets:
        vals = {}
        for s in sets:
            if "=" not in s:
                raise UsageError(_("--set {value}: expected NAME=VALUE, e.g. --set m3=2.5").format(value=repr(s)))
            k, v = s.split("=", 1)
            try:
                vals[k.strip()] = parse_number(v, where=f"--set {k.strip()}")   # exact, never eval
            except ValueError as e:
                raise UsageError(_("{error} (--set NAME=VALUE with a number, e.g. --set m3=2.5)").format(error=e)) from None
        m = m.subs(vals)
    return m


def _numeric(m):
    """``m`` with every parameter a number, or the usage error naming what is missing."""
    if m.is_numeric:
        return m
    try:
        return m.numeric()
    except ValueError as e:
        raise UsageError(_("{error} (use --set NAME=VALUE)").format(error=e)) from None


def _floats(vals, name, n):
    if vals is None:
        return np.zeros(n)
    out = []
    for v in vals:
        for token in str(v).split():
            # '-0.5,,0.1' or ',0.2': a value left out (a token's trailing comma, '-0.5, 0.2', is fine)
            if any(not item for item in token.split(",")[:-1]):
                raise UsageError(_("{name}: an empty value between commas in {value}; write every value, "
                                   "e.g. {name} 0.1,0.2,0.3").format(name=name, value=repr(token)))
        for part in str(v).replace(",", " ").split():
            try:
                out.append(float(part))
            except ValueError:
                raise UsageError(_("{name}: {value} is not a number").format(name=name, value=repr(part))) from None
    if len(out) != n:
        raise UsageError(ngettext("{name}: expected {n} value for this model, got {count}",
                                  "{name}: expected {n} values for this model, got {count}", n).format(
            name=name, n=n, count=len(out)))
    if not np.all(np.isfinite(out)):
        raise UsageError(_("{name}: values must be finite").format(name=name))
    return np.array(out)


def cmd_coefficients(args):
    import sympy as sp
    from . import dynamics
    from .patterns import NONZERO, ZERO, from_matrices
    m = _model(args.model, args.set, args.tip)
    # a 6-joint arm takes seconds: say how far it got, on stderr (stdout stays the result)
    coeffs = dynamics.coefficients(m, lower=True,
                                   progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    if args.json:
        print(json.dumps({k: sp.sstr(v) for k, v in coeffs.items()}, indent=2))
        return 0
    # the same (cached) per-link matrices that coefficients() listed
    zp = from_matrices(m.kinds, dynamics.M_links(m), dynamics.S_links(m), dynamics.K_links(m))
    print("# " + _("{model}: every non-zero coefficient (1-based: m_kij, s_kij, k_kih per link; "
                   "totals; gravity)").format(model=m.name))
    pr = ", ".join(f"h={h}:({l},{t})" for h, (l, t) in enumerate(pairs(m.n), 1))
    if pr:
        print("# " + _("K columns: {pairs}").format(pairs=pr))
    print("# " + _("zero patterns: {nonzero} non-zero, {zero} zero.  An entry vanishes by section 2 (an "
                   "index above k),\n#   by an identity of every arm (s_kii = 0, k_ki(l,i) = 0 for l < i), by "
                   "a prismatic joint j\n#   (s_kij = 0, k_ki(j,t) = 0) or by this arm's geometry and masses "
                   "(see lelib.patterns)").format(nonzero=NONZERO, zero=ZERO))
    width = max((len(k) for k in coeffs), default=0)

    def line(name, value):
        print(f"{name:<{width}} = {value}")

    def entry(name):
        c = parse_name(name, m.n)
        if c.kind == "m" and c.j < c.i:          # (2) is symmetric: say so rather than print it twice
            line(name, coefficient_name("m", c.j, c.i, link=c.link, n=m.n) + " " + _("(symmetry)"))
        else:
            line(name, sp.sstr(coeffs[name]))

    per_link = [k for k in coeffs if k[0] in "msk" and parse_name(k, m.n).link is not None]
    for k in range(1, m.n + 1):
        counts = {}
        for p in zp:
            for why, v in p.counts(k).items():
                counts[why] = counts.get(why, 0) + v
        label = m.links[k - 1].name
        label = _(label) if label else label          # a built-in arm's link names are in the catalog
        print("#\n# " + link_name(k) + (f" ({label})" if label else ""))
        for row in zp.table(k).splitlines():
            print(f"#   {row}")
        print("#   " + _("zeros: {index} by section 2, {identity} by identities, {prismatic} by prismatic "
                      "joints, {arm} by this arm").format(**counts))
        for name in per_link:
            if parse_name(name, m.n).link == k:
                entry(name)
    totals = [k for k in coeffs if k[0] in "msk" and parse_name(k, m.n).link is None]
    if totals:
        print("#\n# " + _("totals") + ": M = Σ_k [m_kij], S = Σ_k [s_kij], K = Σ_k [k_kih]")
        for name in totals:
            entry(name)
    gravity = [k for k in coeffs if k.startswith("QG")]
    if gravity:
        print("#\n# " + _("gravity") + ": Q_G")
        for name in gravity:
            line(name, sp.sstr(coeffs[name]))
    return 0


def cmd_evaluate(args):
    from . import dynamics
    m = _model(args.model, args.set, args.tip)
    m = _numeric(m)
    q = _floats(args.q, "--q", m.n)
    qd = _floats(args.qd, "--qd", m.n)
    qdd = _floats(args.qdd, "--qdd", m.n)
    r = dynamics.dynamics_terms(m, q)
    ks = dynamics.kinetostatics(m, q, qd, qdd)
    out = {"M": r.M, "S": r.S, "K": r.K, "C": dynamics.C(m, q, qd), "QG": ks.QG,
           "QD": ks.QD, "QM": ks.QM, "QS": ks.QS, "QK": ks.QK}
    if args.json:
        print(json.dumps({k: np.asarray(v).tolist() for k, v in out.items()}, indent=2))
        return 0
    np.set_printoptions(precision=6, suppress=True, linewidth=120)
    print("# " + _("{model} at q = {q}, qd = {qd}, qdd = {qdd}").format(model=m.name, q=q.tolist(), qd=qd.tolist(),
                                                                       qdd=qdd.tolist()))
    for k, v in out.items():
        a = np.asarray(v, dtype=float)
        # what prints as 0 at 6 decimals (a rounding residue such as -1e-17) prints without a sign
        print(f"{k} =\n{np.where(np.abs(a) < 5e-7, 0.0, a)}")
    return 0


def cmd_export(args):
    from .urdf import to_urdf
    if not args.urdf:
        raise UsageError(_("choose a format: --urdf"))
    m = _model(args.model, args.set, args.tip)
    m = _numeric(m)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        text = to_urdf(m)
    for w in caught:
        print(_("lelib export: warning: {message}").format(message=w.message), file=sys.stderr)
    if args.output:
        with open(args.output, "w", encoding="utf-8") as fh:
            fh.write(text)
    else:
        sys.stdout.write(text)
    return 0


def cmd_models(args):
    from .models import builtin_models, load_model
    for name in builtin_models():
        m = load_model(name)
        kinds = "".join("R" if k == "revolute" else "P" for k in m.kinds)
        print(f"{name:<12} n={m.n} {kinds:<7} {_(m.description) if m.description else ''}")
    return 0


#: the system's words for the errors a command meets most (a missing file, a full disk), in the catalog
_ERRNO = {errno.ENOENT: N_("no such file or directory"), errno.EACCES: N_("permission denied"),
          errno.EPERM: N_("operation not permitted"), errno.ENOSPC: N_("no space left on the device"),
          errno.EISDIR: N_("is a directory"), errno.ENOTDIR: N_("not a directory"),
          errno.EEXIST: N_("file exists"), errno.EROFS: N_("read-only file system")}


def _os_error(e):
    """An OSError in one line: the system's words (``[Errno 2] No such file or directory: 'x'``) in the
    current language for the common errors; a message of lelib's own (``DiskFull``) as it is."""
    if e.strerror is None:
        return str(e)
    if e.errno in _ERRNO and e.strerror == os.strerror(e.errno):
        what = _(_ERRNO[e.errno])
    else:
        what = e.strerror
    return f"{e.filename}: {what}" if e.filename else what


_TIP_HELP = N_("a URDF model's last link (default: the end of its longest chain)")


#: the commands of this module; the others come from the plugins (``register(subparsers)``)
CORE_COMMANDS = ("coefficients", "evaluate", "export", "models")


def build_parser(plugins=True):
    """The parser of every command; ``plugins=False``: the core commands alone (the plugins'
    modules import nbgrader and Jupyter, seconds of start-up a core command does not need)."""
    p = _Parser(prog="lelib", description=_("Lagrange–Euler analysis of inertial forces (Krakhmalev, 2012)"))
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    c = sub.add_parser("coefficients", help=_("every non-zero coefficient of a model, in the paper's notation"))
    c.add_argument("model", help=_("built-in model name, model file or URDF file"))
    c.add_argument("--json", action="store_true", help=_("one JSON object: name -> sympy string"))
    c.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help=_("give a parameter a value (repeatable)"))
    c.add_argument("--tip", metavar="LINK", help=_(_TIP_HELP))
    c.set_defaults(func=cmd_coefficients)

    e = sub.add_parser("evaluate", help=_("M, S, K, C, QG, QD, QM, QS, QK at one configuration"),
                       description=_("Evaluate the terms of eq. (1) and the kinetostatic split (7) at one "
                                     "configuration.  Give each vector as n numbers separated by spaces or "
                                     "commas; a list may begin with a minus sign: --q -0.5,0.2,0.1 or "
                                     "--q -0.5 0.2 0.1."))
    e.add_argument("model", help=_("built-in model name, model file or URDF file"))
    e.add_argument("--q", nargs="+", required=True, metavar="Q",
                   help=_("joint values q_1 … q_n (rad for revolute, m for prismatic joints)"))
    e.add_argument("--qd", nargs="+", metavar="QD", help=_("joint velocities (default 0)"))
    e.add_argument("--qdd", nargs="+", metavar="QDD", help=_("joint accelerations (default 0)"))
    e.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help=_("give a parameter a value (repeatable; the others take their defaults)"))
    e.add_argument("--json", action="store_true", help=_("one JSON object: name -> nested lists"))
    e.add_argument("--tip", metavar="LINK", help=_(_TIP_HELP))
    e.set_defaults(func=cmd_evaluate)

    x = sub.add_parser("export", help=_("write a numeric model as URDF"))
    x.add_argument("model", help=_("built-in model name, model file or URDF file"))
    x.add_argument("--urdf", action="store_true", help=_("write URDF (the format to export)"))
    x.add_argument("-o", "--output", metavar="FILE", help=_("write to FILE (default: stdout)"))
    x.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help=_("give a parameter a value (repeatable; the others take their defaults)"))
    x.add_argument("--tip", metavar="LINK", help=_(_TIP_HELP))
    x.set_defaults(func=cmd_export)

    ml = sub.add_parser("models", help=_("list the built-in models"))
    ml.set_defaults(func=cmd_models)

    if not plugins:
        return p
    # modules that contribute subcommands: each has register(subparsers) -> None
    from . import reproduce
    from .grading import feedback, grader, solutions, variantplan
    for module in (reproduce, grader, feedback, solutions, variantplan):
        module.register(sub)
    return p


def _command(argv):
    """The command word of ``argv`` (its first token that is not an option), or None."""
    return next((a for a in argv if not a.startswith("-")), None)


def main(argv=None):
    with _argparse_speaks(language()):
        return _main(argv)


def _main(argv):
    argv = _vectors_joined(sys.argv[1:] if argv is None else list(argv))
    parser = build_parser(plugins=_command(argv) not in CORE_COMMANDS)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:
        # the reader (`| head`) closed the pipe: not an error; silence the flush at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (UsageError, ValueError, TypeError, KeyError, OSError) as e:   # OSError: a missing
        # directory, a full disk, a permission: the message names the path and the fix
        text = _os_error(e) if isinstance(e, OSError) else str(e)
        msg = text.strip().splitlines()[0] if text.strip() else type(e).__name__
        if isinstance(e, KeyError):
            msg = msg.strip("'\"")
        print(_("lelib {command}: error: {message}").format(command=args.command, message=msg), file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
