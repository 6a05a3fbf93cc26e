"""Homogeneous 4×4 transforms and the joint generators D (paper, section 1).

Every function here accepts sympy or numeric input.  With sympy input (any
argument a ``sympy.Basic``) the result is an exact ``sympy.Matrix``; with
numeric input it is a ``numpy`` array, and an array of angles of shape
``(N,)`` gives a stack of transforms of shape ``(N, 4, 4)``.

Examples
--------
>>> import sympy as sp
>>> q = sp.Symbol('q')
>>> rotz(q)[:2, :2]
Matrix([
[cos(q), -sin(q)],
[sin(q),  cos(q)]])
>>> generator('revolute', (0, 0, 1))[:2, :2]
Matrix([
[0, -1],
[1,  0]])
"""
from __future__ import annotations

import numbers

import numpy as np
import sympy as sp

from .i18n import gettext as _

__all__ = [
    "is_symbolic", "skew", "rot", "rotx", "roty", "rotz", "trans", "transl",
    "generator", "joint_motion", "inverse", "unit_axis", "AXES",
]

AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1),
        "-x": (-1, 0, 0), "-y": (0, -1, 0), "-z": (0, 0, -1)}


def is_symbolic(*values) -> bool:
    """True when any value (or entry of a sequence / sympy matrix) is symbolic."""
    for v in values:
        if isinstance(v, sp.MatrixBase):
            if v.free_symbols:
                return True
        elif isinstance(v, sp.Basic):
            if not v.is_number or v.free_symbols:
                return True
        elif isinstance(v, (list, tuple)):
            if is_symbolic(*v):
                return True
        elif isinstance(v, np.ndarray) and v.dtype == object:
            if is_symbolic(*v.ravel().tolist()):
                return True
    return False


def _want_sympy(*values) -> bool:
    """Exact (sympy) mode: any sympy value, or only Python integers."""
    if any(isinstance(v, (sp.Basic, sp.MatrixBase)) for v in values):
        return True
    return all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in values)


def _exact(v):
    """Convert a Python number to an exact sympy number (floats stay floats)."""
    if isinstance(v, sp.Basic):
        return v
    if isinstance(v, numbers.Integral):
        return sp.Integer(int(v))
    return sp.sympify(v)


def unit_axis(axis, *, field: str = "axis"):
    """Return ``axis`` as a unit 3-vector (tuple); accepts ``'x'``, ``'-y'`` … too.

    Raises ``ValueError`` naming ``field`` for a zero, non-unit or malformed axis.
    """
    if isinstance(axis, str):
        if axis not in AXES:
            raise ValueError(_("{field}: unknown axis {axis}; use one of {axes} or a 3-vector").format(
                field=field, axis=repr(axis), axes=sorted(AXES)))
        return AXES[axis]
    try:
        vals = list(axis)
    except TypeError:
        raise TypeError(_("{field}: expected a 3-vector or 'x'/'y'/'z', got {type}").format(
            field=field, type=type(axis).__name__)) from None
    if len(vals) != 3:
        raise ValueError(_("{field}: expected 3 components, got {count}").format(field=field, count=len(vals)))
    if is_symbolic(*vals):
        return tuple(_exact(v) for v in vals)
    if any(isinstance(v, sp.Basic) and not v.is_Float for v in vals):
        # exact numbers (Rational(3, 5), sqrt(2)/2 …) stay exact, so symbolic results do too
        exact = tuple(_exact(v) for v in vals)
        if not all(v.is_real for v in exact):
            raise ValueError(_("{field}: components must be real numbers, got {value}").format(field=field, value=vals))
        norm2 = sp.simplify(sum(v ** 2 for v in exact))
        if norm2 == 0:
            raise ValueError(_("{field}: the axis must not be the zero vector").format(field=field))
        if norm2 != 1:
            raise ValueError(_("{field}: the axis {value} is not a unit vector (norm {norm}); normalise it").format(
                field=field, value=vals, norm=sp.sqrt(norm2)))
        return exact
    arr = np.asarray(vals, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(_("{field}: components must be finite, got {value}").format(field=field, value=vals))
    norm = float(np.linalg.norm(arr))
    if norm == 0.0:
        raise ValueError(_("{field}: the axis must not be the zero vector").format(field=field))
    if abs(norm - 1.0) > 1e-9:
        raise ValueError(_("{field}: the axis {value} is not a unit vector (norm {norm}); normalise it").format(
            field=field, value=vals, norm=f"{norm:.6g}"))
    # keep exact integers (the common case of coordinate axes) exact
    if all(float(v).is_integer() for v in arr):
        return tuple(int(v) for v in arr)
    return tuple(float(v) for v in arr)


def skew(v):
    """The 3×3 skew-symmetric matrix ``[v]×`` with ``[v]× w = v × w``."""
    x, y, z = v
    if _want_sympy(x, y, z):
        return sp.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]], dtype=float)


def generator(kind: str, axis=(0, 0, 1)) -> sp.Matrix:
    """The constant 4×4 matrix D of a joint: ``∂/∂q exp(D q) = exp(D q) D`` (section 1).

    Revolute about unit axis u: the upper-left block is ``[u]×`` (for z:
    D[0,1] = −1, D[1,0] = 1).  Prismatic along u: the last column is ``(u, 0)``
    (for z: D[2,3] = 1).  All other entries are 0.

    >>> generator('prismatic', 'z')[2, 3]
    1
    """
    u = unit_axis(axis)
    D = sp.zeros(4, 4)
    if kind == "revolute":
        D[:3, :3] = sp.Matrix(skew(tuple(_exact(c) for c in u)))
    elif kind == "prismatic":
        for r in range(3):
            D[r, 3] = _exact(u[r])
    else:
        raise ValueError(f"joint: unknown joint type {kind!r}; use 'revolute' or 'prismatic'")
    return D


def _rodrigues_sym(u, angle):
    c, s = sp.cos(angle), sp.sin(angle)
    ux, uy, uz = u
    K = sp.Matrix(skew((ux, uy, uz)))
    uu = sp.Matrix([[ux * ux, ux * uy, ux * uz], [uy * ux, uy * uy, uy * uz], [uz * ux, uz * uy, uz * uz]])
    R = c * sp.eye(3) + s * K + (1 - c) * uu
    # keep coordinate-axis rotations free of 0*... clutter
    return R.applyfunc(sp.expand)


def rot(axis, angle):
    """Homogeneous rotation by ``angle`` about the unit ``axis`` through the origin.

    Numeric ``angle`` of shape ``(N,)`` gives ``(N, 4, 4)``.
    """
    u = unit_axis(axis)
    if _want_sympy(angle):
        T = sp.eye(4)
        T[:3, :3] = _rodrigues_sym(tuple(_exact(c) for c in u), angle)
        return T
    ang = np.asarray(angle, dtype=float)
    u = np.asarray(u, dtype=float)
    c, s = np.cos(ang), np.sin(ang)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    uu = np.outer(u, u)
    T = np.zeros(ang.shape + (4, 4))
    T[..., :3, :3] = (c[..., None, None] * np.eye(3) + s[..., None, None] * K
                      + (1 - c)[..., None, None] * uu)
    T[..., 3, 3] = 1.0
    return T


def rotx(angle):
    """Homogeneous rotation about x."""
    return rot("x", angle)


def roty(angle):
    """Homogeneous rotation about y."""
    return rot("y", angle)


def rotz(angle):
    """Homogeneous rotation about z."""
    return rot("z", angle)


def trans(x=0, y=0, z=0):
    """Homogeneous translation by (x, y, z); numeric arrays broadcast to ``(N, 4, 4)``."""
    if _want_sympy(x, y, z):
        T = sp.eye(4)
        T[0, 3], T[1, 3], T[2, 3] = _exact(x), _exact(y), _exact(z)
        return T
    x, y, z = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, z)))
    T = np.zeros(x.shape + (4, 4))
    T[..., 0, 0] = T[..., 1, 1] = T[..., 2, 2] = T[..., 3, 3] = 1.0
    T[..., 0, 3], T[..., 1, 3], T[..., 2, 3] = x, y, z
    return T


def transl(axis, distance):
    """Homogeneous translation by ``distance`` along the unit ``axis``."""
    u = unit_axis(axis)
    if _want_sympy(distance):
        return trans(*(_exact(c) * _exact(distance) for c in u))
    d = np.asarray(distance, dtype=float)
    return trans(*(c * d for c in u))


def joint_motion(kind: str, axis, q):
    """The joint's own motion ``exp(D q)``: a rotation about or a translation along ``axis``."""
    if kind == "revolute":
        return rot(axis, q)
    if kind == "prismatic":
        return transl(axis, q)
    raise ValueError(f"joint: unknown joint type {kind!r}; use 'revolute' or 'prismatic'")


def inverse(T):
    """Inverse of a homogeneous transform (uses Rᵀ, not a general inverse)."""
    if isinstance(T, sp.MatrixBase):
        R = T[:3, :3]
        p = T[:3, 3]
        Ti = sp.eye(4)
        Ti[:3, :3] = R.T
        Ti[:3, 3] = -R.T * p
        return Ti
    T = np.asarray(T, dtype=float)
    R = T[..., :3, :3]
    p = T[..., :3, 3]
    Ti = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    Ti[..., :3, :3] = Rt
    Ti[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, p)
    Ti[..., 3, 3] = 1.0
    return Ti
