"""Chain kinematics: ``A_(i-1),i``, ``A_0,k`` (5) and their derivatives by D-insertion.

Symbolic (``q`` omitted or containing sympy symbols): exact ``sympy.Matrix``.
Numeric (``q`` an array ``(n,)`` or ``(N, n)``): numpy, batched over the leading axis.

D-insertion (section 1): differentiating ``A_0,k`` by ``q_i`` inserts the joint's
generator ``D_i`` right after its motion ``exp(D_i q_i)``; every further
differentiation by ``q_i`` inserts one more ``D_i`` there.  An index above k gives an
exact zero without any computation.  Numerically the same product is evaluated as
``Δ_i1 … Δ_ir A_0,k`` (sorted indices) with the base-frame twist
``Δ_i = F_i D_i F_i⁻¹`` (``F_i`` the frame just after joint i's motion) — an identity
of D-insertion, since ``F_i⁻¹ A_0,k`` is the part of the product after ``D_i``.

>>> from lelib.models import load_model
>>> arm = load_model('paper-3dof')
>>> dA(arm, 2, [1, 3]).is_zero_matrix           # index 3 > k = 2: exact zero
True
"""
from __future__ import annotations

from collections import Counter

import numpy as np
import sympy as sp

from . import _numeric
from ._numeric import angular_columns
from ._validate import as_q, check_index, numeric_path, symbolic_q
from .transforms import inverse

__all__ = ["link_transform", "A", "dA", "D", "frames", "twists", "body_twists", "chain_frames",
           "angular_columns"]


# ---------------------------------------------------------------------------------------
# symbolic
# ---------------------------------------------------------------------------------------
def D(model, i):
    """The constant generator ``D_i`` of joint i (1-based)."""
    i = check_index(model, i, "joint")
    return model.links[i - 1].joint.D


def link_transform(model, i, q=None):
    """``A_(i-1),i`` of joint i (1-based); symbolic in ``q_i`` when q is None."""
    i = check_index(model, i, "joint")
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        T = _numeric.chain(model, qa).links[:, i - 1]
        return T[0] if one else T
    qs = symbolic_q(model, q)
    return model.links[i - 1].transform(qs[i - 1])


def A(model, k, q=None):
    """``A_0,k = A_0,1 A_1,2 … A_(k-1),k`` — eq. (5); ``A(model, 0)`` is the identity."""
    k = check_index(model, k, "link", allow_zero=True)
    if k == 0:
        return sp.eye(4) if not numeric_path(model, q) else _eye_like(model, q)
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        T = _numeric.chain(model, qa).A[:, k - 1]
        return T[0] if one else T
    qs = symbolic_q(model, q)
    T = sp.eye(4)
    for i in range(k):
        T = T * model.links[i].transform(qs[i])
    return T


def _eye_like(model, q):
    qa, one = as_q(model, q)
    E = np.broadcast_to(np.eye(4), (qa.shape[0], 4, 4)).copy()
    return E[0] if one else E


def dA(model, k, wrt, q=None):
    """Derivative of ``A_0,k`` by the multiset of joints ``wrt`` (1-based), by D-insertion.

    ``dA(model, 3, [1, 1])`` is ``∂²A_0,3/∂q_1²``; ``dA(model, 3, [1, 2])`` is
    ``∂²A_0,3/∂q_1∂q_2 = A_0,0 A_0,1 D_1 A_1,1 A_1,2 D_2 A_2,3`` (paper's form).  Any
    index greater than k gives the exact zero matrix without computing anything.
    """
    k = check_index(model, k, "link")
    wrt = [check_index(model, i, "wrt")
           for i in (wrt if not isinstance(wrt, (int, np.integer)) else [wrt])]
    numeric = numeric_path(model, q)
    if any(i > k for i in wrt):
        if numeric:
            qa, one = as_q(model, q)
            Z = np.zeros((qa.shape[0], 4, 4))
            return Z[0] if one else Z
        return sp.zeros(4, 4)
    if numeric:
        qa, one = as_q(model, q)
        ch = _numeric.chain(model, qa)
        T = ch.A[:, k - 1]
        for i in sorted(wrt, reverse=True):
            T = ch.Delta[:, i - 1] @ T
        return T[0] if one else T
    qs = symbolic_q(model, q)
    count = Counter(wrt)
    T = sp.eye(4)
    for i in range(1, k + 1):
        L = model.links[i - 1]
        T = T * L.before * L.joint.motion(qs[i - 1])
        for _ in range(count.get(i, 0)):
            T = T * L.joint.D
        T = T * L.after
    return T


def body_twists(model, k, q=None, *, expand=True, atom=None):
    """``E_i = A_0,k⁻¹ ∂A_0,k/∂q_i`` for i = 1…k (symbolic), each depending on q_(i+1…k) only.

    ``∂A_0,k/∂q_i = A_0,k E_i`` and, for i ≤ j, ``∂²A_0,k/∂q_i∂q_j = A_0,k E_i E_j``:
    D-insertion written in link k's frame.  Since every ``E`` has a zero last row,
    ``tr(∂A H ∂Aᵀ) = tr(E_i H E_jᵀ)``: the paper's traces, free of the outer rotations.
    ``expand=False`` keeps the products as built (shared subtrees, fast).  ``atom``, if
    given, is applied to every intermediate matrix (code generation passes one that names
    each entry, so that expressions stay shallow).
    """
    k = check_index(model, k, "link")
    qs = symbolic_q(model, q)
    at = atom or (lambda M: M)
    out = [None] * k
    tail = sp.eye(4)  # product of the factors after joint i's insertion point, up to link k
    for i in range(k, 0, -1):
        L = model.links[i - 1]
        tail = at(L.after * tail)
        E = inverse(tail) * L.joint.D * tail
        out[i - 1] = E.applyfunc(sp.expand) if expand else at(E)
        tail = at(L.before * L.joint.motion(qs[i - 1]) * tail)
    return out


def chain_frames(model, qs, atom=None):
    """Symbolic ``A_0,1 … A_0,n`` (5), each one product from the previous one."""
    at = atom or (lambda M: M)
    out, T = [], sp.eye(4)
    for i, L in enumerate(model.links):
        T = at(T * L.transform(qs[i]))
        out.append(T)
    return out


# ---------------------------------------------------------------------------------------
# numeric, batched (the engine: :mod:`lelib._numeric`)
# ---------------------------------------------------------------------------------------
def frames(model, q):
    """All ``A_0,k`` at once: shape (n, 4, 4) for q (n,), or (N, n, 4, 4) for q (N, n)."""
    qa, one = as_q(model, q)
    A0 = _numeric.chain(model, qa).A
    return A0[0] if one else A0


def twists(model, q):
    """Base-frame twists ``Δ_i`` (``∂A_0,k/∂q_i = Δ_i A_0,k`` for i ≤ k): (…, n, 4, 4)."""
    qa, one = as_q(model, q)
    T = _numeric.chain(model, qa).Delta
    return T[0] if one else T
