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

from .kinematics import A, body_twists, chain_frames
from .transforms import inverse

__all__ = ["tidy", "TIDY_MAX_TERMS", "LinkTerms", "link_terms", "Totals", "composite_totals",
           "totals", "trace_abt", "inverse_dynamics", "load_forces"]

#: entries with more terms than this are left expanded by :func:`tidy`
TIDY_MAX_TERMS = 40


def tidy(expr):
    """Readable form of a coefficient: powers of sin reduced with sin² = 1 − cos², then factored.

    >>> x, m = sp.symbols('x m')
    >>> tidy(m * sp.sin(x)**2 + m * sp.cos(x)**2)
    m
    """
    e = sp.expand(sp.sympify(expr))
    if e == 0:
        return sp.Integer(0)

    def red(p):
        b, ex = p.as_base_exp()
        if isinstance(b, sp.sin) and ex.is_Integer and ex >= 2:
            return b ** (ex % 2) * (1 - sp.cos(b.args[0]) ** 2) ** (ex // 2)
        return p

    e = sp.expand(e.replace(lambda x: x.is_Pow and isinstance(x.base, sp.sin), red))
    if e == 0:
        return sp.Integer(0)
    if len(sp.Add.make_args(e)) > TIDY_MAX_TERMS:
        # factoring a long trigonometric polynomial (a 6-DOF arm's) costs minutes and reads no
        # better: such entries stay expanded
        return e
    best = min((e, sp.factor(e)), key=sp.count_ops)
    # angle sums (cos q1 cos q2 − sin q1 sin q2 → cos(q1 + q2)) for expressions of readable size;
    # they need two angles or more (trigsimp is the costliest step: skipped otherwise)
    angles = {a for f in best.atoms(sp.sin, sp.cos) for a in f.args[0].free_symbols}
    if len(angles) >= 2 and sp.count_ops(best) <= 80:
        t = sp.factor(sp.trigsimp(best))
        if sp.count_ops(t) < sp.count_ops(best):
            best = t
    return best


def _tidy_sum(e):
    """A sum of tidied per-link terms stays as it is unless tidying it is shorter."""
    t = tidy(e)
    return t if sp.count_ops(t) < sp.count_ops(e) else e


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


def link_terms(model, qs, simplify, atom=None) -> LinkTerms:
    """Per-link terms of (2)–(4) and Q_G.  ``atom`` (code generation) is applied to the
    intermediate matrices; results are then not cached."""
    key = ("links", qs, bool(simplify))
    store = _store(model) if atom is None else {}
    if key in store:
        return store[key]
    f = tidy if simplify else (lambda e: e)
    at = atom or (lambda M: M)
    n = model.n
    g4 = sp.Matrix(list(model.gravity) + [0])
    frames = chain_frames(model, qs, atom) if any(g4) else None
    m_links, h_links, g_links = [], [], []
    for k in range(1, n + 1):
        H = model.links[k - 1].body.H
        if all(x == 0 for x in H):
            m_links.append({}); h_links.append({}); g_links.append({})
            continue
        E = body_twists(model, k, qs, expand=bool(simplify), atom=atom)   # E_i, frame k
        EH = [at(E[i] * H) for i in range(k)]
        mk, hk, gk = {}, {}, {}
        # m_kij = tr(E_i H E_jᵀ), i ≤ j ≤ k (symmetric: the other half is mirrored)
        for i in range(k):
            for j in range(i, k):
                mk[(i, j)] = f(trace_abt(EH[i], E[j]))
        # h_kijl = tr(E_i H (E_j E_l)ᵀ), j ≤ l ≤ k: s_kij = h_kijj, k_kih = h_kilt
        EE = {(j, l): at(E[j] * E[l]) for j in range(k) for l in range(j, k)}
        for i in range(k):
            for (j, l), P in EE.items():
                hk[(i, j, l)] = f(trace_abt(EH[i], P))
        for i in range(k):
            # ∂A_0,k/∂q_i H e4 = A_0,k E_i H e4
            gk[i] = (f((g4.T * (frames[k - 1] * (EH[i][:, 3])))[0, 0]) if frames is not None
                     else sp.Integer(0))
        m_links.append(mk); h_links.append(hk); g_links.append(gk)
    out = LinkTerms(m_links, h_links, g_links)
    store[key] = out
    return out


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


def composite_totals(model, qs, atom=None) -> Totals:
    """Totals (M, h, Q_G) as composite traces in the links' own frames, unexpanded.

    The traces are frame-independent (every ``E`` has a zero last row, so
    ``tr(Δ_i W Δ_jᵀ) = tr(E_i W' E_jᵀ)`` in any link frame): ``M_ij = tr(E^j_i W̄_j E^j_jᵀ)``
    (i ≤ j), ``h_ijl = tr(E^m_i W̄_m (E^m_j E^m_l)ᵀ)`` (j ≤ l, m = max(i, l)),
    ``Q_G,i = g̃ᵀ A_0,i E^i_i W̄_i e_4``.  ``atom`` as in :func:`link_terms`.
    """
    key = ("composite", qs)
    store = _store(model) if atom is None else {}
    if key in store:
        return store[key]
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
    Mt = sp.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            Mt[i, j] = Mt[j, i] = trace_abt(ew(j, i), twists(j)[j])
    h = {}
    for i in range(n):
        for j in range(n):
            for l in range(j, n):
                m = max(i, l)
                if (m, j, l) not in EE:
                    EE[(m, j, l)] = at(twists(m)[j] * twists(m)[l])
                h[(i, j, l)] = trace_abt(ew(m, i), EE[(m, j, l)])
    g4 = sp.Matrix(list(model.gravity) + [0])
    G = sp.zeros(n, 1)
    if any(g4):
        frames = chain_frames(model, qs, atom)
        for i in range(n):
            G[i] = (g4.T * frames[i] * (ew(i, i)[:, 3]))[0, 0]
    out = Totals(Mt, h, G)
    store[key] = out
    return out


def totals(model, qs, simplify) -> Totals:
    """Totals for the public functions: tidied sums of the per-link terms (``simplify``), or
    the composite traces as built."""
    if not simplify:
        return composite_totals(model, qs)
    key = ("totals", qs, True)
    store = _store(model)
    if key in store:
        return store[key]
    lt = link_terms(model, qs, simplify)
    n = model.n
    Mt = sp.zeros(n, n)
    h = {}
    G = sp.zeros(n, 1)
    for i in range(n):
        for j in range(i, n):
            Mt[i, j] = _tidy_sum(sp.Add(*[mk.get((i, j), 0) for mk in lt.m]))
            Mt[j, i] = Mt[i, j]
        G[i] = _tidy_sum(sp.Add(*[gk.get(i, 0) for gk in lt.QG]))
    for i in range(n):
        for j in range(n):
            for l in range(j, n):
                h[(i, j, l)] = _tidy_sum(sp.Add(*[hk.get((i, j, l), 0) for hk in lt.h]))
    out = Totals(Mt, h, G)
    store[key] = out
    return out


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
