"""Answer checking — the ONE implementation behind the course's self-checks and the graders.

An answer is right when it equals the reference *up to algebra*: it is first compared
with the reference by seeded random numeric probing over the parameters' physical
ranges (masses and lengths > 0, angles any real, prismatic coordinates lengths), then
an equality found numerically is confirmed symbolically under a time limit.  Any
equivalent form passes (expanded, factored, ``cos²`` written as ``1 − sin²`` …).  A
wrong answer gets *specific* feedback — a sign error, a constant factor, a missing or
extra dependence on a variable, a missing, extra or mis-signed term — without showing
the reference unless ``reveal=True``.  Anything that is not an expression (a string, a
list, ``None``, a float where an expression is expected, an equation, a function),
undefined symbols and undefined functions get a clear message, never a traceback.

Public API
----------
``check_expression(answer, reference, symbols=None, *, ranges=None, name, reveal, ...)``
    symbolic answers (scalars or matrices) → :class:`CheckResult`
``check_number(answer, reference, *, rtol, atol, name, unit, reveal)``
``check_array(answer, reference, *, rtol, atol, name, unit, reveal)``
``check_choice(answer, reference, choices, *, name, reveal)``
    numeric answers (tolerances are stated in the feedback) and one-of-several answers
``check(name, answer, *, reveal=False)``
    a named exercise: the paper-3dof coefficient names (``m111`` … ``k312``, ``QG3``,
    totals ``m11`` …) with the reference computed by :func:`lelib.coefficient`, or any
    exercise of :mod:`lelib.exercises`
``assert_answer(name, answer, *, reveal=False)``
    :func:`check`, raising ``AssertionError(feedback)`` unless right (test cells)

>>> import sympy as sp
>>> q3 = sp.Symbol('q3', real=True)
>>> m2, m3, l2, l3, q2 = sp.symbols('m2 m3 l2 l3 q2', positive=True)
>>> check('m311', m3*(l2 + q2)**2 + 2*m3*l3*(l2 + q2)*sp.cos(q3) + m3*l3**2*(1 - sp.sin(q3)**2)).ok
True
>>> check('s221', m2*q2).message
's221 is not right: the sign is wrong.'
"""
from __future__ import annotations

import itertools
import math
import numbers
import os
import re
import signal
import threading
import zlib
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

__all__ = ["CheckResult", "check_expression", "check_number", "check_array", "check_choice",
           "check", "assert_answer", "RANGES"]

#: Probe ranges by kind; ``(lo, hi)`` tuples are accepted anywhere a kind is.
RANGES = {
    "angle": (-math.pi, math.pi),     # any real; one period covers every value
    "length": (0.5, 2.0),             # lengths (and prismatic joint coordinates)
    "mass": (0.5, 2.0),
    "positive": (0.5, 2.0),
    "real": (-2.0, 2.0),
}

_N_PROBES = 16
_RTOL = 1e-9          # symbolic answers: probing tolerance (far above float round-off,
_ATOL = 1e-12         # far below any genuine difference of O(1) parameters)
_MAX_TERMS = 40       # term diagnostics only for answers of a readable size


# =======================================================================================
# result
# =======================================================================================
@dataclass
class CheckResult:
    """Outcome of a check.

    ``ok`` — right or not; ``message`` — feedback for the student (never contains the
    reference unless it was asked for); ``details`` — machine-readable facts: ``kind``
    (``'ok'``, ``'sign'``, ``'factor'``, ``'extra_term'``, ``'missing_term'``,
    ``'term_sign'``, ``'term_factor'``, ``'missing_dependence'``, ``'extra_dependence'``,
    ``'wrong'``, ``'type'``, ``'undefined_symbol'``, ``'undefined_function'``,
    ``'not_finite'``, ``'shape'``, ``'tolerance'``, ``'timeout'``, ``'no_answer'``) and, per kind,
    the variables or entries involved.  A result is truthy when ``ok``.
    """

    ok: bool
    message: str
    details: dict = field(default_factory=dict)
    name: str = "answer"

    def __bool__(self):
        return bool(self.ok)

    def __str__(self):
        return self.message

    def _repr_markdown_(self):
        mark = "✅" if self.ok else "❌"
        return f"{mark} {self.message}"

    def raise_if_wrong(self):
        """Raise ``AssertionError(message)`` unless ``ok``; returns self otherwise."""
        __tracebackhide__ = True  # IPython: show the test line, not this frame
        if not self.ok:
            raise AssertionError(self.message)
        return self


def _result(ok, name, text, kind, reveal_text=None, **details):
    msg = f"{name} is right." if ok and not text else (
        f"{name} is right{text}" if ok else f"{name} is not right: {text}")
    if reveal_text is not None:
        msg += f" The right answer is {reveal_text}."
        details["reference"] = reveal_text
    details["kind"] = kind
    return CheckResult(bool(ok), msg, details, name)


def _type_error(name, text, kind="type"):
    return CheckResult(False, f"{name}: {text}", {"kind": kind}, name)


# =======================================================================================
# time limit (symbolic confirmation)
# =======================================================================================
class _Timeout(BaseException):
    """Raised by the alarm; a BaseException so that sympy's ``except Exception`` can't eat it."""


@contextmanager
def _time_limit(seconds):
    """Interrupt the body after ``seconds`` (main thread, POSIX); elsewhere no limit.

    Nests: an enclosing limit keeps running and fires no later than it would have.
    """
    usable = (seconds and seconds > 0 and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return
    import time

    def _raise(signum, frame):
        raise _Timeout()

    start = time.monotonic()
    old_handler = signal.signal(signal.SIGALRM, _raise)
    outer = signal.getitimer(signal.ITIMER_REAL)[0]
    signal.setitimer(signal.ITIMER_REAL, min(seconds, outer) if outer > 0 else seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old_handler)
        if outer > 0:                      # re-arm the enclosing limit with what is left of it
            left = outer - (time.monotonic() - start)
            signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3))


# =======================================================================================
# answer normalisation
# =======================================================================================
def _describe(x):
    if x is None:
        return "None"
    if isinstance(x, bool):
        return f"the boolean {x}"
    if isinstance(x, str):
        s = x if len(x) <= 40 else x[:37] + "..."
        return f"the string {s!r}"
    if isinstance(x, numbers.Number) or isinstance(x, np.number):
        t = type(x).__name__
        return f"the number {x!r} ({'an' if t[0] in 'aeiou' else 'a'} {t})"
    if isinstance(x, (list, tuple)):
        return f"a {type(x).__name__} of {len(x)} item(s)"
    if isinstance(x, np.ndarray):
        return f"a numpy array of shape {x.shape}"
    if isinstance(x, sp.MatrixBase):
        return f"a {x.rows}×{x.cols} Matrix"
    if callable(x) and not isinstance(x, sp.Basic):
        return f"a function ({getattr(x, '__name__', type(x).__name__)})"
    return f"an object of type {type(x).__name__}"


def _symbol_list(names):
    return " ".join(sorted(names, key=_natural))


def _natural(s):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)]


def _as_scalar_expr(answer, name, ref_is_constant):
    """(expr, None) or (None, CheckResult explaining why ``answer`` is not usable)."""
    if answer is None:
        return None, _type_error(name, "got None — assign an expression to the variable (a function "
                                       "that prints instead of returning gives None).")
    if isinstance(answer, bool) or isinstance(answer, np.bool_):
        return None, _type_error(name, f"got {_describe(answer)}; expected a sympy expression.")
    if isinstance(answer, str):
        return None, _type_error(name, f"got {_describe(answer)}; expected a sympy expression — "
                                       "write it without quotes, in the symbols defined at the top.")
    if isinstance(answer, sp.MatrixBase) or isinstance(answer, (list, tuple, np.ndarray, dict, set)):
        return None, _type_error(name, f"got {_describe(answer)}; expected a single expression.")
    if isinstance(answer, (numbers.Number, np.number)) and not isinstance(answer, sp.Basic):
        if isinstance(answer, (complex, np.complexfloating)) and answer.imag != 0:
            return None, _type_error(name, f"got {_describe(answer)}; expected a real expression.")
        if isinstance(answer, (numbers.Integral, np.integer)):
            return sp.Integer(int(answer)), None      # 0 or 1 is an expression; diagnosed below
        if not ref_is_constant:
            return None, _type_error(name, f"got {_describe(answer)}; expected an expression in the "
                                           "problem's symbols, not a plain number.")
        return sp.sympify(float(answer.real if isinstance(answer, complex) else answer)), None
    if isinstance(answer, sp.Basic):
        if isinstance(answer, sp.Equality) or isinstance(answer, sp.core.relational.Relational):
            return None, _type_error(name, "got an equation or inequality; assign only the expression "
                                           "(the right-hand side).")
        if isinstance(answer, (sp.Tuple,)):
            return None, _type_error(name, f"got a tuple of {len(answer)} items; expected a single "
                                           "expression.")
        if not isinstance(answer, sp.Expr):
            return None, _type_error(name, f"got a sympy {type(answer).__name__}, which is not an "
                                           "algebraic expression.")
        if answer.has(sp.Integral, sp.Derivative, sp.Sum):
            try:
                with _time_limit(5):
                    answer = answer.doit()
            except (_Timeout, Exception):
                pass
            if answer.has(sp.Integral, sp.Derivative, sp.Sum):
                return None, _type_error(name, "contains an unevaluated integral, derivative or sum; "
                                               "evaluate it (.doit()) before assigning.")
        return answer, None
    if callable(answer):
        return None, _type_error(name, f"got {_describe(answer)}; call it, or assign the expression "
                                       "itself.")
    return None, _type_error(name, f"got {_describe(answer)}; expected a sympy expression.")


def _canonical(expr, allowed, name):
    """Map the answer's symbols to the reference's by name; report undefined symbols/functions."""
    undef = sorted({type(f).__name__ if not hasattr(f, "func") else str(f.func)
                    for f in expr.atoms(sp.core.function.AppliedUndef)})
    if undef:
        return None, _type_error(name, f"uses undefined function(s) {', '.join(undef)}; only sympy's "
                                       "functions (sin, cos, sqrt …) are known here.",
                                 "undefined_function")
    names = {s.name: s for s in expr.free_symbols if isinstance(s, sp.Symbol)}
    unknown = sorted(set(names) - set(allowed), key=_natural)
    if unknown:
        r = _type_error(name, f"uses undefined symbol(s) {' '.join(unknown)}; use only "
                              f"{_symbol_list(allowed)}.", "undefined_symbol")
        r.details["symbols"] = unknown
        return None, r
    if any(not isinstance(s, sp.Symbol) for s in expr.free_symbols):
        return None, _type_error(name, "contains objects that are not plain symbols.", "undefined_symbol")
    return expr.xreplace({s: allowed[n] for n, s in names.items()}), None


def _as_matrix(answer, shape, name):
    if isinstance(answer, sp.MatrixBase):
        M = answer
    elif isinstance(answer, (list, tuple, np.ndarray)):
        try:
            M = sp.Matrix(answer)
        except Exception:
            return None, _type_error(name, f"got {_describe(answer)} that is not a rectangular matrix; "
                                           f"expected a {shape[0]}×{shape[1]} sympy Matrix.")
    else:
        return None, _type_error(name, f"got {_describe(answer)}; expected a {shape[0]}×{shape[1]} "
                                       "sympy Matrix.")
    if M.shape != shape:
        if M.shape == (shape[1], shape[0]) and shape[0] != shape[1]:
            hint = " (transposed?)"
        else:
            hint = ""
        return None, _type_error(name, f"got a {M.rows}×{M.cols} matrix{hint}; expected "
                                       f"{shape[0]}×{shape[1]}.", "shape")
    return M, None


# =======================================================================================
# numeric probing
# =======================================================================================
def _range_of(sym, ranges):
    spec = (ranges or {}).get(sym.name)
    if spec is None:
        if re.fullmatch(r"q\d+", sym.name):
            spec = "angle"
        elif sym.is_positive or sym.is_nonnegative:
            spec = "positive"
        else:
            spec = "real"
    if isinstance(spec, str):
        if spec not in RANGES:
            raise ValueError(f"ranges[{sym.name!r}]: unknown kind {spec!r}; use one of "
                             f"{sorted(RANGES)} or a (lo, hi) pair")
        return RANGES[spec]
    lo, hi = (float(v) for v in spec)
    if not hi > lo:
        raise ValueError(f"ranges[{sym.name!r}]: need lo < hi, got {spec!r}")
    return lo, hi


def _seed_of(name, seed):
    return zlib.crc32(str(name).encode()) if seed is None else int(seed)


class _Probe:
    """Seeded sample points for the symbols, and vectorised evaluation on them."""

    def __init__(self, syms, ranges, n, seed):
        self.syms = list(syms)
        rng = np.random.default_rng(seed)
        self.lo_hi = [_range_of(s, ranges) for s in self.syms]
        self.n = n
        self.values = [rng.uniform(lo, hi, n) for lo, hi in self.lo_hi]
        self._alt = [rng.uniform(lo, hi, n) for lo, hi in self.lo_hi]

    def eval(self, exprs, values=None):
        """Values of a list of expressions: array (len(exprs), n); nan where undefined."""
        vals = self.values if values is None else values
        if not exprs:
            return np.zeros((0, self.n))
        f = sp.lambdify(self.syms, list(exprs), modules="numpy")
        with np.errstate(all="ignore"):
            out = f(*vals)
        rows = []
        for v in out:
            a = np.asarray(v, dtype=complex) if np.iscomplexobj(v) else np.asarray(v, dtype=float)
            a = np.broadcast_to(a, (self.n,)).astype(complex if np.iscomplexobj(a) else float)
            if np.iscomplexobj(a):
                a = np.where(np.abs(a.imag) <= 1e-12 * (1 + np.abs(a.real)), a.real, np.nan)
            rows.append(a)
        return np.array(rows, dtype=float)

    def varied(self, i):
        """The sample points with symbol i re-drawn (dependence test)."""
        vals = list(self.values)
        vals[i] = self._alt[i]
        return vals


def _close(a, r, scale, rtol=_RTOL, atol=_ATOL):
    return bool(np.all(np.isfinite(a)) and np.all(np.abs(a - r) <= rtol * scale + atol))


def _terms(expr):
    e = sp.expand(expr)
    return list(sp.Add.make_args(e)) if e != 0 else []


# =======================================================================================
# symbolic confirmation
# =======================================================================================
def _proved_zero(d, time_limit):
    """True when d is shown to be 0, False when shown nonzero, None when undecided in time."""
    from .dynamics import tidy  # sin² → 1 − cos², then factor: the library's own normal form
    try:
        with _time_limit(time_limit):
            if sp.expand(d) == 0:
                return True
            if tidy(sp.expand_trig(d)) == 0:
                return True
            s = sp.simplify(d)
            if s == 0:
                return True
            if sp.simplify(sp.expand(s.rewrite(sp.exp))) == 0:
                return True
    except _Timeout:
        return None
    except Exception:                      # a sympy internal failure decides nothing
        return None
    return False


def _high_precision_zero(d, probe):
    """Whether d vanishes at the probe points to 40 digits (sympy could not prove it)."""
    syms = probe.syms
    for k in range(min(probe.n, 6)):
        sub = {s: sp.Float(repr(float(v[k])), 50) for s, v in zip(syms, probe.values)}
        try:
            val = sp.N(d.xreplace(sub), 45)
        except Exception:
            return False
        if not val.is_number or abs(complex(val)) > 1e-35:
            return False
    return True


def _floats_to_rationals(expr):
    if not expr.atoms(sp.Float):
        return expr, False
    return sp.nsimplify(expr, tolerance=1e-12, rational=True), True


# =======================================================================================
# diagnosis of a wrong scalar answer
# =======================================================================================
def _vars_of(expr):
    return sorted((s.name for s in expr.free_symbols), key=_natural)


def _fmt_vars(names):
    names = list(names)
    if not names:
        return "no variable"
    if len(names) == 1:
        return names[0]
    return ", ".join(names[:-1]) + " and " + names[-1]


def _depends(probe, expr_vals_fn, i, base, scale):
    alt = expr_vals_fn(probe.varied(i))
    return not _close(alt, base, scale, rtol=1e-7, atol=1e-10)


def _extra_terms(own, probe, a, r, big):
    """Dropping 1–3 of the student's own terms gives the reference."""
    U = probe.eval(own)
    for k in (1, 2, 3):
        if k >= len(own):
            break
        for S in itertools.combinations(range(len(own)), k):
            if _close(a - U[list(S)].sum(axis=0), r, big + np.abs(U[list(S)]).sum(axis=0), rtol=1e-8):
                shown = [sp.sstr(own[j]) for j in S]
                what = "term " + shown[0] if k == 1 else "terms " + ", ".join(shown)
                return ("extra_term", f"it has {'an extra' if k == 1 else str(k) + ' extra'} "
                                      f"{what} that should not be there.", {"terms": shown})
    return None


def _missing_terms(tr, T, a, r, big, kmin=1, kmax=3):
    """Adding kmin…kmax of the reference's terms to the answer gives the reference."""
    for k in range(kmin, kmax + 1):
        if k >= len(tr):
            break
        for S in itertools.combinations(range(len(tr)), k):
            if _close(a + T[list(S)].sum(axis=0), r, big, rtol=1e-8):
                vs = sorted({v for j in S for v in _vars_of(tr[j])}, key=_natural)
                what = "a term is" if k == 1 else f"{k} terms are"
                return ("missing_term", f"{what} missing (involving {_fmt_vars(vs)}).",
                        {"variables": vs, "count": k})
    return None


def _term_sign_or_factor(ua, U, tr, T, a, r, big):
    """One or two of the reference's terms with the wrong sign, or one with a wrong factor."""
    for k in (1, 2):
        if k > len(tr):
            break
        for S in itertools.combinations(range(len(tr)), k):
            if not _close(a, r - 2 * T[list(S)].sum(axis=0), big, rtol=1e-8):
                continue
            mine = [sp.sstr(u) for i, u in enumerate(ua)
                    if any(_close(U[i], -T[j], big, rtol=1e-8) for j in S)]
            vs = sorted({v for j in S for v in _vars_of(tr[j])}, key=_natural)
            if k == 1:
                where = f"your term {mine[0]}" if mine else f"the term involving {_fmt_vars(vs)}"
                return "term_sign", f"{where} has the wrong sign.", {"variables": vs}
            where = (f"your terms {', '.join(mine)}" if len(mine) == 2
                     else f"two terms (involving {_fmt_vars(vs)})")
            return "term_sign", f"{where} have the wrong sign.", {"variables": vs, "count": 2}
    for j in range(len(tr)):
        d = (r - a) / np.where(T[j] == 0, np.nan, T[j])
        d = d[np.isfinite(d)]
        if d.size and np.all(np.abs(d - d[0]) <= 1e-7 * max(1.0, abs(d[0]))):
            vs = _vars_of(tr[j])
            mine = [sp.sstr(u) for i, u in enumerate(ua)
                    if _close(U[i], (1 - d[0]) * T[j], big, rtol=1e-8)]
            where = f"your term {mine[0]}" if mine else f"the term involving {_fmt_vars(vs)}"
            return "term_factor", f"{where} has the wrong numerical factor.", {"variables": vs}
    return None



def _diagnose(ans, ref, probe, a, r, name):
    """(kind, text, details) for a numerically wrong scalar answer."""
    scale = np.maximum(np.abs(r), np.abs(a)) + 1e-300
    if not np.all(np.isfinite(a)):
        return ("not_finite", "it is undefined (division by zero, log or sqrt of a negative "
                              "number …) for some valid values of the parameters.", {})
    rz = _close(r, 0 * r, np.abs(a) + 1.0)
    az = _close(a, 0 * a, np.abs(r) + 1.0)
    if az and not rz:
        return "wrong", "your answer is 0, but this quantity does not vanish.", {}
    if rz:
        return "wrong", "it should not contain any of the terms it has.", {}
    # whole-answer sign and constant factor
    if _close(a, -r, scale, rtol=1e-8):
        return "sign", "the sign is wrong.", {}
    ratio = a / np.where(r == 0, np.nan, r)
    ratio = ratio[np.isfinite(ratio)]
    if ratio.size and np.all(np.abs(ratio - ratio[0]) <= 1e-8 * np.abs(ratio[0])):
        return "factor", "it is off by a constant factor.", {}

    # term level: the student's own terms (as written, then expanded) and the reference's
    # (never shown)
    written = list(sp.Add.make_args(ans))
    ua = _terms(ans)
    tr = _terms(ref)
    found = None
    if 0 < len(ua) <= _MAX_TERMS and 0 < len(tr) <= _MAX_TERMS:
        T = probe.eval(tr)
        big = scale + np.max(np.abs(T), axis=0)
        for own in ([written] if len(written) > 1 else []) + [ua]:
            found = _extra_terms(own, probe, a, r, big)
            if found:
                return found
        found = _missing_terms(tr, T, a, r, big, kmax=1)
        if found:
            return found
        U = probe.eval(ua)
        found = _term_sign_or_factor(ua, U, tr, T, a, r, big)
        if found:
            return found

    # dependence on the variables
    f_ans = lambda vals: probe.eval([ans], vals)[0]
    f_ref = lambda vals: probe.eval([ref], vals)[0]
    missing, extra = [], []
    for i, s in enumerate(probe.syms):
        da = _depends(probe, f_ans, i, a, scale)
        dr = _depends(probe, f_ref, i, r, scale)
        if dr and not da:
            missing.append(s.name)
        elif da and not dr:
            extra.append(s.name)
    if missing:
        return ("missing_dependence", f"it does not depend on {_fmt_vars(missing)}, but it should.",
                {"variables": missing})
    if extra:
        return ("extra_dependence", f"it depends on {_fmt_vars(extra)}, but it should not.",
                {"variables": extra})
    if 0 < len(ua) <= _MAX_TERMS and 0 < len(tr) <= _MAX_TERMS:
        found = _missing_terms(tr, T, a, r, big, kmin=2, kmax=3)
        if found:
            return found
    hint = ""
    if ans.atoms(sp.Float):
        hint = (" (It contains decimal numbers; write exact fractions such as l2**2/3 or "
                "sp.Rational(1, 12).)")
    return "wrong", "it is not equal to the right answer." + hint, {}


# =======================================================================================
# public checks
# =======================================================================================
def _allowed_symbols(reference, symbols):
    allowed = {}
    if symbols is not None:
        if isinstance(symbols, (str, sp.Symbol)):
            symbols = [symbols]
        for s in symbols:
            if isinstance(s, str):
                for part in s.replace(",", " ").split():
                    allowed[part] = sp.Symbol(part)
            elif isinstance(s, sp.Symbol):
                allowed[s.name] = s
            else:
                raise TypeError(f"symbols: expected sympy Symbols or names, got {type(s).__name__}")
    for s in reference.free_symbols:
        allowed[s.name] = s                    # the reference's own objects win
    return allowed


def check_expression(answer, reference, symbols=None, *, ranges=None, name="answer", reveal=False,
                     n_probes=_N_PROBES, seed=None, time_limit=5.0):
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
    allowed = _allowed_symbols(reference, symbols)
    return _check_scalar(answer, reference, allowed, ranges, name, reveal, n_probes,
                         _seed_of(name, seed), time_limit)


def _check_scalar(answer, reference, allowed, ranges, name, reveal, n_probes, seed, time_limit,
                  label=None):
    label = label or name
    rev = sp.sstr(reference) if reveal else None
    expr, err = _as_scalar_expr(answer, label, not reference.free_symbols)
    if err is not None:
        err.name = name
        if rev is not None:
            err.message += f" The right answer is {rev}."
            err.details["reference"] = rev
        return err
    expr, err = _canonical(expr, allowed, label)
    if err is not None:
        err.name = name
        return err
    syms = sorted(allowed.values(), key=lambda s: _natural(s.name))
    probe = _Probe(syms, ranges, n_probes, seed)
    try:
        a, r = probe.eval([expr, reference])
    except Exception:
        return _result(False, name, "it could not be evaluated numerically.", "wrong", rev)
    if not np.all(np.isfinite(r)):
        raise ValueError(f"reference for {name} is not finite on the probe ranges; give ranges")
    scale = np.maximum(np.abs(r), np.abs(a))
    ua, tr = [], []
    if np.all(np.isfinite(a)):
        # cancellation inside sums: tolerance relative to the size of the largest term
        try:
            tr = _terms(reference)
            big = np.max(np.abs(probe.eval(tr)), axis=0) if 0 < len(tr) <= 200 else 0.0
            scale = np.maximum(scale, big)
        except Exception:
            pass
    if _close(a, r, scale + 1e-300):
        exact, had_floats = _floats_to_rationals(expr)
        proved = _proved_zero(exact - reference, time_limit)
        note = ""
        if had_floats:
            note = (" (It contains decimal numbers — in Python 1/3 is a float; "
                    "sp.Rational(1, 3) keeps it exact.)")
        if proved is False and not _high_precision_zero(exact - reference, probe):
            return _result(False, name, "it is very close to the right answer but not equal "
                                        "(tiny or decimal coefficients?).", "wrong", rev)
        details = {"confirmed": "symbolic" if proved else "numeric"}
        if proved is None:
            details["note"] = "symbolic confirmation ran out of time; accepted on numeric evidence"
        return _result(True, name, "." + note if note else "", "ok", rev, **details)
    kind, text, det = _diagnose(expr, reference, probe, a, r, label)
    return _result(False, name, text, kind, rev, **det)


def _check_matrix(answer, reference, symbols, ranges, name, reveal, n_probes, seed, time_limit):
    rev = sp.sstr(reference) if reveal else None
    M, err = _as_matrix(answer, reference.shape, name)
    if err is not None:
        if rev is not None:
            err.message += f" The right answer is {rev}."
        return err
    allowed = _allowed_symbols(reference, symbols)
    wrong = []
    base = _seed_of(name, seed)
    for (i, j) in itertools.product(range(reference.rows), range(reference.cols)):
        label = f"entry (row {i + 1}, column {j + 1})"
        res = _check_scalar(M[i, j], reference[i, j], allowed, ranges, name, False, n_probes,
                            base + 7 * i + j, time_limit, label=label)
        if not res.ok:
            if res.details.get("kind") in ("undefined_symbol", "undefined_function", "type"):
                return _result(False, name, res.message, res.details["kind"], rev,
                               **{k: v for k, v in res.details.items() if k != "kind"})
            wrong.append((label, res))
    if not wrong:
        return _result(True, name, "", "ok", rev)
    shown = []
    for label, res in wrong[:4]:
        text = res.message.split(" is not right: ", 1)[-1]
        shown.append(f"{label}: {text}")
    more = f" (and {len(wrong) - 4} more)" if len(wrong) > 4 else ""
    head = "1 entry is wrong — " if len(wrong) == 1 else f"{len(wrong)} entries are wrong — "
    return _result(False, name, head + "; ".join(shown) + more, "entries", rev,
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


def _as_float(x, name):
    """(float, None) or (None, CheckResult)."""
    if x is None or isinstance(x, (bool, np.bool_, str)):
        return None, _type_error(name, f"got {_describe(x)}; expected a number.")
    if isinstance(x, sp.Basic):
        if getattr(x, "free_symbols", None):
            return None, _type_error(name, f"got an expression in {_symbol_list(s.name for s in x.free_symbols)}; "
                                           "substitute the numerical values and convert it with float().")
        try:
            c = complex(x)
        except Exception:
            return None, _type_error(name, f"got {_describe(x)}; expected a number.")
        x = c
    if isinstance(x, np.ndarray):
        if x.size != 1:
            return None, _type_error(name, f"got {_describe(x)}; expected one number.")
        x = x.reshape(()).item()
    if isinstance(x, (list, tuple, dict, set)):
        return None, _type_error(name, f"got {_describe(x)}; expected one number.")
    if isinstance(x, (complex, np.complexfloating)):
        if x.imag != 0:
            return None, _type_error(name, f"got the complex number {x}; expected a real number.")
        x = x.real
    try:
        v = float(x)
    except Exception:
        return None, _type_error(name, f"got {_describe(x)}; expected a number.")
    return v, None


def check_number(answer, reference, *, rtol=1e-6, atol=0.0, name="answer", unit="", reveal=False):
    """Check a numeric answer: right when ``|answer − reference| ≤ max(rtol·|reference|, atol)``.

    The feedback states the tolerance; wrong answers are told when the sign is wrong or
    they are off by a power of ten (units?) — never the right value unless ``reveal``.
    """
    ref, err = _as_float(reference, "reference")
    if err is not None:
        raise TypeError(f"check_number: reference must be a number ({err.message})")
    tol_text = _tolerance_text(rtol, atol, unit)
    rev = f"{ref:.6g}{' ' + unit if unit else ''}" if reveal else None
    v, err = _as_float(answer, name)
    if err is not None:
        if rev is not None:
            err.message += f" The right answer is {rev}."
        return err
    if not math.isfinite(v):
        return _result(False, name, f"got {v}; expected a finite number.", "not_finite", rev)
    tol = max(rtol * abs(ref), atol)
    if abs(v - ref) <= tol:
        return _result(True, name, f" ({tol_text}).", "ok", rev, tolerance=tol)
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
    return _result(False, name, text + ".", kind, rev, tolerance=tol)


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
        r = _type_error(name, f"got {_describe(answer)}; expected an array of shape {ref.shape}.")
        return r
    if isinstance(answer, sp.MatrixBase):
        if answer.free_symbols:
            return _type_error(name, "got a Matrix with symbols; substitute the numerical values.")
        answer = np.array(answer.tolist(), dtype=float).reshape(answer.shape)
    try:
        a = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        return _type_error(name, f"got {_describe(answer)} whose items are not all numbers; "
                                 f"expected an array of shape {ref.shape}.")
    if a.shape != ref.shape:
        if a.size == ref.size:
            return _type_error(name, f"got shape {a.shape}; expected {ref.shape} (reshape it?).", "shape")
        return _type_error(name, f"got shape {a.shape}; expected {ref.shape}.", "shape")
    if not np.all(np.isfinite(a)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        return _result(False, name, f"it has non-finite values (first at index {list(bad)}).",
                       "not_finite", rev)
    tol = np.maximum(rtol * np.abs(ref), atol)
    off = np.abs(a - ref) > tol
    if not off.any():
        return _result(True, name, f" ({tol_text}).", "ok", rev)
    if np.all(np.abs(a + ref) <= tol) and np.any(ref != 0):
        return _result(False, name, "the sign is wrong.", "sign", rev)
    if a.ndim >= 1 and a.shape[0] > 1 and np.allclose(np.sort(a, axis=0), np.sort(ref, axis=0),
                                                       rtol=rtol, atol=atol):
        return _result(False, name, "the values are right but in the wrong order.", "order", rev)
    err = np.abs(a - ref) / np.maximum(tol, 1e-300)
    worst = tuple(int(i) for i in np.unravel_index(np.argmax(err), a.shape))
    n = int(off.sum())
    return _result(False, name, f"{n} of {a.size} values {'is' if n == 1 else 'are'} outside the "
                                f"{tol_text}; the worst "
                                f"is at index {list(worst)}.", "tolerance", rev,
                   count=n, worst=list(worst))


def check_choice(answer, reference, choices, *, name="answer", reveal=False):
    """Check a one-of-several answer (case- and blank-insensitive strings)."""
    norm = lambda s: " ".join(str(s).lower().split())
    opts = [norm(c) for c in choices]
    rev = str(reference) if reveal else None
    if not isinstance(answer, str):
        return _type_error(name, f"got {_describe(answer)}; expected one of the strings "
                                 f"{', '.join(repr(c) for c in choices)}.")
    if norm(answer) not in opts:
        return _type_error(name, f"{answer!r} is not one of {', '.join(repr(c) for c in choices)}.")
    ok = norm(answer) == norm(reference)
    return _result(ok, name, "" if ok else "that is not the right choice.", "ok" if ok else "wrong", rev)


# =======================================================================================
# named exercises
# =======================================================================================
def check(name, answer, *, reveal=False):
    """Check the answer to a named exercise.

    ``name`` is a coefficient of the paper's 3-DOF example (``m111`` … ``m333``,
    ``s221`` … ``s331``, ``k211`` … ``k312``, totals ``m11`` …, ``QG1``…``QG3``; the
    reference is :func:`lelib.coefficient` of ``load_model('paper-3dof')``), or the name
    of an exercise of :mod:`lelib.exercises` (``A01``, ``H_tube``, ``QD_peak`` …).
    Symbols are matched by name: ``q1 q2 q3 m1 m2 m3 R1 l1 l2 l3 a2 g``.
    """
    from . import exercises
    if not isinstance(name, str):
        raise TypeError(f"name: expected an exercise name such as 'm311', got {type(name).__name__}")
    ex = exercises.get(name)
    return ex.check(answer, reveal=reveal)


def assert_answer(name, answer, *, reveal=False):
    """:func:`check`, raising ``AssertionError`` with the feedback unless the answer is right.

    For test cells: the message says what is wrong, not what is right (unless ``reveal``).
    Inside a grading kernel (``LELIB_GRADING=1``, set by
    :class:`lelib.nbgrader_plugins.GradingKernelManager`) it does nothing: there the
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
