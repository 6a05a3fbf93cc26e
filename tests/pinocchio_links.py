"""Per-link parts of M, S and K — and the drive forces' split (7) — from Pinocchio reading a
URDF itself: values lelib did not compute, for the tests of real arms.

Link k's share of the inertia matrix is ``M^k = J_kᵀ I_k J_k`` with Pinocchio's joint
Jacobian of body k in its own frame (``pin.LOCAL``) and its spatial inertia; the per-link
Christoffel symbols ``Γ^k_ijl = ½(∂M^k_ij/∂q_l + ∂M^k_il/∂q_j − ∂M^k_jl/∂q_i)`` by central
differences of ``M^k`` give ``s_kij = Γ^k_ijj`` and ``k_kih = Γ^k_ilt`` (h = (l, t)) — the
Lagrange equation of link k alone, which is what each trace of (3)–(4) is.  The centrifugal
and Coriolis parts of the whole arm come from Pinocchio's Coriolis matrix, which is linear in
q̇: ``S_ij = (C(q, e_j) e_j)_i``.
"""
from __future__ import annotations

from itertools import combinations

import numpy as np
import pinocchio as pin


def pin_model(path, model=None, gravity=(0.0, 0.0, -9.81)):
    """Pinocchio's model of the URDF at ``path``; with a lelib ``model`` read from it with a
    ``tip``, the joints off lelib's chain are locked at 0 (as lelib's reader does)."""
    pm = pin.buildModelFromUrdf(str(path))
    if model is not None:
        chain = [pm.frames[pm.getFrameId(L.name)].parentJoint for L in model.links]
        lock = [j for j in range(1, pm.njoints) if j not in chain]
        if lock:
            pm = pin.buildReducedModel(pm, lock, pin.neutral(pm))
    assert pm.nq == pm.nv, "revolute/prismatic joints only"
    pm.gravity = pin.Motion(np.array(gravity, float), np.zeros(3))
    return pm


def link_inertias(pm, q):
    """``M^k`` per body: (n_links, n, n) at one configuration."""
    d = pm.createData()
    pin.computeJointJacobians(pm, d, q)
    out = []
    for j in range(1, pm.njoints):
        J = pin.getJointJacobian(pm, d, j, pin.LOCAL)
        out.append(J.T @ pm.inertias[j].matrix() @ J)
    return np.array(out)


def link_parts(pm, q, h=1e-6):
    """``(M^k, S^k, K^k)`` per link at one configuration: (n, n, n), (n, n, n), (n, n, C(n,2))."""
    n = pm.nv
    q = np.asarray(q, float)
    dM = []
    for l in range(n):
        e = np.zeros(n)
        e[l] = h
        dM.append((link_inertias(pm, q + e) - link_inertias(pm, q - e)) / (2 * h))
    dM = np.array(dM)                                 # [l, k, i, j] = ∂M^k_ij/∂q_l
    G = 0.5 * (np.einsum("lkij->kijl", dM) + np.einsum("jkil->kijl", dM) - np.einsum("ikjl->kijl", dM))
    pr = list(combinations(range(n), 2))
    S = np.einsum("kijj->kij", G)
    K = np.stack([G[:, :, l, t] for l, t in pr], axis=-1)
    return link_inertias(pm, q), S, K


def effects(pm, q, qd, qdd):
    """The split (7) of the drive forces at configurations (N, n): ``{QM, QS, QK, QG, QD}``,
    each (N, n), from CRBA, the Coriolis matrix, the generalized gravity and RNEA."""
    d = pm.createData()
    out = {k: [] for k in ("QM", "QS", "QK", "QG", "QD")}
    n = pm.nv
    for a, v, w in zip(np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd)):
        Mq = pin.crba(pm, d, a)
        Mq = np.triu(Mq) + np.triu(Mq, 1).T
        S = np.array([pin.computeCoriolisMatrix(pm, d, a, np.eye(n)[j])[:, j] for j in range(n)]).T
        QS = S @ v ** 2
        out["QM"].append(Mq @ w)
        out["QS"].append(QS)
        out["QK"].append(pin.computeCoriolisMatrix(pm, d, a, v) @ v - QS)
        out["QG"].append(-pin.computeGeneralizedGravity(pm, d, a))
        out["QD"].append(pin.rnea(pm, d, a, v, w))
    return {k: np.array(v) for k, v in out.items()}


def M(pm, q):
    """Pinocchio's inertia matrix at one configuration (CRBA, both halves)."""
    d = pm.createData()
    Mq = pin.crba(pm, d, np.asarray(q, float))
    return np.triu(Mq) + np.triu(Mq, 1).T


def link_drive_forces(pm, q, qd, qdd):
    """Each body's part of the drive forces (the per-link balance (7)): (n_links, n) at one
    state — body k's own spatial force ``f_k = I_k a_k + v_k ×* I_k v_k`` (gravity in ``a``,
    from RNEA) projected on its joint Jacobian, ``Q_D,i^k = J_k,iᵀ f_k``."""
    d = pm.createData()
    q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
    pin.rnea(pm, d, q, qd, qdd)
    pin.computeJointJacobians(pm, d, q)
    out = []
    for j in range(1, pm.njoints):
        f = d.f[j].vector.copy()               # the force through joint j: body j and all beyond
        for c in range(j + 1, pm.njoints):
            if pm.parents[c] == j:
                f -= d.liMi[c].act(d.f[c]).vector
        out.append(pin.getJointJacobian(pm, d, j, pin.LOCAL).T @ f)
    return np.array(out)
