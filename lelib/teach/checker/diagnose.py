"""Diagnosing a wrong answer: sign, constant factor, extra, missing or mis-signed terms,
missing or extra dependence — said without showing the reference."""
from __future__ import annotations

import itertools

import numpy as np
import sympy as sp

from .normalize import natural
from .probe import close, terms

__all__ = ["diagnose", "vars_of", "fmt_vars"]

_MAX_TERMS = 40       # term diagnostics only for answers of a readable size


def vars_of(expr):
    return sorted((s.name for s in expr.free_symbols), key=natural)


def fmt_vars(names):
    names = list(names)
    if not names:
        return "no variable"
    if len(names) == 1:
        return names[0]
    return ", ".join(names[:-1]) + " and " + names[-1]


def _depends(probe, expr_vals_fn, i, base, scale):
    alt = expr_vals_fn(probe.varied(i))
    return not close(alt, base, scale, rtol=1e-7, atol=1e-10)


def _extra_terms(own, probe, a, r, big):
    """Dropping 1–3 of the student's own terms gives the reference."""
    U = probe.eval(own)
    for k in (1, 2, 3):
        if k >= len(own):
            break
        for S in itertools.combinations(range(len(own)), k):
            if close(a - U[list(S)].sum(axis=0), r, big + np.abs(U[list(S)]).sum(axis=0), rtol=1e-8):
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
            if close(a + T[list(S)].sum(axis=0), r, big, rtol=1e-8):
                vs = sorted({v for j in S for v in vars_of(tr[j])}, key=natural)
                what = "a term is" if k == 1 else f"{k} terms are"
                return ("missing_term", f"{what} missing (involving {fmt_vars(vs)}).",
                        {"variables": vs, "count": k})
    return None


def _term_sign_or_factor(ua, U, tr, T, a, r, big):
    """One or two of the reference's terms with the wrong sign, or one with a wrong factor."""
    for k in (1, 2):
        if k > len(tr):
            break
        for S in itertools.combinations(range(len(tr)), k):
            if not close(a, r - 2 * T[list(S)].sum(axis=0), big, rtol=1e-8):
                continue
            mine = [sp.sstr(u) for i, u in enumerate(ua)
                    if any(close(U[i], -T[j], big, rtol=1e-8) for j in S)]
            vs = sorted({v for j in S for v in vars_of(tr[j])}, key=natural)
            if k == 1:
                where = f"your term {mine[0]}" if mine else f"the term involving {fmt_vars(vs)}"
                return "term_sign", f"{where} has the wrong sign.", {"variables": vs}
            where = (f"your terms {', '.join(mine)}" if len(mine) == 2
                     else f"two terms (involving {fmt_vars(vs)})")
            return "term_sign", f"{where} have the wrong sign.", {"variables": vs, "count": 2}
    for j in range(len(tr)):
        d = (r - a) / np.where(T[j] == 0, np.nan, T[j])
        d = d[np.isfinite(d)]
        if d.size and np.all(np.abs(d - d[0]) <= 1e-7 * max(1.0, abs(d[0]))):
            vs = vars_of(tr[j])
            mine = [sp.sstr(u) for i, u in enumerate(ua)
                    if close(U[i], (1 - d[0]) * T[j], big, rtol=1e-8)]
            where = f"your term {mine[0]}" if mine else f"the term involving {fmt_vars(vs)}"
            return "term_factor", f"{where} has the wrong numerical factor.", {"variables": vs}
    return None



def diagnose(ans, ref, probe, a, r, name):
    """(kind, text, details) for a numerically wrong scalar answer."""
    scale = np.maximum(np.abs(r), np.abs(a)) + 1e-300
    if not np.all(np.isfinite(a)):
        return ("not_finite", "it is undefined (division by zero, log or sqrt of a negative "
                              "number …) for some valid values of the parameters.", {})
    rz = close(r, 0 * r, np.abs(a) + 1.0)
    az = close(a, 0 * a, np.abs(r) + 1.0)
    if az and not rz:
        return "wrong", "your answer is 0, but this quantity does not vanish.", {}
    if rz:
        return "wrong", "it should not contain any of the terms it has.", {}
    # whole-answer sign and constant factor
    if close(a, -r, scale, rtol=1e-8):
        return "sign", "the sign is wrong.", {}
    ratio = a / np.where(r == 0, np.nan, r)
    ratio = ratio[np.isfinite(ratio)]
    if ratio.size and np.all(np.abs(ratio - ratio[0]) <= 1e-8 * np.abs(ratio[0])):
        return "factor", "it is off by a constant factor.", {}

    # term level: the student's own terms (as written, then expanded) and the reference's
    # (never shown)
    written = list(sp.Add.make_args(ans))
    ua = terms(ans)
    tr = terms(ref)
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
        return ("missing_dependence", f"it does not depend on {fmt_vars(missing)}, but it should.",
                {"variables": missing})
    if extra:
        return ("extra_dependence", f"it depends on {fmt_vars(extra)}, but it should not.",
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
