"""Rigid bodies and their 4×4 pseudo-inertia matrices H (paper, section 1).

``H = ∫ r rᵀ dm`` with ``r = (x, y, z, 1)ᵀ`` in the link's own frame:

* upper-left 3×3 block ``J = ∫ r̄ r̄ᵀ dm`` (second moments about the frame origin),
  related to the inertia tensor about the origin by ``J = tr(I_o)/2 · 1 − I_o``;
* last column and row ``m · c`` (first moments), ``m`` at (4, 4).

Any parameter may be a sympy symbol; numeric bodies are validated (symmetric,
mass > 0, inertia positive semi-definite with the triangle inequalities).

Examples
--------
>>> import sympy as sp
>>> m, l = sp.symbols('m l', positive=True)
>>> slender_rod(m, 2 * l, axis='x').H[0, 0]
l**2*m/3
>>> point_mass(2.0, (1.0, 0.0, 0.0)).H[0, 3]
2.00000000000000
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from .i18n import N_, gettext as _
from .transforms import is_symbolic, unit_axis

__all__ = [
    "Body", "pseudo_inertia", "inertia_from_pseudo", "inertia_about_origin",
    "point_mass", "slender_rod", "thin_tube", "solid_cylinder", "box", "sphere",
    "massless", "validate_pseudo_inertia", "validate_pseudo_inertia_values",
]

_TOL = 1e-9

#: the primitives' labels, in the catalog (a label given by a model file or a URDF's link name is a name)
_PRIMITIVES = (N_("point mass"), N_("slender rod"), N_("thin-walled tube"), N_("solid cylinder"), N_("box"),
               N_("hollow sphere"), N_("sphere"), N_("massless"))


def _vec3(v, field):
    try:
        vals = list(v)
    except TypeError:
        raise TypeError(_("{field}: expected a 3-vector, got {type}").format(field=field, type=type(v).__name__)) from None
    if len(vals) != 3:
        raise ValueError(_("{field}: expected 3 components [x, y, z], got {count}").format(field=field, count=len(vals)))
    return sp.Matrix([sp.sympify(x) for x in vals])


def _inertia3(inertia, field="inertia"):
    """Accept a 3×3 matrix or ``[Ixx, Iyy, Izz, Ixy, Iyz, Ixz]``."""
    if isinstance(inertia, sp.MatrixBase):
        I = inertia
    else:
        try:
            arr = np.asarray(inertia, dtype=object)
        except Exception:  # pragma: no cover - exotic input
            raise TypeError(_("{field}: expected a 3×3 matrix or 6 values").format(field=field)) from None
        if arr.shape == (6,):
            ixx, iyy, izz, ixy, iyz, ixz = arr.tolist()
            I = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        elif arr.shape == (3, 3):
            I = sp.Matrix(arr.tolist())
        else:
            raise ValueError(_("{field}: expected a 3×3 matrix or [Ixx, Iyy, Izz, Ixy, Iyz, Ixz], "
                               "got shape {shape}").format(field=field, shape=arr.shape))
    if I.shape != (3, 3):
        raise ValueError(_("{field}: expected a 3×3 matrix, got shape {shape}").format(field=field, shape=I.shape))
    return I.applyfunc(sp.sympify)


def _check_finite(M, field):
    for x in M:
        if not isinstance(x, sp.Basic):
            x = sp.sympify(x)
        if x.is_number and not x.free_symbols:
            if x in (sp.nan, sp.zoo, sp.oo, -sp.oo) or not sp.Abs(x).is_finite:
                raise ValueError(_("{field}: entries must be finite numbers, got {value}").format(field=field, value=x))
            if not x.is_real:
                raise ValueError(_("{field}: entries must be real numbers, got {value}").format(field=field, value=x))


def inertia_about_origin(mass, com, inertia):
    """Parallel-axis theorem: ``I_o = I_c + m (|c|² 1 − c cᵀ)``."""
    c = _vec3(com, "com")
    Ic = _inertia3(inertia)
    m = sp.sympify(mass)
    return Ic + m * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)


def pseudo_inertia(mass, com=(0, 0, 0), inertia=((0, 0, 0), (0, 0, 0), (0, 0, 0)), *, check=True):
    """Pseudo-inertia H (4×4) from mass, centre of mass and inertia about the centre of mass.

    Parameters
    ----------
    mass : number or sympy expression
    com : 3-vector, centre of mass in the link frame
    inertia : 3×3, or ``[Ixx, Iyy, Izz, Ixy, Iyz, Ixz]``; about the centre of mass, link-frame axes.
        The entries are those of the inertia tensor (as in URDF and Pinocchio): the off-diagonal
        ``Ixy = −∫(x − x̄)(y − ȳ) dm``, the negative of the product of inertia.
    check : validate a numeric body (see :func:`validate_pseudo_inertia`)

    >>> pseudo_inertia(1, (0, 0, 0), [1, 1, 1, 0, 0, 0])[:3, :3]
    Matrix([
    [1/2,   0,   0],
    [  0, 1/2,   0],
    [  0,   0, 1/2]])
    """
    m = sp.sympify(mass)
    _check_finite([m], "mass")
    c = _vec3(com, "com")
    _check_finite(c, "com")
    Io = inertia_about_origin(m, c, inertia)
    J = (Io.trace() / 2) * sp.eye(3) - Io
    H = sp.zeros(4, 4)
    H[:3, :3] = J
    H[:3, 3] = m * c
    H[3, :3] = (m * c).T
    H[3, 3] = m
    H = H.applyfunc(sp.expand)
    if check:
        validate_pseudo_inertia(H)
    return H


def inertia_from_pseudo(H):
    """Inverse of :func:`pseudo_inertia`: ``(mass, com, inertia about com)``."""
    H = sp.Matrix(H)
    if H.shape != (4, 4):
        raise ValueError(_("pseudo_inertia: expected a 4×4 matrix, got shape {shape}").format(shape=H.shape))
    m = H[3, 3]
    if m == 0:
        if any(x != 0 for x in H):
            raise ValueError(_("pseudo_inertia: zero mass with non-zero moments is not a rigid body"))
        return sp.Integer(0), sp.zeros(3, 1), sp.zeros(3, 3)
    c = (H[:3, 3] / m).applyfunc(sp.simplify)
    J = H[:3, :3]
    Io = J.trace() * sp.eye(3) - J
    Ic = (Io - m * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)).applyfunc(sp.simplify)
    return m, c, Ic


def validate_pseudo_inertia(H, *, where: str | None = None):
    """Raise ``ValueError`` unless H is a physically realisable pseudo-inertia.

    Checks, where the entries are numbers: 4×4, finite, symmetric, mass > 0 (or an
    all-zero massless body), inertia about the centre of mass positive semi-definite
    and satisfying the triangle inequalities ``I1 + I2 ≥ I3`` of its principal moments.
    Symbolic entries are checked once they are given values.
    """
    where = _("body") if where is None else where
    H = sp.Matrix(H) if not isinstance(H, sp.MatrixBase) else H
    if H.shape != (4, 4):
        raise ValueError(_("{where}: pseudo-inertia must be 4×4, got shape {shape}").format(where=where, shape=H.shape))
    _check_finite(H, _("{where}: pseudo-inertia").format(where=where))
    if is_symbolic(H):
        # symmetry can be checked exactly even with symbols
        if any(sp.simplify(H[i, j] - H[j, i]) != 0 for i in range(4) for j in range(i + 1, 4)):
            raise ValueError(_("{where}: pseudo-inertia must be symmetric (H = Hᵀ)").format(where=where))
        return
    A = np.array(H.tolist(), dtype=float)
    if not np.all(np.isfinite(A)):      # finite for sympy (arbitrary precision), not as floats
        i, j = np.argwhere(~np.isfinite(A))[0]
        raise ValueError(_("{where}: pseudo-inertia entries must be finite floating-point numbers; "
                           "H[{i},{j}] = {value} overflows").format(where=where, i=i + 1, j=j + 1, value=H[i, j]))
    validate_pseudo_inertia_values(A, where=where)


def validate_pseudo_inertia_values(A, *, where: str | None = None):
    """The numeric part of :func:`validate_pseudo_inertia` for a finite float array (4, 4):
    symmetric, mass, inertia about the centre of mass, triangle inequalities."""
    where = _("body") if where is None else where
    scale = max(1.0, float(np.abs(A).max()))
    asym = np.abs(A - A.T)
    if float(asym.max()) > _TOL * scale:
        i, j = np.unravel_index(np.argmax(asym), A.shape)
        raise ValueError(_("{where}: pseudo-inertia must be symmetric (H = Hᵀ); H[{i},{j}] = {a} but "
                           "H[{j},{i}] = {b}").format(where=where, i=i + 1, j=j + 1, a=f"{A[i, j]:g}",
                                                      b=f"{A[j, i]:g}"))
    m = A[3, 3]
    if m < 0:
        raise ValueError(_("{where}: mass must be > 0, got {mass}").format(where=where, mass=f"{m:g}"))
    if m == 0:
        if np.abs(A).max() > 0:
            raise ValueError(_("{where}: mass must be > 0, got 0 (a massless link must have all-zero "
                               "inertia; give the link a mass)").format(where=where))
        return
    c = A[:3, 3] / m
    J = A[:3, :3]
    Io = np.trace(J) * np.eye(3) - J
    Ic = Io - m * (c @ c * np.eye(3) - np.outer(c, c))
    ev = np.linalg.eigvalsh((Ic + Ic.T) / 2)
    tol = _TOL * max(1.0, abs(float(ev[0])), abs(float(ev[-1])))
    if ev[0] < -tol:
        raise ValueError(_("{where}: inertia about the centre of mass must be positive semi-definite; "
                           "principal moments {moments}").format(where=where, moments=np.round(ev, 12).tolist()))
    if ev[0] + ev[1] < ev[2] - tol:
        raise ValueError(_("{where}: impossible inertia, principal moments {moments} violate the triangle "
                           "inequality I1 + I2 >= I3").format(where=where, moments=np.round(ev, 12).tolist()))


@dataclass(frozen=True, eq=False)
class Body:
    """A rigid body attached to a link frame, stored as its pseudo-inertia ``H``.

    Build one with :meth:`from_inertia`, :meth:`from_pseudo_inertia` or a
    primitive (:func:`point_mass`, :func:`slender_rod`, :func:`thin_tube`,
    :func:`solid_cylinder`, :func:`box`, :func:`sphere`).
    """

    H: sp.Matrix
    label: str = ""
    check: bool = True

    @classmethod
    def from_inertia(cls, mass, com=(0, 0, 0), inertia=(0, 0, 0, 0, 0, 0), *, label="", check=True):
        """Body from mass, centre of mass (link frame) and inertia about the centre of mass."""
        return cls(pseudo_inertia(mass, com, inertia, check=check), label, check)

    @classmethod
    def from_pseudo_inertia(cls, H, *, label="", check=True):
        """Body from an explicit 4×4 pseudo-inertia matrix."""
        if isinstance(H, np.ndarray) and H.shape != (4, 4):
            raise ValueError(_("pseudo_inertia: expected a 4×4 matrix, got shape {shape}").format(shape=H.shape))
        try:
            Hm = sp.Matrix(H)
        except Exception:
            raise TypeError(_("pseudo_inertia: expected a 4×4 matrix of numbers or expressions")) from None
        Hm = Hm.applyfunc(sp.sympify)
        if check:
            validate_pseudo_inertia(Hm)
        return cls(Hm, label, check)

    @property
    def mass(self):
        """m = H[4, 4]."""
        return self.H[3, 3]

    @property
    def com(self):
        """Centre of mass in the link frame."""
        return inertia_from_pseudo(self.H)[1]

    @property
    def inertia(self):
        """Inertia tensor about the centre of mass, link-frame axes."""
        return inertia_from_pseudo(self.H)[2]

    def subs(self, values):
        """The same body with symbols replaced (validated when it becomes numeric)."""
        H = self.H.subs(values)
        if self.check and not is_symbolic(H):
            validate_pseudo_inertia(H, where=self.where())
        return Body(H, self.label, self.check)

    def where(self):
        """The body as an error message names it: its label (a primitive's, in the current
        language) or "body"."""
        if not self.label:
            return _("body")
        return _(self.label) if self.label in _PRIMITIVES else self.label

    def __repr__(self):
        return f"Body(mass={self.mass}, label={self.label!r})"


def _axis_index(axis):
    u = unit_axis(axis)
    if sorted(abs(int(c)) if float(c).is_integer() else 2 for c in u) != [0, 0, 1]:
        raise ValueError(_("axis: primitives are aligned with x, y or z, got {axis}").format(axis=repr(axis)))
    return [abs(c) for c in u].index(1), (1 if sum(u) > 0 else -1)


def _along(axis, origin, length):
    """Centre of a body of ``length`` along ``axis`` whose frame is at its centre/start/end."""
    i, sign = _axis_index(axis)
    c = [0, 0, 0]
    if origin == "center":
        pass
    elif origin == "start":
        c[i] = sign * sp.sympify(length) / 2
    elif origin == "end":
        c[i] = -sign * sp.sympify(length) / 2
    else:
        raise ValueError(_("origin: expected 'center', 'start' or 'end', got {origin}").format(origin=repr(origin)))
    return i, c


def _diag(i, axial, transverse):
    d = [transverse] * 3
    d[i] = axial
    return [d[0], d[1], d[2], 0, 0, 0]


def massless() -> Body:
    """A link without mass (all-zero H): a frame that carries no body."""
    return Body(sp.zeros(4, 4), "massless")


def point_mass(mass, position=(0, 0, 0)) -> Body:
    """Point mass ``m`` at ``position`` (link frame). ``H = m r rᵀ`` with r = (position, 1)."""
    return Body.from_inertia(mass, position, (0, 0, 0, 0, 0, 0), label="point mass")


def slender_rod(mass, length, axis="x", origin="center", offset=(0, 0, 0)) -> Body:
    """Slender rod (no thickness) of ``length`` along ``axis``.

    ``origin``: where the link frame sits on the rod — ``'center'``, ``'start'`` (the
    rod extends along +axis from the frame) or ``'end'``; ``offset`` shifts the rod.
    Inertia about its centre: ``m L²/12`` transverse, 0 axial.
    """
    i, c = _along(axis, origin, length)
    L = sp.sympify(length)
    com = [c[k] + sp.sympify(offset[k]) for k in range(3)]
    return Body.from_inertia(mass, com, _diag(i, 0, mass * L ** 2 / 12), label="slender rod")


def thin_tube(mass, radius, length, axis="z", origin="center", offset=(0, 0, 0)) -> Body:
    """Thin-walled tube of ``radius`` and ``length`` along ``axis``.

    Inertia about its centre: ``m R²`` axial, ``m (R²/2 + L²/12)`` transverse.
    ``origin`` as in :func:`slender_rod`.
    """
    i, c = _along(axis, origin, length)
    R, L = sp.sympify(radius), sp.sympify(length)
    com = [c[k] + sp.sympify(offset[k]) for k in range(3)]
    return Body.from_inertia(mass, com, _diag(i, mass * R ** 2, mass * (R ** 2 / 2 + L ** 2 / 12)),
                             label="thin-walled tube")


def solid_cylinder(mass, radius, length, axis="z", origin="center", offset=(0, 0, 0)) -> Body:
    """Solid cylinder: ``m R²/2`` axial, ``m (3R² + L²)/12`` transverse about its centre."""
    i, c = _along(axis, origin, length)
    R, L = sp.sympify(radius), sp.sympify(length)
    com = [c[k] + sp.sympify(offset[k]) for k in range(3)]
    return Body.from_inertia(mass, com, _diag(i, mass * R ** 2 / 2, mass * (3 * R ** 2 + L ** 2) / 12),
                             label="solid cylinder")


def box(mass, size, center=(0, 0, 0)) -> Body:
    """Rectangular parallelepiped with edge lengths ``size = (sx, sy, sz)`` along the link axes,
    centred at ``center``. ``Ixx = m (sy² + sz²)/12`` etc. about its centre."""
    sx, sy, sz = (sp.sympify(s) for s in _vec3(size, "size"))
    m = sp.sympify(mass)
    return Body.from_inertia(m, center, [m * (sy ** 2 + sz ** 2) / 12, m * (sx ** 2 + sz ** 2) / 12,
                                         m * (sx ** 2 + sy ** 2) / 12, 0, 0, 0], label="box")


def sphere(mass, radius, center=(0, 0, 0), hollow=False) -> Body:
    """Solid sphere (``2/5 m r²``) or thin spherical shell (``hollow=True``: ``2/3 m r²``)."""
    R = sp.sympify(radius)
    k = sp.Rational(2, 3) if hollow else sp.Rational(2, 5)
    I = k * sp.sympify(mass) * R ** 2
    return Body.from_inertia(mass, center, [I, I, I, 0, 0, 0], label="hollow sphere" if hollow else "sphere")
