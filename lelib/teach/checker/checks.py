"""The checks: symbolic answers (scalars, matrices), numbers, arrays, choices, named exercises."""
from __future__ import annotations

import itertools
import math
import os
import sys

import numpy as np
import sympy as sp

from .diagnose import diagnose
from .normalize import allowed_symbols, as_float, as_matrix, as_scalar_expr, canonical, describe, natural
from .probe import (N_PROBES, Probe, branch_args, close, floats_to_rationals, high_precision_zero,
                    kind_of, proved_zero, quick_zero, seed_of, terms)
from ...i18n import gettext as _, ngettext
from .result import code, result, reveal_text, type_error

__all__ = ["check_expression", "check_number", "check_array", "check_choice", "check", "assert_answer"]


def check_expression(answer, reference, symbols=None, *, ranges=None, name="answer", reveal=False,
                     n_probes=N_PROBES, seed=None, time_limit=5.0):
    """Check a symbolic answer (an expression or a Matrix) against ``reference``.

    Parameters
    ----------
    answer : the student's object (anything: wrong types get a clear message)
    reference : sympy expression or Matrix
    symbols : sympy Symbols or names the answer may use (besides the reference's own);
        matched by *name*, so assumptions (``positive=True``) do not matter
    ranges : dict name → kind (``'angle'``, ``'coordinate'`` — a prismatic joint coordinate,
        either sign —, ``'length'``, ``'mass'``, ``'positive'``, ``'real'``) or ``(lo, hi)``,
        the symbol's whole domain; default: ``q<i>`` angles, positive symbols positive,
        others real (see :data:`~lelib.teach.checker.probe.RANGES` and ``DOMAINS``: each
        kind is probed over its whole domain, a given pair over that interval)
    name : how the feedback calls the answer (``'m311'``)
    reveal : append the reference to the message (and to ``details['reference']``)
    n_probes, seed : number of random probe points and their seed (default: derived from
        ``name``, so a check is reproducible)
    time_limit : seconds for the symbolic confirmation of a numerically equal answer

    An answer is first compared by expansion (a proof, cheap); otherwise at seeded random
    points over each symbol's whole domain, with more points on both sides of any ``Abs``,
    ``sign``, ``Piecewise`` … switch; equality found there is confirmed symbolically, and
    when sympy cannot prove it, at fresh points and to 40 digits.

    Returns
    -------
    CheckResult
    """
    if isinstance(reference, (list, tuple, np.ndarray)):
        reference = sp.Matrix(reference)
    reference = sp.sympify(reference)
    for nm in ranges or {}:                    # a bad range is the caller's error, said at once
        kind_of(sp.Symbol(nm), ranges)
    if isinstance(reference, sp.MatrixBase):
        return _check_matrix(answer, sp.ImmutableMatrix(reference), symbols, ranges, name, reveal,
                             n_probes, seed, time_limit)
    allowed = allowed_symbols(reference, symbols)
    return _check_scalar(answer, reference, allowed, ranges, name, reveal, n_probes,
                         seed_of(name, seed), time_limit)


def _check_scalar(answer, reference, allowed, ranges, name, reveal, n_probes, seed, time_limit,
                  label=None, hide_zero=False):
    label = label or name
    rev = sp.sstr(reference) if reveal else None
    expr, err = as_scalar_expr(answer, label, not reference.free_symbols)
    if err is not None:
        err.name = name
        if rev is not None:
            err.message += reveal_text(rev)
            err.details["reference"] = rev
        return err
    expr, err = canonical(expr, allowed, label)
    if err is not None:
        err.name = name
        return err
    exact, had_floats = floats_to_rationals(expr)
    note = " " + _("(It contains decimal numbers — in Python `1/3` is a float; `sp.Rational(1, 3)` "
                   "keeps it exact.)") if had_floats else ""
    if not had_floats and quick_zero(expr - reference):          # a proof, before any probing
        return result(True, name, "", "ok", rev, confirmed="symbolic")
    syms = sorted(allowed.values(), key=lambda s: natural(s.name))
    probe = Probe(syms, ranges, n_probes, seed)
    branches = branch_args(expr) + branch_args(reference)
    probe.cover(branches)
    try:
        a, r = probe.eval([expr, reference])
    except Exception:
        return result(False, name, _("it could not be evaluated numerically."), "wrong", rev)
    if not np.all(np.isfinite(r)):
        raise ValueError(f"reference for {name} is not finite on the probe ranges; give ranges")
    scale = _scale(probe, reference, a, r)
    if close(a, r, scale + 1e-300):
        proved = proved_zero(exact - reference, time_limit)
        details = {"confirmed": "symbolic" if proved else "numeric"}
        if not proved:
            # not proven: more points over the whole domain, then 40 digits at a few of them
            fresh = probe.fresh(seed + 1)
            fresh.cover(branches)
            fa, fr = fresh.eval([expr, reference])
            fscale = _scale(fresh, reference, fa, fr)
            if not close(fa, fr, fscale + 1e-300):
                kind, text, det = diagnose(expr, reference, fresh, fa, fr, label, hide_zero)
                return result(False, name, text, kind, rev, **det)
            if proved is False and not high_precision_zero(exact - reference, fresh):
                return result(False, name, _("it is very close to the right answer but not equal "
                                             "(tiny or decimal coefficients?)."), "wrong", rev)
            if proved is None:
                details["note"] = "symbolic confirmation ran out of time; accepted on numeric evidence"
        return result(True, name, "." + note if note else "", "ok", rev, **details)
    kind, text, det = diagnose(expr, reference, probe, a, r, label, hide_zero)
    return result(False, name, text, kind, rev, **det)


def _scale(probe, reference, a, r):
    """Tolerance scale at each point: cancellation inside sums is judged against the size of
    the reference's largest term."""
    scale = np.maximum(np.abs(r), np.abs(a))
    if np.all(np.isfinite(a)):
        try:
            tr = terms(reference)
            if 0 < len(tr) <= 200:
                scale = np.maximum(scale, np.max(np.abs(probe.eval(tr)), axis=0))
        except Exception:
            pass
    return scale


def _entry_text(res):
    text = res.reason
    return text[:-1] if text.endswith(".") else text


def _check_matrix(answer, reference, symbols, ranges, name, reveal, n_probes, seed, time_limit):
    rev = f"Matrix({sp.sstr(reference.tolist())})" if reveal else None     # one line, pastable
    M, err = as_matrix(answer, reference.shape, name)
    if err is not None:
        if rev is not None:
            err.message += reveal_text(rev)
            err.details["reference"] = rev
        return err
    allowed = allowed_symbols(reference, symbols)
    wrong = []
    base = seed_of(name, seed)
    for (i, j) in itertools.product(range(reference.rows), range(reference.cols)):
        label = _("entry (row {row}, column {column})").format(row=i + 1, column=j + 1)
        res = _check_scalar(M[i, j], reference[i, j], allowed, ranges, name, False, n_probes,
                            base + 7 * i + j, time_limit, label=label, hide_zero=True)
        if not res.ok:
            if res.details.get("kind") in ("undefined_symbol", "undefined_function", "type"):
                return result(False, name, res.message, res.details["kind"], rev,
                               **{k: v for k, v in res.details.items() if k != "kind"})
            wrong.append(((i + 1, j + 1), label, res))
    if not wrong:
        return result(True, name, "", "ok", rev)
    if len(wrong) > 1 and reference.rows == reference.cols and _transposed(M, reference, allowed, ranges,
                                                                           n_probes, base):
        return result(False, name, _("it is the transpose of the right matrix (rows and columns "
                                     "exchanged)."), "transposed", rev,
                      entries=[lbl for _, lbl, _ in wrong], positions=[p for p, _, _ in wrong])
    shown = [f"{label}: {_entry_text(res)}" for _p, label, res in wrong[:4]]
    more = " " + _("(and {count} more)").format(count=len(wrong) - 4) if len(wrong) > 4 else ""
    head = ngettext("{count} entry is wrong — ", "{count} entries are wrong — ", len(wrong)).format(
        count=len(wrong))
    return result(False, name, head + "; ".join(shown) + more + ".", "entries", rev,
                  entries=[lbl for _, lbl, _ in wrong], positions=[p for p, _, _ in wrong],
                  entry_kinds=[res.details.get("kind") for _, _, res in wrong])


def _transposed(M, reference, allowed, ranges, n_probes, seed):
    """Whether the answer's transpose is the reference (numerically, at probe points)."""
    try:
        T = sp.Matrix(M).T
        ents = []
        for e in T:
            e, err = canonical(sp.sympify(e), allowed, "entry")
            if err is not None:
                return False
            ents.append(e)
        syms = sorted(allowed.values(), key=lambda s: natural(s.name))
        probe = Probe(syms, ranges, n_probes, seed)
        vals = probe.eval(ents + list(reference))
    except Exception:
        return False
    a, r = vals[:len(ents)], vals[len(ents):]
    scale = np.maximum(np.abs(a), np.abs(r)) + 1.0
    return bool(np.all(np.isfinite(a)) and np.all(np.abs(a - r) <= 1e-9 * scale))


# ---------------------------------------------------------------------------------------
# numbers and arrays
# ---------------------------------------------------------------------------------------
def digits_tolerance(ref, digits):
    """How far a value rounded to ``digits`` significant digits can be from ``ref``: half a unit
    in its last digit (0 when ``digits`` is None or ``ref`` is 0)."""
    if not digits or ref == 0 or not math.isfinite(ref):
        return 0.0
    e = math.floor(math.log10(abs(ref)))
    return 0.5 * 10.0 ** (e - int(digits) + 1) * (1 + 1e-9)


def _tolerance(ref, rtol, atol, digits):
    return max(rtol * abs(ref), atol, digits_tolerance(ref, digits))


def _tolerance_text(rtol, atol, unit="", digits=None, dtol=0.0):
    u = f" {unit}" if unit else ""
    parts = []
    if rtol:
        parts.append(_("{rtol} relative").format(rtol=f"{rtol * 100:.3g} %" if rtol >= 1e-3 else f"{rtol:g}"))
    if atol:
        parts.append(_("{atol} absolute").format(atol=f"{atol:g}{u}"))
    if digits:
        parts.append(ngettext("{digits} significant digit", "{digits} significant digits", int(digits)).format(
            digits=int(digits)) + (f" (±{dtol:.1g}{u})" if dtol else ""))
    return _("tolerance {what}").format(what=_(" or ").join(parts) if parts else _("exact"))


def _within(v, ref, tol):
    """THE acceptance test of a number — the reveal prints a value that passes it."""
    return abs(v - ref) <= tol


def shown_number(x, tol):
    """``x`` with the fewest significant digits (6 at least) that still pass :func:`_within`
    its own tolerance: what a reveal prints, so that the printed value is always accepted."""
    x = float(x)
    if not math.isfinite(x):
        return repr(x)
    for p in range(6, 18):
        s = f"{x:.{p}g}"
        if _within(float(s), x, tol):
            return s
    return repr(x)


def check_number(answer, reference, *, rtol=1e-6, atol=0.0, name="answer", unit="", reveal=False,
                 digits=None):
    """Check a numeric answer: right when ``|answer − reference| ≤ max(rtol·|reference|, atol,
    d)``, where d is half a unit in the last of ``digits`` significant digits of the reference
    (``digits=3``: a value rounded by hand to 3 significant digits passes).

    The feedback states the tolerance; wrong answers are told when the sign is wrong or
    they are off by a power of ten (units?) — never the right value unless ``reveal``, and
    the value a reveal prints always passes.
    """
    ref, err = as_float(reference, "reference")
    if err is not None:
        raise TypeError(f"check_number: reference must be a number ({err.message})")
    tol = _tolerance(ref, rtol, atol, digits)
    tol_text = _tolerance_text(rtol, atol, unit, digits, digits_tolerance(ref, digits))
    rev = f"{shown_number(ref, tol)}{' ' + unit if unit else ''}" if reveal else None
    v, err = as_float(answer, name)
    if err is not None:
        return _with_reveal(err, rev)
    if not math.isfinite(v):
        return result(False, name, _("got {value}; expected a finite number.").format(value=v), "not_finite", rev)
    if _within(v, ref, tol):
        return result(True, name, f" ({tol_text}).", "ok", rev, tolerance=tol)
    text = _("it is outside the {tolerance}").format(tolerance=tol_text)
    kind = "tolerance"
    if ref != 0 and _within(-v, ref, tol):
        text, kind = _("the sign is wrong"), "sign"
    elif ref != 0 and v != 0:
        k = round(math.log10(abs(v / ref)))
        if k != 0 and abs(k) <= 12 and _within(v / 10.0 ** k, ref, tol * (1 + 1e-9)):
            text, kind = _("it is off by a factor of 10^{power} (units?)").format(power=f"{k:d}"), "factor"
        elif not digits and _within(v, ref, digits_tolerance(ref, 3)):
            text += " " + _("— it agrees with the right value to 3 significant digits: compute it rather "
                            "than round it")
        elif abs(v / ref) < 2 and abs(v / ref) > 0.5:
            text += " " + _("(relative error {error})").format(error=f"{abs(v - ref) / abs(ref):.2g}")
    return result(False, name, text + ".", kind, rev, tolerance=tol)


def check_array(answer, reference, *, rtol=1e-6, atol=0.0, name="answer", unit="", reveal=False,
                digits=None):
    """Check a numeric array element-wise (same shape; tolerance as :func:`check_number`).

    The feedback states the tolerance, how many values are off and where the worst is
    (a numpy index, 0-based), a global sign error or a permuted order — not the right values,
    unless ``reveal``: then they are printed as a nested list that passes when pasted back.
    """
    ref = np.asarray(reference, dtype=float)
    tol_text = _tolerance_text(rtol, atol, unit, digits)
    rev = _shown_array(ref, rtol, atol, digits) if reveal else None
    if answer is None or isinstance(answer, (str, bool, dict, set)) or (
            isinstance(answer, sp.Basic) and not isinstance(answer, sp.MatrixBase)):
        return _with_reveal(type_error(name, _("got {what}; expected an array of shape {shape}.").format(
            what=describe(answer), shape=ref.shape)), rev)
    if isinstance(answer, sp.MatrixBase):
        if answer.free_symbols:
            return _with_reveal(type_error(name, _("got a Matrix with symbols; substitute the numerical "
                                                   "values.")), rev)
        answer = np.array(answer.tolist(), dtype=float).reshape(answer.shape)
    try:
        a = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        return _with_reveal(type_error(name, _("got {what} whose items are not all numbers; expected an "
                                               "array of shape {shape}.").format(what=describe(answer),
                                                                                 shape=ref.shape)), rev)
    if a.shape != ref.shape:
        if a.size == ref.size:
            return _with_reveal(type_error(name, _("got shape {got}; expected {shape} (reshape it?).").format(
                got=a.shape, shape=ref.shape), "shape"), rev)
        return _with_reveal(type_error(name, _("got shape {got}; expected {shape}.").format(
            got=a.shape, shape=ref.shape), "shape"), rev)
    if not np.all(np.isfinite(a)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        return result(False, name, _("it has non-finite values (first at index {index}).").format(
            index=list(bad)), "not_finite", rev)
    tol = np.vectorize(lambda x: _tolerance(x, rtol, atol, digits), otypes=[float])(ref) if ref.size \
        else np.zeros(ref.shape)
    off = ~_within(a, ref, tol)
    if not off.any():
        return result(True, name, f" ({tol_text}).", "ok", rev)
    if np.all(_within(-a, ref, tol)) and np.any(ref != 0):
        return result(False, name, _("the sign is wrong."), "sign", rev)
    if a.ndim >= 1 and a.shape[0] > 1 and np.allclose(np.sort(a, axis=0), np.sort(ref, axis=0),
                                                       rtol=rtol, atol=atol):
        return result(False, name, _("the values are right but in the wrong order."), "order", rev)
    err = np.abs(a - ref) / np.maximum(tol, 1e-300)
    worst = tuple(int(i) for i in np.unravel_index(np.argmax(err), a.shape))
    n = int(off.sum())
    text = ngettext("{count} of {size} values is outside the {tolerance}; the worst is at index {index} "
                    "(0-based, as numpy counts).",
                    "{count} of {size} values are outside the {tolerance}; the worst is at index {index} "
                    "(0-based, as numpy counts).", n).format(count=n, size=a.size, tolerance=tol_text,
                                                             index=list(worst))
    return result(False, name, text, "tolerance", rev, count=n, worst=list(worst))


def _with_reveal(r, rev):
    if rev is not None:
        r.message += reveal_text(rev)
        r.details["reference"] = rev
    return r


def _shown_array(ref, rtol, atol, digits):
    """The reference as a nested list of numbers, each printed so that it passes."""
    fmt = lambda x: shown_number(x, _tolerance(float(x), rtol, atol, digits))
    if ref.ndim == 0:
        return fmt(ref)
    return np.array2string(ref, separator=", ", threshold=sys.maxsize, max_line_width=10 ** 9,
                           formatter={"float_kind": fmt})


def check_choice(answer, reference, choices, *, name="answer", reveal=False):
    """Check a one-of-several answer (case- and blank-insensitive strings)."""
    norm = lambda s: " ".join(str(s).lower().split())
    opts = [norm(c) for c in choices]
    rev = str(reference) if reveal else None
    listed = ", ".join(f"`{c!r}`" for c in choices)
    if not isinstance(answer, str) or norm(answer) not in opts:
        text = (_("{answer} is not one of {choices}.").format(answer=code(repr(answer)), choices=listed)
                if isinstance(answer, str) else
                _("got {what}; expected one of the strings {choices}.").format(what=describe(answer),
                                                                               choices=listed))
        return _with_reveal(type_error(name, text), rev)
    ok = norm(answer) == norm(reference)
    return result(ok, name, "" if ok else _("that is not the right choice."), "ok" if ok else "wrong", rev)


def check(name, answer, *, reveal=False, hint=False):
    """Check the answer to a named exercise.

    ``name`` is a coefficient of the paper's 3-DOF example (``m111`` … ``m333``,
    ``s221`` … ``s331``, ``k211`` … ``k312``, totals ``m11`` …, ``QG1``…``QG3``; the
    reference is :func:`lelib.coefficient` of ``load_model('paper-3dof')``), or the name
    of an exercise of :mod:`lelib.teach.exercises` (``A01``, ``H_tube``, ``QD_peak``, the
    course's ``ex3.1`` …).  Symbols are matched by name: ``q1 q2 q3 m1 m2 m3 R1 l1 l2 l3 a2 g``.
    ``hint=True`` adds the exercise's next hint to the feedback of a wrong answer; the check
    is recorded in the student's progress (:mod:`lelib.teach.progress`).
    """
    from .. import exercises, progress
    if not isinstance(name, str):
        raise TypeError(f"name: expected an exercise name such as 'm311', got {type(name).__name__}")
    ex = exercises.get(name)
    return progress.after_check(name, ex.check(answer, reveal=reveal), answered=answer is not None,
                                hint=hint, reveal=reveal, exercise=ex)


def assert_answer(name, answer, *, reveal=False):
    """:func:`check`, raising ``AssertionError`` with the feedback unless the answer is right.

    For test cells: the message says what is wrong, not what is right (unless ``reveal``).
    Inside a grading kernel (``LELIB_GRADING=1``, set by
    :class:`lelib.grading.kernelmanager.GradingKernelManager`) it does nothing: there the
    verdict is computed outside the kernel, and checking twice would only cost time.
    """
    __tracebackhide__ = True
    if os.environ.get("LELIB_GRADING") == "1":
        return None
    res = check(name, answer, reveal=reveal)
    if not res.ok:
        raise AssertionError(res.message)
    print(res.message)      # returns nothing: nbgrader's Validate would try to score a value
