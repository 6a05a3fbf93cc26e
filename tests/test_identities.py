"""Physical identities the dynamics must satisfy, on random chains and on the paper's arm,
and the forward dynamics / RK4 simulation.

* M symmetric positive definite;
* Ṁ − 2C skew-symmetric (Ṁ from finite differences along q̇, or by sympy.diff);
* the Christoffel symbols are those of M's derivatives (finite differences);
* with Q_D = 0 and no gravity the RK4 simulation keeps the kinetic energy within 1e-8
  relative over 1 s at dt = 1e-3 (and T + V with gravity);
* forward(inverse(q̈)) = q̈; RK4 against an analytic motion and against SciPy's DOP853.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.bodies import point_mass
from lelib.model import Link, Model
from lelib.models import load_model

CONVENTIONS = ["dh", "mdh", "explicit", "mixed"]


@pytest.mark.parametrize("conv", CONVENTIONS)
@pytest.mark.parametrize("n", range(1, 8))
def test_M_symmetric_positive_definite(n, conv, rng, chain):
    model, _ = chain(rng, n, conv)
    q = rng.uniform(-3, 3, (20, n))
    M = lelib.M(model, q)
    assert np.array_equal(M, np.swapaxes(M, 1, 2))
    ev = np.linalg.eigvalsh(M)
    assert np.all(ev[:, 0] > 1e-10 * ev[:, -1])


def _fd_along(f, q, direction, h=1e-4):
    """d/dε f(q + ε·direction) at ε = 0, 4th-order central difference (batched)."""
    pts = [q + s * h * direction for s in (2, 1, -1, -2)]
    return (-f(pts[0]) + 8 * f(pts[1]) - 8 * f(pts[2]) + f(pts[3])) / (12 * h)


@pytest.mark.parametrize("conv", CONVENTIONS)
@pytest.mark.parametrize("n", [2, 4, 7])
def test_Mdot_minus_2C_is_skew(n, conv, rng, chain, rel):
    model, _ = chain(rng, n, conv)
    q, qd = rng.uniform(-2, 2, (5, n)), rng.uniform(-2, 2, (5, n))
    Mdot = _fd_along(lambda x: lelib.M(model, x), q, qd)      # Ṁ = dM/dt along q̇
    C = lelib.C(model, q, qd)
    N = Mdot - 2 * C
    # the difference quotient's rounding is ~1e-12 |M| |q̇|; Ṁ itself may be that small
    tol = 1e-8 * np.abs(lelib.M(model, q)).max() * np.abs(qd).max()
    rel(N + np.swapaxes(N, 1, 2), np.zeros_like(N), rtol=0, atol=tol)
    # equivalently Ṁ = C + Cᵀ
    rel(C + np.swapaxes(C, 1, 2), Mdot, rtol=1e-8, atol=tol)


def test_Mdot_minus_2C_is_skew_symbolically():
    arm = load_model("paper-3dof")
    qd = sp.symbols("qd1:4", real=True)
    M = lelib.M(arm)
    Mdot = sum((M.diff(qi) * v for qi, v in zip(arm.q, qd)), sp.zeros(3, 3))
    N = Mdot - 2 * lelib.C(arm, qd=qd)
    assert sp.simplify(N + N.T) == sp.zeros(3, 3)


@pytest.mark.parametrize("conv", CONVENTIONS)
def test_christoffel_symbols_from_derivatives_of_M(conv, rng, chain, rel):
    """Γ_ijl = ½(∂M_ij/∂q_l + ∂M_il/∂q_j − ∂M_jl/∂q_i), so S_ij = Γ_ijj and K_ih = Γ_ilt."""
    n = 5
    model, _ = chain(rng, n, conv)
    q = rng.uniform(-2, 2, n)
    dM = np.stack([_fd_along(lambda x: lelib.M(model, x), q, e) for e in np.eye(n)], -1)  # (i,j,l)
    G = 0.5 * (dM + np.transpose(dM, (0, 2, 1)) - np.transpose(dM, (2, 0, 1)))
    rel(lelib.christoffel_symbols(model, q), G, rtol=1e-8)
    rel(lelib.S(model, q), np.einsum("ijj->ij", G), rtol=1e-8)
    pr = np.array(lelib.pairs(n)) - 1
    rel(lelib.K(model, q), G[:, pr[:, 0], pr[:, 1]], rtol=1e-8)


def test_gravity_is_minus_the_gradient_of_potential_energy(rng, chain, rel):
    model, _ = chain(rng, 6, "mixed")
    q = rng.uniform(-2, 2, (3, 6))
    grad = np.stack([_fd_along(lambda x: lelib.potential_energy(model, x), q, e)
                     for e in np.eye(6)], -1)
    rel(lelib.Q_G(model, q), -grad, rtol=1e-8)


# ---------------------------------------------------------------------------------------
# forward dynamics and simulation
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("conv", CONVENTIONS)
def test_forward_inverts_inverse_dynamics(conv, rng, chain, rel):
    n = 6
    model, _ = chain(rng, n, conv)
    q, qd, qdd = (rng.uniform(-2, 2, (8, n)) for _ in range(3))
    loads = [lelib.Load(link=n, force=(0.5, -1.0, 2.0), point=(0.1, 0.0, 0.05))]
    QD = lelib.Q_D(model, q, qd, qdd, loads)
    rel(lelib.forward_dynamics(model, q, qd, QD, loads), qdd, rtol=1e-9)
    # one configuration at a time gives the same
    for s in range(3):
        rel(lelib.forward_dynamics(model, q[s], qd[s], QD[s], loads), qdd[s], rtol=1e-9)
    # and the free motion (no drives) is M⁻¹ (Q_G − C q̇)
    free = np.linalg.solve(lelib.M(model, q),
                           (lelib.Q_G(model, q) + lelib.Q_F(model, q, loads)
                           - np.einsum("nij,nj->ni", lelib.C(model, q, qd), qd))[..., None])[..., 0]
    rel(lelib.forward_dynamics(model, q, qd, loads=loads), free, rtol=1e-9)


def _energy_model(rng, chain, gravity):
    model, _ = chain(rng, 4, "mixed", gravity=gravity)
    return model


def test_rk4_conserves_kinetic_energy_without_drives_and_gravity(rng, chain):
    """Issue 2: Q_D = 0 and no gravity: T stays within 1e-8 relative over 1 s at dt = 1e-3."""
    model = _energy_model(rng, chain, (0.0, 0.0, 0.0))
    B = 3
    q0, qd0 = rng.uniform(-1, 1, (B, 4)), rng.uniform(-1, 1, (B, 4))
    res = lelib.simulate(model, q0, qd0, t_end=1.0, dt=1e-3)
    assert res.t.shape == (1001,) and res.q.shape == (1001, B, 4)
    T = lelib.kinetic_energy(model, res.q.reshape(-1, 4), res.qd.reshape(-1, 4)).reshape(1001, B)
    drift = np.abs(T - T[0]).max(0) / T[0]
    assert np.all(drift < 1e-8), drift
    # the motion is not trivial: the joints really moved
    assert np.abs(res.q[-1] - res.q[0]).max() > 0.3


def test_rk4_conserves_total_energy_with_gravity(rng, chain):
    model = _energy_model(rng, chain, (0.0, 0.0, -9.81))
    q0, qd0 = rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 4)
    res = lelib.simulate(model, q0, qd0, t_end=1.0, dt=1e-3)
    E = lelib.kinetic_energy(model, res.q, res.qd) + lelib.potential_energy(model, res.q)
    scale = np.abs(lelib.potential_energy(model, res.q)).max() + np.abs(E).max()
    assert np.abs(E - E[0]).max() < 1e-8 * scale


def test_power_balance_with_drives(rng, chain):
    """dE/dt = Q_D · q̇: the work of the drives is the change of T + V (trapezoid in time)."""
    model = _energy_model(rng, chain, (0.0, 0.0, -9.81))
    drive = lambda t, q, qd: np.array([np.sin(3 * t), 0.5, -0.2 * qd[2], np.cos(t)])
    res = lelib.simulate(model, np.zeros(4), np.zeros(4), t_end=0.5, dt=5e-4, drive=drive)
    E = lelib.kinetic_energy(model, res.q, res.qd) + lelib.potential_energy(model, res.q)
    P = np.einsum("ti,ti->t", np.array([drive(t, q, v) for t, q, v in zip(res.t, res.q, res.qd)]),
                  res.qd)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(res.t))])
    assert np.abs((E - E[0]) - work).max() < 1e-5 * (np.abs(work).max() + 1e-3)


def test_rk4_exact_for_constant_acceleration():
    """A point mass on a prismatic joint under gravity and a constant drive:
    q = q0 + v0 t + ½ a t², which RK4 integrates exactly."""
    m = 2.0
    model = Model([Link.explicit("prismatic", (0.6, 0.0, 0.8), body=point_mass(m))],
                  gravity=(0, 0, -9.81))
    F = 3.0
    a = (F - m * 9.81 * 0.8) / m
    res = lelib.simulate(model, [0.1], [0.4], t_end=0.7, dt=0.03, drive=[F])   # 0.7/0.03 not integer
    assert res.t[-1] == 0.7 and np.all(np.diff(res.t) > 0)
    np.testing.assert_allclose(res.q[:, 0], 0.1 + 0.4 * res.t + 0.5 * a * res.t ** 2, atol=1e-12)
    np.testing.assert_allclose(res.qd[:, 0], 0.4 + a * res.t, atol=1e-12)
    np.testing.assert_allclose(res.qdd[:, 0], a, atol=1e-12)


def test_rk4_against_scipy_dop853():
    """The same equation of motion integrated by SciPy's adaptive DOP853 at tight tolerance."""
    from scipy.integrate import solve_ivp

    model = load_model("planar-2r", numeric=True)
    drive = lambda t, q, qd: np.array([2.0 * np.cos(2 * t), -0.5])

    def rhs(t, x):
        q, qd = x[:2], x[2:]
        return np.concatenate([qd, lelib.forward_dynamics(model, q, qd, drive(t, q, qd))])

    q0, qd0 = np.array([0.3, -0.5]), np.array([0.0, 1.0])
    ref = solve_ivp(rhs, (0, 1.0), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-12,
                    atol=1e-12, dense_output=True)
    res = lelib.simulate(model, q0, qd0, t_end=1.0, dt=1e-3, drive=drive)
    X = ref.sol(res.t).T
    np.testing.assert_allclose(res.q, X[:, :2], atol=1e-9)
    np.testing.assert_allclose(res.qd, X[:, 2:], atol=1e-8)
    # 4th order: halving dt divides the error by ~16
    e1 = np.abs(lelib.simulate(model, q0, qd0, 1.0, 0.04, drive).q[-1] - X[-1, :2]).max()
    e2 = np.abs(lelib.simulate(model, q0, qd0, 1.0, 0.02, drive).q[-1] - X[-1, :2]).max()
    assert 10 < e1 / e2 < 24


def test_simulate_batch_equals_single_runs(rng, chain):
    model, _ = chain(rng, 3, "mixed")
    q0, qd0 = rng.uniform(-1, 1, (4, 3)), rng.uniform(-1, 1, (4, 3))
    tau = rng.uniform(-1, 1, (4, 3))
    batch = lelib.simulate(model, q0, qd0, 0.05, 1e-2, drive=tau)
    # a callable drive returning (B, n) for the batch
    batch2 = lelib.simulate(model, q0, qd0, 0.05, 1e-2, drive=lambda t, q, qd: tau)
    for s in range(4):
        one = lelib.simulate(model, q0[s], qd0[s], 0.05, 1e-2, drive=tau[s])
        assert one.q.shape == (6, 3)
        for field in ("q", "qd", "qdd"):
            np.testing.assert_allclose(getattr(batch, field)[:, s], getattr(one, field), atol=1e-13)
            np.testing.assert_allclose(getattr(batch2, field)[:, s], getattr(one, field), atol=1e-13)
    # qdd is the forward dynamics at the stored states
    np.testing.assert_allclose(batch.qdd[3], lelib.forward_dynamics(model, batch.q[3], batch.qd[3], tau),
                               atol=1e-12)


def test_simulate_with_loads_equals_the_loads_as_drives(rng, chain):
    """A constant external load acts as the configuration-dependent drive Q_F(q)."""
    model, _ = chain(rng, 3, "mixed")
    loads = [lelib.Load(link=3, force=(0.0, 2.0, -1.0), point=(0.1, 0.0, 0.0), frame="link")]
    q0, qd0 = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    a = lelib.simulate(model, q0, qd0, 0.1, 1e-2, loads=loads)
    b = lelib.simulate(model, q0, qd0, 0.1, 1e-2, drive=lambda t, q, qd: lelib.Q_F(model, q, loads))
    c = lelib.simulate(model, q0, qd0, 0.1, 1e-2)
    np.testing.assert_allclose(a.q, b.q, atol=1e-13)
    assert np.abs(a.q[-1] - c.q[-1]).max() > 1e-4            # the load really acts
