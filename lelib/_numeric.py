"""The numeric engine: the chain (5) and the traces of (2)–(4) for a batch of configurations.

Everything here works on validated arrays ``q`` of shape (N, n) and returns named results
(:class:`Chain`, :class:`Terms`); :mod:`lelib.dynamics` and :mod:`lelib.kinematics` put the
paper's names on top.  The ideas that make it fast:

* **Twists** — ``∂A_0,k/∂q_i = Δ_i A_0,k`` (i ≤ k) with the base-frame twist
  ``Δ_i = A_0,i E_i A_0,i⁻¹`` (``E_i = F_i⁻¹ D_i F_i`` joint i's twist in link i's frame, a
  constant): D-insertion written once per joint instead of once per (k, i).
* **Link sums** — since ``m_kij = 0`` for ``k < max(i, j)`` (section 2), the links beyond
  m can be summed first, ``W̄_m = Σ_{k≥m} A_0,k H_k A_0,kᵀ``, so that
  ``M_ij = tr(Δ_i W̄_max(i,j) Δ_jᵀ)``: the structurally zero terms are never formed and
  M's symmetry halves the work.  The velocity-product tensor
  ``h_ijl = tr(Δ_i W̄_m (Δ_jΔ_l)ᵀ)`` (m = max(i, l)) is, with ``Ω_j`` the rotation block of
  Δ_j, ``Σ Ω_j ∘ (Δ_i W̄_l Δ_lᵀ)`` for i ≤ l and ``Σ Ω_j ∘ (Δ_l W̄_i Δ_iᵀ)ᵀ`` for i > l:
  one matrix ``C = [Δ_i W̄ Δ_lᵀ]`` per configuration holds every h.
* **Inverse dynamics without M, S, K** — ``Q_D,i = Σ_k tr(Δ_i W_k Λ_kᵀ)`` with
  ``Ä_0,k = Λ_k A_0,k`` (:func:`inverse_dynamics`): O(n) products.
* **Data layout** — inside a chunk the arrays are joint-major, so that every product with a
  constant of the model (the link terms, ``E_i``, ``H_k``) is one large matrix product per
  joint; batches are evaluated in chunks of a few MB (the intermediates stay in cache,
  memory is bounded for any N).

The results of recent batches are remembered per model (:class:`Memo`): ``M(q)``, ``S(q)``,
``K(q)``, ``Q_G(q)`` at the same q cost one evaluation, the velocity products are formed only
when asked for, and the memo is keyed on the configurations' content (a caller's array
changed in place is a new batch), bounded in entries and bytes.
"""
from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, fields, replace
from functools import cached_property, lru_cache
from typing import NamedTuple

import numpy as np

from .notation import pairs

__all__ = ["Chain", "chain", "angular_columns", "PairIndex", "pair_index", "base_inertias",
           "Terms", "terms", "one_terms", "batched", "map_chunks", "pair_weights", "drive_forces",
           "inverse_dynamics", "load_forces", "solve_inertia", "SINGULAR", "Memo", "memo", "quantities",
           "MEMO_N", "MEMO_ENTRIES", "MEMO_BYTES", "CHUNK_BYTES", "chunk_size", "ONE_DOT_MAX_N"]

# working set of one chunk: a few MB keeps the intermediates in cache (faster than big
# chunks) and bounds memory for any N
CHUNK_BYTES = 2 * 2 ** 20

#: one configuration's products with O(n²) constants (the links at once, the sums from the
#: tip) are for chains up to this many joints
ONE_DOT_MAX_N = 16

#: batches up to this size are always remembered (one configuration: a slider)
MEMO_N = 8
#: at most this many batches are remembered per model …
MEMO_ENTRIES = 4
#: … holding at most this many bytes together (a larger batch is computed, not kept): PUMA 560
#: at N = 10⁴ with its intermediates (≈ 60 MB) fits, so that M(q), S(q), K(q), Q_G(q) at the
#: same q share one chain
MEMO_BYTES = 96 * 2 ** 20


# =======================================================================================
# the chain: A_(i-1),i, A_0,k (5) and the twists Δ_i
# =======================================================================================
@dataclass(frozen=True, eq=False)
class Chain:
    """Frames and twists at a batch of configurations (N, n).

    ``links`` — ``A_(i-1),i`` (N, n, 4, 4); ``A`` — ``A_0,k`` (N, n, 4, 4), eq. (5);
    ``D3`` — the top three rows of the base-frame twists Δ_i (N, n, 3, 4) (their last row
    is zero); ``Delta`` — the twists themselves (N, n, 4, 4), with
    ``∂A_0,k/∂q_i = Δ_i A_0,k`` (i ≤ k).  The arrays may be views of joint-major ones.
    """

    links: np.ndarray
    A: np.ndarray
    D3: np.ndarray

    @cached_property
    def Delta(self):
        N, n = self.D3.shape[:2]
        out = np.zeros((N, n, 4, 4))
        out[:, :, :3] = self.D3
        return out

    def rows(self, sl):
        """The chain of the configurations ``sl`` (a slice of the batch)."""
        return Chain(self.links[sl], self.A[sl], self.D3[sl])


#: the entries of ω× (3 × 3, row-major) as positions in ω and signs
_SKEW = np.array([0, 2, 1, 2, 0, 0, 1, 0, 0])
_SKEW_SIGN = np.array([0.0, -1.0, 1.0, 1.0, 0.0, -1.0, -1.0, 1.0, 0.0])


def _chain_jm(arr, q):
    """Joint-major chain of validated q (N, n): links, A_0,k (n, N, 4, 4), Δ's rows (n, N, 3, 4)."""
    N, n = q.shape
    T = np.empty((n, 4, N))                            # (cos q, sin q, q, 1), contiguous rows
    qt = q.T
    np.cos(qt, out=T[:, 0])
    np.sin(qt, out=T[:, 1])
    T[:, 2] = qt
    T[:, 3] = 1.0
    # A_(i-1),i = T0 + sin q T1 + (1 − cos q) T2 + q T3: one product per joint
    links = (T.transpose(0, 2, 1) @ arr.link_terms_csq1).reshape(n, N, 4, 4)
    acc = links[0]
    A = [acc]
    for L in links[1:]:                                # the one sequential step: A_0,k (5)
        acc = acc @ L
        A.append(acc)
    A0 = np.stack(A)
    # Δ_i = A_0,i E_i A_0,i⁻¹ = [ω× | R v' + p × ω] with ω = R ω', E_i = [ω'× | v']: the
    # columns R ω', R v' in one product per joint, the rest elementwise
    Rw = (A0.reshape(n, N * 4, 4)[:, :, :3] @ arr.twist_wv).reshape(n, N, 4, 2)[:, :, :3]
    w = Rw[..., 0]
    D3 = np.empty((n, N, 3, 4))
    D3[..., :3] = (w[..., _SKEW] * _SKEW_SIGN).reshape(n, N, 3, 3)
    D3[..., 3] = Rw[..., 1] + np.cross(A0[:, :, :3, 3], w)
    return links, A0, D3


def _chain_one(arr, q):
    """The chain of one configuration ``q`` (n,) — a slider, a simulation step — by the
    formulas of :func:`_chain_jm` in the fewest numpy calls (each costs about a microsecond
    there, whatever its size): links, A_0,k (n, 4, 4), Δ's rows (n, 3, 4), their rotation
    blocks Ω (n, 3, 3) and W_k = A_0,k H_k A_0,kᵀ (n, 4, 4)."""
    n = q.shape[0]
    if arr.link_terms_one is not None:                 # every link from one product
        links = np.concatenate((np.cos(q), np.sin(q), q, _ones(n))).dot(
            arr.link_terms_one).reshape(n, 4, 4)
    else:
        T = np.concatenate((np.cos(q), np.sin(q), q, _ones(n))).reshape(4, n).T  # (c, s, q, 1)
        links = (T[:, None] @ arr.link_terms_csq1).reshape(n, 4, 4)
    acc = links[0]
    A = [acc]
    for L in links[1:]:                                # the one sequential step: A_0,k (5)
        acc = acc.dot(L)
        A.append(acc)
    A0 = np.concatenate(A).reshape(n, 4, 4)
    AX = A0 @ arr.H_twist                              # [A_0,k H_k | R E rows]
    At = A0.transpose(0, 2, 1)
    X = AX[:, :3, 4:]
    Om = X[..., :3] @ At[:, :3, :3]
    D3 = np.concatenate((Om, X[..., 3:] - Om @ A0[:, :3, 3:]), axis=-1)
    return links, A0, D3, Om, AX[..., :4] @ At


def _rows_one(D3, W):
    """``Y_j = Δ_j W̄_j`` (3 rows, (n, 3, 4)) of one configuration, ``W̄_m = Σ_{k≥m} W_k``:
    one product with the upper triangle of ones (O(n²): small chains), else a cumulative sum."""
    n = D3.shape[0]
    if n <= ONE_DOT_MAX_N:
        return D3 @ _upper_ones(n).dot(W.reshape(n, 16)).reshape(n, 4, 4)
    return D3 @ W[::-1].cumsum(axis=0)[::-1]


def _blocks_one(D3, Y):
    """The blocks ``[Δ_i W̄ Δ_lᵀ]`` of one configuration that the totals and h need,
    (n², 9) [(i, l), (a e)] (:func:`_blocks`): M_il is a block's trace, h its products
    with the Ω_j."""
    n = D3.shape[0]
    return D3.reshape(3 * n, 4).dot(Y.reshape(3 * n, 4).T).take(_blocks(n)).reshape(n * n, 9)


def _totals_one(arr, Y, Cb):
    """M (n, n) and Q_G (n,) of one configuration: ``M_il = tr(Δ_i W̄ Δ_lᵀ)`` (the block
    (i, l) or its transpose: symmetric as it stands), ``Q_G,i = g̃ᵀ Δ_i W̄_i e_4``."""
    n = Y.shape[0]
    return Cb.dot(_TRACE9).reshape(n, n), Y[:, :, 3].dot(arr.gravity)


def _velocity_one(Cb, Om):
    """h (n, n(n+1)/2), S (n, n), K (n, C(n,2)) of one configuration: ``h_ijl = Σ Ω_j ∘ C_il``."""
    n = Om.shape[0]
    flat, (a, b) = _h_flat(n)
    out = Cb.dot(Om.reshape(n, 9).T).take(flat)        # h, S, K side by side
    return out[:a].reshape(n, -1), out[a:b].reshape(n, n), out[b:].reshape(n, -1)


def one_terms(model, qa) -> Terms:
    """M, S, K, Q_G and h at one validated configuration ``qa`` (1, n), without batch axis,
    in the fewest numpy calls: fresh arrays, the caller's, not remembered (every term was
    asked for at once; the memo serves M, S, K, Q_G asked for one by one)."""
    arr = model.arrays
    _, _, D3, Om, W = _chain_one(arr, qa[0])
    Y = _rows_one(D3, W)
    Cb = _blocks_one(D3, Y)
    M, QG = _totals_one(arr, Y, Cb)
    h, S, K = _velocity_one(Cb, Om)
    return Terms(M, QG, S, K, h)


#: the diagonal of a flat 3 × 3 block: its trace as a product
_TRACE9 = np.eye(3).ravel()


@lru_cache(maxsize=64)
def _ones(n):
    return np.ones(n)


def chain(model, q) -> Chain:
    """Frames and twists for validated ``q`` of shape (N, n)."""
    links, A0, D3 = _chain_jm(model.arrays, q)
    return Chain(links.transpose(1, 0, 2, 3), A0.transpose(1, 0, 2, 3), D3.transpose(1, 0, 2, 3))


def angular_columns(Delta):
    """Angular-velocity columns ``ω_i = vee(Δ_i[:3, :3])`` of twists (…, k, 4, 4) or their
    top rows (…, k, 3, 4) → (…, k, 3).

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
    J = np.array([p[0] for p in pf], dtype=int)
    L = np.array([p[1] for p in pf], dtype=int)
    s_cols = np.array([pos[(j, j)] for j in range(n)], dtype=int)
    k_cols = np.array([pos[(l - 1, t - 1)] for (l, t) in pairs(n)], dtype=int)
    full = np.array([[pos[(min(j, l), max(j, l))] for l in range(n)] for j in range(n)])
    return PairIndex(J, L, s_cols, k_cols, full)


@lru_cache(maxsize=64)
def _upper(n):
    """The upper triangle (i ≤ j) of an n × n matrix."""
    return np.triu(np.ones((n, n), bool))


@lru_cache(maxsize=64)
def _upper_ones(n):
    """Ones on and above the diagonal: its product sums from the tip, ``Σ_{k≥m}``."""
    return np.triu(np.ones((n, n)))


@lru_cache(maxsize=64)
def _blocks(n):
    """Positions in ``C = [Δ_i W̄ Δ_lᵀ]`` ((3n)², row-major) of the entries ``[i, l, a, e]``
    that h needs: block (i, l) for i ≤ l, block (l, i) transposed for i > l."""
    i, l, a, e = np.meshgrid(*[np.arange(k) for k in (n, n, 3, 3)], indexing="ij")
    return np.where(i <= l, (i * 3 + a) * 3 * n + l * 3 + e,
                    (l * 3 + e) * 3 * n + i * 3 + a).ravel()


@lru_cache(maxsize=64)
def _h_flat(n):
    """Positions of h's, S's and K's entries ``[i, (j, l)]`` in the flat ``[i, l, j]``
    products of :meth:`_Chunk.velocity_products` (one configuration)."""
    ix = pair_index(n)
    h = (np.arange(n)[:, None] * n + ix.L) * n + ix.J
    return np.concatenate((h.ravel(), h[:, ix.s_cols].ravel(), h[:, ix.k_cols].ravel())), (h.size, h.size + n * n)


def chunk_size(n, per_link=False):
    """Configurations per chunk: :data:`CHUNK_BYTES` over the bytes one configuration's
    intermediates take."""
    return _chunk_size(n, per_link, CHUNK_BYTES)


@lru_cache(maxsize=256)
def _chunk_size(n, per_link, budget):
    npf = n * (n + 1) // 2
    per = 8 * (n * 16 * 6 + 3 * 9 * n * n + n * n * n + n * npf * 2 + 2 * n * n)
    if per_link:
        per += 8 * (n * npf * 12 + n * n * npf * 2)
    return max(1, budget // per)


def base_inertias(A0, H):
    """Pseudo-inertias in the base frame, ``W_k = A_0,k H_k A_0,kᵀ``, and their sums from the
    tip, ``W̄_m = Σ_{k≥m} W_k`` — every trace of (2)–(4) is ``tr(X W Yᵀ)`` with one of them.

    ``A0`` (N, n, 4, 4), ``H`` (n, 4, 4) → ``(W, W̄)``, each (N, n, 4, 4).
    """
    W = (A0 @ H[None]) @ np.swapaxes(A0, -1, -2)
    Wb = np.cumsum(W[:, ::-1], axis=1)[:, ::-1]
    return W, Wb


def _inertias_jm(arr, A0):
    """Joint-major W_k (n, N, 4, 4): ``A_0,k H_k`` is one product per link."""
    n, N = A0.shape[:2]
    AH = (A0.reshape(n, N * 4, 4) @ arr.H).reshape(n, N, 4, 4)
    # a contiguous A_0,kᵀ: the stacked 4 × 4 products are faster than with a transposed view
    return AH @ np.ascontiguousarray(np.swapaxes(A0, -1, -2))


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


class _Chunk:
    """One chunk's intermediates (joint-major): what the velocity products, the per-link
    parts and the loads need once M and Q_G are known."""

    __slots__ = ("links", "A0", "D3", "W", "_Y", "_one")

    def __init__(self, arr, q):
        if q.shape[0] == 1:                            # one configuration: fewest calls
            links, A0, D3, Om, W = _chain_one(arr, q[0])
            self._one = [D3, W, Om, None]              # … and its blocks, when formed
            self.links, self.A0, self.D3, self.W = links[:, None], A0[:, None], D3[:, None], W[:, None]
        else:
            self._one = None
            self.links, self.A0, self.D3 = _chain_jm(arr, q)
            self.W = _inertias_jm(arr, self.A0)
        self._Y = None

    @property
    def Y(self):
        """``Y_j = Δ_j W̄_j`` (3 rows), ``W̄_m = Σ_{k≥m} W_k``."""
        if self._Y is None:
            if self._one is not None:
                D3, W = self._one[:2]
                self._Y = _rows_one(D3, W)[:, None]
            else:
                self._Y = self.D3 @ np.cumsum(self.W[::-1], axis=0)[::-1]
        return self._Y

    def _blocks_one(self):
        one = self._one
        if one[3] is None:
            one[3] = _blocks_one(one[0], self.Y[:, 0])
        return one[3]

    @property
    def nbytes(self):
        return sum(x.nbytes for x in (self.links, self.A0, self.D3, self.W, self._Y,
                                      self._one and self._one[3]) if x is not None)

    def chain(self):
        return Chain(self.links.transpose(1, 0, 2, 3), self.A0.transpose(1, 0, 2, 3),
                     self.D3.transpose(1, 0, 2, 3))

    def totals(self, arr):
        """M (N, n, n) and Q_G (N, n): ``M_ij = <Δ_i, Δ_j W̄_j>`` (i ≤ j, mirrored) and
        ``Q_G,i = g̃ᵀ Δ_i W̄_i e_4`` (W̄_i's last column: ``A_0,kᵀ e_4 = e_4``)."""
        n, N = self.D3.shape[:2]
        if self._one is not None:                          # the same products, fewest calls
            M, QG = _totals_one(arr, self.Y[:, 0], self._blocks_one())
            return M[None], QG[None]
        Df = self.D3.reshape(n, N, 12).transpose(1, 0, 2)
        Yf = self.Y.reshape(n, N, 12).transpose(1, 0, 2)
        Mu = Df @ np.swapaxes(Yf, 1, 2)
        M = np.where(_upper(n), Mu, np.swapaxes(Mu, 1, 2))
        QG = (self.Y[..., 3] @ arr.gravity).T
        return M, np.ascontiguousarray(QG)

    def velocity_products(self):
        """h (N, n, n(n+1)/2) and its columns S (N, n, n), K (N, n, C(n,2)):
        ``C = [Δ_i W̄ Δ_lᵀ]`` (3n × 3n per configuration) and ``h_ijl = Σ Ω_j ∘ C_il`` with
        C_il the block (i, l) for i ≤ l, (l, i) transposed else."""
        n, N = self.D3.shape[:2]
        if self._one is not None:                          # the same products, fewest calls
            h, S, K = _velocity_one(self._blocks_one(), self._one[2])
            return h[None], S[None], K[None]
        D = self.D3.transpose(1, 0, 2, 3).reshape(N, 3 * n, 4)
        Y = self.Y.transpose(1, 0, 2, 3).reshape(N, 3 * n, 4)
        C = (D @ np.swapaxes(Y, 1, 2)).reshape(N, -1)   # [(i a), (l e)] = Δ_i W̄_l Δ_lᵀ
        Ch = C[:, _blocks(n)].reshape(N, n * n, 9)       # [(i, l), (a e)]: block (i,l) or (l,i)ᵀ
        Om = np.ascontiguousarray(np.swapaxes(             # Ω_j [a e] → (N, 9, n)
            self.D3.transpose(1, 0, 2, 3)[..., :3].reshape(N, n, 9), 1, 2))
        Hf = (Ch @ Om).reshape(N, n, n, n)                 # [i, l, j]
        ix = pair_index(n)
        h = Hf[:, :, ix.L, ix.J]
        return h, h[:, :, ix.s_cols], h[:, :, ix.k_cols]


def _chunk_terms(model, ck, *, per_link=False, need_h=True):
    """The :class:`Terms` of one chunk."""
    arr = model.arrays
    M, QG = ck.totals(arr)
    out = Terms(M=M, QG=QG, chain=ck.chain())
    if need_h:
        out.h, out.S, out.K = ck.velocity_products()
    if per_link:
        _link_terms(model, out, ck, need_h)
    return out


def terms(model, q, *, per_link=False, need_h=True) -> Terms:
    """All terms for validated ``q`` (N, n), one chunk.  ``need_h=False`` stops at M and Q_G
    (and their per-link parts): the velocity products are the costly part."""
    return _chunk_terms(model, _Chunk(model.arrays, q), per_link=per_link, need_h=need_h)


def _link_terms(model, out, ck, need_h):
    """Per-link parts: m_kij = <Δ_i, Δ_j W_k> (i, j ≤ k), h_kijl = <Δ_i, Δ_jΔ_l W_k>
    (i, l ≤ k) and link k's gravity forces; the zero patterns of section 2 are masked."""
    n, N = ck.D3.shape[:2]
    D3 = ck.D3.transpose(1, 0, 2, 3)                       # (N, n, 3, 4)
    W = ck.W.transpose(1, 0, 2, 3)                         # (N, k, 4, 4)
    Df = D3.reshape(N, n, 12)
    ar = np.arange(n)
    Yk = D3[:, None, :] @ W[:, :, None]                    # (N, k, j, 3, 4)
    mk = np.einsum("nia,nkja->nkij", Df, Yk.reshape(N, n, n, 12))
    mask_m = (ar[:, None, None] >= ar[None, :, None]) & (ar[:, None, None] >= ar[None, None, :])
    out.M_links = np.where(mask_m, mk, 0.0)
    c = W[..., 3]                                          # A_0,k H_k e4 (A_0,kᵀ e4 = e4)
    qg = np.einsum("a,niab,nkb->nki", model.arrays.gravity, D3, c)
    out.QG_links = np.where(ar[:, None] >= ar[None, :], qg, 0.0)
    if need_h:
        ix = pair_index(n)
        P = D3[:, ix.J, :, :3] @ D3[:, ix.L]               # Δ_j Δ_l (rows), j ≤ l
        Gk = P[:, None] @ W[:, :, None]                    # (N, k, p, 3, 4)
        hk = np.einsum("nia,nkpa->nkip", Df, Gk.reshape(N, n, -1, 12))
        mask_h = (ar[:, None, None] >= ar[None, :, None]) & (ar[:, None, None] >= ix.L[None, None, :])
        hk = np.where(mask_h, hk, 0.0)
        out.h_links, out.S_links, out.K_links = hk, hk[..., ix.s_cols], hk[..., ix.k_cols]


# =======================================================================================
# the memo of recent batches
# =======================================================================================
#: the fields computed together: totals, velocity products, and their per-link parts
_GROUPS = {"T": ("M", "QG"), "H": ("h", "S", "K"), "L": ("M_links", "QG_links"),
           "LH": ("h_links", "S_links", "K_links")}
_GROUP_OF = {f: g for g, fs in _GROUPS.items() for f in fs}


class Memo:
    """What has been computed at one batch of configurations: its chunks' intermediates
    (kept while they fit in the memo's budget) and every field asked for so far, filled on
    demand — M and Q_G first, the velocity products only when S, K, h … are asked for."""

    __slots__ = ("q", "keep", "step", "chunks", "values", "nbytes")

    def __init__(self, model, q, keep):
        self.q = q
        self.keep = keep                 # remembered: hold the intermediates and by-products
        self.step = chunk_size(model.n)
        self.chunks = None
        self.values = {}
        self.nbytes = q.nbytes

    def _chunks(self, model):
        """The chunks' intermediates: kept ones, or computed now (and kept if ``keep``)."""
        if self.chunks is not None:
            return self.chunks
        N = self.q.shape[0]
        cks = (_Chunk(model.arrays, self.q[a:a + self.step]) for a in range(0, N, self.step))
        if self.keep:
            self.chunks = list(cks)
            return self.chunks
        return cks

    def fields(self, model, names):
        """``{name: array}`` for the fields ``names`` (shared with the memo when it is
        remembered: callers copy what they hand out)."""
        v = self.values
        missing = [k for k in names if k not in v]
        if missing:
            self._fill(model, missing)
        return {k: v[k] for k in names}

    def _fill(self, model, missing):
        N, n = self.q.shape
        groups = {_GROUP_OF[k] for k in missing}
        if N == 1 and self.keep and groups <= {"T", "H"}:
            # one configuration (a slider, a step): its chain kept, the groups asked for
            # filled with their by-products, none of the chunk bookkeeping below
            if self.chunks is None:
                self.chunks = [_Chunk(model.arrays, self.q)]
            ck, v = self.chunks[0], self.values
            if "T" in groups:
                v["M"], v["QG"] = ck.totals(model.arrays)
            if "H" in groups:
                v["h"], v["S"], v["K"] = ck.velocity_products()
            self.nbytes = self.q.nbytes + ck.nbytes + sum(x.nbytes for x in v.values())
            return
        store = set(missing)
        if self.keep:                               # by-products are kept for the next call
            store |= {f for g in groups for f in _GROUPS[g]}
        ix = pair_index(n)
        out = {}
        one = N <= self.step
        for a, ck in zip(range(0, N, self.step), self._chunks(model)):
            t = {}
            if "T" in groups:
                t["M"], t["QG"] = ck.totals(model.arrays)
            if "H" in groups:
                t["h"], t["S"], t["K"] = ck.velocity_products()
            if "L" in groups or "LH" in groups:
                lt = Terms(M=None, QG=None)
                _link_terms(model, lt, ck, "LH" in groups)
                t.update({k: getattr(lt, k) for k in _GROUPS["L"] + _GROUPS["LH"]
                          if getattr(lt, k) is not None})
            for k in store:
                v = t[k]
                if one:
                    out[k] = v
                    continue
                if k not in out:
                    out[k] = np.empty((N,) + v.shape[1:])
                out[k][a:a + v.shape[0]] = v
        self.values.update(out)
        if self.keep:
            self.nbytes = (self.q.nbytes + sum(x.nbytes for x in self.values.values())
                           + (sum(c.nbytes for c in self.chunks) if self.chunks else 0))

    def chain(self, model):
        """The chain of the whole batch when it is one chunk (else None)."""
        if self.q.shape[0] > self.step:
            return None
        return next(iter(self._chunks(model))).chain()


_MEMO_LOCK = threading.Lock()
_TERMS_FIELDS = tuple(f.name for f in fields(Terms) if f.name != "chain")


def _names(per_link, need_h):
    names = list(_GROUPS["T"]) + (list(_GROUPS["H"]) if need_h else [])
    if per_link:
        names += list(_GROUPS["L"]) + (list(_GROUPS["LH"]) if need_h else [])
    return names


def memo(model, qa, names=None):
    """The :class:`Memo` of configurations ``qa`` for ``model``: found by content among the
    recent ones (the caller's array may have changed in place since: its bytes are the key),
    or a new one — remembered if it fits in :data:`MEMO_BYTES` with its intermediates."""
    N, n = qa.shape
    raw = qa.tobytes()                       # a copy: the key, and the memo's own q
    key = (qa.shape, raw)
    recent = model.cache.get("memo")
    if recent is None:
        recent = model.cache.setdefault("memo", OrderedDict())
    m = recent.get(key)
    if m is not None:
        with _MEMO_LOCK:
            if key in recent:
                recent.move_to_end(key)
        return m
    if N <= MEMO_N:
        keep = True
    else:
        npf = n * (n + 1) // 2
        links = names is not None and any(k.endswith("_links") for k in names)
        est = 8 * N * (n * 72 + n * n * 3 + n * npf * 3
                       + (n * n * npf * 3 + n * n * n * 2 if links else 0))
        keep = est <= MEMO_BYTES
    m = Memo(model, np.frombuffer(raw).reshape(qa.shape), keep)
    if keep:
        with _MEMO_LOCK:
            recent[key] = m
            _trim(recent)
    return m


def _trim(recent):
    """Oldest first out, until at most :data:`MEMO_ENTRIES` batches of at most
    :data:`MEMO_BYTES` together remain (the newest one always stays)."""
    while len(recent) > 1 and (len(recent) > MEMO_ENTRIES or
                               sum(m.nbytes for m in recent.values()) > MEMO_BYTES):
        recent.popitem(last=False)


def _lookup(model, qa, names, copy):
    m = memo(model, qa, names)
    out = m.fields(model, names)
    if m.keep:
        if m.q.shape[0] > MEMO_N:
            with _MEMO_LOCK:                                # the memo grew: stay in budget
                _trim(model.cache.get("memo", {}))
        if copy:
            out = {k: v.copy() for k, v in out.items()}
    return m, out


def quantities(model, qa, names, *, copy=True):
    """``{name: array}`` of the fields ``names`` at ``qa`` (N, n) through the model's memo;
    copies when the memo keeps the arrays (``copy``), so that callers own what they get."""
    return _lookup(model, qa, names, copy)[1]


def batched(model, qa, *, per_link=False, need_h=True, copy=False, one=False) -> Terms:
    """All terms for ``qa`` (N, n), chunked, through the model's memo (without ``copy`` the
    arrays may be the memo's own: read them, do not hand them out).  ``one``: configuration
    0 alone (no batch axis), copied, without its chain."""
    names = _names(per_link, need_h)
    m, out = _lookup(model, qa, names, copy and not one)
    if one:
        return Terms(*[out[k][0].copy() if k in out else None for k in _TERMS_FIELDS])
    t = Terms(**out)
    t.chain = m.chain(model)
    return t


def map_chunks(model, qa, fn, *, per_link=False, need_h=True):
    """``fn(terms, rows)`` chunk by chunk — ``terms`` of the configurations ``qa[rows]`` —
    stacked along the batch axis: a quantity derived from the terms (C, kinetostatics …)
    never holds M, S, K for all N at once, so memory stays bounded for any N; a batch the
    memo holds (or a small one) is served from it.  ``fn`` returns an array or a dict of
    arrays with the chunk's rows first."""
    N, n = qa.shape
    step = chunk_size(n, per_link)
    recent = model.cache.get("memo")
    held = recent is not None and (qa.shape, qa.tobytes()) in recent
    if N <= MEMO_N or (held and (not per_link or N <= step)):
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
    """``M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G`` (eqs. (1), (6)) from evaluated terms, batched."""
    return (np.einsum("nij,nj->ni", M, qdd)
            + np.einsum("nip,np->ni", h, pair_weights(M.shape[-1], qd)) - QG)


def _rows_of(X, Y):
    """The top rows of the product of two twist-like matrices (zero last rows): (…, 3, 4)."""
    return X[..., :3] @ Y


def _inverse_dynamics_chunk(arr, ck, qd, qdd):
    """Q_D of one chunk (N, n): ``Q_D,i = <Δ_i, Σ_{k≥i} Λ_k W_k>`` with the base-frame
    ``Λ_k = Σ_{j≤k} (Δ_j q̈_j + [V_j−1, V_j]) + V_k² − g̃ e_4ᵀ`` and ``V_k = Σ_{j≤k} Δ_j q̇_j``
    (``Ä_0,k = (Λ_k + g̃ e_4ᵀ) A_0,k``; gravity is the base accelerated upwards)."""
    D3 = ck.D3                                             # (n, N, 3, 4)
    V = D3 * qd.T[:, :, None, None]
    np.cumsum(V, axis=0, out=V)                            # V_k (rows)
    Lam = D3 * qdd.T[:, :, None, None]
    # [V_k−1, V_k] = [V_k−1, Δ_k] q̇_k (zero for k = 1)
    Lam[1:] += _rows_of(V[:-1], V[1:]) - _rows_of(V[1:], V[:-1])
    np.cumsum(Lam, axis=0, out=Lam)
    Lam += _rows_of(V, V)
    Lam[..., 3] -= arr.gravity                             # − g̃ e_4ᵀ: only the last column
    U = Lam @ ck.W
    np.cumsum(U[::-1], axis=0, out=U[::-1])                # Σ_{k≥i} Λ_k W_k
    return np.einsum("inab,inab->ni", D3, U)


def inverse_dynamics(model, qa, qd, qdd, loads=()):
    """Drive forces ``Q_D = M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G − Q_F`` (eqs. (1), (6)) for
    validated arrays (N, n), chunked, without forming M, S, K: the traces
    ``Σ_k tr(∂A_0,k/∂q_i H_k Ä_0,kᵀ)`` summed as they stand in the Lagrange equations
    (:func:`lelib._symbolic.inverse_dynamics` is the same recursion in link frames).  A batch
    the memo holds with M and h is served from them; ``loads`` are checked ones."""
    N, n = qa.shape
    arr = model.arrays
    recent = model.cache.get("memo")
    m = recent.get((qa.shape, qa.tobytes())) if recent is not None else None
    if m is not None and "h" in m.values and not loads:
        v = m.values
        return drive_forces(v["M"], v["h"], v["QG"], qd, qdd)
    step = chunk_size(n)
    # a batch the memo holds the chain of (M or Q_G asked for first) is not built again
    held = m.chunks if m is not None and m.chunks is not None else None
    out = np.empty((N, n))
    for c, a in enumerate(range(0, N, step)):
        b = min(N, a + step)
        ck = held[c] if held is not None else _Chunk(arr, qa[a:b])
        out[a:b] = _inverse_dynamics_chunk(arr, ck, qd[a:b], qdd[a:b])
        if loads:
            out[a:b] -= load_forces(n, ck.chain(), loads, slice(a, b)).sum(axis=1)
    return out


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
    A0, D3 = ch.A, ch.D3
    for ld in loads:
        k = ld.link - 1
        f = np.broadcast_to(_load_vector(ld, "force", rows), (N, 3))
        tau = np.broadcast_to(_load_vector(ld, "moment", rows), (N, 3))
        if ld.frame == "link":
            R = A0[:, k, :3, :3]
            f = np.einsum("nab,nb->na", R, f)
            tau = np.einsum("nab,nb->na", R, tau)
        p = A0[:, k] @ np.append(np.asarray(ld.point, dtype=float), 1.0)   # (N, 4) world point
        v = np.einsum("niab,nb->nia", D3[:, :k + 1], p)                    # ∂p/∂q_i, i ≤ k
        w = angular_columns(D3[:, :k + 1])                                 # ω_i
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
