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

from .transforms import inverse, is_symbolic

__all__ = ["as_q", "link_transform", "A", "dA", "D", "frames", "twists", "body_twists",
           "symbolic_q", "angular_columns"]


# ---------------------------------------------------------------------------------------
# input handling
# ---------------------------------------------------------------------------------------
def symbolic_q(model, q):
    """Return q as a tuple of sympy expressions (``model.q`` when ``q`` is None)."""
    if q is None:
        return tuple(model.q)
    if isinstance(q, str):      # would otherwise be read character by character as symbols
        raise TypeError(f"q: expected {model.n} joint values, got the string {q!r}")
    vals = list(q.tolist() if isinstance(q, np.ndarray) else q)
    if any(isinstance(v, (list, tuple, np.ndarray)) for v in vals):
        hint = ("; a batch (N, n) of configurations needs a numeric model: use model.numeric(...)"
                if not model.is_numeric else "")
        raise ValueError(f"q: expected {model.n} joint values (one configuration), "
                         f"got nested sequences{hint}")
    if len(vals) != model.n:
        raise ValueError(f"q: expected {model.n} joint values for model {model.name!r}, got {len(vals)}")
    out = []
    for i, v in enumerate(vals, 1):
        if isinstance(v, (str, bool, np.bool_)):
            raise TypeError(f"q: entry {i} is {v!r}; use numbers or sympy symbols (model.q)")
        e = sp.sympify(v)
        if not isinstance(e, sp.Expr) or e.is_real is False:
            raise ValueError(f"q: entry {i} must be a real number or a real expression, got {v!r}")
        out.append(e)
    return tuple(out)


def as_q(model, q, name="q"):
    """Validate a numeric configuration array; returns ``(array (N, n), was_1d)``."""
    if isinstance(q, (sp.Basic, sp.MatrixBase)):
        raise TypeError(f"{name}: got a sympy object; pass a numeric array for numeric evaluation")
    try:
        raw = np.asarray(q)
        if raw.dtype.kind in "bUSO" and raw.dtype.kind != "O" or \
                (raw.dtype.kind == "O" and any(isinstance(v, (str, bool)) for v in raw.ravel())):
            raise TypeError
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected real numbers of shape ({model.n},) or (N, {model.n}), "
                        f"got {type(q).__name__}"
                        + _dtype_note(q)) from None
    if arr.ndim == 1:
        one = True
        arr = arr[None, :]
    elif arr.ndim == 2:
        one = False
    else:
        raise ValueError(f"{name}: expected shape ({model.n},) or (N, {model.n}), got {arr.shape}")
    if arr.shape[0] == 0:
        raise ValueError(f"{name}: an empty batch (0 configurations); pass at least one of shape ({model.n},)")
    if arr.shape[1] != model.n:
        raise ValueError(f"{name}: expected {model.n} values per configuration for model "
                         f"{model.name!r}, got shape {arr.shape if not one else arr.shape[1:]}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"{name}: values must be finite; {name}[{bad[0]}, {bad[1]}] = {arr[tuple(bad)]}")
    return arr, one


def _dtype_note(q):
    try:
        kind = np.asarray(q).dtype
    except Exception:
        return ""
    return f" of {'bool' if kind.kind == 'b' else kind}" if kind.kind in "bUS" else ""


def _check_index(model, idx, what="index"):
    if not isinstance(idx, (int, np.integer)) or isinstance(idx, bool):
        raise TypeError(f"{what}: expected an integer 1..{model.n}, got {idx!r}")
    if not 1 <= idx <= model.n:
        raise ValueError(f"{what}: expected 1..{model.n} (1-based), got {idx}")
    return int(idx)


# ---------------------------------------------------------------------------------------
# symbolic
# ---------------------------------------------------------------------------------------
def D(model, i):
    """The constant generator ``D_i`` of joint i (1-based)."""
    i = _check_index(model, i, "joint")
    return model.links[i - 1].joint.D


def link_transform(model, i, q=None):
    """``A_(i-1),i`` of joint i (1-based); symbolic in ``q_i`` when q is None."""
    i = _check_index(model, i, "joint")
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        T = _numeric_chain(model, qa)["links"][:, i - 1]
        return T[0] if one else T
    qs = symbolic_q(model, q)
    return model.links[i - 1].transform(qs[i - 1])


def _numeric_like(q):
    try:
        np.asarray(q, dtype=float)
        return True
    except (TypeError, ValueError):
        return False


def _is_numeric_q(model, q):
    if q is None or is_symbolic(q):
        return False
    if isinstance(q, (sp.Basic, sp.MatrixBase)):
        return False
    return model.is_numeric and _numeric_like(q)


def A(model, k, q=None):
    """``A_0,k = A_0,1 A_1,2 … A_(k-1),k`` — eq. (5); ``A(model, 0)`` is the identity."""
    if k == 0:
        return sp.eye(4) if not _is_numeric_q(model, q) else _eye_like(model, q)
    k = _check_index(model, k, "link")
    if _is_numeric_q(model, q):
        qa, one = as_q(model, q)
        T = _numeric_chain(model, qa)["A"][:, k - 1]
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
    k = _check_index(model, k, "link")
    wrt = [_check_index(model, i, "wrt")
           for i in (wrt if not isinstance(wrt, (int, np.integer)) else [wrt])]
    numeric = _is_numeric_q(model, q)
    if any(i > k for i in wrt):
        if numeric:
            qa, one = as_q(model, q)
            Z = np.zeros((qa.shape[0], 4, 4))
            return Z[0] if one else Z
        return sp.zeros(4, 4)
    if numeric:
        qa, one = as_q(model, q)
        ch = _numeric_chain(model, qa)
        T = ch["A"][:, k - 1]
        for i in sorted(wrt, reverse=True):
            T = ch["Delta"][:, i - 1] @ T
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
    k = _check_index(model, k, "link")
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


def _chain_frames(model, qs, atom=None):
    """Symbolic ``A_0,1 … A_0,n`` (5), each one product from the previous one."""
    at = atom or (lambda M: M)
    out, T = [], sp.eye(4)
    for i, L in enumerate(model.links):
        T = at(T * L.transform(qs[i]))
        out.append(T)
    return out


# ---------------------------------------------------------------------------------------
# numeric, batched
# ---------------------------------------------------------------------------------------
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


def _numeric_chain(model, q):
    """Frames and twists for q of shape (N, n).

    Returns a dict: ``links`` A_(i-1),i (N, n, 4, 4); ``A`` A_0,k (N, n, 4, 4);
    ``Delta`` base-frame twists Δ_i (N, n, 4, 4) with ``∂A_0,k/∂q_i = Δ_i A_0,k`` (i ≤ k).
    """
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
    return {"links": links, "A": A0, "Delta": Delta}


def angular_columns(Delta):
    """Angular-velocity columns ``ω_i = vee(Δ_i[:3, :3])`` of twists (…, k, 4, 4) → (…, k, 3).

    Zero for prismatic joints; ``ω = Σ_i ω_i q̇_i`` for the links i ≤ k move.
    """
    return np.stack([Delta[..., 2, 1], Delta[..., 0, 2], Delta[..., 1, 0]], -1)


def frames(model, q):
    """All ``A_0,k`` at once: shape (n, 4, 4) for q (n,), or (N, n, 4, 4) for q (N, n)."""
    qa, one = as_q(model, q)
    A0 = _numeric_chain(model, qa)["A"]
    return A0[0] if one else A0


def twists(model, q):
    """Base-frame twists ``Δ_i`` (``∂A_0,k/∂q_i = Δ_i A_0,k`` for i ≤ k): (…, n, 4, 4)."""
    qa, one = as_q(model, q)
    T = _numeric_chain(model, qa)["Delta"]
    return T[0] if one else T
