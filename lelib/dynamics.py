"""Dynamics in the paper's names: M (2), S (3), K (4), Q_G, Q_F, Q_D and the kinetostatic
decomposition (7) — symbolic and numeric (batched) from the same model.

Every function takes the model first and the configuration second.  ``q=None`` (or
sympy entries) selects the symbolic path and returns ``sympy.Matrix`` objects; a
numeric array of shape ``(n,)`` or ``(N, n)`` selects the numeric path, batched over
the leading axis with no Python loop over N.

Index conventions: 0-based array positions, 1-based names (``m311`` is
``M_links[2, 0, 0]``); K's columns follow the C(n,2) pairs of
:func:`lelib.notation.pairs` in lexicographic order; per-link arrays put the link
index first (``[k, i, j]``).

Numeric evaluation sums the links first (``W̄_m = Σ_{k≥m} A_0,k H_k A_0,kᵀ``): since
``m_kij = 0`` for ``k < max(i, j)`` (section 2), ``M_ij = tr(Δ_i W̄_max(i,j) Δ_jᵀ)`` —
the structurally zero terms are never formed, and M's symmetry halves the work.

Examples
--------
>>> from lelib.models import load_model
>>> arm = load_model('paper-3dof')
>>> M(arm)[0, 0]
R1**2*m1 + m2*(a2**2 + 4*l2**2 + 12*q2**2)/12 + m3*(l2 + l3*cos(q3) + q2)**2
>>> K_links(arm)[2][0, 1]            # k312
-l3*m3*(l2 + l3*cos(q3) + q2)*sin(q3)
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import sympy as sp

from .kinematics import (_chain_frames, _is_numeric_q, _numeric_chain, angular_columns, as_q,
                         body_twists, symbolic_q, A as _A)
from .loads import Load
from .notation import coefficient_name, pairs, parse_name

__all__ = [
    "M", "S", "K", "M_links", "S_links", "K_links", "Q_G", "Q_G_links", "Q_F", "Q_F_links",
    "Q_D", "C", "christoffel_symbols", "velocity_terms", "kinetostatics", "Kinetostatics",
    "coefficient", "coefficients", "kinetic_energy", "potential_energy", "tidy", "dynamics_terms",
]

# working set of one chunk: a few MB keeps the intermediates in cache (faster than big
# chunks: 7.5 vs 10.5 µs per PUMA 560 configuration at 6 vs 32 MB) and bounds memory for any N
_CHUNK_BYTES = 6 * 2 ** 20


# =======================================================================================
# symbolic helpers
# =======================================================================================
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


def _sym_store(model):
    c = model.__dict__.get("_lelib_sym")
    if c is None:
        c = model.__dict__["_lelib_sym"] = {}
    return c


def _sym_links(model, qs, simplify, atom=None):
    """Per-link symbolic terms: m[k][i][j] (i ≤ j ≤ k), h[k][i][(j, l)], QG[k][i] (0-based).

    ``simplify`` True: each term tidied (:func:`tidy`); False: the traces exactly as built
    from the body twists, unexpanded — fast, and what code generation wants.  ``atom``
    (code generation) is applied to the intermediate matrices; results are then not cached.
    """
    key = (qs, bool(simplify))
    store = _sym_store(model) if atom is None else {}
    if key in store:
        return store[key]
    f = tidy if simplify else (lambda e: e)
    at = atom or (lambda M: M)
    n = model.n
    g4 = sp.Matrix(list(model.gravity) + [0])
    frames = _chain_frames(model, qs, atom) if any(g4) else None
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
                mk[(i, j)] = f(_trace_abt(EH[i], E[j]))
        # h_kijl = tr(E_i H (E_j E_l)ᵀ), j ≤ l ≤ k: s_kij = h_kijj, k_kih = h_kilt
        EE = {(j, l): at(E[j] * E[l]) for j in range(k) for l in range(j, k)}
        for i in range(k):
            for (j, l), P in EE.items():
                hk[(i, j, l)] = f(_trace_abt(EH[i], P))
        for i in range(k):
            # ∂A_0,k/∂q_i H e4 = A_0,k E_i H e4
            gk[i] = (f((g4.T * (frames[k - 1] * (EH[i][:, 3])))[0, 0]) if frames is not None
                     else sp.Integer(0))
        m_links.append(mk); h_links.append(hk); g_links.append(gk)
    out = (m_links, h_links, g_links)
    store[key] = out
    return out


def _sym_composite(model, qs, atom=None):
    """Totals (M upper half, h, Q_G) as composite traces in the links' own frames, unexpanded.

    The traces are frame-independent (every ``E`` has a zero last row, so
    ``tr(Δ_i W Δ_jᵀ) = tr(E_i W' E_jᵀ)`` in any link frame), and ``m_kij = 0`` for
    ``k < max(i, j)`` (section 2) lets the links beyond ``m`` be summed first:
    ``W̄_m = H_m + A_m,m+1 W̄_m+1 A_m,m+1ᵀ`` (links m…n in frame m), then
    ``M_ij = tr(E^j_i W̄_j E^j_jᵀ)`` (i ≤ j), ``h_ijl = tr(E^m_i W̄_m (E^m_j E^m_l)ᵀ)``
    (j ≤ l, m = max(i, l)), ``Q_G,i = g̃ᵀ A_0,i E^i_i W̄_i e_4``.  O(n³) traces instead
    of the per-link O(n⁴) — the symbolic twin of the numeric path's W̄ sums.  ``atom`` as
    in :func:`_sym_links`.
    """
    key = ("composite", qs)
    store = _sym_store(model) if atom is None else {}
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
            Mt[i, j] = Mt[j, i] = _trace_abt(ew(j, i), twists(j)[j])
    h = {}
    for i in range(n):
        for j in range(n):
            for l in range(j, n):
                m = max(i, l)
                if (m, j, l) not in EE:
                    EE[(m, j, l)] = at(twists(m)[j] * twists(m)[l])
                h[(i, j, l)] = _trace_abt(ew(m, i), EE[(m, j, l)])
    g4 = sp.Matrix(list(model.gravity) + [0])
    G = sp.zeros(n, 1)
    if any(g4):
        frames = _chain_frames(model, qs, atom)
        for i in range(n):
            G[i] = (g4.T * frames[i] * (ew(i, i)[:, 3]))[0, 0]
    out = (Mt, h, G)
    store[key] = out
    return out


def _trace_abt(X, Y):
    """tr(X Yᵀ) = Σ X∘Y without forming the product."""
    return sp.Add(*[X[a, b] * Y[a, b] for a in range(X.rows) for b in range(X.cols)
                    if X[a, b] != 0 and Y[a, b] != 0])


def _sym_totals(model, qs, simplify):
    if not simplify:
        return _sym_composite(model, qs)
    key = ("totals", qs, True)
    store = _sym_store(model)
    if key in store:
        return store[key]
    f = _tidy_sum
    m_links, h_links, g_links = _sym_links(model, qs, simplify)
    n = model.n
    Mt = sp.zeros(n, n)
    h = {}
    G = sp.zeros(n, 1)
    for i in range(n):
        for j in range(i, n):
            Mt[i, j] = f(sp.Add(*[mk.get((i, j), 0) for mk in m_links]))
            Mt[j, i] = Mt[i, j]
        G[i] = f(sp.Add(*[gk.get(i, 0) for gk in g_links]))
    for i in range(n):
        for j in range(n):
            for l in range(j, n):
                h[(i, j, l)] = f(sp.Add(*[hk.get((i, j, l), 0) for hk in h_links]))
    out = (Mt, h, G)
    store[key] = out
    return out


def _tidy_sum(e):
    """A sum of tidied per-link terms stays as it is unless tidying it is shorter."""
    t = tidy(e)
    return t if sp.count_ops(t) < sp.count_ops(e) else e


def _h_get(h, i, j, l):
    return h.get((i, min(j, l), max(j, l)), sp.Integer(0))


# =======================================================================================
# numeric core (batched, chunked)
# =======================================================================================
@lru_cache(maxsize=64)
def _index(n):
    """Index arrays for the pair products Δ_j Δ_l (j ≤ l) and K's / S's columns."""
    pf = [(j, l) for j in range(n) for l in range(j, n)]
    pos = {p: x for x, p in enumerate(pf)}
    J = np.array([p[0] for p in pf]); L = np.array([p[1] for p in pf])
    s_cols = np.array([pos[(j, j)] for j in range(n)])
    k_cols = np.array([pos[(l - 1, t - 1)] for (l, t) in pairs(n)], dtype=int)
    # full (j, l) → position, for the Christoffel symbols
    full = np.array([[pos[(min(j, l), max(j, l))] for l in range(n)] for j in range(n)])
    return J, L, s_cols, k_cols, full


@lru_cache(maxsize=64)
def _masks(n):
    """Constant masks of the numeric core: upper triangle (i ≤ j), i ≤ l per pair column,
    and U with ``U[m, k] = 1`` for k ≥ m (``W̄ = U W`` sums the links from m on)."""
    J, L = _index(n)[:2]
    iu = np.triu(np.ones((n, n), bool))
    i_le_l = np.arange(n)[:, None] <= L[None, :]
    U = np.triu(np.ones((n, n)))
    return iu, i_le_l, U


def _chunk_size(n, per_link=False):
    npf = n * (n + 1) // 2
    per = 8 * (n * 16 * 6 + npf * 12 * 3 + 2 * n * npf + 2 * n * n)
    if per_link:
        per += 8 * (n * npf * 12 + n * n * npf * 2)
    return max(1, _CHUNK_BYTES // per)


def base_inertias(A0, H):
    """Pseudo-inertias in the base frame, ``W_k = A_0,k H_k A_0,kᵀ``, and their sums from the
    tip, ``W̄_m = Σ_{k≥m} W_k`` — every trace of (2)–(4) is ``tr(X W Yᵀ)`` with one of them.

    ``A0`` (N, n, 4, 4), ``H`` (n, 4, 4) → ``(W, W̄)``, each (N, n, 4, 4).
    """
    N, n = A0.shape[:2]
    W = A0 @ H[None] @ np.swapaxes(A0, -1, -2)
    Wb = (_masks(n)[2] @ W.reshape(N, n, 16)).reshape(N, n, 4, 4)
    return W, Wb


def _core(model, q, need_links=False, need_h=True):
    """All numeric terms for q of shape (N, n) (one chunk); ``need_h=False`` stops at M and
    Q_G (and their per-link parts): the velocity products are the costly part."""
    arr = model.arrays
    N, n = q.shape
    ch = _numeric_chain(model, q)
    A0, Dl = ch["A"], ch["Delta"]
    Hs = arr.H
    W, Wb = base_inertias(A0, Hs)
    iu, i_le_l, U = _masks(n)
    D3 = Dl[:, :, :3, :]                                   # Δ has a zero last row
    Df = D3.reshape(N, n, 12)
    J, L, s_cols, k_cols, full = _index(n)
    Y = D3 @ Wb                                            # Y_j = Δ_j W̄_j
    Yf = Y.reshape(N, n, 12)
    Mu = Df @ np.swapaxes(Yf, 1, 2)                        # <Δ_i, Δ_j W̄_j>, valid for i ≤ j
    Mt = np.where(iu, Mu, np.swapaxes(Mu, 1, 2))           # symmetry: mirror the upper half
    # Σ_{k≥i} A_0,k H_k e4 is W̄_i's last column (A_0,kᵀ e4 = e4)
    QG = (D3 @ Wb[..., 3:])[..., 0] @ arr.gravity         # g̃ᵀ Δ_i W̄_i e4
    out = {"M": Mt, "QG": QG}
    P = None
    if need_h:
        P = D3[:, J] @ Dl[:, L]                            # Δ_j Δ_l, j ≤ l (3×4 blocks)
        G = P @ Wb[:, L]                                   # Δ_j Δ_l W̄_l
        R1 = Df @ np.swapaxes(G.reshape(N, -1, 12), 1, 2)  # <Δ_i W̄_l, Δ_jΔ_l>  (i ≤ l)
        R2 = Yf @ np.swapaxes(P.reshape(N, -1, 12), 1, 2)  # <Δ_i W̄_i, Δ_jΔ_l>  (i > l)
        h = np.where(i_le_l, R1, R2)                       # (N, n, npf)
        out.update(h=h, S=h[:, :, s_cols], K=h[:, :, k_cols])
    if need_links:
        c = A0 @ Hs[None, :, :, 3:4]                       # A_0,k H_k e4 : (N, n, 4, 1)
        out.update(_core_links(model, Dl, D3, W, P, c, J, L, s_cols, k_cols))
    out["_chain"] = ch
    return out


def _core_links(model, Dl, D3, W, P, c, J, L, s_cols, k_cols):
    N, n = Dl.shape[:2]
    Df = D3.reshape(N, n, 12)
    ar = np.arange(n)
    # m_kij = <Δ_i, Δ_j W_k>  for i, j ≤ k
    Yk = D3[:, None, :] @ W[:, :, None]                    # (N, k, j, 3, 4)
    mk = np.einsum("nia,nkja->nkij", Df, Yk.reshape(N, n, n, 12))
    mask_m = (ar[:, None, None] >= ar[None, :, None]) & (ar[:, None, None] >= ar[None, None, :])
    mk = np.where(mask_m, mk, 0.0)
    g = model.arrays.gravity
    qg = np.einsum("a,niab,nkb->nki", g, Dl[:, :, :3, :], c[..., 0])
    qg = np.where(ar[:, None] >= ar[None, :], qg, 0.0)
    out = {"M_links": mk, "QG_links": qg}
    if P is not None:
        # h_kijl = <Δ_i, Δ_jΔ_l W_k> for i ≤ k, l ≤ k
        Gk = P[:, None] @ W[:, :, None]                    # (N, k, p, 3, 4)
        hk = np.einsum("nia,nkpa->nkip", Df, Gk.reshape(N, n, -1, 12))
        mask_h = (ar[:, None, None] >= ar[None, :, None]) & (ar[:, None, None] >= L[None, None, :])
        hk = np.where(mask_h, hk, 0.0)
        out.update(h_links=hk, S_links=hk[..., s_cols], K_links=hk[..., k_cols])
    return out


def dynamics_terms(model, q, *, per_link=False):
    """All numeric terms at once, chunked for bounded memory.

    Returns a dict with ``M`` (N, n, n), ``S`` (N, n, n), ``K`` (N, n, C(n,2)), ``QG`` (N, n),
    ``h`` (N, n, n(n+1)/2) — the velocity-product tensor — and, with ``per_link``,
    ``M_links``, ``S_links``, ``K_links``, ``QG_links`` (link axis after the batch axis).
    """
    qa, one = as_q(model, q)
    out = _batched(model, qa, per_link)
    if qa.shape[0] <= _MEMO_N:                 # the memo's arrays are shared: hand out copies
        out = {k: v.copy() for k, v in out.items()}
    if one:
        out = {k: v[0] for k, v in out.items()}
    return out


#: batches up to this size are remembered (last one per model): M(q), S(q), K(q), Q_G(q) at
#: the same q — a slider's refresh — cost one evaluation
_MEMO_N = 8


def _keys(per_link, need_h=True):
    k = ["M", "QG"] + (["S", "K", "h"] if need_h else [])
    if per_link:
        k += ["M_links", "QG_links"] + (["S_links", "K_links", "h_links"] if need_h else [])
    return k


def _batched(model, qa, per_link, need_h=True):
    """All terms for qa (N, n), chunked; the arrays may be shared (memo) for N ≤ _MEMO_N:
    callers that return them copy.  The memo always holds every term (h included)."""
    N, n = qa.shape
    if N <= _MEMO_N:
        memo = model.__dict__.get("_lelib_memo")
        tag = qa.tobytes()
        if memo is not None and memo[0] == tag and (memo[1] or not per_link):
            return memo[2]
        r = _core(model, qa, per_link)
        out = {k: r[k] for k in _keys(per_link)}
        model.__dict__["_lelib_memo"] = (tag, per_link, out)
        return out
    keys = _keys(per_link, need_h)
    step = _chunk_size(n, per_link)
    if N <= step:
        r = _core(model, qa, per_link, need_h)
        return {k: r[k] for k in keys}
    res = None
    for a in range(0, N, step):
        r = _core(model, qa[a:a + step], per_link, need_h)
        if res is None:
            res = {k: np.empty((N,) + r[k].shape[1:]) for k in keys}
        for k in keys:
            res[k][a:a + step] = r[k]
    return res


def _map_chunks(model, qa, per_link, fn, need_h=True):
    """``fn(terms, rows)`` chunk by chunk — ``terms`` of the configurations ``qa[rows]`` —
    stacked along the batch axis: a quantity derived from the terms (Q_D, C, …) never holds
    M, S, K for all N at once, so memory stays bounded for any N.  ``fn`` returns an array
    or a dict of arrays with the chunk's rows first."""
    N, n = qa.shape
    step = _chunk_size(n, per_link)
    if N <= max(step, _MEMO_N):
        return fn(_batched(model, qa, per_link, need_h), slice(0, N))
    out = None
    for a in range(0, N, step):
        rows = slice(a, min(N, a + step))
        r = fn(_core(model, qa[rows], per_link, need_h), rows)
        if out is None:
            out = ({k: np.empty((N,) + v.shape[1:]) for k, v in r.items()} if isinstance(r, dict)
                   else np.empty((N,) + r.shape[1:]))
        if isinstance(r, dict):
            for k, v in r.items():
                out[k][rows] = v
        else:
            out[rows] = r
    return out


def _numeric(model, q, key, per_link=False):
    qa, one = as_q(model, q)
    need_h = key not in ("M", "QG", "M_links", "QG_links")
    r = _map_chunks(model, qa, per_link, lambda t, rows: t[key], need_h)
    if qa.shape[0] <= _MEMO_N:                 # the memo's array: hand out a copy
        r = r.copy()
    return r[0] if one else r


# =======================================================================================
# public: M, S, K and their per-link parts
# =======================================================================================
def M(model, q=None, *, simplify=True):
    """Inertia matrix ``M = Σ_k [m_kij]``, ``m_kij = tr(∂A_0,k/∂q_i H_k ∂A_0,kᵀ/∂q_j)`` — eq. (2).

    Symmetric positive definite.  Numeric: shape (n, n) or (N, n, n).
    """
    if _is_numeric_q(model, q):
        return _numeric(model, q, "M")
    return _sym_totals(model, symbolic_q(model, q), simplify)[0]


def S(model, q=None, *, simplify=True):
    """Centrifugal matrix ``S = Σ_k [s_kij]``, ``s_kij = tr(∂A_0,k/∂q_i H_k ∂²A_0,kᵀ/∂q_j²)`` — eq. (3).

    Row i is joint i's equation, column j multiplies ``q̇_j²``.  Not symmetric.
    """
    if _is_numeric_q(model, q):
        return _numeric(model, q, "S")
    Mt, h, _ = _sym_totals(model, symbolic_q(model, q), simplify)
    n = model.n
    return sp.Matrix(n, n, lambda i, j: _h_get(h, i, j, j))


def K(model, q=None, *, simplify=True):
    """Coriolis matrix ``K = Σ_k [k_kih]``, ``k_kih = tr(∂A_0,k/∂q_i H_k ∂²A_0,kᵀ/∂q_l∂q_t)`` — eq. (4).

    Shape n × C(n,2); column h is the pair (l, t) of :func:`lelib.notation.pairs`, and the
    equation carries ``2 K {q̇_l q̇_t}``.
    """
    if _is_numeric_q(model, q):
        return _numeric(model, q, "K")
    _, h, _ = _sym_totals(model, symbolic_q(model, q), simplify)
    n = model.n
    pr = pairs(n)
    return sp.Matrix(n, len(pr), lambda i, c: _h_get(h, i, pr[c][0] - 1, pr[c][1] - 1))


def M_links(model, q=None, *, simplify=True):
    """Per-link parts ``[m_kij]`` of eq. (2): list of n matrices (symbolic) or array (…, n, n, n).

    ``m_kij = 0`` when i > k or j > k; those entries are never computed.
    """
    if _is_numeric_q(model, q):
        return _numeric(model, q, "M_links", True)
    m_links, _, _ = _sym_links(model, symbolic_q(model, q), simplify)
    n = model.n
    out = []
    for mk in m_links:
        out.append(sp.Matrix(n, n, lambda i, j: mk.get((min(i, j), max(i, j)), sp.Integer(0))))
    return out


def S_links(model, q=None, *, simplify=True):
    """Per-link parts ``[s_kij]`` of eq. (3)."""
    if _is_numeric_q(model, q):
        return _numeric(model, q, "S_links", True)
    _, h_links, _ = _sym_links(model, symbolic_q(model, q), simplify)
    n = model.n
    return [sp.Matrix(n, n, lambda i, j: hk.get((i, j, j), sp.Integer(0))) for hk in h_links]


def K_links(model, q=None, *, simplify=True):
    """Per-link parts ``[k_kih]`` of eq. (4) (``[k_1ih]`` is all zero)."""
    if _is_numeric_q(model, q):
        return _numeric(model, q, "K_links", True)
    _, h_links, _ = _sym_links(model, symbolic_q(model, q), simplify)
    n = model.n
    pr = pairs(n)
    return [sp.Matrix(n, len(pr), lambda i, c: hk.get((i, pr[c][0] - 1, pr[c][1] - 1), sp.Integer(0)))
            for hk in h_links]


# =======================================================================================
# gravity, external loads
# =======================================================================================
def _with_gravity(model, gravity):
    if gravity is None:
        return model
    from .model import Model
    return Model(model.links, gravity, model.name, model.defaults, model.description)


def Q_G(model, q=None, *, gravity=None, simplify=True):
    """Generalized gravity forces ``Q_G,i = Σ_k g̃ᵀ ∂A_0,k/∂q_i H_k e_4``, ``g̃ = (g, 0)``.

    ``gravity`` overrides the model's vector (any direction, may be symbolic).
    Shape (n,) or (N, n) numerically; an n×1 Matrix symbolically.
    """
    model = _with_gravity(model, gravity)
    if _is_numeric_q(model, q):
        return _numeric(model, q, "QG")
    return _sym_totals(model, symbolic_q(model, q), simplify)[2]


def Q_G_links(model, q=None, *, gravity=None, simplify=True):
    """Gravity forces of each link separately (the Q_G of eq. (6) per link): (…, n_links, n) or a list
    of n×1 Matrices."""
    model = _with_gravity(model, gravity)
    if _is_numeric_q(model, q):
        return _numeric(model, q, "QG_links", True)
    _, _, g_links = _sym_links(model, symbolic_q(model, q), simplify)
    return [sp.Matrix(model.n, 1, lambda i, _: gk.get(i, sp.Integer(0))) for gk in g_links]


def _check_loads(model, loads):
    if loads is None:
        return []
    if isinstance(loads, Load):
        loads = [loads]
    loads = list(loads)
    for x in loads:
        if not isinstance(x, Load):
            raise TypeError(f"loads: expected lelib.Load objects, got {type(x).__name__}")
        x.check(model)
    return loads


def _load_vector(ld, field, N):
    """A load's force or moment as (N, 3) floats; (3,) is held constant over the batch."""
    try:
        v = np.asarray(getattr(ld, field), dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"load {field}: symbolic values need the symbolic path (q=None or sympy q)") from None
    if v.shape not in ((3,), (N, 3)):
        raise ValueError(f"load {field}: shape {v.shape} does not fit {N} configuration(s); "
                         f"use (3,) or ({N}, 3)")
    return np.broadcast_to(v, (N, 3))


def _qf_numeric(model, ch, loads, N):
    n = model.n
    out = np.zeros((N, n, n))                              # [batch, link, joint]
    A0, Dl = ch["A"], ch["Delta"]
    for ld in loads:
        k = ld.link - 1
        f, tau = _load_vector(ld, "force", N), _load_vector(ld, "moment", N)
        if ld.frame == "link":
            R = A0[:, k, :3, :3]
            f = np.einsum("nab,nb->na", R, f)
            tau = np.einsum("nab,nb->na", R, tau)
        p = A0[:, k] @ np.append(np.asarray(ld.point, dtype=float), 1.0)   # (N, 4) world point
        v = np.einsum("niab,nb->nia", Dl[:, :k + 1, :3, :], p)               # ∂p/∂q_i, i ≤ k
        w = angular_columns(Dl[:, :k + 1])                                   # ω_i
        out[:, k, :k + 1] += np.einsum("na,nia->ni", f, v) + np.einsum("na,nia->ni", tau, w)
    return out


def _qf_symbolic(model, qs, loads):
    n = model.n
    out = [sp.zeros(n, 1) for _ in range(n)]
    for ld in loads:
        for field in ("force", "moment"):
            if isinstance(getattr(ld, field), np.ndarray) and getattr(ld, field).ndim > 1:
                raise ValueError(f"load {field}: a batch (N, 3) needs numeric q of shape (N, n)")
        k = ld.link
        A0k = _A(model, k, qs)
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


def Q_F_links(model, q=None, loads=None):
    """Generalized forces of external loads (the Q_F of eq. (6)) per loaded link: (…, n_links, n) or a
    list of Matrices."""
    loads = _check_loads(model, loads)
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        r = _qf_numeric(model, _numeric_chain(model, qa), loads, qa.shape[0])
        return r[0] if one else r
    return _qf_symbolic(model, symbolic_q(model, q), loads)


def Q_F(model, q=None, loads=None):
    """Generalized forces of external loads (eq. (6)): ``Q_F,i = Σ f̃ᵀ ∂A_0,k/∂q_i p̃ + τ·ω_i``."""
    parts = Q_F_links(model, q, loads)
    if isinstance(parts, np.ndarray):
        return parts.sum(axis=-2)
    return sp.Matrix(model.n, 1, lambda i, _: tidy(sp.Add(*[p[i] for p in parts])))


# =======================================================================================
# velocity terms, Christoffel C
# =======================================================================================
def _pair_weights_numeric(model, qd):
    """{q̇_j q̇_l} for j ≤ l with the factor of the equation: 1 for j = l, 2 for j < l."""
    J, L, *_ = _index(model.n)
    return np.where(J == L, 1.0, 2.0) * qd[:, J] * qd[:, L]


def velocity_terms(model, q=None, qd=None, *, simplify=True):
    """Velocity terms of eq. (1): ``S {q̇²} + 2 K {q̇_l q̇_t}`` (centrifugal plus Coriolis), (…, n) or
    an n×1 Matrix."""
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        qda = _as_rate(model, qd, qa, "qd")
        w = _pair_weights_numeric(model, qda)
        r = _map_chunks(model, qa, False, lambda t, rows: np.einsum("nip,np->ni", t["h"], w[rows]))
        return r[0] if one else r
    qs = symbolic_q(model, q)
    qds = _sym_rate(model, qd, "qd")
    Ss, Ks = S(model, qs, simplify=simplify), K(model, qs, simplify=simplify)
    sq = sp.Matrix([v ** 2 for v in qds])
    pp = sp.Matrix([qds[l - 1] * qds[t - 1] for l, t in pairs(model.n)])
    return Ss * sq + 2 * Ks * pp


def christoffel_symbols(model, q=None, *, simplify=True):
    """Christoffel symbols of the first kind ``Γ_ijl = ½(∂M_ij/∂q_l + ∂M_il/∂q_j − ∂M_jl/∂q_i)``.

    With the paper's traces, ``Γ_ijl = Σ_k tr(∂A_0,k/∂q_i H_k ∂²A_0,kᵀ/∂q_j∂q_l)``: so
    ``S_ij = Γ_ijj`` and ``K_ih = Γ_ilt``.  Numeric shape (…, n, n, n).
    """
    n = model.n
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        full = _index(n)[4]
        G = _map_chunks(model, qa, False, lambda t, rows: t["h"][:, :, full])   # (N, i, j, l)
        return G[0] if one else G
    _, h, _ = _sym_totals(model, symbolic_q(model, q), simplify)
    return [[[_h_get(h, i, j, l) for l in range(n)] for j in range(n)] for i in range(n)]


def C(model, q=None, qd=None, *, simplify=True):
    """Christoffel form of the velocity terms of eq. (1): ``C(q, q̇) q̇ = S q̇² + 2K q̇_iq̇_j``.

    ``C_ij = Σ_l Γ_ijl q̇_l``; with this choice ``Ṁ − 2C`` is skew-symmetric.
    """
    n = model.n
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        qda = _as_rate(model, qd, qa, "qd")
        full = _index(n)[4]
        r = _map_chunks(model, qa, False, lambda t, rows: np.einsum(
            "nijl,nl->nij", t["h"][:, :, full], qda[rows]))
        return r[0] if one else r
    qs = symbolic_q(model, q)
    qds = _sym_rate(model, qd, "qd")
    G = christoffel_symbols(model, qs, simplify=simplify)
    return sp.Matrix(n, n, lambda i, j: sp.Add(*[G[i][j][l] * qds[l] for l in range(n)]))


def _as_rate(model, v, qa, name):
    if v is None:
        raise ValueError(f"{name}: required for numeric evaluation (shape like q)")
    arr, one = as_q(model, v, name)
    if arr.shape[0] == 1 and qa.shape[0] > 1:
        arr = np.broadcast_to(arr, qa.shape)
    if arr.shape != qa.shape:
        raise ValueError(f"{name}: {arr.shape[0]} configuration(s) do not match q's {qa.shape[0]}; "
                         f"give {name} the shape of q")
    return arr


def _sym_rate(model, v, name):
    if v is None:
        return tuple(sp.Symbol(f"{name}{i + 1}", real=True) for i in range(model.n))
    if isinstance(v, str):          # would otherwise be read character by character
        raise TypeError(f"{name}: expected {model.n} values, got the string {v!r}")
    vals = list(v)
    if len(vals) != model.n:
        raise ValueError(f"{name}: expected {model.n} values, got {len(vals)}")
    for i, x in enumerate(vals, 1):
        if isinstance(x, (str, bool)):
            raise TypeError(f"{name}: entry {i} is {x!r}; use numbers or sympy expressions")
    return tuple(sp.sympify(x) for x in vals)


# =======================================================================================
# inverse dynamics and the kinetostatic decomposition (7)
# =======================================================================================
@dataclass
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
    loads = _check_loads(model, loads)
    n = model.n
    pr = pairs(n)
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        qda = _as_rate(model, qd, qa, "qd")
        qdda = _as_rate(model, qdd, qa, "qdd")
        sq = qda ** 2
        L, T = np.array([p[0] - 1 for p in pr], int), np.array([p[1] - 1 for p in pr], int)
        pp = qda[:, L] * qda[:, T]

        def parts(r, rows):
            m = rows.stop - rows.start
            lk = {
                "QM": np.einsum("nkij,nj->nki", r["M_links"], qdda[rows]),
                "QS": np.einsum("nkij,nj->nki", r["S_links"], sq[rows]),
                "QK": 2 * np.einsum("nkih,nh->nki", r["K_links"], pp[rows]),
                "QG": r["QG_links"].copy(),
                "QF": (_qf_numeric(model, _numeric_chain(model, qa[rows]), loads, m) if loads
                       else np.zeros((m, n, n))),
            }
            lk["QD"] = lk["QM"] + lk["QS"] + lk["QK"] - lk["QG"] - lk["QF"]
            return lk

        lk = _map_chunks(model, qa, True, parts)
        tot = {k: v.sum(axis=1) for k, v in lk.items()}
        if one:
            lk = {k: v[0] for k, v in lk.items()}
            tot = {k: v[0] for k, v in tot.items()}
        return Kinetostatics(links=lk, **tot)
    qs = symbolic_q(model, q)
    qds = _sym_rate(model, qd, "qd")
    qdds = _sym_rate(model, qdd, "qdd")
    sq = sp.Matrix([v ** 2 for v in qds])
    pp = sp.Matrix([qds[l - 1] * qds[t - 1] for l, t in pr])
    qddm = sp.Matrix(qdds)
    Ml, Sl, Kl = M_links(model, qs, simplify=simplify), S_links(model, qs, simplify=simplify), \
        K_links(model, qs, simplify=simplify)
    Gl = Q_G_links(model, qs, simplify=simplify)
    Fl = _qf_symbolic(model, qs, loads) if loads else [sp.zeros(n, 1) for _ in range(n)]
    lk = {"QM": [Ml[k] * qddm for k in range(n)], "QS": [Sl[k] * sq for k in range(n)],
          "QK": [2 * Kl[k] * pp for k in range(n)], "QG": Gl, "QF": Fl}
    lk["QD"] = [lk["QM"][k] + lk["QS"][k] + lk["QK"][k] - lk["QG"][k] - lk["QF"][k] for k in range(n)]
    tot = {k: sum(v, sp.zeros(n, 1)) for k, v in lk.items()}
    return Kinetostatics(links=lk, **tot)


def _drive_forces(model, Mq, h, QG, qd, qdd):
    """``M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G`` from evaluated terms (batched, ``h`` the
    velocity-product tensor); shared by the direct and the compiled path."""
    return (np.einsum("nij,nj->ni", Mq, qdd)
            + np.einsum("nip,np->ni", h, _pair_weights_numeric(model, qd)) - QG)


def Q_D(model, q=None, qd=None, qdd=None, loads=None, *, simplify=True):
    """Inverse dynamics: drive forces ``Q_D = M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G − Q_F`` (eqs. (1), (6))."""
    if _is_numeric_q(model, q):
        loads = _check_loads(model, loads)
        qa, one = as_q(model, q)
        qda = _as_rate(model, qd, qa, "qd")
        qdda = _as_rate(model, qdd, qa, "qdd")

        def drive(r, rows):
            out = _drive_forces(model, r["M"], r["h"], r["QG"], qda[rows], qdda[rows])
            if loads:
                out -= _qf_numeric(model, _numeric_chain(model, qa[rows]), loads,
                                   rows.stop - rows.start).sum(axis=1)
            return out

        out = _map_chunks(model, qa, False, drive)
        return out[0] if one else out
    return kinetostatics(model, q, qd, qdd, loads, simplify=simplify).QD


# =======================================================================================
# energies, names
# =======================================================================================
def kinetic_energy(model, q, qd):
    """``T = ½ q̇ᵀ M q̇``."""
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        qda = _as_rate(model, qd, qa, "qd")
        r = _map_chunks(model, qa, False, lambda t, rows: 0.5 * np.einsum(
            "ni,nij,nj->n", qda[rows], t["M"], qda[rows]), need_h=False)
        return r[0] if one else r
    qds = sp.Matrix(_sym_rate(model, qd, "qd"))
    return sp.expand((qds.T * M(model, q) * qds)[0, 0] / 2)


def potential_energy(model, q):
    """``V = −Σ_k g̃ᵀ A_0,k H_k e_4`` (zero at the base origin's height)."""
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        ch = _numeric_chain(model, qa)
        c = ch["A"] @ model.arrays.H[None, :, :, 3:4]
        r = -np.einsum("a,nka->n", model.arrays.gravity, c[:, :, :3, 0])
        return r[0] if one else r
    qs = symbolic_q(model, q)
    g4 = sp.Matrix(list(model.gravity) + [0])
    return -sp.Add(*[(g4.T * _A(model, k, qs) * model.links[k - 1].body.H[:, 3])[0, 0]
                     for k in range(1, model.n + 1)])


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


def coefficients(model, *, per_link=True, totals=True, gravity=True, simplify=True):
    """Every non-zero symbolic coefficient of eqs. (2)–(4) and Q_G by name:
    ``{'m111': m1*R1**2, …, 'QG3': …}``.

    Per-link ones first (m, s, k; link, i, j order), then totals, then gravity; zero
    entries are omitted (M's lower half too: ``m_kji = m_kij``).
    """
    n = model.n
    out = {}
    pr = pairs(n)
    if per_link:
        Ml, Sl, Kl = (M_links(model, simplify=simplify), S_links(model, simplify=simplify),
                      K_links(model, simplify=simplify))
        for kind, mats, cols in (("m", Ml, n), ("s", Sl, n), ("k", Kl, len(pr))):
            for k, mat in enumerate(mats):
                for i in range(n):
                    for j in range(cols):
                        if kind == "m" and j < i:
                            continue
                        if mat[i, j] != 0:
                            out[coefficient_name(kind, i + 1, j + 1, link=k + 1, n=n)] = mat[i, j]
    if totals:
        for kind, mat in (("m", M(model, simplify=simplify)), ("s", S(model, simplify=simplify)),
                          ("k", K(model, simplify=simplify))):
            for i in range(mat.rows):
                for j in range(mat.cols):
                    if kind == "m" and j < i:
                        continue
                    if mat[i, j] != 0:
                        out[coefficient_name(kind, i + 1, j + 1, n=n)] = mat[i, j]
    if gravity:
        G = Q_G(model, simplify=simplify)
        for i in range(n):
            if G[i] != 0:
                out[f"QG{i + 1}"] = G[i]
    return out
