"""The checks: symbolic answers (scalars, matrices), numbers, arrays, choices, named exercises."""
from __future__ import annotations

import itertools
import math
import os

import numpy as np
import sympy as sp

from .diagnose import diagnose
from .normalize import allowed_symbols, as_float, as_matrix, as_scalar_expr, canonical, describe, natural
from .probe import N_PROBES, Probe, close, floats_to_rationals, high_precision_zero, proved_zero, seed_of, terms
from .result import result, type_error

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
    ranges : dict name → kind (``'angle'``, ``'length'``, ``'mass'``, ``'positive'``,
        ``'real'``) or ``(lo, hi)``; default: ``q<i>`` angles, positive symbols
        positive, others real (see :data:`RANGES`)
    name : how the feedback calls the answer (``'m311'``)
    reveal : append the reference to the message (and to ``details['reference']``)
    n_probes, seed : number of random probe points and their seed (default: derived from
        ``name``, so a check is reproducible)
    time_limit : seconds for the symbolic confirmation of a numerically equal answer

    Returns
    -------
    CheckResult
    """
    if isinstance(reference, (list, tuple, np.ndarray)):
        reference = sp.Matrix(reference)
    reference = sp.sympify(reference)
    if isinstance(reference, sp.MatrixBase):
        return _check_matrix(answer, sp.ImmutableMatrix(reference), symbols, ranges, name, reveal,
                             n_probes, seed, time_limit)
    allowed = allowed_symbols(reference, symbols)
    return _check_scalar(answer, reference, allowed, ranges, name, reveal, n_probes,
                         seed_of(name, seed), time_limit)


def _check_scalar(answer, reference, allowed, ranges, name, reveal, n_probes, seed, time_limit,
                  label=None):
    label = label or name
    rev = sp.sstr(reference) if reveal else None
    expr, err = as_scalar_expr(answer, label, not reference.free_symbols)
    if err is not None:
        err.name = name
        if rev is not None:
            err.message += f" The right answer is {rev}."
            err.details["reference"] = rev
        return err
    expr, err = canonical(expr, allowed, label)
    if err is not None:
        err.name = name
        return err
    syms = sorted(allowed.values(), key=lambda s: natural(s.name))
    probe = Probe(syms, ranges, n_probes, seed)
    try:
        a, r = probe.eval([expr, reference])
    except Exception:
        return result(False, name, "it could not be evaluated numerically.", "wrong", rev)
    if not np.all(np.isfinite(r)):
        raise ValueError(f"reference for {name} is not finite on the probe ranges; give ranges")
    scale = np.maximum(np.abs(r), np.abs(a))
    tr = []
    if np.all(np.isfinite(a)):
        # cancellation inside sums: tolerance relative to the size of the largest term
        try:
            tr = terms(reference)
            big = np.max(np.abs(probe.eval(tr)), axis=0) if 0 < len(tr) <= 200 else 0.0
            scale = np.maximum(scale, big)
        except Exception:
            pass
    if close(a, r, scale + 1e-300):
        exact, had_floats = floats_to_rationals(expr)
        proved = proved_zero(exact - reference, time_limit)
        note = ""
        if had_floats:
            note = (" (It contains decimal numbers — in Python 1/3 is a float; "
                    "sp.Rational(1, 3) keeps it exact.)")
        if proved is False and not high_precision_zero(exact - reference, probe):
            return result(False, name, "it is very close to the right answer but not equal "
                                        "(tiny or decimal coefficients?).", "wrong", rev)
        details = {"confirmed": "symbolic" if proved else "numeric"}
        if proved is None:
            details["note"] = "symbolic confirmation ran out of time; accepted on numeric evidence"
        return result(True, name, "." + note if note else "", "ok", rev, **details)
    kind, text, det = diagnose(expr, reference, probe, a, r, label)
    return result(False, name, text, kind, rev, **det)


def _check_matrix(answer, reference, symbols, ranges, name, reveal, n_probes, seed, time_limit):
    rev = sp.sstr(reference) if reveal else None
    M, err = as_matrix(answer, reference.shape, name)
    if err is not None:
        if rev is not None:
            err.message += f" The right answer is {rev}."
        return err
    allowed = allowed_symbols(reference, symbols)
    wrong = []
    base = seed_of(name, seed)
    for (i, j) in itertools.product(range(reference.rows), range(reference.cols)):
        label = f"entry (row {i + 1}, column {j + 1})"
        res = _check_scalar(M[i, j], reference[i, j], allowed, ranges, name, False, n_probes,
                            base + 7 * i + j, time_limit, label=label)
        if not res.ok:
            if res.details.get("kind") in ("undefined_symbol", "undefined_function", "type"):
                return result(False, name, res.message, res.details["kind"], rev,
                               **{k: v for k, v in res.details.items() if k != "kind"})
            wrong.append((label, res))
    if not wrong:
        return result(True, name, "", "ok", rev)
    shown = []
    for label, res in wrong[:4]:
        text = res.message.split(" is not right: ", 1)[-1]
        shown.append(f"{label}: {text}")
    more = f" (and {len(wrong) - 4} more)" if len(wrong) > 4 else ""
    head = "1 entry is wrong — " if len(wrong) == 1 else f"{len(wrong)} entries are wrong — "
    return result(False, name, head + "; ".join(shown) + more, "entries", rev,
                   entries=[lbl for lbl, _ in wrong])


# ---------------------------------------------------------------------------------------
# numbers and arrays
# ---------------------------------------------------------------------------------------
def _tolerance_text(rtol, atol, unit=""):
    u = f" {unit}" if unit else ""
    parts = []
    if rtol:
        parts.append(f"{rtol * 100:.3g} % relative" if rtol >= 1e-3 else f"{rtol:g} relative")
    if atol:
        parts.append(f"{atol:g}{u} absolute")
    return "tolerance " + (" or ".join(parts) if parts else "exact")


def check_number(answer, reference, *, rtol=1e-6, atol=0.0, name="answer", unit="", reveal=False):
    """Check a numeric answer: right when ``|answer − reference| ≤ max(rtol·|reference|, atol)``.

    The feedback states the tolerance; wrong answers are told when the sign is wrong or
    they are off by a power of ten (units?) — never the right value unless ``reveal``.
    """
    ref, err = as_float(reference, "reference")
    if err is not None:
        raise TypeError(f"check_number: reference must be a number ({err.message})")
    tol_text = _tolerance_text(rtol, atol, unit)
    rev = f"{ref:.6g}{' ' + unit if unit else ''}" if reveal else None
    v, err = as_float(answer, name)
    if err is not None:
        if rev is not None:
            err.message += f" The right answer is {rev}."
        return err
    if not math.isfinite(v):
        return result(False, name, f"got {v}; expected a finite number.", "not_finite", rev)
    tol = max(rtol * abs(ref), atol)
    if abs(v - ref) <= tol:
        return result(True, name, f" ({tol_text}).", "ok", rev, tolerance=tol)
    text = f"it is outside the {tol_text}"
    kind = "tolerance"
    if ref != 0 and abs(v + ref) <= tol:
        text, kind = "the sign is wrong", "sign"
    elif ref != 0 and v != 0:
        k = math.log10(abs(v / ref))
        if abs(k - round(k)) < 1e-6 and round(k) != 0 and v * ref > 0:
            text, kind = f"it is off by a factor of 10^{round(k):d} (units?)", "factor"
        elif abs(v / ref) < 2 and abs(v / ref) > 0.5:
            text += f" (relative error {abs(v - ref) / abs(ref):.2g})"
    return result(False, name, text + ".", kind, rev, tolerance=tol)


def check_array(answer, reference, *, rtol=1e-6, atol=0.0, name="answer", unit="", reveal=False):
    """Check a numeric array element-wise (same shape; tolerance as :func:`check_number`).

    The feedback states the tolerance, how many values are off and where the worst is
    (0-based index), a global sign error or a permuted order — not the right values.
    """
    ref = np.asarray(reference, dtype=float)
    tol_text = _tolerance_text(rtol, atol, unit)
    rev = np.array2string(ref, precision=6) if reveal else None
    if answer is None or isinstance(answer, (str, bool, dict, set)) or (
            isinstance(answer, sp.Basic) and not isinstance(answer, sp.MatrixBase)):
        r = type_error(name, f"got {describe(answer)}; expected an array of shape {ref.shape}.")
        return r
    if isinstance(answer, sp.MatrixBase):
        if answer.free_symbols:
            return type_error(name, "got a Matrix with symbols; substitute the numerical values.")
        answer = np.array(answer.tolist(), dtype=float).reshape(answer.shape)
    try:
        a = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        return type_error(name, f"got {describe(answer)} whose items are not all numbers; "
                                 f"expected an array of shape {ref.shape}.")
    if a.shape != ref.shape:
        if a.size == ref.size:
            return type_error(name, f"got shape {a.shape}; expected {ref.shape} (reshape it?).", "shape")
        return type_error(name, f"got shape {a.shape}; expected {ref.shape}.", "shape")
    if not np.all(np.isfinite(a)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        return result(False, name, f"it has non-finite values (first at index {list(bad)}).",
                       "not_finite", rev)
    tol = np.maximum(rtol * np.abs(ref), atol)
    off = np.abs(a - ref) > tol
    if not off.any():
        return result(True, name, f" ({tol_text}).", "ok", rev)
    if np.all(np.abs(a + ref) <= tol) and np.any(ref != 0):
        return result(False, name, "the sign is wrong.", "sign", rev)
    if a.ndim >= 1 and a.shape[0] > 1 and np.allclose(np.sort(a, axis=0), np.sort(ref, axis=0),
                                                       rtol=rtol, atol=atol):
        return result(False, name, "the values are right but in the wrong order.", "order", rev)
    err = np.abs(a - ref) / np.maximum(tol, 1e-300)
    worst = tuple(int(i) for i in np.unravel_index(np.argmax(err), a.shape))
    n = int(off.sum())
    return result(False, name, f"{n} of {a.size} values {'is' if n == 1 else 'are'} outside the "
                                f"{tol_text}; the worst "
                                f"is at index {list(worst)}.", "tolerance", rev,
                   count=n, worst=list(worst))


def check_choice(answer, reference, choices, *, name="answer", reveal=False):
    """Check a one-of-several answer (case- and blank-insensitive strings)."""
    norm = lambda s: " ".join(str(s).lower().split())
    opts = [norm(c) for c in choices]
    rev = str(reference) if reveal else None
    if not isinstance(answer, str):
        return type_error(name, f"got {describe(answer)}; expected one of the strings "
                                 f"{', '.join(repr(c) for c in choices)}.")
    if norm(answer) not in opts:
        return type_error(name, f"{answer!r} is not one of {', '.join(repr(c) for c in choices)}.")
    ok = norm(answer) == norm(reference)
    return result(ok, name, "" if ok else "that is not the right choice.", "ok" if ok else "wrong", rev)


def check(name, answer, *, reveal=False):
    """Check the answer to a named exercise.

    ``name`` is a coefficient of the paper's 3-DOF example (``m111`` … ``m333``,
    ``s221`` … ``s331``, ``k211`` … ``k312``, totals ``m11`` …, ``QG1``…``QG3``; the
    reference is :func:`lelib.coefficient` of ``load_model('paper-3dof')``), or the name
    of an exercise of :mod:`lelib.teach.exercises` (``A01``, ``H_tube``, ``QD_peak`` …).
    Symbols are matched by name: ``q1 q2 q3 m1 m2 m3 R1 l1 l2 l3 a2 g``.
    """
    from .. import exercises
    if not isinstance(name, str):
        raise TypeError(f"name: expected an exercise name such as 'm311', got {type(name).__name__}")
    ex = exercises.get(name)
    return ex.check(answer, reveal=reveal)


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
    print(res.message)
    return res
