"""The same robot in other libraries: a lelib model as a Pinocchio model.

Only the model's numbers cross over (fixed transforms, joint axes, pseudo-inertias,
gravity); Pinocchio then computes everything with its own recursive algorithms (RNEA,
CRBA, ABA), which makes it an independent check of the Lagrange–Euler traces.

lelib writes ``A_(i-1),i = B_i · exp(D_i q_i) · F_i`` and puts body i in the frame after
``F_i``; Pinocchio writes ``oMi = oMparent · placement_i · motion_i(q_i)`` and puts the body
in joint i's frame (right after the motion).  So joint i's placement is ``F_(i-1) · B_i``
(with ``F_0 = 1``) and body i sits in joint frame i at ``F_i``.

>>> import lelib
>>> pm = to_pinocchio(lelib.load_model('puma560'))        # doctest: +SKIP
>>> pm.nq                                                  # doctest: +SKIP
6
"""
from __future__ import annotations

import numpy as np
import sympy as sp

__all__ = ["model_spec", "pinocchio_from_spec", "pinocchio_inertia", "to_pinocchio"]


def model_spec(model):
    """A numeric model's parameters as plain arrays: ``{'links': [...], 'gravity': (3,)}``,
    each link ``{kind, axis, before, after, H}``."""
    if not model.is_numeric:
        raise ValueError(f"model {model.name!r} has symbolic parameters; use model.numeric(...) first")
    f = lambda M: np.array(sp.Matrix(M).evalf().tolist(), dtype=float)
    links = [dict(kind=L.kind, axis=np.array(L.joint.axis, float), before=f(L.before),
                  after=f(L.after), body=None, H=f(L.body.H)) for L in model.links]
    return dict(links=links, gravity=np.array([float(x) for x in model.gravity]))


def pinocchio_inertia(H):
    """Pinocchio spatial inertia from ``H = ∫ r rᵀ dm``: m = H₄₄, m c = H[:3, 3],
    ``I_o = tr(J) 1 − J`` with J the upper 3×3 block."""
    import pinocchio as pin

    H = np.asarray(H, float)
    m = H[3, 3]
    J = H[:3, :3]
    I_o = np.trace(J) * np.eye(3) - J
    if m == 0:
        # a massless body with a rotational inertia (the published PUMA link 1)
        return pin.Inertia(0.0, np.zeros(3), I_o)
    c = H[:3, 3] / m
    return pin.Inertia(m, c, I_o - m * (c @ c * np.eye(3) - np.outer(c, c)))


def pinocchio_from_spec(spec):
    """A ``pinocchio.Model`` of the chain described by ``spec`` (see :func:`model_spec`).

    A link may give its body as ``H`` (pseudo-inertia) or as ``body = (m, c, I_c)``
    (``None``: massless).
    """
    import pinocchio as pin

    pm = pin.Model()
    parent = 0
    F_prev = np.eye(4)
    for i, L in enumerate(spec["links"]):
        u = np.asarray(L["axis"], float)
        jm = (pin.JointModelRevoluteUnaligned(u) if L["kind"] == "revolute"
              else pin.JointModelPrismaticUnaligned(u))
        P = F_prev @ L["before"]
        parent = pm.addJoint(parent, jm, pin.SE3(P[:3, :3], P[:3, 3]), f"j{i + 1}")
        F = L["after"]
        if L.get("H") is not None:
            inertia = pinocchio_inertia(L["H"])
        elif L.get("body") is None:
            inertia = pin.Inertia.Zero()
        else:
            m, c, Ic = L["body"]
            inertia = pin.Inertia(m, np.asarray(c, float), np.asarray(Ic, float))
        pm.appendBodyToJoint(parent, pin.SE3(F[:3, :3], F[:3, 3]).act(inertia), pin.SE3.Identity())
        F_prev = F
    pm.gravity = pin.Motion(np.asarray(spec["gravity"], float), np.zeros(3))
    return pm


def to_pinocchio(model):
    """A ``pinocchio.Model`` with the kinematics, inertias and gravity of a numeric lelib model."""
    return pinocchio_from_spec(model_spec(model))
