"""The ``lelib`` command line.

    lelib coefficients MODEL [--json]
    lelib evaluate MODEL --q Q... [--qd ...] [--qdd ...] [--set NAME=VALUE ...] [--json]
    lelib export MODEL --urdf [-o FILE] [--set NAME=VALUE ...]
    lelib models

MODEL is a built-in name (``lelib models``), a model file (YAML/JSON) or a URDF file
(``--tip LINK`` chooses its chain's last link).  Bad input
exits with code 2 and one line on stderr saying what is wrong.

Other modules add their own subcommands through ``register(subparsers)`` functions
listed in ``_PLUGINS`` (``reproduce``, ``grade``, ``solutions`` …).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import warnings

import numpy as np

from .expressions import parse_number

__all__ = ["main", "UsageError"]



class UsageError(Exception):
    """Bad input from the command line: printed as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _model(spec, sets=(), tip=None):
    from .models import load_model
    with warnings.catch_warnings(record=True) as caught:     # a URDF's locked branches: one line
        warnings.simplefilter("always")
        m = load_model(spec, tip=tip)
    for w in caught:
        print(f"lelib: warning: {w.message}", file=sys.stderr)
    if sets:
        vals = {}
        for s in sets:
            if "=" not in s:
                raise UsageError(f"--set {s!r}: expected NAME=VALUE, e.g. --set m3=2.5")
            k, v = s.split("=", 1)
            try:
                vals[k.strip()] = parse_number(v, where=f"--set {k.strip()}")   # exact, never eval
            except ValueError as e:
                raise UsageError(f"{e} (--set NAME=VALUE with a number, e.g. --set m3=2.5)") from None
        m = m.subs(vals)
    return m


def _floats(vals, name, n):
    if vals is None:
        return np.zeros(n)
    out = []
    for v in vals:
        for part in str(v).replace(",", " ").split():
            try:
                out.append(float(part))
            except ValueError:
                raise UsageError(f"{name}: {part!r} is not a number") from None
    if len(out) != n:
        raise UsageError(f"{name}: expected {n} values for this model, got {len(out)}")
    if not np.all(np.isfinite(out)):
        raise UsageError(f"{name}: values must be finite")
    return np.array(out)


def cmd_coefficients(args):
    import sympy as sp
    from . import dynamics
    m = _model(args.model, args.set, args.tip)
    coeffs = dynamics.coefficients(m)
    if args.json:
        print(json.dumps({k: sp.sstr(v) for k, v in coeffs.items()}, indent=2))
        return 0
    print(f"# {m.name}: non-zero coefficients (1-based: m_kij, s_kij, k_kih per link; totals; gravity)")
    pr = ", ".join(f"h={h}:({l},{t})" for h, (l, t) in enumerate(__import__("lelib").pairs(m.n), 1))
    if pr:
        print(f"# K columns: {pr}")
    width = max(len(k) for k in coeffs) if coeffs else 0
    for k, v in coeffs.items():
        print(f"{k:<{width}} = {sp.sstr(v)}")
    return 0


def cmd_evaluate(args):
    from . import dynamics
    m = _model(args.model, args.set, args.tip)
    if not m.is_numeric:
        try:
            m = m.numeric()
        except ValueError as e:
            raise UsageError(f"{e} (use --set NAME=VALUE)") from None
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
    print(f"# {m.name} at q = {q.tolist()}, qd = {qd.tolist()}, qdd = {qdd.tolist()}")
    for k, v in out.items():
        print(f"{k} =\n{np.asarray(v)}")
    return 0


def cmd_export(args):
    from .urdf import to_urdf
    if not args.urdf:
        raise UsageError("choose a format: --urdf")
    m = _model(args.model, args.set, args.tip)
    if not m.is_numeric:
        try:
            m = m.numeric()
        except ValueError as e:
            raise UsageError(f"{e} (use --set NAME=VALUE)") from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        text = to_urdf(m)
    for w in caught:
        print(f"lelib export: warning: {w.message}", file=sys.stderr)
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
        print(f"{name:<12} n={m.n} {kinds:<7} {m.description}")
    return 0


_TIP_HELP = "a URDF model's last link (default: the end of its longest chain)"


def build_parser():
    p = _Parser(prog="lelib", description="Lagrange–Euler analysis of inertial forces (Krakhmalev, 2012)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    c = sub.add_parser("coefficients", help="every non-zero coefficient of a model, in the paper's notation")
    c.add_argument("model", help="built-in model name, model file or URDF file")
    c.add_argument("--json", action="store_true", help="one JSON object: name -> sympy string")
    c.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="give a parameter a value (repeatable)")
    c.add_argument("--tip", metavar="LINK", help=_TIP_HELP)
    c.set_defaults(func=cmd_coefficients)

    e = sub.add_parser("evaluate", help="M, S, K, C, QG, QD, QM, QS, QK at one configuration")
    e.add_argument("model")
    e.add_argument("--q", nargs="+", required=True, help="joint values (n numbers)")
    e.add_argument("--qd", nargs="+", help="joint velocities (default 0)")
    e.add_argument("--qdd", nargs="+", help="joint accelerations (default 0)")
    e.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    e.add_argument("--json", action="store_true")
    e.add_argument("--tip", metavar="LINK", help=_TIP_HELP)
    e.set_defaults(func=cmd_evaluate)

    x = sub.add_parser("export", help="write a numeric model as URDF")
    x.add_argument("model", help="built-in model name, model file or URDF file")
    x.add_argument("--urdf", action="store_true", help="write URDF (the format to export)")
    x.add_argument("-o", "--output", metavar="FILE", help="write to FILE (default: stdout)")
    x.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="give a parameter a value (repeatable; the others take their defaults)")
    x.add_argument("--tip", metavar="LINK", help=_TIP_HELP)
    x.set_defaults(func=cmd_export)

    ml = sub.add_parser("models", help="list the built-in models")
    ml.set_defaults(func=cmd_models)

    # modules that contribute subcommands: each has register(subparsers) -> None
    from . import reproduce
    from .grading import grader, solutions
    for module in (reproduce, grader, solutions):
        module.register(sub)
    return p


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:
        # the reader (`| head`) closed the pipe: not an error; silence the flush at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (UsageError, ValueError, TypeError, KeyError, OSError) as e:
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        if isinstance(e, KeyError):
            msg = msg.strip("'\"")
        print(f"lelib {args.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
