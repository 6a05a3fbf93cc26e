"""Probing: seeded random sample points over each symbol's whole domain, vectorised evaluation
on them, and the symbolic proofs tried before and after.

A symbol's *kind* says where it lives: angles and joint coordinates take either sign
(a prismatic coordinate too — ρ = l2 + q2 + l3·cos q3 is negative inside the paper's own
workspace), masses and lengths are positive.  Each probe has *core* points in a typical range
of the kind (what the diagnosis and the feedback's sample pose use) and *far* points spread
over the kind's whole domain, so an answer that agrees with the reference only on the
typical range (``Min(l3, 2)``, ``atan2(sin q, cos q)`` for q) is caught.  Branching functions
(``Abs``, ``sign``, ``Piecewise``, ``Max``/``Min``, even roots) get further points on both
sides of their switch, so ``Abs(ρ)`` for ρ or a single branch of a ``Piecewise`` cannot pass
by luck of the draw.
"""
from __future__ import annotations

import inspect
import math
import re
import zlib

import numpy as np
import sympy as sp

from .timelimit import Timeout, time_limit

__all__ = ["RANGES", "DOMAINS", "N_PROBES", "RTOL", "ATOL", "numeric_function", "kind_of", "range_of",
           "seed_of", "Probe", "close", "terms", "BRANCHING", "branch_args", "quick_zero", "proved_zero",
           "high_precision_zero", "floats_to_rationals"]

#: Typical probe ranges by kind (the core points); ``(lo, hi)`` tuples are accepted anywhere a
#: kind is, and then they are the symbol's whole domain.
RANGES = {
    "angle": (-math.pi, math.pi),     # a revolute joint coordinate: any real
    "coordinate": (-3.0, 3.0),        # a prismatic joint coordinate: any real, either sign
    "length": (0.5, 2.0),
    "mass": (0.5, 2.0),
    "positive": (0.5, 2.0),
    "real": (-2.0, 2.0),
}

#: The whole domain of each kind, as the far points sample it: ``('uniform', lo, hi)`` or
#: ``('log', lo, hi)`` (log-uniform: positive quantities over four decades).
DOMAINS = {
    "angle": ("uniform", -4 * math.pi, 4 * math.pi),
    "coordinate": ("uniform", -12.0, 12.0),
    "length": ("log", 0.02, 50.0),
    "mass": ("log", 0.02, 50.0),
    "positive": ("log", 0.02, 50.0),
    "real": ("uniform", -12.0, 12.0),
}

N_PROBES = 16        # core points; half as many far points come on top
RTOL = 1e-9          # symbolic answers: probing tolerance (far above float round-off,
ATOL = 1e-12         # far below any genuine difference of O(1) parameters)
_COVER_CANDIDATES = 256
_COVER_POINTS = 3    # points added per side of a branch that the draw left uncovered


# lambdify spends most of its time printing the expression into the function's docstring
# (sympy ≥ 1.13 can skip it): a check compiles a few dozen small functions
_LAMBDIFY = {"docstring_limit": -1} if "docstring_limit" in inspect.signature(sp.lambdify).parameters else {}


def numeric_function(args, exprs):
    """``lambdify(args, exprs)`` for numpy, without the docstring."""
    return sp.lambdify(args, exprs, modules="numpy", **_LAMBDIFY)


def kind_of(sym, ranges):
    """The kind of ``sym`` (a key of :data:`RANGES`), or a ``(lo, hi)`` pair given for it."""
    spec = (ranges or {}).get(sym.name)
    if spec is None:
        if re.fullmatch(r"q\d+", sym.name):
            return "angle"
        return "positive" if (sym.is_positive or sym.is_nonnegative) else "real"
    if isinstance(spec, str):
        if spec not in RANGES:
            raise ValueError(f"ranges[{sym.name!r}]: unknown kind {spec!r}; use one of "
                             f"{sorted(RANGES)} or a (lo, hi) pair")
        return spec
    try:
        lo, hi = (float(v) for v in spec)
    except (TypeError, ValueError):
        raise ValueError(f"ranges[{sym.name!r}]: expected a kind such as 'angle' or a (lo, hi) "
                         f"pair of numbers, got {spec!r}") from None
    if not hi > lo:
        raise ValueError(f"ranges[{sym.name!r}]: need lo < hi, got {spec!r}")
    return (lo, hi)


def range_of(sym, ranges):
    """The typical (core) range of ``sym``: ``(lo, hi)``."""
    k = kind_of(sym, ranges)
    return RANGES[k] if isinstance(k, str) else k


def seed_of(name, seed):
    return zlib.crc32(str(name).encode()) if seed is None else int(seed)


def _draw(kind, n, rng, far):
    if not isinstance(kind, str):                    # a given (lo, hi) is the whole domain
        return rng.uniform(kind[0], kind[1], n)
    if not far:
        lo, hi = RANGES[kind]
        return rng.uniform(lo, hi, n)
    how, lo, hi = DOMAINS[kind]
    if how == "log":
        return np.exp(rng.uniform(math.log(lo), math.log(hi), n))
    return rng.uniform(lo, hi, n)


class Probe:
    """Seeded sample points for the symbols, and vectorised evaluation on them.

    ``values[i]`` holds symbol i's values at the points: the first ``n_core`` are core points
    (typical ranges), then far points (whole domains), then any added by :meth:`cover`.
    """

    def __init__(self, syms, ranges, n, seed):
        self.syms = list(syms)
        self.kinds = [kind_of(s, ranges) for s in self.syms]
        self.rng = np.random.default_rng(seed)
        n_far = max(n // 2, 1)
        self.n_core = n
        self.values = [np.concatenate([_draw(k, n, self.rng, False), _draw(k, n_far, self.rng, True)])
                       for k in self.kinds]
        self._alt = [np.concatenate([_draw(k, n, self.rng, False), _draw(k, n_far, self.rng, True)])
                     for k in self.kinds]
        self._fns = {}

    @property
    def n(self):
        return len(self.values[0]) if self.values else self.n_core + max(self.n_core // 2, 1)

    def function(self, exprs, extra=()):
        """The compiled numpy function of ``exprs`` in the symbols (and ``extra`` ones), cached."""
        key = (tuple(exprs), tuple(extra))
        f = self._fns.get(key)
        if f is None:
            f = self._fns[key] = numeric_function(self.syms + list(extra), list(exprs))
        return f

    def eval(self, exprs, values=None, extra=(), extra_values=()):
        """Values of a list of expressions: array (len(exprs), n); nan where undefined or complex."""
        vals = self.values if values is None else values
        n = len(vals[0]) if len(vals) else self.n
        if not exprs:
            return np.zeros((0, n))
        f = self.function(exprs, extra)
        with np.errstate(all="ignore"):
            out = f(*vals, *extra_values)
        rows = []
        for v in out:
            a = np.asarray(v)
            if a.dtype == object:
                a = a.astype(complex)
            a = np.broadcast_to(a, (n,))
            if np.iscomplexobj(a):
                a = np.where(np.abs(a.imag) <= 1e-12 * (1 + np.abs(a.real)), a.real, np.nan)
            rows.append(np.asarray(a, dtype=float))
        return np.array(rows, dtype=float)

    def varied(self, i):
        """The sample points with symbol i re-drawn (dependence test)."""
        vals = list(self.values)
        vals[i] = self._alt[i]
        return vals

    def cover(self, args):
        """Add points so that each expression of ``args`` takes both signs where it can.

        An argument the points leave on one side is sampled at candidates over the whole
        domain; a few with the missing sign are added (none when the domain has none: then
        the branch never switches and the answer is right to use it).
        """
        args = [a for a in dict.fromkeys(args) if a.free_symbols & set(self.syms)]
        if not args:
            return
        for a in args:
            try:
                v = self.eval([a])[0]
            except Exception:
                continue
            for side in (1.0, -1.0):
                if np.any(side * v > 1e-9 * (1 + np.abs(v))):
                    continue
                cand = [np.concatenate([_draw(k, _COVER_CANDIDATES // 2, self.rng, False),
                                        _draw(k, _COVER_CANDIDATES // 2, self.rng, True)])
                        for k in self.kinds]
                try:
                    cv = self.eval([a], cand)[0]
                except Exception:
                    continue
                pick = np.flatnonzero(side * cv > 1e-9 * (1 + np.abs(cv)))[:_COVER_POINTS]
                if pick.size:
                    alt = [_draw(k, pick.size, self.rng, False) for k in self.kinds]
                    self.values = [np.concatenate([x, c[pick]]) for x, c in zip(self.values, cand)]
                    self._alt = [np.concatenate([x, y]) for x, y in zip(self._alt, alt)]
                    v = self.eval([a])[0]

    def fresh(self, seed):
        """Another probe of the same symbols (new points, same kinds)."""
        p = Probe.__new__(Probe)
        p.syms, p.kinds, p.n_core, p._fns = self.syms, self.kinds, self.n_core, self._fns
        p.rng = np.random.default_rng(seed)
        n_far = max(self.n_core // 2, 1)
        p.values = [np.concatenate([_draw(k, self.n_core, p.rng, False), _draw(k, 3 * n_far, p.rng, True)])
                    for k in self.kinds]
        p._alt = [np.concatenate([_draw(k, self.n_core, p.rng, False), _draw(k, 3 * n_far, p.rng, True)])
                  for k in self.kinds]
        return p


def close(a, r, scale, rtol=RTOL, atol=ATOL):
    return bool(np.all(np.isfinite(a)) and np.all(np.abs(a - r) <= rtol * scale + atol))


def terms(expr):
    e = sp.expand(expr)
    return list(sp.Add.make_args(e)) if e != 0 else []


BRANCHING = (sp.Abs, sp.sign, sp.Heaviside, sp.Max, sp.Min, sp.Piecewise, sp.atan2, sp.floor,
              sp.ceiling, sp.frac)


def branch_args(expr):
    """The expressions whose sign switches a branch of ``expr`` (``Abs(u)`` → u, a Piecewise
    condition ``u < v`` → u − v, ``Max(u, v)`` → u − v, an even root of u → u …)."""
    out = []
    for node in sp.preorder_traversal(expr):
        if isinstance(node, (sp.Abs, sp.sign, sp.Heaviside)):
            out.append(node.args[0])
        elif isinstance(node, (sp.Max, sp.Min)):
            a = node.args
            out += [a[i] - a[j] for i in range(len(a)) for j in range(i + 1, len(a))]
        elif isinstance(node, sp.Piecewise):
            for _, cond in node.args:
                for rel in getattr(cond, "atoms", lambda *_: ())(sp.core.relational.Relational):
                    out.append(rel.lhs - rel.rhs)
        elif isinstance(node, sp.atan2):
            out += [node.args[1], node.args[0]]
        elif isinstance(node, (sp.floor, sp.ceiling, sp.frac)):
            x = node.args[0]
            out.append(sp.sin(sp.pi * x))            # the integer steps
        elif node.is_Pow and node.exp.is_Rational and not node.exp.is_Integer and node.exp.q % 2 == 0:
            out.append(node.base)
    return [o for o in out if isinstance(o, sp.Expr) and o.free_symbols]


def quick_zero(d, seconds=0.5):
    """True when ``d`` is 0 by expansion alone (cheap; a proof, tried before any probing)."""
    if d == 0:
        return True
    try:
        if sp.count_ops(d) > 400 or any(p.base.is_Add and p.exp.is_Integer and abs(p.exp) > 6
                                        for p in d.atoms(sp.Pow)):
            return False             # expanding could cost more than probing (no alarm off the main thread)
        with time_limit(seconds):
            return sp.expand(d) == 0
    except Timeout:
        return False
    except Exception:
        return False


def proved_zero(d, seconds):
    """True when d is shown to be 0, False when sympy's simplifications leave it nonzero (which
    proves nothing), None when undecided in time."""
    from ...dynamics import tidy  # sin² → 1 − cos², then factor: the library's own normal form
    try:
        with time_limit(seconds):
            if sp.expand(d) == 0:
                return True
            if tidy(sp.expand_trig(d)) == 0:
                return True
            s = sp.simplify(d)
            if s == 0:
                return True
            if sp.simplify(sp.expand(s.rewrite(sp.exp))) == 0:
                return True
    except Timeout:
        return None
    except Exception:                      # a sympy internal failure decides nothing
        return None
    return False


def high_precision_zero(d, probe, k_max=6):
    """Whether d vanishes at the probe's first points to 40 digits (sympy could not prove it)."""
    syms = probe.syms
    for k in range(min(probe.n, k_max)):
        sub = {s: sp.Float(repr(float(v[k])), 50) for s, v in zip(syms, probe.values)}
        try:
            val = sp.N(d.xreplace(sub), 45)
        except Exception:
            return False
        if not val.is_number or abs(complex(val)) > 1e-35:
            return False
    return True


def floats_to_rationals(expr):
    if not expr.atoms(sp.Float):
        return expr, False
    return sp.nsimplify(expr, tolerance=1e-12, rational=True), True
