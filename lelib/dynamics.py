"""Dynamics in the paper's names: M (2), S (3), K (4), Q_G, Q_F, Q_D and the kinetostatic
decomposition (7) — symbolic and numeric (batched) from the same model.

Every function takes the model first and the configuration second, and follows one rule
(:mod:`lelib._validate`): ``q=None`` (or sympy entries) gives exact ``sympy`` results; a
numeric array of shape ``(n,)`` or ``(N, n)`` on a numeric model gives numpy arrays,
batched over the leading axis with no Python loop over N; one numeric configuration on a
symbolic model gives the exact result at those joint values, in the parameters.

Index conventions: 0-based array positions, 1-based names (``m311`` is
``M_links[2, 0, 0]``); K's columns follow the C(n,2) pairs of
:func:`lelib.notation.pairs` in lexicographic order; per-link arrays put the link
index first (``[k, i, j]``).

The engines behind the equations: :mod:`lelib._numeric` (twists and link sums, batched,
chunked) and :mod:`lelib._symbolic` (the same traces in sympy).

Examples
--------
>>> from lelib.models import load_model
>>> arm = load_model('paper-3dof')
>>> M(arm)[0, 0]
R1**2*m1 + m2*(a2**2 + 4*l2**2 + 12*q2**2)/12 + m3*(l2 + l3*cos(q3) + q2)**2
>>> M_links(arm)[1][1, 1]            # m222
m2
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from . import _numeric, _symbolic
from ._numeric import Terms as DynamicsTerms
from ._symbolic import tidy
from ._validate import as_q, as_rate, check_loads, numeric_path, sym_rate, symbolic_q
from .kinematics import A as _A
from .notation import coefficient_name, pairs, parse_name

__all__ = [
    "M", "S", "K", "M_links", "S_links", "K_links", "Q_G", "Q_G_links", "Q_F", "Q_F_links",
    "Q_D", "C", "christoffel_symbols", "velocity_terms", "kinetostatics", "Kinetostatics",
    "coefficient", "coefficients", "kinetic_energy", "potential_energy", "tidy", "dynamics_terms",
    "DynamicsTerms",
]


def _numeric_field(model, q, name, *, per_link=False):
    """One field of the numeric terms, for q (n,) or (N, n), through the model's memo: the
    same q again (M, then S, K, Q_G: a slider's refresh) costs no second chain, and what is
    not asked for (the velocity products, for M or Q_G) is not formed."""
    qa, one = as_q(model, q)
    r = _numeric.quantities(model, qa, [name], copy=not one)[name]
    return r[0].copy() if one else r


def dynamics_terms(model, q, *, per_link=False) -> DynamicsTerms:
    """All numeric terms of eq. (1) at once — M, S, K, Q_G and the velocity-product tensor h
    (and, with ``per_link``, their per-link parts) — chunked for bounded memory.

    Returns a :class:`DynamicsTerms`; for q of shape (n,) its arrays have no batch axis.
    """
    qa, one = as_q(model, q)
    if one and not per_link:              # a slider, a step: the leanest path, the caller's arrays
        return _numeric.one_terms(model, qa)
    return _numeric.batched(model, qa, per_link=per_link, copy=True, one=one)


# =======================================================================================
# M, S, K — eqs. (2)–(4) — and their per-link parts
# =======================================================================================
def M(model, q=None, *, simplify=True):
    """Inertia matrix ``M = Σ_k [m_kij]``, ``m_kij = tr(∂A_0,k/∂q_i H_k ∂A_0,kᵀ/∂q_j)`` — eq. (2).

    Symmetric positive definite.  Numeric: shape (n, n) or (N, n, n).
    """
    if numeric_path(model, q):
        return _numeric_field(model, q, "M")
    return _symbolic.totals(model, symbolic_q(model, q), simplify, ("M",)).M


def S(model, q=None, *, simplify=True):
    """Centrifugal matrix ``S = Σ_k [s_kij]``, ``s_kij = tr(∂A_0,k/∂q_i H_k ∂²A_0,kᵀ/∂q_j²)`` — eq. (3).

    Row i is joint i's equation, column j multiplies ``q̇_j²``.  Not symmetric.
    """
    if numeric_path(model, q):
        return _numeric_field(model, q, "S")
    t = _symbolic.totals(model, symbolic_q(model, q), simplify, ("h",))
    return sp.Matrix(model.n, model.n, lambda i, j: t.h_of(i, j, j))


def K(model, q=None, *, simplify=True):
    """Coriolis matrix ``K = Σ_k [k_kih]``, ``k_kih = tr(∂A_0,k/∂q_i H_k ∂²A_0,kᵀ/∂q_l∂q_t)`` — eq. (4).

    Shape n × C(n,2); column h is the pair (l, t) of :func:`lelib.notation.pairs`, and the
    equation carries ``2 K {q̇_l q̇_t}``.
    """
    if numeric_path(model, q):
        return _numeric_field(model, q, "K")
    t = _symbolic.totals(model, symbolic_q(model, q), simplify, ("h",))
    pr = pairs(model.n)
    return sp.Matrix(model.n, len(pr), lambda i, c: t.h_of(i, pr[c][0] - 1, pr[c][1] - 1))


def M_links(model, q=None, *, simplify=True):
    """Per-link parts ``[m_kij]`` of eq. (2): list of n matrices (symbolic) or array (…, n, n, n).

    ``m_kij = 0`` when i > k or j > k (section 2); those entries are never computed
    symbolically.
    """
    if numeric_path(model, q):
        return _numeric_field(model, q, "M_links", per_link=True)
    lt = _symbolic.link_terms(model, symbolic_q(model, q), simplify, parts=("m",))
    n = model.n
    return [sp.Matrix(n, n, lambda i, j: mk.get((min(i, j), max(i, j)), sp.Integer(0)))
            for mk in lt.m]


def S_links(model, q=None, *, simplify=True):
    """Per-link parts ``[s_kij]`` of eq. (3)."""
    if numeric_path(model, q):
        return _numeric_field(model, q, "S_links", per_link=True)
    lt = _symbolic.link_terms(model, symbolic_q(model, q), simplify, parts=("h",))
    n = model.n
    return [sp.Matrix(n, n, lambda i, j: hk.get((i, j, j), sp.Integer(0))) for hk in lt.h]


def K_links(model, q=None, *, simplify=True):
    """Per-link parts ``[k_kih]`` of eq. (4) (``[k_1ih]`` is all zero)."""
    if numeric_path(model, q):
        return _numeric_field(model, q, "K_links", per_link=True)
    lt = _symbolic.link_terms(model, symbolic_q(model, q), simplify, parts=("h",))
    n = model.n
    pr = pairs(n)
    return [sp.Matrix(n, len(pr), lambda i, c: hk.get((i, pr[c][0] - 1, pr[c][1] - 1), sp.Integer(0)))
            for hk in lt.h]


# =======================================================================================
# gravity and external loads — the Q_G and Q_F of eq. (6)
# =======================================================================================
def _with_gravity(model, gravity):
    if gravity is None:
        return model
    return model.with_gravity(gravity)


def Q_G(model, q=None, *, gravity=None, simplify=True):
    """Generalized gravity forces ``Q_G,i = Σ_k g̃ᵀ ∂A_0,k/∂q_i H_k e_4``, ``g̃ = (g, 0)``.

    ``gravity`` overrides the model's vector (any direction, may be symbolic).
    Shape (n,) or (N, n) numerically; an n×1 Matrix symbolically.
    """
    model = _with_gravity(model, gravity)
    if numeric_path(model, q):
        return _numeric_field(model, q, "QG")
    return _symbolic.totals(model, symbolic_q(model, q), simplify, ("QG",)).QG


def Q_G_links(model, q=None, *, gravity=None, simplify=True):
    """Gravity forces of each link separately (the Q_G of eq. (6) per link): (…, n_links, n) or a list
    of n×1 Matrices."""
    model = _with_gravity(model, gravity)
    if numeric_path(model, q):
        return _numeric_field(model, q, "QG_links", per_link=True)
    lt = _symbolic.link_terms(model, symbolic_q(model, q), simplify, parts=("QG",))
    return [sp.Matrix(model.n, 1, lambda i, _: gk.get(i, sp.Integer(0))) for gk in lt.QG]


def Q_F_links(model, q=None, loads=None):
    """Generalized forces of external loads (the Q_F of eq. (6)) per loaded link: (…, n_links, n) or a
    list of Matrices."""
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        loads = check_loads(model, loads, batch=qa.shape[0])
        r = _numeric.load_forces(model.n, _numeric.chain(model, qa), loads)
        return r[0] if one else r
    return _symbolic.load_forces(model, symbolic_q(model, q), check_loads(model, loads))


def Q_F(model, q=None, loads=None):
    """Generalized forces of external loads (eq. (6)): ``Q_F,i = Σ f̃ᵀ ∂A_0,k/∂q_i p̃ + τ·ω_i``."""
    parts = Q_F_links(model, q, loads)
    if isinstance(parts, np.ndarray):
        return parts.sum(axis=-2)
    return sp.Matrix(model.n, 1, lambda i, _: tidy(sp.Add(*[p[i] for p in parts])))


# =======================================================================================
# velocity terms of eq. (1), Christoffel C
# =======================================================================================
def velocity_terms(model, q=None, qd=None, *, simplify=True):
    """Velocity terms of eq. (1): ``S {q̇²} + 2 K {q̇_l q̇_t}`` (centrifugal plus Coriolis), (…, n) or
    an n×1 Matrix."""
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        w = _numeric.pair_weights(model.n, as_rate(model, qd, qa, "qd"))
        r = _numeric.map_chunks(model, qa, lambda t, rows: np.einsum("nip,np->ni", t.h, w[rows]))
        return r[0] if one else r
    qs = symbolic_q(model, q)
    qds = sym_rate(model, qd, "qd")
    sq = sp.Matrix([v ** 2 for v in qds])
    pp = sp.Matrix([qds[l - 1] * qds[t - 1] for l, t in pairs(model.n)])
    return S(model, qs, simplify=simplify) * sq + 2 * K(model, qs, simplify=simplify) * pp


def christoffel_symbols(model, q=None, *, simplify=True):
    """Christoffel symbols of the first kind ``Γ_ijl = ½(∂M_ij/∂q_l + ∂M_il/∂q_j − ∂M_jl/∂q_i)``.

    With the paper's traces, ``Γ_ijl = Σ_k tr(∂A_0,k/∂q_i H_k ∂²A_0,kᵀ/∂q_j∂q_l)``: so
    ``S_ij = Γ_ijj`` and ``K_ih = Γ_ilt``.  Numeric shape (…, n, n, n).
    """
    n = model.n
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        full = _numeric.pair_index(n).full
        G = _numeric.map_chunks(model, qa, lambda t, rows: t.h[:, :, full])   # (N, i, j, l)
        return G[0] if one else G
    t = _symbolic.totals(model, symbolic_q(model, q), simplify, ("h",))
    return [[[t.h_of(i, j, l) for l in range(n)] for j in range(n)] for i in range(n)]


def C(model, q=None, qd=None, *, simplify=True):
    """Christoffel form of the velocity terms of eq. (1): ``C(q, q̇) q̇ = S q̇² + 2K q̇_iq̇_j``.

    ``C_ij = Σ_l Γ_ijl q̇_l``; with this choice ``Ṁ − 2C`` is skew-symmetric.
    """
    n = model.n
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        qda = as_rate(model, qd, qa, "qd")
        full = _numeric.pair_index(n).full
        r = _numeric.map_chunks(model, qa, lambda t, rows: np.einsum(
            "nijl,nl->nij", t.h[:, :, full], qda[rows]))
        return r[0] if one else r
    qs = symbolic_q(model, q)
    qds = sym_rate(model, qd, "qd")
    G = christoffel_symbols(model, qs, simplify=simplify)
    return sp.Matrix(n, n, lambda i, j: sp.Add(*[G[i][j][l] * qds[l] for l in range(n)]))


# =======================================================================================
# inverse dynamics (1), (6) and the kinetostatic decomposition (7)
# =======================================================================================
@dataclass(eq=False)
class Kinetostatics:
    """The kinetostatic balance (7): ``Q_D + Q_G + Q_F − Q_M − Q_S − Q_K = 0``.

    Totals per joint have shape (…, n); ``links`` holds the same quantities per link,
    shape (…, n_links, n): link k's share of each generalized force.  ``QD`` per link is
    the part of the drive forces spent on link k.
    """

    QD: object
    QM: object
    QS: object
    QK: object
    QG: object
    QF: object
    links: dict = field(default_factory=dict)

    def balance(self):
        """``Q_D + Q_G + Q_F − Q_M − Q_S − Q_K`` — zero up to rounding."""
        return self.QD + self.QG + self.QF - self.QM - self.QS - self.QK

    def as_dict(self):
        return {"QD": self.QD, "QM": self.QM, "QS": self.QS, "QK": self.QK, "QG": self.QG,
                "QF": self.QF}


def kinetostatics(model, q=None, qd=None, qdd=None, loads=None, *, simplify=True):
    """Kinetostatic decomposition (7) of the drive forces, per joint and per link.

    ``Q_M = M q̈`` (tangential), ``Q_S = S q̇²`` (centrifugal), ``Q_K = 2K q̇_lq̇_t``
    (Coriolis), ``Q_G``, ``Q_F`` and ``Q_D = Q_M + Q_S + Q_K − Q_G − Q_F``.
    """
    n = model.n
    pr = pairs(n)
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        loads = check_loads(model, loads, batch=qa.shape[0])
        qda = as_rate(model, qd, qa, "qd")
        qdda = as_rate(model, qdd, qa, "qdd")
        sq = qda ** 2
        L, T = np.array([p[0] - 1 for p in pr], int), np.array([p[1] - 1 for p in pr], int)
        pp = qda[:, L] * qda[:, T]

        def parts(t, rows):
            m = rows.stop - rows.start
            lk = {
                "QM": np.einsum("nkij,nj->nki", t.M_links, qdda[rows]),
                "QS": np.einsum("nkij,nj->nki", t.S_links, sq[rows]),
                "QK": 2 * np.einsum("nkih,nh->nki", t.K_links, pp[rows]),
                "QG": t.QG_links.copy(),
                # the chain of these very terms: loads cost no second chain
                "QF": (_numeric.load_forces(n, t.chain, loads, rows) if loads
                       else np.zeros((m, n, n))),
            }
            lk["QD"] = lk["QM"] + lk["QS"] + lk["QK"] - lk["QG"] - lk["QF"]
            return lk

        lk = _numeric.map_chunks(model, qa, parts, per_link=True)
        tot = {k: v.sum(axis=1) for k, v in lk.items()}
        if one:
            lk = {k: v[0] for k, v in lk.items()}
            tot = {k: v[0] for k, v in tot.items()}
        return Kinetostatics(links=lk, **tot)
    loads = check_loads(model, loads)
    qs = symbolic_q(model, q)
    qds = sym_rate(model, qd, "qd")
    qdds = sym_rate(model, qdd, "qdd")
    sq = sp.Matrix([v ** 2 for v in qds])
    pp = sp.Matrix([qds[l - 1] * qds[t - 1] for l, t in pr])
    qddm = sp.Matrix(qdds)
    Ml, Sl, Kl = (M_links(model, qs, simplify=simplify), S_links(model, qs, simplify=simplify),
                  K_links(model, qs, simplify=simplify))
    Gl = Q_G_links(model, qs, simplify=simplify)
    Fl = _symbolic.load_forces(model, qs, loads) if loads else [sp.zeros(n, 1) for _ in range(n)]
    lk = {"QM": [Ml[k] * qddm for k in range(n)], "QS": [Sl[k] * sq for k in range(n)],
          "QK": [2 * Kl[k] * pp for k in range(n)], "QG": Gl, "QF": Fl}
    lk["QD"] = [lk["QM"][k] + lk["QS"][k] + lk["QK"][k] - lk["QG"][k] - lk["QF"][k] for k in range(n)]
    tot = {k: sum(v, sp.zeros(n, 1)) for k, v in lk.items()}
    return Kinetostatics(links=lk, **tot)


def Q_D(model, q=None, qd=None, qdd=None, loads=None, *, simplify=True):
    """Inverse dynamics: drive forces ``Q_D = M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G − Q_F`` (eqs. (1), (6))."""
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        loads = check_loads(model, loads, batch=qa.shape[0])
        qda = as_rate(model, qd, qa, "qd")
        qdda = as_rate(model, qdd, qa, "qdd")

        out = _numeric.inverse_dynamics(model, qa, qda, qdda, loads)
        return out[0] if one else out
    return kinetostatics(model, q, qd, qdd, loads, simplify=simplify).QD


# =======================================================================================
# energies
# =======================================================================================
def kinetic_energy(model, q, qd):
    """``T = ½ q̇ᵀ M q̇``."""
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        qda = as_rate(model, qd, qa, "qd")
        r = _numeric.map_chunks(model, qa, lambda t, rows: 0.5 * np.einsum(
            "ni,nij,nj->n", qda[rows], t.M, qda[rows]), need_h=False)
        return r[0] if one else r
    qds = sp.Matrix(sym_rate(model, qd, "qd"))
    return sp.expand((qds.T * M(model, q) * qds)[0, 0] / 2)


def potential_energy(model, q):
    """``V = −Σ_k g̃ᵀ A_0,k H_k e_4`` (zero at the base origin's height)."""
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        c = _numeric.chain(model, qa).A @ model.arrays.H[None, :, :, 3:4]
        r = -np.einsum("a,nka->n", model.arrays.gravity, c[:, :, :3, 0])
        return r[0] if one else r
    qs = symbolic_q(model, q)
    g4 = sp.Matrix(list(model.gravity) + [0])
    return -sp.Add(*[(g4.T * _A(model, k, qs) * model.links[k - 1].body.H[:, 3])[0, 0]
                     for k in range(1, model.n + 1)])


# =======================================================================================
# coefficients by their paper names
# =======================================================================================
def coefficient(model, name, q=None, *, simplify=True):
    """A coefficient of eqs. (2)–(4) or Q_G by its paper name: ``'m311'``, ``'m11'``, ``'s21'``,
    ``'k312'``, ``'QG3'``.

    Symbolic (q None) returns an expression; numeric q (n,) or (N, n) returns a float or (N,).
    """
    c = parse_name(name, model.n)
    i = c.i - 1
    if c.kind == "QG":
        G = Q_G(model, q, simplify=simplify)
        if isinstance(G, np.ndarray):
            return float(G[i]) if G.ndim == 1 else G[:, i]
        return G[i]
    j = c.j - 1
    if c.link is None:
        mat = {"m": M, "s": S, "k": K}[c.kind](model, q, simplify=simplify)
    else:
        mat = {"m": M_links, "s": S_links, "k": K_links}[c.kind](model, q, simplify=simplify)
        mat = mat[..., c.link - 1, :, :] if isinstance(mat, np.ndarray) else mat[c.link - 1]
    if isinstance(mat, np.ndarray):
        r = mat[..., i, j]
        return float(r) if r.ndim == 0 else r
    return mat[i, j]


def coefficients(model, *, per_link=True, totals=True, gravity=True, simplify=True, lower=False,
                 progress=None):
    """Every non-zero symbolic coefficient of eqs. (2)–(4) and Q_G by name:
    ``{'m111': m1*R1**2, …, 'QG3': …}``.

    Per-link ones first (m, s, k; link, i, j order), then totals, then gravity; zero
    entries are omitted.  M's lower half (``m_kji = m_kij``, ``m_ji = m_ij``: (2) is
    symmetric) is left out unless ``lower=True`` — the paper prints ``m332 = m323`` in (19)
    and uses it in the third equation of (23).
    ``progress(message)``, if given, is told each link as its coefficients are done (a
    6-joint arm takes seconds).

    >>> from lelib.models import load_model
    >>> c = coefficients(load_model('paper-3dof'), lower=True)
    >>> c['m332'] == c['m323'], 'm32' in c, 'm32' in coefficients(load_model('paper-3dof'))
    (True, True, False)
    """
    n = model.n
    out = {}
    pr = pairs(n)
    if progress is not None:
        qs = symbolic_q(model, None)
        _symbolic.link_terms(model, qs, simplify, parts=_symbolic.PARTS if per_link or totals
                             else ("QG",), progress=progress)
    if per_link:
        Ml, Sl, Kl = (M_links(model, simplify=simplify), S_links(model, simplify=simplify),
                      K_links(model, simplify=simplify))
        for kind, mats, cols in (("m", Ml, n), ("s", Sl, n), ("k", Kl, len(pr))):
            for k, mat in enumerate(mats):
                for i in range(n):
                    for j in range(cols):
                        if kind == "m" and j < i and not lower:
                            continue
                        if mat[i, j] != 0:
                            out[coefficient_name(kind, i + 1, j + 1, link=k + 1, n=n)] = mat[i, j]
    if totals:
        for kind, mat in (("m", M(model, simplify=simplify)), ("s", S(model, simplify=simplify)),
                          ("k", K(model, simplify=simplify))):
            for i in range(mat.rows):
                for j in range(mat.cols):
                    if kind == "m" and j < i and not lower:
                        continue
                    if mat[i, j] != 0:
                        out[coefficient_name(kind, i + 1, j + 1, n=n)] = mat[i, j]
    if gravity:
        G = Q_G(model, simplify=simplify)
        for i in range(n):
            if G[i] != 0:
                out[f"QG{i + 1}"] = G[i]
    return out
