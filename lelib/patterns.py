"""Zero patterns of the per-link coefficients ``[m_kij]``, ``[s_kij]``, ``[k_kih]`` (section 2):
which entries vanish, and why.

An entry of eqs. (2)–(4) vanishes for one of four reasons:

``index``
    section 2 of the paper: ``m_kij = 0`` and ``s_kij = 0`` when i > k or j > k,
    ``k_kih = 0`` when i, l or t > k (h = (l, t)) — link k does not move when a joint
    after it moves, so ``∂A_0,k/∂q_i = 0`` for i > k.  These are never computed.
``identity``
    for every arm: ``s_kii = 0``, and ``k_kih = 0`` for the pair h = (l, i) with l < i.
    Both equal ``½ ∂m_kii/∂q_l`` (l ≤ i; the Christoffel form of (3)–(4),
    :func:`lelib.christoffel_symbols`), and ``m_kii`` — link k's inertia about joint i's
    axis — depends only on the joints between i and k: turning joint i, or moving any
    joint before it, carries link k and the axis together.
``prismatic``
    for every prismatic joint j: ``s_kij = 0`` and ``k_kih = 0`` for h = (j, t).  The
    generator of a translation kills what follows it: ``D_j D_j = 0`` and
    ``D_j A_j,(t-1) A_(t-1),t D_t = 0`` (the bottom row of a rigid transform is (0, 0, 0, 1),
    that of a generator 0), so the second derivatives ``∂²A_0,k/∂q_j²`` and
    ``∂²A_0,k/∂q_j∂q_t`` in (3)–(4) vanish (section 1, D-insertion).
``arm``
    this arm's geometry and masses: a centre of mass on a joint axis, perpendicular or
    parallel axes, a body symmetric about an axis … (the UR5's wrist links, whose centres
    of mass lie on the wrist axes, give many).

The first three hold for any arm of the kind (:func:`known_zeros`); ``arm`` zeros are
found per model, exactly from the symbolic entries (:func:`zero_patterns` with
``exact=True``, or :func:`from_matrices` on matrices at hand) or by sampling numerically
(an entry that vanishes at every one of ``samples`` random configurations — a non-zero
trigonometric polynomial vanishes only on a set of measure zero).

>>> import lelib
>>> zp = zero_patterns(lelib.load_model('paper-3dof'))
>>> print(zp.s.text(3))                       # s321, s323, s331 — as printed after (21)
· · ·
× · ×
× · ·
>>> zp.s.reasons(3)[0]                        # s311, s312, s313
('identity', 'prismatic', 'arm')
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .notation import coefficient_name, pairs

__all__ = ["REASONS", "ZERO", "NONZERO", "ZeroPattern", "ZeroPatterns", "known_zeros",
           "zero_patterns", "from_matrices", "pattern_text"]

#: why an entry vanishes, in the order they are told apart
REASONS = ("index", "identity", "prismatic", "arm")
#: the marks of a printed pattern
ZERO, NONZERO = "·", "×"
_KINDS = ("m", "s", "k")


def _cols(kind, n):
    return len(pairs(n)) if kind == "k" else n


def known_zeros(kinds) -> dict:
    """The zeros every arm with these joint ``kinds`` has: ``{kind: {reason: mask}}`` with a
    boolean mask (n, n, cols) indexed ``[k, i, j]`` (0-based) for ``reason`` in
    ``'index'``, ``'identity'``, ``'prismatic'`` (each entry under its first reason only).

    >>> z = known_zeros(('revolute', 'prismatic', 'revolute'))
    >>> int(z['k']['index'].sum()), int(z['k']['identity'].sum()), int(z['k']['prismatic'].sum())
    (16, 4, 2)
    """
    kinds = tuple(kinds)
    n = len(kinds)
    pr = pairs(n)
    prism = [kd == "prismatic" for kd in kinds]
    out = {}
    for kind in _KINDS:
        c = _cols(kind, n)
        index = np.zeros((n, n, c), bool)
        ident = np.zeros((n, n, c), bool)
        pris = np.zeros((n, n, c), bool)
        for k in range(n):
            for i in range(n):
                for j in range(c):
                    if kind == "k":
                        l, t = pr[j][0] - 1, pr[j][1] - 1
                        index[k, i, j] = max(i, l, t) > k
                        ident[k, i, j] = t == i            # the pair (l, i), l < i
                        pris[k, i, j] = prism[l]
                    else:
                        index[k, i, j] = max(i, j) > k
                        ident[k, i, j] = kind == "s" and i == j
                        pris[k, i, j] = kind == "s" and prism[j]
        ident &= ~index
        pris &= ~index & ~ident
        out[kind] = {"index": index, "identity": ident, "prismatic": pris}
    return out


def pattern_text(nonzero) -> str:
    """A boolean matrix as rows of ``×`` (non-zero) and ``·`` (zero).

    >>> print(pattern_text([[True, False], [False, True]]))
    × ·
    · ×
    """
    a = np.atleast_2d(np.asarray(nonzero, bool))
    return "\n".join(" ".join(NONZERO if x else ZERO for x in row) for row in a)


@dataclass(frozen=True, eq=False)
class ZeroPattern:
    """Which entries of one kind of per-link coefficient vanish, and why.

    ``kind`` is ``'m'``, ``'s'`` or ``'k'``; ``nonzero[k, i, j]`` (0-based link, row,
    column; j is h for K) is True where the entry is not identically zero; ``reason``
    holds, for each zero entry, one of :data:`REASONS` (``''`` for a non-zero one).
    ``exact``: from the symbolic entries (True) or sampled at ``samples`` configurations.
    """

    kind: str
    nonzero: np.ndarray
    reason: np.ndarray
    exact: bool
    samples: int = 0

    @property
    def n(self):
        return self.nonzero.shape[0]

    def _link(self, link):
        if isinstance(link, bool) or not isinstance(link, (int, np.integer)) or not 1 <= link <= self.n:
            raise ValueError(f"link: expected 1..{self.n} (1-based), got {link!r}")
        return int(link) - 1

    def text(self, link) -> str:
        """Link ``link``'s (1-based) pattern as rows of ``×`` and ``·``."""
        return pattern_text(self.nonzero[self._link(link)])

    def reasons(self, link):
        """Link ``link``'s (1-based) reasons as a tuple of rows (``''`` where non-zero)."""
        return tuple(tuple(str(x) for x in row) for row in self.reason[self._link(link)])

    def names(self, link=None, *, reason=None, lower=True):
        """Paper names of the non-zero entries (``reason=None``) or of the zeros of one reason,
        of one link (1-based) or all; ``lower=False`` leaves out M's lower half."""
        n = self.n
        links = range(n) if link is None else [self._link(link)]
        out = []
        for k in links:
            for i in range(n):
                for j in range(self.nonzero.shape[2]):
                    if self.kind == "m" and not lower and j < i:
                        continue
                    hit = self.nonzero[k, i, j] if reason is None else self.reason[k, i, j] == reason
                    if hit:
                        out.append(coefficient_name(self.kind, i + 1, j + 1, link=k + 1, n=n))
        return out

    def counts(self, link=None) -> dict:
        """How many entries (of one link, 1-based, or of all) are non-zero and how many vanish
        for each reason: ``{'nonzero': …, 'index': …, 'identity': …, 'prismatic': …, 'arm': …}``."""
        sel = slice(None) if link is None else self._link(link)
        r = self.reason[sel]
        out = {"nonzero": int(self.nonzero[sel].sum())}
        out.update({why: int((r == why).sum()) for why in REASONS})
        return out


@dataclass(frozen=True, eq=False)
class ZeroPatterns:
    """The zero patterns of ``[m_kij]`` (``.m``), ``[s_kij]`` (``.s``) and ``[k_kih]`` (``.k``)
    of one model: :class:`ZeroPattern` each."""

    m: ZeroPattern
    s: ZeroPattern
    k: ZeroPattern

    def __iter__(self):
        return iter((self.m, self.s, self.k))

    def table(self, link) -> str:
        """The three patterns of link ``link`` (1-based) side by side, headed ``[m_kij]``,
        ``[s_kij]``, ``[k_kih]`` with k the link's number."""
        blocks = [(f"[{p.kind}_{link}{'ih' if p.kind == 'k' else 'ij'}]", p.text(link).splitlines())
                  for p in self]
        widths = [max(len(h), max(len(r) for r in rows)) for h, rows in blocks]
        lines = ["   ".join(h.ljust(w) for (h, _), w in zip(blocks, widths)).rstrip()]
        for r in range(self.m.n):
            lines.append("   ".join(rows[r].ljust(w) for (_, rows), w in zip(blocks, widths)).rstrip())
        return "\n".join(lines)


def _patterns(kinds, nonzero, exact, samples):
    """Reasons for the zeros of ``nonzero`` ({kind: bool (n, n, cols)})."""
    known = known_zeros(kinds)
    out = {}
    for kind in _KINDS:
        nz = np.asarray(nonzero[kind], bool)
        reason = np.full(nz.shape, "", dtype=object)
        reason[~nz] = "arm"
        for why in ("prismatic", "identity", "index"):       # the first reason wins: set it last
            reason[known[kind][why] & ~nz] = why
        out[kind] = ZeroPattern(kind, nz, reason, exact, samples)
    return ZeroPatterns(**out)


def from_matrices(kinds, m_links, s_links, k_links) -> ZeroPatterns:
    """Exact zero patterns from symbolic per-link matrices (lists of n Matrices, as
    :func:`lelib.M_links`, :func:`lelib.S_links`, :func:`lelib.K_links` return them): an
    entry is zero when sympy's tidied expression is exactly 0."""
    nz = {kind: np.array([[[mat[i, j] != 0 for j in range(mat.cols)] for i in range(mat.rows)]
                          for mat in mats], bool).reshape(len(mats), len(kinds), -1)
          for kind, mats in zip(_KINDS, (m_links, s_links, k_links))}
    return _patterns(kinds, nz, True, 0)


def zero_patterns(model, q=None, *, exact=None, samples=64, seed=0, rtol=1e-12) -> ZeroPatterns:
    """The zero patterns of a model's per-link coefficients, with the reason of every zero.

    Parameters
    ----------
    model : Model
    exact : True — from the symbolic per-link parts (sympy's exact zeros; minutes for a
        six-joint arm with every inertia given); False — sampled: an entry is zero when it
        vanishes (|value| ≤ ``rtol`` × the largest coefficient) at every configuration of
        ``q`` (N, n), or of ``samples`` random ones (``seed``; joints uniform in [−π, π]).
        Default: exact for a model with symbolic parameters, sampled for a numeric one.

    Returns
    -------
    ZeroPatterns
    """
    from . import dynamics
    if exact is None:
        exact = not model.is_numeric and q is None
    if exact:
        if q is not None:
            raise ValueError("q: an exact zero pattern is symbolic in q; give q only with exact=False")
        return from_matrices(model.kinds, dynamics.M_links(model), dynamics.S_links(model),
                             dynamics.K_links(model))
    if not model.is_numeric:
        raise ValueError(f"model {model.name!r} has symbolic parameters {model.parameters}: a sampled "
                         "zero pattern needs numbers (model.numeric()), or use exact=True")
    if q is None:
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
            raise ValueError(f"samples: expected an integer >= 1, got {samples!r}")
        q = np.random.default_rng(seed).uniform(-np.pi, np.pi, (int(samples), model.n))
    q = np.atleast_2d(np.asarray(q, float))
    r = dynamics.dynamics_terms(model, q, per_link=True)
    arrays = {"m": r.M_links, "s": r.S_links, "k": r.K_links}
    scale = max(float(np.abs(a).max()) for a in arrays.values())
    tol = rtol * max(scale, 1e-300)
    nz = {kind: np.abs(a).max(axis=0) > tol for kind, a in arrays.items()}
    return _patterns(model.kinds, nz, False, q.shape[0])
