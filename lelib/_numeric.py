"""The numeric engine: the chain (5) and the traces of (2)–(4) for a batch of configurations.

Everything here works on validated arrays ``q`` of shape (N, n) and returns named results
(:class:`Chain`, :class:`Terms`); :mod:`lelib.dynamics` and :mod:`lelib.kinematics` put the
paper's names on top.  Two ideas make it fast:

* **Twists** — ``∂A_0,k/∂q_i = Δ_i A_0,k`` (i ≤ k) with the base-frame twist
  ``Δ_i = F_i D_i F_i⁻¹`` (``F_i`` the frame just after joint i's motion): D-insertion
  written once per joint instead of once per (k, i).
* **Link sums** — since ``m_kij = 0`` for ``k < max(i, j)`` (section 2), the links beyond
  m can be summed first, ``W̄_m = Σ_{k≥m} A_0,k H_k A_0,kᵀ``, so that
  ``M_ij = tr(Δ_i W̄_max(i,j) Δ_jᵀ)``: the structurally zero terms are never formed and
  M's symmetry halves the work.

Batches are evaluated in chunks of a few MB (the intermediates stay in cache, memory is
bounded for any N); the last small batch of each model is remembered, so that ``M(q)``,
``S(q)``, ``K(q)``, ``Q_G(q)`` at one configuration (a slider's refresh) cost one evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .notation import pairs

__all__ = ["Chain", "chain", "angular_columns", "PairIndex", "pair_index", "base_inertias",
           "Terms", "terms", "batched", "map_chunks", "pair_weights", "drive_forces",
           "load_forces", "solve_inertia", "SINGULAR", "MEMO_N"]

# working set of one chunk: a few MB keeps the intermediates in cache (faster than big
# chunks: 7.5 vs 10.5 µs per PUMA 560 configuration at 6 vs 32 MB) and bounds memory for any N
CHUNK_BYTES = 6 * 2 ** 20

#: batches up to this size are remembered (the last one per model)
MEMO_N = 8


# =======================================================================================
# the chain: A_(i-1),i, A_0,k (5) and the twists Δ_i
# =======================================================================================
@dataclass(frozen=True, eq=False)
class Chain:
    """Frames and twists at a batch of configurations (N, n).

    ``links`` — ``A_(i-1),i`` (N, n, 4, 4); ``A`` — ``A_0,k`` (N, n, 4, 4), eq. (5);
    ``Delta`` — base-frame twists Δ_i (N, n, 4, 4) with ``∂A_0,k/∂q_i = Δ_i A_0,k`` (i ≤ k).
    """

    links: np.ndarray
    A: np.ndarray
    Delta: np.ndarray

    def rows(self, sl):
        """The chain of the configurations ``sl`` (a slice of the batch)."""
        return Chain(self.links[sl], self.A[sl], self.Delta[sl])


def _joint_motions(arr, q):
    """``B_i exp(D_i q_i)`` for all joints at once (N, n, 4, 4): the fixed part before the
    motion times the motion, from the model's precomputed Rodrigues terms."""
    N, n = q.shape
    T = np.empty((N, n, 1, 4))
    T[..., 0, 0] = 1.0
    T[..., 0, 1] = np.sin(q)
    T[..., 0, 2] = 1.0 - np.cos(q)
    T[..., 0, 3] = q
    return (T @ arr.motion.reshape(n, 4, 16)).reshape(N, n, 4, 4)


def chain(model, q) -> Chain:
    """Frames and twists for validated ``q`` of shape (N, n)."""
    arr = model.arrays
    N, n = q.shape
    BJ = _joint_motions(arr, q)                         # before · motion
    links = BJ @ arr.after[None]
    A0 = links.copy()
    for i in range(1, n):                               # the one sequential step: A_0,k (5)
        np.matmul(A0[:, i - 1], links[:, i], out=A0[:, i])
    F = BJ.copy()                                       # frame just after joint i's motion
    F[:, 1:] = A0[:, :-1] @ BJ[:, 1:]
    # Δ_i = F_i D_i F_i⁻¹ for all joints at once; D's zero last row keeps Δ's exactly zero
    Finv = np.zeros((N, n, 4, 4))
    Rt = np.swapaxes(F[..., :3, :3], -1, -2)
    Finv[..., :3, :3] = Rt
    Finv[..., :3, 3:] = -(Rt @ F[..., :3, 3:])
    Finv[..., 3, 3] = 1.0
    Delta = (F @ arr.D) @ Finv
    return Chain(links, A0, Delta)


def angular_columns(Delta):
    """Angular-velocity columns ``ω_i = vee(Δ_i[:3, :3])`` of twists (…, k, 4, 4) → (…, k, 3).

    Zero for prismatic joints; ``ω = Σ_i ω_i q̇_i`` for the links i ≤ k move.
    """
    return np.stack([Delta[..., 2, 1], Delta[..., 0, 2], Delta[..., 1, 0]], -1)


# =======================================================================================
# index arrays and masks
# =======================================================================================
class PairIndex(NamedTuple):
    """Index arrays of the velocity products ``q̇_j q̇_l`` (j ≤ l, row-major): ``J``, ``L``
    (0-based joints of each product), ``s_cols`` (the products j = l: S's columns),
    ``k_cols`` (the pairs of K's columns, :func:`lelib.notation.pairs` order) and ``full``
    ((n, n) → position of (min, max): the Christoffel symbols)."""

    J: np.ndarray
    L: np.ndarray
    s_cols: np.ndarray
    k_cols: np.ndarray
    full: np.ndarray


@lru_cache(maxsize=64)
def pair_index(n) -> PairIndex:
    pf = [(j, l) for j in range(n) for l in range(j, n)]
    pos = {p: x for x, p in enumerate(pf)}
    J = np.array([p[0] for p in pf])
    L = np.array([p[1] for p in pf])
    s_cols = np.array([pos[(j, j)] for j in range(n)])
    k_cols = np.array([pos[(l - 1, t - 1)] for (l, t) in pairs(n)], dtype=int)
    full = np.array([[pos[(min(j, l), max(j, l))] for l in range(n)] for j in range(n)])
    return PairIndex(J, L, s_cols, k_cols, full)


@lru_cache(maxsize=64)
def _masks(n):
    """Upper triangle (i ≤ j), i ≤ l per pair column, and U with ``U[m, k] = 1`` for k ≥ m
    (``W̄ = U W`` sums the links from m on)."""
    L = pair_index(n).L
    iu = np.triu(np.ones((n, n), bool))
    i_le_l = np.arange(n)[:, None] <= L[None, :]
    U = np.triu(np.ones((n, n)))
    return iu, i_le_l, U


def chunk_size(n, per_link=False):
    npf = n * (n + 1) // 2
    per = 8 * (n * 16 * 6 + npf * 12 * 3 + 2 * n * npf + 2 * n * n)
    if per_link:
        per += 8 * (n * npf * 12 + n * n * npf * 2)
    return max(1, CHUNK_BYTES // per)


def base_inertias(A0, H):
    """Pseudo-inertias in the base frame, ``W_k = A_0,k H_k A_0,kᵀ``, and their sums from the
    tip, ``W̄_m = Σ_{k≥m} W_k`` — every trace of (2)–(4) is ``tr(X W Yᵀ)`` with one of them.

    ``A0`` (N, n, 4, 4), ``H`` (n, 4, 4) → ``(W, W̄)``, each (N, n, 4, 4).
    """
    N, n = A0.shape[:2]
    W = A0 @ H[None] @ np.swapaxes(A0, -1, -2)
    Wb = (_masks(n)[2] @ W.reshape(N, n, 16)).reshape(N, n, 4, 4)
    return W, Wb


# =======================================================================================
# the terms of (2)–(4) and Q_G
# =======================================================================================
@dataclass(eq=False)
class Terms:
    """Numeric terms of eq. (1) at a batch of configurations (batch axis first).

    ``M`` (N, n, n) eq. (2); ``S`` (N, n, n) eq. (3); ``K`` (N, n, C(n,2)) eq. (4);
    ``QG`` (N, n); ``h`` (N, n, n(n+1)/2) — the velocity-product tensor
    ``h_ijl = Σ_k tr(∂A_0,k/∂q_i H_k ∂²A_0,kᵀ/∂q_j∂q_l)`` (j ≤ l), of which S and K are
    columns.  With ``per_link``: ``M_links``, ``S_links``, ``K_links``, ``QG_links``,
    ``h_links`` (link axis after the batch axis).  ``chain`` — the :class:`Chain` they were
    computed from (reused for external loads).  Fields not asked for are None.
    """

    M: np.ndarray
    QG: np.ndarray
    S: np.ndarray = None
    K: np.ndarray = None
    h: np.ndarray = None
    M_links: np.ndarray = None
    QG_links: np.ndarray = None
    S_links: np.ndarray = None
    K_links: np.ndarray = None
    h_links: np.ndarray = None
    chain: Chain = None

    @property
    def has_h(self):
        return self.h is not None

    @property
    def has_links(self):
        return self.M_links is not None

    def arrays(self):
        """``{name: array}`` of the fields that are set (the chain excluded)."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.name != "chain" and getattr(self, f.name) is not None}

    def copy(self):
        return replace(self, **{k: v.copy() for k, v in self.arrays().items()})

    def row(self, i):
        """The terms of configuration i alone (no batch axis), as a new object."""
        return replace(self, chain=None, **{k: v[i] for k, v in self.arrays().items()})


def terms(model, q, *, per_link=False, need_h=True) -> Terms:
    """All terms for validated ``q`` (N, n), one chunk.  ``need_h=False`` stops at M and Q_G
    (and their per-link parts): the velocity products are the costly part."""
    arr = model.arrays
    N, n = q.shape
    ch = chain(model, q)
    A0, Dl = ch.A, ch.Delta
    W, Wb = base_inertias(A0, arr.H)
    iu, i_le_l, _ = _masks(n)
    D3 = Dl[:, :, :3, :]                                   # Δ has a zero last row
    Df = D3.reshape(N, n, 12)
    ix = pair_index(n)
    Y = D3 @ Wb                                            # Y_j = Δ_j W̄_j
    Yf = Y.reshape(N, n, 12)
    Mu = Df @ np.swapaxes(Yf, 1, 2)                        # <Δ_i, Δ_j W̄_j>, valid for i ≤ j
    Mt = np.where(iu, Mu, np.swapaxes(Mu, 1, 2))           # symmetry: mirror the upper half
    # Σ_{k≥i} A_0,k H_k e4 is W̄_i's last column (A_0,kᵀ e4 = e4)
    QG = (D3 @ Wb[..., 3:])[..., 0] @ arr.gravity         # g̃ᵀ Δ_i W̄_i e4
    out = Terms(M=Mt, QG=QG, chain=ch)
    P = None
    if need_h:
        P = D3[:, ix.J] @ Dl[:, ix.L]                      # Δ_j Δ_l, j ≤ l (3×4 blocks)
        G = P @ Wb[:, ix.L]                                # Δ_j Δ_l W̄_l
        R1 = Df @ np.swapaxes(G.reshape(N, -1, 12), 1, 2)  # <Δ_i W̄_l, Δ_jΔ_l>  (i ≤ l)
        R2 = Yf @ np.swapaxes(P.reshape(N, -1, 12), 1, 2)  # <Δ_i W̄_i, Δ_jΔ_l>  (i > l)
        h = np.where(i_le_l, R1, R2)                       # (N, n, npf)
        out.h, out.S, out.K = h, h[:, :, ix.s_cols], h[:, :, ix.k_cols]
    if per_link:
        _link_terms(model, out, Dl, D3, W, P, ix)
    return out


def _link_terms(model, out, Dl, D3, W, P, ix):
    """Per-link parts: m_kij = <Δ_i, Δ_j W_k> (i, j ≤ k), h_kijl = <Δ_i, Δ_jΔ_l W_k>
    (i, l ≤ k) and link k's gravity forces; the zero patterns of section 2 are masked."""
    N, n = Dl.shape[:2]
    Df = D3.reshape(N, n, 12)
    ar = np.arange(n)
    Yk = D3[:, None, :] @ W[:, :, None]                    # (N, k, j, 3, 4)
    mk = np.einsum("nia,nkja->nkij", Df, Yk.reshape(N, n, n, 12))
    mask_m = (ar[:, None, None] >= ar[None, :, None]) & (ar[:, None, None] >= ar[None, None, :])
    out.M_links = np.where(mask_m, mk, 0.0)
    c = out.chain.A @ model.arrays.H[None, :, :, 3:4]      # A_0,k H_k e4 : (N, n, 4, 1)
    qg = np.einsum("a,niab,nkb->nki", model.arrays.gravity, Dl[:, :, :3, :], c[..., 0])
    out.QG_links = np.where(ar[:, None] >= ar[None, :], qg, 0.0)
    if P is not None:
        Gk = P[:, None] @ W[:, :, None]                    # (N, k, p, 3, 4)
        hk = np.einsum("nia,nkpa->nkip", Df, Gk.reshape(N, n, -1, 12))
        mask_h = (ar[:, None, None] >= ar[None, :, None]) & (ar[:, None, None] >= ix.L[None, None, :])
        hk = np.where(mask_h, hk, 0.0)
        out.h_links, out.S_links, out.K_links = hk, hk[..., ix.s_cols], hk[..., ix.k_cols]


def batched(model, qa, *, per_link=False, need_h=True) -> Terms:
    """All terms for ``qa`` (N, n), chunked.  For N ≤ :data:`MEMO_N` the result may be the
    model's remembered one (shared: callers that hand arrays out copy them); the memo always
    holds h."""
    N, n = qa.shape
    if N <= MEMO_N:
        cache = model.cache
        tag = qa.tobytes()
        memo = cache.get("memo")
        if memo is not None and memo[0] == tag and (memo[1].has_links or not per_link):
            return memo[1]
        r = terms(model, qa, per_link=per_link)
        cache["memo"] = (tag, r)
        return r
    step = chunk_size(n, per_link)
    if N <= step:
        return terms(model, qa, per_link=per_link, need_h=need_h)
    # chunk by chunk into the result: the working set stays one chunk's, and the chains
    # (needed only chunk by chunk, for loads) are not kept
    out = None
    for a in range(0, N, step):
        r = terms(model, qa[a:a + step], per_link=per_link, need_h=need_h)
        if out is None:
            out = Terms(**{k: np.empty((N,) + v.shape[1:]) for k, v in r.arrays().items()})
        for k, v in r.arrays().items():
            getattr(out, k)[a:a + step] = v
    return out


def map_chunks(model, qa, fn, *, per_link=False, need_h=True):
    """``fn(terms, rows)`` chunk by chunk — ``terms`` of the configurations ``qa[rows]`` —
    stacked along the batch axis: a quantity derived from the terms (Q_D, C, …) never holds
    M, S, K for all N at once, so memory stays bounded for any N.  ``fn`` returns an array
    or a dict of arrays with the chunk's rows first."""
    N, n = qa.shape
    step = chunk_size(n, per_link)
    if N <= max(step, MEMO_N):
        return fn(batched(model, qa, per_link=per_link, need_h=need_h), slice(0, N))
    out = None
    for a in range(0, N, step):
        rows = slice(a, min(N, a + step))
        r = fn(terms(model, qa[rows], per_link=per_link, need_h=need_h), rows)
        if out is None:
            out = ({k: np.empty((N,) + v.shape[1:]) for k, v in r.items()} if isinstance(r, dict)
                   else np.empty((N,) + r.shape[1:]))
        if isinstance(r, dict):
            for k, v in r.items():
                out[k][rows] = v
        else:
            out[rows] = r
    return out


# =======================================================================================
# velocity products, drive forces, external loads
# =======================================================================================
def pair_weights(n, qd):
    """``{q̇_j q̇_l}`` for j ≤ l with the factor of eq. (1): 1 for j = l (S), 2 for j < l (2K)."""
    ix = pair_index(n)
    return np.where(ix.J == ix.L, 1.0, 2.0) * qd[:, ix.J] * qd[:, ix.L]


def drive_forces(M, h, QG, qd, qdd):
    """``M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G`` (eqs. (1), (6)) from evaluated terms, batched;
    shared by the direct and the compiled path."""
    return (np.einsum("nij,nj->ni", M, qdd)
            + np.einsum("nip,np->ni", h, pair_weights(M.shape[-1], qd)) - QG)


def _load_vector(ld, name, rows):
    """A load's force or moment for the configurations ``rows`` of the batch (checked by
    :func:`lelib._validate.check_loads`): (3,) or (chunk, 3)."""
    v = np.asarray(getattr(ld, name), dtype=float)
    return v[rows] if v.ndim == 2 else v


def load_forces(n, ch: Chain, loads, rows=slice(None)):
    """Generalized forces of external loads per loaded link, (N, n_links, n) [batch, link,
    joint]: ``Q_F,i = f̃ᵀ ∂A_0,k/∂q_i p̃ + τ·ω_i`` (eq. (6)) with ω_i the angular-velocity
    column of joint i; ``ch`` is the chain of the configurations ``rows`` of the batch."""
    N = ch.A.shape[0]
    out = np.zeros((N, n, n))
    A0, Dl = ch.A, ch.Delta
    for ld in loads:
        k = ld.link - 1
        f = np.broadcast_to(_load_vector(ld, "force", rows), (N, 3))
        tau = np.broadcast_to(_load_vector(ld, "moment", rows), (N, 3))
        if ld.frame == "link":
            R = A0[:, k, :3, :3]
            f = np.einsum("nab,nb->na", R, f)
            tau = np.einsum("nab,nb->na", R, tau)
        p = A0[:, k] @ np.append(np.asarray(ld.point, dtype=float), 1.0)   # (N, 4) world point
        v = np.einsum("niab,nb->nia", Dl[:, :k + 1, :3, :], p)               # ∂p/∂q_i, i ≤ k
        w = angular_columns(Dl[:, :k + 1])                                   # ω_i
        out[:, k, :k + 1] += np.einsum("na,nia->ni", f, v) + np.einsum("na,nia->ni", tau, w)
    return out


# =======================================================================================
# forward dynamics: M q̈ = rhs
# =======================================================================================
#: M is singular (to working precision) when its smallest eigenvalue is below this
#: fraction of the largest: a joint that moves no mass, or a degenerate configuration
SINGULAR = 1e-12


def solve_inertia(M, rhs, q, index=0):
    """``q̈ = M⁻¹ rhs`` for a batch (N, n, n), (N, n); a singular M at some configuration is
    a ValueError naming it and its q — the forward dynamics of eq. (1) for the direct and
    the compiled path alike.  ``index``: the caller's number of the first row (an int) or
    of every row (an array)."""
    ev = np.linalg.eigvalsh(M)
    bad = ev[:, 0] <= SINGULAR * np.maximum(ev[:, -1], np.finfo(float).tiny)
    if np.any(bad):
        s = int(np.argmax(bad))
        at = int(index[s]) if np.ndim(index) else int(index) + s
        raise ValueError(f"M: the inertia matrix is singular at configuration {at} "
                         f"(q = {np.round(q[s], 6).tolist()}, smallest eigenvalue "
                         f"{ev[s, 0]:.3g}); every joint must move some mass — give the links bodies")
    return np.linalg.solve(M, rhs[..., None])[..., 0]
