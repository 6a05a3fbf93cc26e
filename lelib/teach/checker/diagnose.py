"""Diagnosing a wrong answer — sign, constant factor, rounded decimals, a branch that agrees only
on part of the domain, one wrong edit (:mod:`.edits`: sin↔cos, angle, length, power), extra,
missing or mis-signed terms, missing or extra dependence — said without showing the
reference.  The last resort says, at one sample pose, what the answer's value is and how the
right value compares with it."""
from __future__ import annotations

import itertools
import re
from fractions import Fraction

import numpy as np
import sympy as sp

from ...i18n import gettext as _
from .edits import find_edit
from .normalize import natural
from .probe import BRANCHING, branch_args, close, numeric_function, terms
from .result import code

__all__ = ["diagnose", "vars_of", "fmt_vars"]

_MAX_TERMS = 40       # term diagnostics only for answers of a readable size


def vars_of(expr):
    return sorted((s.name for s in expr.free_symbols), key=natural)


def fmt_vars(names):
    names = list(names)
    if not names:
        return _("no variable")
    if len(names) == 1:
        return names[0]
    return ", ".join(names[:-1]) + _(" and ") + names[-1]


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
                text = _("it has an extra term {terms} that should not be there.") if k == 1 else \
                    _("it has {count} extra terms {terms} that should not be there.")
                return ("extra_term", text.format(count=k, terms=", ".join(map(code, shown))),
                        {"terms": shown})
    return None


def _missing_terms(tr, T, a, r, big, kmin=1, kmax=3):
    """Adding kmin…kmax of the reference's terms to the answer gives the reference."""
    for k in range(kmin, kmax + 1):
        if k >= len(tr):
            break
        for S in itertools.combinations(range(len(tr)), k):
            if close(a + T[list(S)].sum(axis=0), r, big, rtol=1e-8):
                vs = sorted({v for j in S for v in vars_of(tr[j])}, key=natural)
                text = _("a term is missing (involving {variables}).") if k == 1 else \
                    _("{count} terms are missing (involving {variables}).")
                return ("missing_term", text.format(count=k, variables=fmt_vars(vs)),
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
                text = (_("your term {term} has the wrong sign.").format(term=code(mine[0])) if mine
                        else _("the term involving {variables} has the wrong sign.").format(
                            variables=fmt_vars(vs)))
                return "term_sign", text, {"variables": vs}
            text = (_("your terms {terms} have the wrong sign.").format(terms=", ".join(map(code, mine)))
                    if len(mine) == 2 else
                    _("two terms (involving {variables}) have the wrong sign.").format(variables=fmt_vars(vs)))
            return "term_sign", text, {"variables": vs, "count": 2}
    for j in range(len(tr)):
        d = (r - a) / np.where(T[j] == 0, np.nan, T[j])
        d = d[np.isfinite(d)]
        if d.size and np.all(np.abs(d - d[0]) <= 1e-7 * max(1.0, abs(d[0]))):
            vs = vars_of(tr[j])
            mine = [sp.sstr(u) for i, u in enumerate(ua)
                    if close(U[i], (1 - d[0]) * T[j], big, rtol=1e-8)]
            text = (_("your term {term} has the wrong numerical factor.").format(term=code(mine[0])) if mine
                    else _("the term involving {variables} has the wrong numerical factor.").format(
                        variables=fmt_vars(vs)))
            return "term_factor", text, {"variables": vs}
    return None


def _decimal(ans, ref, probe, r, big):
    """The answer is right once its rounded decimals (0.333) are the fractions they stand for."""
    floats = sorted(ans.atoms(sp.Float), key=float)
    if not floats:
        return None
    sub = {}
    for f in floats:
        x = float(f)
        digits = re.sub(r"e.*$", "", repr(abs(x))).partition(".")[2]
        unit = 10.0 ** -max(len(digits), 1)
        best = None
        for den in range(1, 1001):
            num = round(x * den)
            if abs(num / den - x) <= unit:
                best = sp.Rational(num, den)
                break
        sub[f] = best if best is not None else sp.Rational(Fraction(x).limit_denominator(10 ** 6))
    cand = ans.xreplace(sub)
    try:
        c = probe.eval([cand])[0]
    except Exception:
        return None
    if not close(c, r, big, rtol=1e-8):
        return None
    rounded = [f for f in floats if sub[f] != sp.nsimplify(f, rational=True)]
    shown = ", ".join(f"`{float(f):g}`" for f in (rounded or floats))
    return ("decimal", _("it is right except for the rounded decimal number(s) {numbers}: write exact "
                         "fractions (in Python `1/3` is the float 0.333…; write `sp.Rational(1, 3)`, or "
                         "put a symbol first, as in `m2/3`).").format(numbers=shown),
            {"decimals": [float(f) for f in floats]})


def _branch(ans, ref, probe, a, r, scale):
    """Abs, sign, Piecewise … (not in the reference) that make the answer agree with it only
    where some expression has one sign."""
    own = [n for n in sp.preorder_traversal(ans) if isinstance(n, BRANCHING)
           or (n.is_Pow and n.exp.is_Rational and not n.exp.is_Integer and n.exp.q % 2 == 0)]
    own = [n for n in own if not ref.has(n)]
    if not own:
        return None
    agree = np.abs(a - r) <= 1e-8 * scale + 1e-12
    if agree.all() or not agree.any():
        return None
    coords = {s for s, k in zip(probe.syms, probe.kinds) if k in ("angle", "coordinate", "real")}
    for node in own:
        for u in branch_args(node):
            v = probe.eval([u])[0]
            for side in (1, -1):
                if np.all(side * v[agree] >= 0) and np.any(side * v[~agree] < 0):
                    pos = u if side > 0 else -u              # said as "where … is positive"
                    why = (" " + _("(joint coordinates and angles take either sign)")
                           if u.free_symbols & coords else "")
                    return ("branch", _("it agrees with the right answer only where {argument} is "
                                        "positive: check {node}{why}.").format(
                                argument=code(pos), node=code(node), why=why),
                            {"argument": sp.sstr(pos), "node": sp.sstr(node)})
    return ("branch", _("it agrees with the right answer only for some values of the symbols: check "
                        "{node}.").format(node=code(own[0])), {"node": sp.sstr(own[0])})


def _num(x):
    return "0" if x == 0 else f"{x:.3g}".replace("e+0", "e").replace("e-0", "e-")


def _pose(ans, ref, probe):
    """A sample pose, rounded, with the answer's value there and how the right value compares."""
    syms = [s for s in probe.syms if s in ans.free_symbols | ref.free_symbols]
    if not ref.free_symbols:         # a constant: its value at a pose would be the answer
        return None
    idx = [probe.syms.index(s) for s in syms]
    f = numeric_function(syms, [ans, ref])
    coords = {"angle", "coordinate", "real"}
    best = None
    for k in range(probe.n_core):
        pose = {}
        for s, i in zip(syms, idx):
            v = float(probe.values[i][k])
            kind = probe.kinds[i]
            v = round(v, 1)
            if not (isinstance(kind, str) and kind in coords) and not isinstance(kind, tuple):
                v = max(v, 0.1)
            if isinstance(kind, tuple):
                v = min(max(v, kind[0]), kind[1])
            pose[s] = v
        with np.errstate(all="ignore"):
            try:
                av, rv = (float(x) for x in f(*pose.values()))
            except Exception:
                continue
        if not (np.isfinite(av) and np.isfinite(rv)) or abs(rv) < 1e-6 or abs(av - rv) < 1e-3 * abs(rv):
            continue
        best = (pose, av, rv)
        if abs(av) >= 1e-6:
            break
    if best is None:
        return None
    pose, av, rv = best
    first = [s for s, i in zip(syms, idx) if probe.kinds[i] in ("angle", "coordinate")]
    rest = [s for s in syms if s not in first]
    at = ", ".join(f"{s.name} = {_num(pose[s])}" for s in first)
    w = ", ".join(f"{s.name} = {_num(pose[s])}" for s in rest)
    if at and w:
        where = _("at {pose} (with {parameters})").format(pose=at, parameters=w)
    else:
        where = _("at {pose}").format(pose=at or w)
    negative = rv < 0
    if abs(av) < 1e-9:
        rel = _("the right value is negative") if negative else _("the right value is positive")
    else:
        if (av > 0) == (rv > 0):
            rel = _("the right value is also negative") if negative else _("the right value is also positive")
        else:
            rel = _("the right value is negative") if negative else _("the right value is positive")
        q = abs(rv) / abs(av)
        if 0.95 <= q <= 1.05:
            mag = _("about as large")
        elif 1.8 <= q <= 2.2:
            mag = _("about twice as large")
        elif 0.45 <= q <= 0.55:
            mag = _("about half as large")
        elif q > 1:
            mag = _("about {ratio} times as large").format(ratio=f"{q:.2g}")
        else:
            mag = _("about {ratio} times smaller").format(ratio=f"{1 / q:.2g}")
        rel = _("{relation} and {magnitude}").format(relation=rel, magnitude=mag)
    text = _("{where} your expression is {value}; {relation}").format(where=where, value=_num(av),
                                                                     relation=rel)
    return text, {"pose": {s.name: pose[s] for s in syms}, "value": av}


def diagnose(ans, ref, probe, a, r, name, hide_zero=False):
    """(kind, text, details) for a numerically wrong scalar answer.

    ``hide_zero``: say nothing that tells the reference is 0 (a matrix entry: where a matrix
    has its zeros is part of the answer).
    """
    scale = np.maximum(np.abs(r), np.abs(a)) + 1e-300
    if not np.all(np.isfinite(a)):
        return ("not_finite", _("it is undefined (division by zero, log or sqrt of a negative "
                                "number …) for some valid values of the parameters."), {})
    rz = close(r, 0 * r, np.abs(a) + 1.0)
    az = close(a, 0 * a, np.abs(r) + 1.0)
    if az and not rz:
        return "wrong", _("your answer is 0, but this quantity does not vanish."), {}
    if rz:
        if hide_zero:
            return "wrong", _("it is not equal to the right answer."), {}
        return "wrong", _("it should not contain any of the terms it has."), {}
    tr = terms(ref)
    T = probe.eval(tr) if 0 < len(tr) <= _MAX_TERMS else None
    big = scale + (np.max(np.abs(T), axis=0) if T is not None and len(T) else 0.0)
    found = _decimal(ans, ref, probe, r, big)          # 0.333 for 1/3 is also a "factor"
    if found:
        return found
    # whole-answer sign and constant factor
    if close(a, -r, scale, rtol=1e-8):
        return "sign", _("the sign is wrong."), {}
    ratio = a / np.where(r == 0, np.nan, r)
    ratio = ratio[np.isfinite(ratio)]
    if ratio.size and np.all(np.abs(ratio - ratio[0]) <= 1e-8 * np.abs(ratio[0])):
        return "factor", _("it is off by a constant factor."), {}

    for find in (lambda: _branch(ans, ref, probe, a, r, scale),
                 lambda: find_edit(ans, ref, probe, r, big)):
        found = find()
        if found:
            return found

    # term level: the student's own terms (as written, then expanded) and the reference's
    # (never shown)
    written = list(sp.Add.make_args(ans))
    ua = terms(ans)
    if 0 < len(ua) <= _MAX_TERMS and T is not None:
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
        return ("missing_dependence", _("it does not depend on {variables}, but it should.").format(
            variables=fmt_vars(missing)), {"variables": missing})
    if extra:
        return ("extra_dependence", _("it depends on {variables}, but it should not.").format(
            variables=fmt_vars(extra)), {"variables": extra})
    if 0 < len(ua) <= _MAX_TERMS and T is not None:
        found = _missing_terms(tr, T, a, r, big, kmin=2, kmax=3)
        if found:
            return found
    hint = ""
    if ans.atoms(sp.Float):
        hint = " " + _("(It contains decimal numbers; write exact fractions such as `sp.Rational(1, 3)` "
                       "or put a symbol first, as in `m2/3`.)")
    pose = _pose(ans, ref, probe)
    if pose is None:
        return "wrong", _("it is not equal to the right answer.") + hint, {}
    text, det = pose
    return "wrong", _("it is not equal to the right answer: {detail}.").format(detail=text) + hint, det
