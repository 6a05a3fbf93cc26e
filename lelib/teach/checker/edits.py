"""Single edits that turn a wrong answer into the right one — sin and cos swapped, a wrong angle
argument, a wrong length or parameter, a wrong power of a factor — found numerically at the
probe points and said in the student's own terms (their atoms, their terms).

Every candidate edit is evaluated without rebuilding expressions: the answer's terms are
compiled once with each ``sin``/``cos`` atom as an input of its own, so swapping a function,
changing an argument or a symbol's value is a change of the inputs.
"""
from __future__ import annotations

import itertools

import numpy as np
import sympy as sp

from ...i18n import gettext as _
from .normalize import natural
from .probe import close
from .result import code

__all__ = ["find_edit"]

_MAX_TERMS = 24       # per-term edits only for answers of a readable size
_MAX_ATOMS = 12
_SCALES = (sp.Integer(2), sp.Rational(1, 2), sp.Integer(3), sp.Rational(1, 3))
_COORDS = ("angle", "coordinate")


def _is_mass(sym, kind):
    return kind == "mass" or (kind == "positive" and sym.name[:1] in "mM")


def _is_length(sym, kind):
    return kind == "length" or (kind == "positive" and not _is_mass(sym, kind) and sym.name != "g")


class _Answer:
    """The answer's terms as a function of the symbols and of its sin/cos occurrences.

    Each occurrence of a ``sin`` or ``cos`` gets an input of its own (``cos(q3)`` inside
    ρ = l2 + q2 + l3·cos q3 and a factor ``cos(q3)`` beside it are two), so that one of
    them can be changed alone.
    """

    def __init__(self, ans, probe, terms):
        self.probe = probe
        self.expr = ans
        self.written = list(terms)
        self.atoms, self.dummies = [], []
        self.W = [self._mark(w) for w in self.written]
        self.T0 = self.atom_values(probe.values)
        self.U0 = self.terms_at(probe.values, self.T0)

    def _mark(self, e):
        if isinstance(e, (sp.sin, sp.cos)) and len(self.atoms) < _MAX_ATOMS:
            d = sp.Dummy(f"t{len(self.atoms)}")
            self.atoms.append(e)
            self.dummies.append(d)
            return d
        if not e.args or not e.has(sp.sin, sp.cos):
            return e
        return e.func(*[self._mark(a) for a in e.args])

    def repeated(self, k):
        """Whether the answer has the atom of occurrence k more than once."""
        return sum(t == self.atoms[k] for t in self.atoms) > 1

    def atom_values(self, values):
        return list(self.probe.eval(self.atoms, values)) if self.atoms else []

    def terms_at(self, values, atom_values=None):
        if atom_values is None:
            atom_values = self.atom_values(values)
        return self.probe.eval(self.W, values, self.dummies, atom_values)


def _fits(cand, r, big):
    return close(cand, r, big, rtol=1e-8)


def _where(ans, i):
    return "" if i is None else _("in your term {term}, ").format(term=code(ans.written[i]))


def _try(ans, U, r, big, per_term=True, skip=()):
    """Index of what the edited term values U fix: None for the whole answer, i for term i
    alone (not those in ``skip``), False when neither."""
    if not np.all(np.isfinite(U)):
        return False
    if _fits(U.sum(axis=0), r, big):
        return None
    if per_term and 1 < len(ans.written) <= _MAX_TERMS:
        a = ans.U0.sum(axis=0)
        for i in range(len(ans.written)):
            if i in skip or np.allclose(U[i], ans.U0[i], rtol=1e-12, atol=1e-300):
                continue
            if _fits(a - ans.U0[i] + U[i], r, big):
                return i
    return False


def _sin_cos(ans, r, big):
    if not ans.atoms:
        return None
    swapped = [(sp.cos if isinstance(t, sp.sin) else sp.sin)(t.args[0]) for t in ans.atoms]
    Tsw = list(ans.probe.eval(swapped))
    if len(ans.atoms) > 1:
        where = _try(ans, ans.terms_at(ans.probe.values, Tsw), r, big, per_term=False)
        if where is None:
            return ("sin_cos", _("sin and cos are swapped throughout: each sin belongs where you "
                                 "have a cos, and each cos where you have a sin."),
                    {"atoms": [[sp.sstr(t), sp.sstr(s)] for t, s in zip(ans.atoms, swapped)]})
    for group in _groups(ans, key=lambda t: t):
        T = list(ans.T0)
        for k in group:
            T[k] = Tsw[k]
        where = _try(ans, ans.terms_at(ans.probe.values, T), r, big)
        if where is not False:
            t, s = ans.atoms[group[0]], swapped[group[0]]
            text = (_("sin and cos are swapped: one of your {atom} where {right} belongs.")
                    if len(group) == 1 and ans.repeated(group[0]) else
                    _("sin and cos are swapped: {atom} where {right} belongs."))
            return ("sin_cos", _where(ans, where) + text.format(atom=code(t), right=code(s)),
                    {"atoms": [[sp.sstr(t), sp.sstr(s)]]})
    # one factor of a power: sin(q3)**2 where sin(q3)*cos(q3) belongs
    a = ans.U0.sum(axis=0)
    for k, (t, s) in enumerate(zip(ans.atoms, swapped)):
        with np.errstate(all="ignore"):
            f = Tsw[k] / np.where(ans.T0[k] == 0, np.nan, ans.T0[k])
        for i, w in enumerate(ans.written):
            p = _power(w, t)
            if p >= 2 and _fits(a - ans.U0[i] + ans.U0[i] * f, r, big):
                text = (_("sin and cos are swapped in one factor: your answer has {power} where {right} "
                          "belongs.") if len(ans.written) == 1 else
                        _("sin and cos are swapped in one factor: your term {term} has {power} where "
                          "{right} belongs."))
                return ("sin_cos", text.format(term=code(w), power=code(t ** p), right=code(t ** (p - 1) * s)),
                        {"atoms": [[sp.sstr(t), sp.sstr(s)]]})
    return None


def _groups(ans, key):
    """Occurrences to change together: all with the same key, then each alone."""
    by = {}
    for k, t in enumerate(ans.atoms):
        by.setdefault(key(t), []).append(k)
    out = list(by.values())
    out += [[k] for ks in by.values() if len(ks) > 1 for k in ks]
    return out


def _arguments(ans, ref, r, big):
    probe = ans.probe
    coords = [s for s, k in zip(probe.syms, probe.kinds) if k in _COORDS]
    idx = {s: i for i, s in enumerate(probe.syms)}
    # a joint coordinate written for another, throughout
    for s in sorted(ans.expr.free_symbols & set(coords), key=lambda x: natural(x.name)):
        for t in coords:
            if t == s:
                continue
            vals = list(probe.values)
            vals[idx[s]] = probe.values[idx[t]]
            if _try(ans, ans.terms_at(vals), r, big, per_term=False) is None:
                return ("argument", _("a joint coordinate is wrong: {wrong} where {right} belongs.").format(
                    wrong=code(s), right=code(t)),
                        {"wrong": s.name, "right": t.name})
    if not ans.atoms:
        return None
    angles = [s for s, k in zip(probe.syms, probe.kinds) if k == "angle"]
    cands = list(dict.fromkeys(
        [t.args[0] for t in sorted(ref.atoms(sp.sin, sp.cos), key=sp.sstr)]
        + angles + [a + b for a, b in itertools.combinations(angles, 2)]
        + [a - b for a, b in itertools.permutations(angles, 2)]))[:40]
    vals = probe.eval([sp.sin(v) for v in cands] + [sp.cos(v) for v in cands])
    sin_of = dict(zip(cands, vals[:len(cands)]))
    cos_of = dict(zip(cands, vals[len(cands):]))
    for ks in _groups(ans, key=lambda t: t.args[0]):
        u = ans.atoms[ks[0]].args[0]
        for v in cands:
            if v == u:
                continue
            T = list(ans.T0)
            for k in ks:
                T[k] = sin_of[v] if isinstance(ans.atoms[k], sp.sin) else cos_of[v]
            where = _try(ans, ans.terms_at(probe.values, T), r, big)
            if where is not False:
                shown = ", ".join(dict.fromkeys(code(ans.atoms[k]) for k in ks))
                text = (_("the angle is wrong: {wrong} where {right} belongs (in one of your {atoms}).")
                        if len(ks) == 1 and ans.repeated(ks[0]) else
                        _("the angle is wrong: {wrong} where {right} belongs (in {atoms})."))
                return ("argument", _where(ans, where) + text.format(wrong=code(u), right=code(v), atoms=shown),
                        {"wrong": sp.sstr(u), "right": sp.sstr(v)})
    return None


def _proportional(term, s):
    """Whether ``term`` is s times a factor free of s."""
    pw = term.as_powers_dict()
    return pw.get(s, 0) == 1 and not any(s in b.free_symbols for b in pw if b != s)


def _parameters(ans, r, big):
    probe = ans.probe
    idx = {s: i for i, s in enumerate(probe.syms)}
    kind = dict(zip(probe.syms, probe.kinds))
    for s in sorted(ans.expr.free_symbols, key=lambda x: natural(x.name)):
        k = kind.get(s)
        if not isinstance(k, str) or k in _COORDS or k == "real":
            continue
        length = _is_length(s, k)
        peers = [t for t in probe.syms if t != s and kind[t] == k
                 and _is_length(t, kind[t]) == length and _is_mass(t, kind[t]) == _is_mass(s, k)]
        # in a term proportional to s, c·s for s is a wrong numerical factor of the term
        linear = {i for i, w in enumerate(ans.written) if _proportional(w, s)}
        scaled = [] if all(i in linear for i, w in enumerate(ans.written) if w.has(s)) else _SCALES
        x = probe.values[idx[s]]
        for repl, v in [(c * s, float(c) * x) for c in scaled] + [(t, probe.values[idx[t]]) for t in peers]:
            vals = list(probe.values)
            vals[idx[s]] = v
            where = _try(ans, ans.terms_at(vals), r, big, skip=linear if repl.is_Mul else ())
            if where is not False:
                text = (_("a length is wrong: {wrong} where {right} belongs.") if length
                        else _("a parameter is wrong: {wrong} where {right} belongs."))
                return ("length" if length else "parameter",
                        _where(ans, where) + text.format(wrong=code(s), right=code(repl)),
                        {"wrong": s.name, "right": sp.sstr(repl)})
    return None


def _power(expr, b):
    """The integer power of the factor ``b`` in the product ``expr`` (0 when absent)."""
    p = expr.as_powers_dict().get(b, 0)
    return int(p) if getattr(p, "is_Integer", False) or isinstance(p, int) else 0


def _power_text(where, g, p, e):
    new = p + e
    f = dict(where=where, factor=code(g), power=code(g ** p), right=code(g ** new))
    if p == 0:
        return (_("{where} lacks a factor {factor}.") if e > 0
                else _("{where} lacks a division by {factor}.")).format(**f)
    if p == 1 and e < 0:
        return _("{where} has a factor {factor} too many.").format(**f)
    if p == -1 and e > 0:
        return _("{where} has a division by {factor} too many.").format(**f)
    if p > 0:
        why = ((" " + _("(a missing square?)") if new == 2 else "") if e > 0
               else " " + _("(a factor {factor} too many)").format(**f))
        return _("{where} has {power} where {right} belongs{why}.").format(why=why, **f)
    return _("{where} has the wrong power of {factor}: {power} where {right} belongs.").format(**f)


def _powers(ans, ref, r, big):
    probe = ans.probe
    bases = set(ans.expr.free_symbols | ref.free_symbols) | set(ans.atoms)
    for w in ans.written + [ans.expr]:
        for b in w.as_powers_dict():
            if isinstance(b, sp.Expr) and b.free_symbols and not b.is_Symbol and sp.count_ops(b) <= 30:
                bases.add(b)
    bases = sorted(bases, key=lambda b: (sp.count_ops(b), sp.sstr(b)))[:30]
    G = probe.eval(bases)
    a = ans.U0.sum(axis=0)
    n_terms = len(ans.written)
    for e in (1, -1):
        for b, g in zip(bases, G):
            ge = g if e > 0 else 1.0 / np.where(g == 0, np.nan, g)
            if np.all(np.isfinite(ge)) and _fits(a * ge, r, big):
                return ("power", _power_text(_("your answer"), b, _power(ans.expr, b), e),
                        {"factor": sp.sstr(b), "change": e})
    if not 1 < n_terms <= _MAX_TERMS:
        return None
    for i, w in enumerate(ans.written):
        for e in (1, -1):
            for b, g in zip(bases, G):
                ge = g if e > 0 else 1.0 / np.where(g == 0, np.nan, g)
                cand = a - ans.U0[i] + ans.U0[i] * ge
                if np.all(np.isfinite(cand)) and _fits(cand, r, big):
                    return ("power", _power_text(_("your term {term}").format(term=code(w)), b, _power(w, b), e),
                            {"factor": sp.sstr(b), "change": e, "term": sp.sstr(w)})
    return None


def find_edit(ans, ref, probe, r, big):
    """(kind, text, details) of one edit that makes ``ans`` equal to ``ref``, or None.

    Tried on the answer's terms as written, then on its expanded terms (a wrong power inside
    a bracket is a wrong power of one expanded term)."""
    written = list(sp.Add.make_args(ans))
    expanded = list(sp.Add.make_args(sp.expand(ans)))
    forms = [written] + ([expanded] if len(expanded) > len(written) and len(expanded) <= _MAX_TERMS
                         else [])
    for form in forms:               # the written form first: its edits read as the student wrote
        try:
            A = _Answer(ans, probe, form)
        except Exception:            # an answer sympy cannot compile term by term
            continue
        if not np.all(np.isfinite(A.U0)):
            continue
        for find in (_sin_cos, lambda A, r, big: _arguments(A, ref, r, big), _parameters,
                     lambda A, r, big: _powers(A, ref, r, big)):
            found = find(A, r, big)
            if found:
                return found
    return None
