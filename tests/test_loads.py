"""External loads Q_F: virtual work against finite differences of the loaded point and frame."""
import numpy as np
import pytest
import sympy as sp

import lelib


def _fd_jacobians(model, q, k, point, h=1e-6):
    """Finite-difference point-velocity and angular-velocity Jacobians of link k (1-based)."""
    n = model.n
    Jv, Jw = np.zeros((3, n)), np.zeros((3, n))
    p = np.append(point, 1.0)
    for i in range(n):
        e = np.zeros(n); e[i] = h
        Ap, Am = lelib.A(model, k, q + e), lelib.A(model, k, q - e)
        Jv[:, i] = ((Ap @ p) - (Am @ p))[:3] / (2 * h)
        dR = (Ap[:3, :3] - Am[:3, :3]) / (2 * h)
        W = dR @ lelib.A(model, k, q)[:3, :3].T            # ω̂ = Ṙ Rᵀ
        Jw[:, i] = [W[2, 1], W[0, 2], W[1, 0]]
    return Jv, Jw


@pytest.mark.parametrize("name", ["puma560", "scara", "paper-3dof"])
def test_force_and_moment_by_virtual_work(name):
    model = lelib.load_model(name, numeric=True)
    rng = np.random.default_rng(7)
    q = rng.uniform(-1, 1, model.n)
    k = model.n
    point = np.array([0.05, -0.02, 0.1])
    f, tau = np.array([3.0, -1.0, 2.0]), np.array([0.4, 0.2, -0.7])
    Jv, Jw = _fd_jacobians(model, q, k, point)
    ref = Jv.T @ f + Jw.T @ tau
    got = lelib.Q_F(model, q, lelib.Load(k, force=f, moment=tau, point=point))
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-8)
    # the same wrench given in the link frame
    R = lelib.A(model, k, q)[:3, :3]
    got_l = lelib.Q_F(model, q, lelib.Load(k, force=R.T @ f, moment=R.T @ tau, point=point, frame="link"))
    np.testing.assert_allclose(got_l, ref, rtol=1e-7, atol=1e-8)


def test_load_on_an_inner_link_only_moves_joints_up_to_it():
    model = lelib.load_model("puma560")
    q = np.linspace(0.1, 0.6, 6)
    QF = lelib.Q_F(model, q, lelib.Load(2, force=(0, 0, -10.0), point=(0.1, 0, 0)))
    assert np.all(QF[2:] == 0) and np.any(QF[:2] != 0)


def test_weight_as_an_external_force_equals_gravity_of_that_body():
    """A point mass's weight applied as Q_F equals its own Q_G (two independent routes)."""
    base = lelib.load_model("paper-3dof", numeric=True)
    q = np.array([[0.2, 0.1, 0.7], [1.0, -0.3, -1.2]])
    m3, l3, g = 2.0, 0.25, 9.81
    weight = lelib.Load(3, force=(0, 0, -m3 * g), point=(l3, 0, 0))
    QG3 = lelib.Q_G_links(base, q)[:, 2]
    np.testing.assert_allclose(lelib.Q_F(base, q, weight), QG3, atol=1e-12)
    # batched, time-varying force
    F = np.array([[0, 0, -1.0], [0, 0, -2.0]])
    QF = lelib.Q_F(base, q, lelib.Load(3, force=F, point=(l3, 0, 0)))
    np.testing.assert_allclose(QF[1], 2 * lelib.Q_F(base, q[1], lelib.Load(3, force=(0, 0, -1.0), point=(l3, 0, 0))))


def test_symbolic_load_matches_numeric():
    model = lelib.load_model("paper-3dof")
    Fz = sp.Symbol("Fz")
    ld = lelib.Load(3, force=(0, 0, Fz), point=(model.symbol("l3"), 0, 0))
    QF = lelib.Q_F(model, None, [ld])
    assert sp.simplify(QF[2] - Fz * model.symbol("l3") * sp.cos(model.q[2])) == 0
    assert QF[0] == 0 and QF[1] == 0
    ks = lelib.kinetostatics(model, loads=[ld])
    assert sp.simplify((ks.balance()).applyfunc(sp.expand)) == sp.zeros(3, 1)


def test_inverse_dynamics_subtracts_the_load():
    model = lelib.load_model("puma560")
    rng = np.random.default_rng(1)
    q, qd, qdd = rng.uniform(-1, 1, (3, 4, 6))
    ld = lelib.Load(6, force=(1.0, 2.0, 3.0), moment=(0.1, 0, 0))
    diff = lelib.Q_D(model, q, qd, qdd) - lelib.Q_D(model, q, qd, qdd, loads=[ld])
    np.testing.assert_allclose(diff, lelib.Q_F(model, q, ld), atol=1e-12)
    ks = lelib.kinetostatics(model, q, qd, qdd, [ld])
    np.testing.assert_allclose(ks.QD, lelib.Q_D(model, q, qd, qdd, loads=[ld]), atol=1e-12)
    np.testing.assert_allclose(ks.balance(), 0, atol=1e-12)
    np.testing.assert_allclose(ks.links["QD"].sum(axis=1), ks.QD, atol=1e-12)


@pytest.mark.parametrize("kw, match", [
    (dict(link=9), r"load link: expected 1..6"),
    (dict(link=1, force=(1, 2)), r"load force: expected 3 components"),
    (dict(link=1, frame="tool"), r"load frame"),
    (dict(link=1, point=(0, float("nan"), 0)), r"load point: values must be finite"),
    (dict(link="2"), r"load link: expected an integer"),
])
def test_bad_loads(kw, match):
    model = lelib.load_model("puma560")
    with pytest.raises((ValueError, TypeError), match=match):
        lelib.Q_F(model, np.zeros(6), lelib.Load(**kw))


def test_partly_symbolic_configuration():
    """Any q may be a symbol: fix q2 = 0.1 and keep q1, q3 symbolic."""
    model = lelib.load_model("paper-3dof")
    q1, _, q3 = model.q
    Mq = lelib.M(model, (q1, sp.Rational(1, 10), q3))
    full = lelib.M(model).subs(model.q[1], sp.Rational(1, 10))
    assert sp.simplify(Mq - full) == sp.zeros(3, 3)
    assert lelib.dA(model, 2, [3]) == sp.zeros(4, 4)


def test_numpy_integer_link_is_a_plain_int():
    ld = lelib.Load(link=np.int64(3), force=(0, 0, -10.0))
    assert type(ld.link) is int and repr(ld).startswith("Load(link=3,")
