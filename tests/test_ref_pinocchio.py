"""lelib against Pinocchio on random chains.

Random chains n = 1…7, mixed revolute/prismatic joints, links in standard DH, modified
DH, explicit (arbitrary fixed transforms and arbitrary unit axes) or a mix, with random
physically valid bodies.  The Pinocchio model is built in ``conftest.pinocchio_model``
from the same parameters; everything below compares numbers Pinocchio computed with its
own algorithms (CRBA, RNEA, ABA, Coriolis matrix, Jacobians) with lelib's traces.
"""
from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")   # the peer; installed by the test extra

import lelib
from lelib.notation import pairs

CONVENTIONS = ["dh", "mdh", "explicit", "mixed"]
N_CONFIGS = 4


def _configs(rng, n, N=N_CONFIGS):
    return rng.uniform(-2, 2, (N, n)), rng.uniform(-2, 2, (N, n)), rng.uniform(-3, 3, (N, n))


def _pin_all(pm, q, v, a):
    """Pinocchio's M, C, g, nle, rnea for each configuration (Pinocchio is not batched)."""
    pd = pm.createData()
    out = {k: [] for k in ("M", "C", "g", "nle", "tau", "aba")}
    for qi, vi, ai in zip(q, v, a):
        Mp = pin.crba(pm, pd, qi).copy()
        out["M"].append(np.triu(Mp) + np.triu(Mp, 1).T)       # CRBA fills the upper half
        out["C"].append(pin.computeCoriolisMatrix(pm, pd, qi, vi).copy())
        out["g"].append(pin.computeGeneralizedGravity(pm, pd, qi).copy())
        out["nle"].append(pin.nonLinearEffects(pm, pd, qi, vi).copy())
        out["tau"].append(pin.rnea(pm, pd, qi, vi, ai).copy())
    return {k: np.array(v) for k, v in out.items() if v}


@pytest.mark.parametrize("conv", CONVENTIONS)
@pytest.mark.parametrize("n", range(1, 8))
def test_dynamics_match_pinocchio(n, conv, rng, chain, to_pinocchio, rel):
    model, spec = chain(rng, n, conv)
    q, v, a = _configs(rng, n)
    ref = _pin_all(to_pinocchio(spec), q, v, a)

    rel(lelib.M(model, q), ref["M"])
    # Pinocchio's C is the Christoffel-consistent one, as lelib's: the matrices agree
    C = lelib.C(model, q, v)
    rel(C, ref["C"])
    rel(np.einsum("nij,nj->ni", C, v), ref["nle"] - ref["g"])
    # the paper's form of the velocity terms, S {q̇²} + 2 K {q̇_l q̇_t}, built here from S, K
    pr = np.array(pairs(n), int).reshape(-1, 2) - 1
    vv = v[:, pr[:, 0]] * v[:, pr[:, 1]]
    SK = (np.einsum("nij,nj->ni", lelib.S(model, q), v ** 2)
          + 2 * np.einsum("nih,nh->ni", lelib.K(model, q), vv))
    rel(SK, ref["nle"] - ref["g"])
    rel(lelib.velocity_terms(model, q, v), ref["nle"] - ref["g"])
    # Pinocchio's g(q) is the torque that holds the arm against gravity: −Q_G
    rel(lelib.Q_G(model, q), -ref["g"])
    rel(lelib.Q_D(model, q, v, a), ref["tau"])


@pytest.mark.parametrize("conv", CONVENTIONS)
def test_chain_with_massless_links(conv, rng, chain, to_pinocchio, rel):
    """Massless intermediate links (frames that carry nothing) change nothing in the method."""
    model, spec = chain(rng, 5, conv, massless=(2, 4))
    q, v, a = _configs(rng, 5)
    ref = _pin_all(to_pinocchio(spec), q, v, a)
    rel(lelib.M(model, q), ref["M"])
    rel(lelib.C(model, q, v), ref["C"])
    rel(lelib.Q_D(model, q, v, a), ref["tau"])


def _pin_link_parts(pm, q):
    """Per-link inertia ``J_kᵀ I_k J_k`` and gravity ``m_k gᵀ ∂c_k/∂q`` from Pinocchio."""
    pd = pm.createData()
    n = pm.nv
    Mk = np.zeros((len(q), n, n, n))
    Gk = np.zeros((len(q), n, n))
    g = pm.gravity.linear
    for s, qi in enumerate(q):
        pin.computeJointJacobians(pm, pd, qi)
        pin.updateFramePlacements(pm, pd)
        for k in range(1, n + 1):
            J = pin.getJointJacobian(pm, pd, k, pin.LOCAL)       # body twist of joint frame k
            I = pm.inertias[k]
            Mk[s, k - 1] = J.T @ I.matrix() @ J
            R = pd.oMi[k].rotation
            dc = R @ (J[:3] - pin.skew(I.lever) @ J[3:])        # ∂(centre of mass)/∂q in world
            Gk[s, k - 1] = I.mass * g @ dc
    return Mk, Gk


@pytest.mark.parametrize("conv", CONVENTIONS)
@pytest.mark.parametrize("n", [3, 6])
def test_per_link_parts_match_pinocchio(n, conv, rng, chain, to_pinocchio, rel):
    """[m_kij] = J_kᵀ I_k J_k and link k's gravity share, each link separately."""
    model, spec = chain(rng, n, conv)
    q, _, _ = _configs(rng, n, 3)
    Mk, Gk = _pin_link_parts(to_pinocchio(spec), q)
    rel(lelib.M_links(model, q), Mk)
    rel(lelib.Q_G_links(model, q), Gk)


def test_per_link_S_K_match_christoffel_of_pinocchio_link_inertia(rng, chain, to_pinocchio, rel):
    """Each link is a mechanical system of its own, so its [s_kij], [k_kih] are the
    Christoffel symbols of its [m_kij]: built here from finite differences of Pinocchio's
    per-link inertia J_kᵀ I_k J_k."""
    n = 4
    model, spec = chain(rng, n, "mixed")
    pm = to_pinocchio(spec)
    q0 = rng.uniform(-2, 2, n)
    h = 1e-3
    # dM[l] = ∂M_k/∂q_l by the 4th-order central stencil
    steps = np.array([2, 1, -1, -2])
    w = np.array([-1, 8, -8, 1]) / (12 * h)
    Q = q0 + h * steps[None, :, None] * np.eye(n)[:, None, :]          # (l, stencil, n)
    Mk, _ = _pin_link_parts(pm, Q.reshape(-1, n))
    dM = np.einsum("s,lskij->lkij", w, Mk.reshape(n, 4, n, n, n))      # (l, k, i, j)
    # Γ_kijl = ½(∂M_k,ij/∂q_l + ∂M_k,il/∂q_j − ∂M_k,jl/∂q_i)
    d = np.transpose(dM, (1, 2, 3, 0))                                 # (k, i, j, l)
    G = 0.5 * (d + np.transpose(d, (0, 1, 3, 2)) - np.transpose(d, (0, 3, 1, 2)))
    pr = np.array(pairs(n)) - 1
    S_ref = np.stack([G[:, :, j, j] for j in range(n)], -1)
    K_ref = np.stack([G[:, :, l, t] for l, t in pr], -1)
    rel(lelib.S_links(model, q0), S_ref, rtol=1e-7)
    rel(lelib.K_links(model, q0), K_ref, rtol=1e-7)


@pytest.mark.parametrize("conv", CONVENTIONS)
def test_per_link_parts_sum_to_totals(conv, rng, chain, rel):
    n = 5
    model, _ = chain(rng, n, conv)
    q, v, a = _configs(rng, n)
    terms = lelib.dynamics.dynamics_terms(model, q, per_link=True)
    rel(lelib.M_links(model, q).sum(1), lelib.M(model, q), 1e-12)
    rel(lelib.S_links(model, q).sum(1), lelib.S(model, q), 1e-12)
    rel(lelib.K_links(model, q).sum(1), lelib.K(model, q), 1e-12)
    rel(lelib.Q_G_links(model, q).sum(1), lelib.Q_G(model, q), 1e-12)
    for key in ("M", "S", "K", "QG"):
        rel(getattr(terms, key + "_links").sum(1), getattr(terms, key), 1e-12)
    # structural zeros (section 2): m_kij = 0 for i > k or j > k, k_kih = 0 for l, t > k
    ar = np.arange(n)
    Ml, Kl = lelib.M_links(model, q), lelib.K_links(model, q)
    outside = (ar[None, :, None] > ar[:, None, None]) | (ar[None, None, :] > ar[:, None, None])
    assert np.all(Ml[:, outside] == 0.0)
    pr = np.array(pairs(n)) - 1
    for k in range(n):
        assert np.all(Kl[:, k, :, pr[:, 1] > k] == 0.0)
        assert np.all(Kl[:, k, k + 1:, :] == 0.0)
    ks = lelib.kinetostatics(model, q, v, a)
    assert np.abs(ks.balance()).max() <= 1e-12 * np.abs(ks.QD).max()
    for key in ("QD", "QM", "QS", "QK", "QG"):
        rel(ks.links[key].sum(1), getattr(ks, key), 1e-12)
    rel(ks.QD, lelib.Q_D(model, q, v, a), 1e-12)


def test_batch_equals_per_configuration(rng, chain, rel):
    """A batch (N, n) gives exactly the stack of the single-configuration results."""
    n = 6
    model, _ = chain(rng, n, "mixed")
    q, v, a = _configs(rng, n, 7)
    loads = [lelib.Load(link=4, force=(1.0, -2.0, 0.5), moment=(0.1, 0.0, -0.3),
                        point=(0.1, 0.2, -0.1))]
    batched = {
        "M": lelib.M(model, q), "S": lelib.S(model, q), "K": lelib.K(model, q),
        "QG": lelib.Q_G(model, q), "C": lelib.C(model, q, v), "QD": lelib.Q_D(model, q, v, a, loads),
        "QF": lelib.Q_F(model, q, loads), "M_links": lelib.M_links(model, q),
        "K_links": lelib.K_links(model, q), "A": lelib.kinematics.frames(model, q),
        "T": lelib.kinetic_energy(model, q, v),
    }
    for s in range(len(q)):
        single = {
            "M": lelib.M(model, q[s]), "S": lelib.S(model, q[s]), "K": lelib.K(model, q[s]),
            "QG": lelib.Q_G(model, q[s]), "C": lelib.C(model, q[s], v[s]),
            "QD": lelib.Q_D(model, q[s], v[s], a[s], loads), "QF": lelib.Q_F(model, q[s], loads),
            "M_links": lelib.M_links(model, q[s]), "K_links": lelib.K_links(model, q[s]),
            "A": lelib.kinematics.frames(model, q[s]), "T": lelib.kinetic_energy(model, q[s], v[s]),
        }
        for key, val in single.items():
            assert np.shape(val) == batched[key].shape[1:], key
            np.testing.assert_allclose(batched[key][s], val, rtol=1e-13, atol=1e-13, err_msg=key)


def test_large_batch_is_chunked_consistently(rng, chain, rel, monkeypatch):
    """Chunked evaluation (bounded memory) gives the same numbers as one chunk."""
    model, _ = chain(rng, 4, "mixed")
    q = rng.uniform(-2, 2, (50, 4))
    whole = lelib.dynamics.dynamics_terms(model, q, per_link=True)
    monkeypatch.setattr(lelib._numeric, "CHUNK_BYTES", 1)     # one configuration per chunk
    chunked = lelib.dynamics.dynamics_terms(model, q, per_link=True)
    for key, val in whole.arrays().items():
        np.testing.assert_allclose(getattr(chunked, key), val, rtol=1e-13, atol=1e-13, err_msg=key)


def _pin_fext(pm, q, spec, loads):
    """External wrenches in Pinocchio's convention: one Force per joint, in its local frame."""
    pd = pm.createData()
    pin.forwardKinematics(pm, pd, q)
    fext = [pin.Force.Zero() for _ in range(pm.njoints)]
    for ld in loads:
        k = ld.link
        R = pd.oMi[k].rotation
        F = spec["links"][k - 1]["after"]            # lelib's link frame inside joint frame k
        f, tau = np.array(ld.force, float), np.array(ld.moment, float)
        if ld.frame == "link":                       # link-frame vectors → joint frame
            f, tau = F[:3, :3] @ f, F[:3, :3] @ tau
        else:                                        # world vectors → joint frame
            f, tau = R.T @ f, R.T @ tau
        r = F[:3, :3] @ np.array(ld.point, float) + F[:3, 3]
        fext[k] = fext[k] + pin.Force(f, np.cross(r, f) + tau)
    return fext


@pytest.mark.parametrize("conv", CONVENTIONS)
def test_external_loads_match_pinocchio_rnea(conv, rng, chain, to_pinocchio, rel):
    n = 5
    model, spec = chain(rng, n, conv)
    pm = to_pinocchio(spec)
    pd = pm.createData()
    loads = [
        lelib.Load(link=5, force=tuple(rng.uniform(-5, 5, 3)), point=tuple(rng.uniform(-.3, .3, 3))),
        lelib.Load(link=3, force=tuple(rng.uniform(-5, 5, 3)), moment=tuple(rng.uniform(-1, 1, 3)),
                   point=tuple(rng.uniform(-.3, .3, 3)), frame="link"),
        lelib.Load(link=3, moment=tuple(rng.uniform(-1, 1, 3)), frame="world"),
    ]
    q, v, a = _configs(rng, n)
    QD = lelib.Q_D(model, q, v, a, loads)
    for s in range(len(q)):
        tau = pin.rnea(pm, pd, q[s], v[s], a[s], _pin_fext(pm, q[s], spec, loads))
        rel(QD[s], tau)
    # the load part alone: Q_F = rnea(no load) − rnea(load)
    QF = lelib.Q_F(model, q, loads)
    for s in range(len(q)):
        t0 = pin.rnea(pm, pd, q[s], v[s], a[s])
        t1 = pin.rnea(pm, pd, q[s], v[s], a[s], _pin_fext(pm, q[s], spec, loads))
        rel(QF[s], t0 - t1)


@pytest.mark.parametrize("conv", CONVENTIONS)
def test_forward_dynamics_match_pinocchio_aba(conv, rng, chain, to_pinocchio, rel):
    n = 6
    model, spec = chain(rng, n, conv)
    pm = to_pinocchio(spec)
    pd = pm.createData()
    q, v, tau = _configs(rng, n)
    qdd = lelib.forward_dynamics(model, q, v, tau)
    for s in range(len(q)):
        rel(qdd[s], pin.aba(pm, pd, q[s], v[s], tau[s]), 1e-8)
