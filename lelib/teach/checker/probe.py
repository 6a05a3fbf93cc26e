"""Probing: seeded random sample points over each symbol's physical range, vectorised
evaluation on them, and the symbolic confirmation of an equality found numerically."""
from __future__ import annotations

import math
import re
import zlib

import numpy as np
import sympy as sp

from .timelimit import Timeout, time_limit

__all__ = ["RANGES", "N_PROBES", "RTOL", "ATOL", "range_of", "seed_of", "Probe", "close", "terms",
           "proved_zero", "high_precision_zero", "floats_to_rationals"]

#: Probe ranges by kind; ``(lo, hi)`` tuples are accepted anywhere a kind is.
RANGES = {
    "angle": (-math.pi, math.pi),     # any real; one period covers every value
    "length": (0.5, 2.0),             # lengths (and prismatic joint coordinates)
    "mass": (0.5, 2.0),
    "positive": (0.5, 2.0),
    "real": (-2.0, 2.0),
}

N_PROBES = 16
RTOL = 1e-9          # symbolic answers: probing tolerance (far above float round-off,
ATOL = 1e-12         # far below any genuine difference of O(1) parameters)


def range_of(sym, ranges):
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


def seed_of(name, seed):
    return zlib.crc32(str(name).encode()) if seed is None else int(seed)


class Probe:
    """Seeded sample points for the symbols, and vectorised evaluation on them."""

    def __init__(self, syms, ranges, n, seed):
        self.syms = list(syms)
        rng = np.random.default_rng(seed)
        self.lo_hi = [range_of(s, ranges) for s in self.syms]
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


def close(a, r, scale, rtol=RTOL, atol=ATOL):
    return bool(np.all(np.isfinite(a)) and np.all(np.abs(a - r) <= rtol * scale + atol))


def terms(expr):
    e = sp.expand(expr)
    return list(sp.Add.make_args(e)) if e != 0 else []


def proved_zero(d, seconds):
    """True when d is shown to be 0, False when shown nonzero, None when undecided in time."""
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


def high_precision_zero(d, probe):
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


def floats_to_rationals(expr):
    if not expr.atoms(sp.Float):
        return expr, False
    return sp.nsimplify(expr, tolerance=1e-12, rational=True), True
