"""The symbolic engine: the traces of (2)–(4) and Q_G as exact sympy expressions.

Two builders, one formula (the paper's traces written in a link frame with the body twists
``E_i = A_0,k⁻¹ ∂A_0,k/∂q_i`` of :func:`lelib.kinematics.body_twists`, which depend on
q_(i+1…k) only, so that ``tr(∂A H ∂Aᵀ) = tr(E_i H E_jᵀ)``):

* :func:`link_terms` — every per-link term ``m_kij``, ``h_kijl`` (``s_kij = h_kijj``,
  ``k_kih = h_kilt``) and link k's gravity force, skipping the zeros of section 2
  (i, j, l ≤ k only);
* :func:`composite_totals` — the totals by link sums ``W̄_m = H_m + A_m,m+1 W̄_m+1 A_m,m+1ᵀ``
  (links m…n in frame m): O(n³) traces instead of the per-link O(n⁴), the symbolic twin of
  the numeric engine's W̄.

``simplify=True`` tidies every term (:func:`tidy`); ``False`` keeps the traces as built
(fast, and what code generation wants).  Results are cached on the model
(:attr:`lelib.Model.cache`).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy import binomial

from .i18n import gettext as _
from .kinematics import A, body_twists, chain_frames
from .transforms import inverse

__all__ = ["tidy", "TIDY_MAX_TERMS", "TrigRing", "PARTS", "LinkTerms", "link_terms", "Totals", "composite_totals",
           "totals", "trace_abt", "inverse_dynamics", "load_forces"]

#: entries with more terms than this are left expanded by :func:`tidy`
TIDY_MAX_TERMS = 40


def tidy(expr, ring=None):
    """Readable form of a coefficient: powers of sin reduced with sin² = 1 − cos², then factored.

    ``ring`` (a :class:`TrigRing`) shares the conversion of common subexpressions between
    the coefficients of one model.

    >>> x, m = sp.symbols('x m')
    >>> tidy(m * sp.sin(x)**2 + m * sp.cos(x)**2)
    m
    """
    e = sp.sympify(expr)
    p = ring.polynomial(e) if ring is not None else None
    if p is None:
        ring = TrigRing.of(e)
        p = ring.polynomial(e) if ring is not None else None
    if p is None:                      # not a polynomial in sin, cos and symbols: by hand
        e = _reduce_sin_powers(sp.expand(e))
    else:
        e = p.as_expr()                # expanded, every sin to the power 0 or 1
    if e == 0:
        return sp.Integer(0)
    terms = len(sp.Add.make_args(e))
    if terms > TIDY_MAX_TERMS:
        # factoring a long trigonometric polynomial (a 6-DOF arm's) costs minutes and reads no
        # better: such entries stay expanded
        return e
    best = min((e, _factor(e, terms)), key=sp.count_ops)
    # angle sums (cos q1 cos q2 − sin q1 sin q2 → cos(q1 + q2)) for expressions of readable size;
    # they need two angles or more
    if sp.count_ops(best) <= 80:
        t = ring.angle_sums(p) if p is not None else (
            sp.trigsimp(best) if len({f.args[0] for f in e.atoms(sp.sin, sp.cos)}) >= 2 else None)
        if t is not None:
            t = _factor(t, len(sp.Add.make_args(t)))
            if sp.count_ops(t) < sp.count_ops(best):
                best = t
    return best


#: sums of more terms than this get their common factors pulled out (``factor_terms``) but
#: no search for squared factors (which costs seconds on a real arm's coefficients)
FACTOR_MAX_TERMS = 16


def _factor(e, terms):
    """Common factors out, and squared factors found (square-free decomposition): the forms
    the paper prints, ``m3 (l2 + q2 + l3 cos q3)²``, without a full factorization."""
    return sp.factor_terms(sp.sqf(e) if terms <= FACTOR_MAX_TERMS else e)


def _reduce_sin_powers(e):
    def red(p):
        b, ex = p.as_base_exp()
        if isinstance(b, sp.sin) and ex.is_Integer and ex >= 2:
            return b ** (ex % 2) * (1 - sp.cos(b.args[0]) ** 2) ** (ex // 2)
        return p

    return sp.expand(e.replace(lambda x: x.is_Pow and isinstance(x.base, sp.sin), red))


class _NotPolynomial(Exception):
    pass


class TrigRing:
    """Polynomials in the sines and cosines of some angles (plain symbols) and in symbols,
    over the rationals (the reals when there are floats), reduced modulo
    ``sin² + cos² − 1`` (every sine to the power 0 or 1): expansion and reduction in
    sympy's sparse polynomial ring, orders of magnitude faster than on expressions, with
    the conversion of every subexpression remembered (a model's coefficients share most of
    theirs).  Two spare generators (S, C) stand for an angle sum."""

    def __init__(self, angles, symbols, floats=False):
        self.angles = sorted(set(angles), key=str)
        S, C = sp.Dummy("S"), sp.Dummy("C")
        gens = ([S, C] + [sp.sin(a) for a in self.angles] + [sp.cos(a) for a in self.angles]
                + sorted(set(symbols) | set(self.angles), key=str))
        self.domain = sp.RR if floats else sp.QQ
        self.ring, *self.g = sp.ring(gens, self.domain, sp.lex)
        self.index = {x: i for i, x in enumerate(gens)}
        na = len(self.angles)
        self.pairs = [(2 + i, 2 + na + i) for i in range(na)]   # (sin, cos) positions
        self.memo = {}

    @classmethod
    def of(cls, e):
        """A ring for the expression ``e`` alone (None if it has angles that are not symbols
        after expanding sums and multiples)."""
        trig = e.atoms(sp.sin, sp.cos)
        args = set()
        for f in trig:
            a = f.args[0]
            args |= {a} if a.is_Symbol else set(a.free_symbols)
        return cls(args, e.free_symbols, bool(e.atoms(sp.Float)))

    @classmethod
    def of_model(cls, model, qs):
        """A ring for every coefficient of ``model`` at the joint values ``qs``."""
        syms = set(model.free_symbols) | {q for q in qs if isinstance(q, sp.Symbol)}
        floats = any(M.atoms(sp.Float) for L in model.links for M in (L.before, L.after, L.body.H))
        return cls([q for q, L in zip(qs, model.links) if isinstance(q, sp.Symbol)
                    and L.kind == "revolute"], syms, floats or bool(model.gravity.atoms(sp.Float)))

    # -- conversion ---------------------------------------------------------------------
    def polynomial(self, e):
        """``e`` as a reduced polynomial of the ring, or None if it is not one."""
        try:
            return self._conv(e)
        except (_NotPolynomial, sp.CoercionFailed, ValueError, TypeError):
            return None

    def _conv(self, e):
        r = self.memo.get(e)
        if r is not None:
            return r
        R = self.ring
        i = self.index.get(e)
        if i is not None:
            r = self.g[i]
        elif e.is_Number:
            if e.is_Float and self.domain == sp.QQ:
                raise _NotPolynomial
            r = R.ground_new(self.domain.from_sympy(e))
        elif e.is_Add:
            r = R.zero
            for a in e.args:
                r = r + self._conv(a)
        elif e.is_Mul:
            r = R.one
            for a in e.args:
                r = self.reduce(r * self._conv(a))
        elif e.is_Pow and e.exp.is_Integer and e.exp >= 0:
            r = self.reduce(self._conv(e.base) ** int(e.exp))
        elif isinstance(e, (sp.sin, sp.cos)) and not e.args[0].is_Symbol:
            x = sp.expand_trig(e)              # cos(q2 + q3), sin(2 q3) … in sines and cosines
            if x == e:
                raise _NotPolynomial
            r = self._conv(x)
        else:
            raise _NotPolynomial
        self.memo[e] = r
        return r

    def reduce(self, p, pairs=None):
        """p with every ``sin^k`` (k ≥ 2) replaced by ``sin^(k mod 2) (1 − cos²)^(k div 2)``."""
        pairs = self.pairs if pairs is None else pairs
        if not any(m[s] >= 2 for m in p.itermonoms() for s, _ in pairs):
            return p
        terms = dict(p)
        for s, c in pairs:
            if not any(m[s] >= 2 for m in terms):
                continue
            out = {}
            for m, v in terms.items():
                k, r = divmod(m[s], 2)
                if k == 0:
                    out[m] = out.get(m, 0) + v
                    continue
                for t in range(k + 1):
                    mm = list(m)
                    mm[s], mm[c] = r, m[c] + 2 * t
                    mm = tuple(mm)
                    out[mm] = out.get(mm, 0) + v * (binomial(k, t) * (-1) ** t)
            terms = {m: v for m, v in out.items() if v}
        return self.ring.from_dict(terms) if terms else self.ring.zero

    # -- angle sums -----------------------------------------------------------------------
    def angle_sums(self, p):
        """p with ``cos(q_i + q_j)``, ``sin(q_i + q_j)`` for the pair of angles that shortens
        it most (``cos q_j``, ``sin q_j`` eliminated through ``q_j = (q_i + q_j) − q_i``),
        as an expression, or None if no pair does."""
        na, g = len(self.angles), self.g
        meet = set()                            # pairs that meet in some term
        for mono in p.itermonoms():
            present = [i for i, (s, c) in enumerate(self.pairs) if mono[s] or mono[c]]
            meet |= {(i, j) for i in present for j in present if i != j}
        best, size = None, len(p)
        S, C = g[0], g[1]
        for i, j in sorted(meet):
            (si, ci), (sj, cj) = self.pairs[i], self.pairs[j]
            t = p.compose([(g[cj], C * g[ci] + S * g[si]), (g[sj], S * g[ci] - C * g[si])])
            t = self.reduce(t, self.pairs + [(0, 1)])
            if len(t) < size:
                best, size = (t, self.angles[i], self.angles[j]), len(t)
        if best is None:
            return None
        t, a, b = best
        Sx, Cx = self.ring.symbols[:2]
        return t.as_expr().xreplace({Cx: sp.cos(a + b), Sx: sp.sin(a + b)})


def _tidy_sum(e, ring=None):
    """A sum of tidied per-link terms stays as it is unless tidying it is shorter."""
    t = tidy(e, ring)
    return t if sp.count_ops(t) < sp.count_ops(e) else e


def _model_ring(model, qs):
    """The model's :class:`TrigRing` at ``qs`` (kept in its cache: the conversions are shared
    by the per-link terms and the totals)."""
    return _store(model).setdefault(("ring", qs), TrigRing.of_model(model, qs))


def trace_abt(X, Y):
    """tr(X Yᵀ) = Σ X∘Y without forming the product."""
    return sp.Add(*[X[a, b] * Y[a, b] for a in range(X.rows) for b in range(X.cols)
                    if X[a, b] != 0 and Y[a, b] != 0])


def _store(model):
    return model.cache.setdefault("symbolic", {})


# =======================================================================================
# per-link terms
# =======================================================================================
@dataclass(frozen=True, eq=False)
class LinkTerms:
    """Per-link symbolic terms (0-based keys; only the non-zero pattern of section 2):
    ``m[k][(i, j)]`` (i ≤ j ≤ k), ``h[k][(i, j, l)]`` (j ≤ l ≤ k, i ≤ k), ``QG[k][i]`` (i ≤ k)."""

    m: list
    h: list
    QG: list


PARTS = ("m", "h", "QG")


def link_terms(model, qs, simplify, atom=None, parts=PARTS, progress=None) -> LinkTerms:
    """Per-link terms of (2)–(4) and Q_G — only the ``parts`` asked for (``'m'``, ``'h'``,
    ``'QG'``; the velocity products h are the costly ones, built only when S or K are
    asked for); the others are None.  ``atom`` (code generation) is applied to the
    intermediate matrices; results are then not cached.  ``progress(message)`` is told
    each link as it is done (real arms take seconds)."""
    store = _store(model) if atom is None else {}
    at = atom or (lambda M: M)
    n = model.n
    done = {p: store.get(("links", qs, bool(simplify), p)) for p in PARTS}
    if simplify and any(done[p] is None for p in parts):
        ring = _model_ring(model, qs)
        f = lambda e: tidy(e, ring)
    else:
        f = lambda e: e
    todo = [p for p in parts if done[p] is None]
    if todo:
        g4 = sp.Matrix(list(model.gravity) + [0])
        frames = chain_frames(model, qs, atom) if "QG" in todo and any(g4) else None
        new = {p: [] for p in todo}
        for k in range(1, n + 1):
            H = model.links[k - 1].body.H
            if all(x == 0 for x in H):
                for p in todo:
                    new[p].append({})
                continue
            E = body_twists(model, k, qs, expand=bool(simplify), atom=atom)   # E_i, frame k
            EH = [at(E[i] * H) for i in range(k)]
            if "m" in todo:
                # m_kij = tr(E_i H E_jᵀ), i ≤ j ≤ k (symmetric: the other half is mirrored)
                new["m"].append({(i, j): f(trace_abt(EH[i], E[j]))
                                 for i in range(k) for j in range(i, k)})
            if "h" in todo:
                # h_kijl = tr(E_i H (E_j E_l)ᵀ), j ≤ l ≤ k: s_kij = h_kijj, k_kih = h_kilt
                EE = {(j, l): at(E[j] * E[l]) for j in range(k) for l in range(j, k)}
                new["h"].append({(i, j, l): f(trace_abt(EH[i], P))
                                 for i in range(k) for (j, l), P in EE.items()})
            if "QG" in todo:
                # ∂A_0,k/∂q_i H e4 = A_0,k E_i H e4
                new["QG"].append({i: (f((g4.T * (frames[k - 1] * (EH[i][:, 3])))[0, 0])
                                      if frames is not None else sp.Integer(0))
                                  for i in range(k)})
            if progress is not None:
                count = sum(len(new[p][-1]) for p in todo)
                progress(_("{model}: link {k}/{n} — {count} per-link coefficients ({parts})").format(
                    model=model.name, k=k, n=n, count=count, parts=", ".join(todo)))
        for p in todo:
            store[("links", qs, bool(simplify), p)] = done[p] = new[p]
    return LinkTerms(*(done[p] if p in parts else None for p in PARTS))


# =======================================================================================
# totals
# =======================================================================================
@dataclass(frozen=True, eq=False)
class Totals:
    """Symbolic totals: ``M`` (n×n Matrix), ``h[(i, j, l)]`` (j ≤ l, 0-based) and ``QG``
    (n×1 Matrix).  ``S_ij = h_ijj``, ``K_ih = h_ilt`` (:meth:`h_of`)."""

    M: sp.Matrix
    h: dict
    QG: sp.Matrix

    def h_of(self, i, j, l):
        return self.h.get((i, min(j, l), max(j, l)), sp.Integer(0))


def composite_totals(model, qs, atom=None, parts=("M", "h", "QG")) -> Totals:
    """Totals (M, h, Q_G) as composite traces in the links' own frames, unexpanded.

    The traces are frame-independent (every ``E`` has a zero last row, so
    ``tr(Δ_i W Δ_jᵀ) = tr(E_i W' E_jᵀ)`` in any link frame): ``M_ij = tr(E^j_i W̄_j E^j_jᵀ)``
    (i ≤ j), ``h_ijl = tr(E^m_i W̄_m (E^m_j E^m_l)ᵀ)`` (j ≤ l, m = max(i, l)),
    ``Q_G,i = g̃ᵀ A_0,i E^i_i W̄_i e_4``.  ``atom`` as in :func:`link_terms`; only ``parts``
    (``'M'``, ``'h'``, ``'QG'``) are formed — the others are None (M alone, for the forward
    dynamics' kernel, needs none of the O(n³) velocity products).
    """
    parts = tuple(p for p in ("M", "h", "QG") if p in parts)
    key = ("composite", qs, parts)
    store = _store(model) if atom is None else {}
    for k in (key, ("composite", qs, ("M", "h", "QG"))):
        if k in store:
            return store[k]
    at = atom or (lambda M: M)
    n = model.n
    Wb = [None] * n
    acc = sp.zeros(4, 4)
    for m in range(n - 1, -1, -1):
        if m < n - 1:
            T = model.links[m + 1].transform(qs[m + 1])          # A_m,m+1 (0-based m)
            acc = at(T * acc * T.T)
        acc = at(acc + model.links[m].body.H)
        Wb[m] = acc
    E = {}                                                   # E[m][i]: twist of joint i in frame m

    def twists(m):
        if m not in E:
            E[m] = body_twists(model, m + 1, qs, expand=False, atom=atom)
        return E[m]

    EW = {}

    def ew(m, i):
        if (m, i) not in EW:
            EW[(m, i)] = at(twists(m)[i] * Wb[m])
        return EW[(m, i)]

    EE = {}
    Mt = h = G = None
    if "M" in parts:
        Mt = sp.zeros(n, n)
        for i in range(n):
            for j in range(i, n):
                Mt[i, j] = Mt[j, i] = trace_abt(ew(j, i), twists(j)[j])
    if "h" in parts:
        h = {}
        for i in range(n):
            for j in range(n):
                for l in range(j, n):
                    m = max(i, l)
                    if (m, j, l) not in EE:
                        EE[(m, j, l)] = at(twists(m)[j] * twists(m)[l])
                    h[(i, j, l)] = trace_abt(ew(m, i), EE[(m, j, l)])
    g4 = sp.Matrix(list(model.gravity) + [0])
    if "QG" in parts:
        G = sp.zeros(n, 1)
    if "QG" in parts and any(g4):
        frames = chain_frames(model, qs, atom)
        for i in range(n):
            G[i] = (g4.T * frames[i] * (ew(i, i)[:, 3]))[0, 0]
    out = Totals(Mt, h, G)
    store[key] = out
    return out


def totals(model, qs, simplify, parts=("M", "h", "QG"), progress=None) -> Totals:
    """Totals for the public functions: tidied sums of the per-link terms (``simplify``), or
    the composite traces as built.  Only ``parts`` (``'M'``, ``'h'``, ``'QG'``) are formed;
    the others are None."""
    if not simplify:
        return composite_totals(model, qs, parts=parts)
    store = _store(model)
    n = model.n
    done = {p: store.get(("totals", qs, p)) for p in ("M", "h", "QG")}
    todo = [p for p in parts if done[p] is None]
    if todo:
        lt = link_terms(model, qs, simplify, parts=[{"M": "m"}.get(p, p) for p in todo],
                        progress=progress)
        ring = _model_ring(model, qs)
        _tidy = lambda e: _tidy_sum(e, ring)
        if "M" in todo:
            Mt = sp.zeros(n, n)
            for i in range(n):
                for j in range(i, n):
                    Mt[i, j] = Mt[j, i] = _tidy(sp.Add(*[mk.get((i, j), 0) for mk in lt.m]))
            done["M"] = Mt
        if "QG" in todo:
            done["QG"] = sp.Matrix(n, 1, lambda i, _: _tidy(
                sp.Add(*[gk.get(i, 0) for gk in lt.QG])))
        if "h" in todo:
            done["h"] = {(i, j, l): _tidy(sp.Add(*[hk.get((i, j, l), 0) for hk in lt.h]))
                         for i in range(n) for j in range(n) for l in range(j, n)}
        for p in todo:
            store[("totals", qs, p)] = done[p]
    return Totals(*(done[p] if p in parts else None for p in ("M", "h", "QG")))


# =======================================================================================
# inverse dynamics without forming M, S, K
# =======================================================================================
def inverse_dynamics(model, qs, qd, qdd, atom=None):
    """Drive forces ``Q_D = M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G`` (eqs. (1), (6), no external loads)
    as n expressions, by the Lagrange–Euler traces summed before they are split into M, S, K.

    The velocity and acceleration terms of (1) are one trace each:
    ``Σ_j m_ij q̈_j + Σ_jl h_ijl q̇_j q̇_l = Σ_k tr(∂A_0,k/∂q_i H_k Ä_0,kᵀ)`` with
    ``Ä_0,k = Σ_j ∂A_0,k/∂q_j q̈_j + Σ_jl ∂²A_0,k/∂q_j∂q_l q̇_j q̇_l``, and gravity is the
    same trace with ``Ä_0,k`` replaced by ``−g̃ e_4ᵀ`` (the base accelerated upwards).  In link
    k's frame (every trace is frame-independent, since the twists have a zero last row):
    ``Ä_0,k = A_0,k Λ_k`` with ``V_k = A_k−1,k⁻¹ V_k−1 A_k−1,k + E_k q̇_k`` (the velocity
    twist), ``Ψ_k = A⁻¹ Ψ_k−1 A + E_k q̈_k + [A⁻¹ V_k−1 A, E_k] q̇_k`` (its rate, ``Ψ_0 = −g̃ e_4ᵀ``),
    ``Λ_k = Ψ_k + V_k²``; then ``Z_k = H_k Λ_kᵀ + A_k,k+1 Z_k+1 A_k,k+1ᵀ`` (links k…n in
    frame k, like W̄) and ``Q_D,k = tr(E_k Z_k)``, ``E_k`` joint k's twist in its link's
    frame.  O(n) matrix products instead of the O(n³) traces of M, S and K.
    ``qdd`` may be zeros (the velocity and gravity terms alone); ``atom`` as in
    :func:`link_terms`.
    """
    at = atom or (lambda M: M)
    n = model.n
    g = model.gravity
    Psi = sp.zeros(4, 4)
    Psi[:3, 3] = -sp.Matrix(g)                      # gravity as an upward base acceleration
    V = sp.zeros(4, 4)
    frames, twists, lam = [], [], []
    for k, L in enumerate(model.links):
        T = at(L.transform(qs[k]))                  # A_k−1,k
        Ti = inverse(T)
        E = inverse(L.after) * L.joint.D * L.after  # joint k's twist in link k's frame
        Vin = at(Ti * V * T)
        V = at(Vin + E * qd[k])
        Psi = at(Ti * Psi * T + E * qdd[k] + (Vin * E - E * Vin) * qd[k])
        lam.append(at(Psi + V * V))
        frames.append(T)
        twists.append(E)
    out = [sp.Integer(0)] * n
    Z = None
    for k in range(n - 1, -1, -1):
        Zk = model.links[k].body.H * lam[k].T
        if Z is not None:
            T = frames[k + 1]
            Zk = Zk + T * Z * T.T
        Z = at(Zk)
        out[k] = trace_abt(twists[k], Z.T)
    return out


# =======================================================================================
# external loads
# =======================================================================================
def load_forces(model, qs, loads):
    """Generalized forces of external loads per link (eq. (6)), a list of n×1 Matrices:
    ``Q_F,i = f̃ᵀ ∂A_0,k/∂q_i p̃ + τ·ω_i``, written in link k's frame with the body twists."""
    n = model.n
    out = [sp.zeros(n, 1) for _ in range(n)]
    for ld in loads:
        for name in ("force", "moment"):
            v = getattr(ld, name)
            if hasattr(v, "ndim") and v.ndim > 1:
                raise ValueError(f"load {name}: a batch (N, 3) needs numeric q of shape (N, n)")
        k = ld.link
        A0k = A(model, k, qs)
        E = body_twists(model, k, qs)
        f = sp.Matrix([sp.sympify(x) for x in ld.force])
        tau = sp.Matrix([sp.sympify(x) for x in ld.moment])
        if ld.frame == "world":
            R = A0k[:3, :3]
            f, tau = R.T * f, R.T * tau                       # express in link frame k
        p = sp.Matrix([sp.sympify(x) for x in ld.point] + [1])
        for i in range(k):
            v = (E[i] * p)[:3, 0]                             # ∂p/∂q_i in frame k
            w = sp.Matrix([E[i][2, 1], E[i][0, 2], E[i][1, 0]])
            out[k - 1][i] += tidy((f.T * v)[0, 0] + (tau.T * w)[0, 0])
    return out
