"""The paper's worked example (section 4) against its printed coefficients and against
``sympy.physics.mechanics``.

The printed values are the paper's, typed once in tests/paper_printed.py (eqs. (19)–(21) and
the coefficient list); the mechanics model is built here from the geometry reading of
docs/method.md (section 4) and the textbook inertia formulas, without any lelib function.
"""
from __future__ import annotations

import pytest
import sympy as sp
from sympy.physics import mechanics as me

import lelib
from lelib.models import load_model

import paper_printed


@pytest.fixture(scope="module")
def arm():
    return load_model("paper-3dof")


@pytest.fixture(scope="module")
def sym(arm):
    names = "q1 q2 q3 m1 m2 m3 R1 l1 l2 l3 a2 g".split()
    return {s: arm.symbol(s) for s in names}


def printed(sym):
    """The per-link coefficients exactly as printed (tests/paper_printed.py), without Q_G."""
    assert all(sym[k] == v for k, v in paper_printed.SYMBOLS.items())   # the same symbols
    return {k: v for k, v in paper_printed.PRINTED.items() if k != "QG3"}


def _entry(arm, name):
    """The per-link entry called ``name`` (k, i, j/h 1-based) from lelib's per-link matrices."""
    kind, k, i, j = name[0], int(name[1]), int(name[2]), int(name[3])
    mats = {"m": lelib.M_links, "s": lelib.S_links, "k": lelib.K_links}[kind](arm)
    return mats[k - 1][i - 1, j - 1]


def test_every_printed_coefficient(arm, sym):
    for name, value in printed(sym).items():
        assert sp.simplify(_entry(arm, name) - value) == 0, name
        # the same through the paper-name API
        assert sp.simplify(lelib.coefficient(arm, name) - value) == 0, name


def test_every_printed_zero(arm, sym):
    """(19)–(21): every per-link entry the paper does not print is exactly 0."""
    pr = printed(sym)
    for kind, fn in (("m", lelib.M_links), ("s", lelib.S_links), ("k", lelib.K_links)):
        mats = fn(arm)
        assert len(mats) == 3
        for k, mat in enumerate(mats, start=1):
            assert mat.shape == (3, 3)          # K is 3 × C(3,2) = 3 × 3
            for i in range(3):
                for j in range(3):
                    name = f"{kind}{k}{i + 1}{j + 1}"
                    if name not in pr:
                        assert mat[i, j] == 0, f"{name} = {mat[i, j]} but the paper has 0"
    # and the non-zero list of lelib.coefficients holds no per-link name the paper lacks
    listed = {k for k in lelib.coefficients(arm, totals=False, gravity=False)}
    assert listed == {k for k in pr if k != "m332"}      # M's lower half is not listed


def test_totals_are_the_sums_printed_in_23(arm, sym):
    pr = printed(sym)
    M, S, K = lelib.M(arm), lelib.S(arm), lelib.K(arm)
    expect_M = sp.Matrix([[pr["m111"] + pr["m211"] + pr["m311"], 0, 0],
                          [0, pr["m222"] + pr["m322"], pr["m323"]],
                          [0, pr["m332"], pr["m333"]]])
    expect_S = sp.Matrix([[0, 0, 0], [pr["s221"] + pr["s321"], 0, pr["s323"]], [pr["s331"], 0, 0]])
    expect_K = sp.Matrix([[pr["k211"] + pr["k311"], pr["k312"], 0], [0, 0, 0], [0, 0, 0]])
    assert sp.simplify(M - expect_M) == sp.zeros(3, 3)
    assert sp.simplify(S - expect_S) == sp.zeros(3, 3)
    assert sp.simplify(K - expect_K) == sp.zeros(3, 3)


def test_gravity_printed(arm, sym):
    expect = sp.Matrix(paper_printed.QG)
    assert sp.simplify(lelib.Q_G(arm) - expect) == sp.zeros(3, 1)
    assert sp.simplify(lelib.coefficient(arm, "QG3") - expect[2]) == 0
    for k, part in enumerate(lelib.Q_G_links(arm), start=1):   # only the point mass counts
        assert sp.simplify(part - (expect if k == 3 else sp.zeros(3, 1))) == sp.zeros(3, 1)


# ---------------------------------------------------------------------------------------
# equations (23) against sympy.physics.mechanics
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def lagrange(sym):
    """The arm built with sympy.physics.mechanics from the geometry reading of section 4.

    Link 1: thin-walled tube (m1, R1, l1) standing on the base, turning about z (q1).
    Link 2: bar of square section a2 and total length 2·l2, centred on its frame, which
    slides along the arm's horizontal x at height l1, q2 from the vertical axis.
    Link 3: point mass m3 at l3 from joint 3, which sits l2 beyond the bar's centre; the
    wrist turns by q3 about −y of the arm (q3 > 0 lifts the mass).  Gravity −g along z.
    """
    m1, m2, m3, R1, l1, l2, l3, a2, g = (sym[s] for s in "m1 m2 m3 R1 l1 l2 l3 a2 g".split())
    q = me.dynamicsymbols("q1:4")
    qd = [x.diff(me.dynamicsymbols._t) for x in q]
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    F1 = N.orientnew("F1", "Axis", [q[0], N.z])          # column (link 1)
    F2 = F1                                                # the arm only slides: same axes
    F3 = F2.orientnew("F3", "Axis", [q[2], -F2.y])         # wrist (link 3)
    C1 = O.locatenew("C1", l1 / 2 * N.z)
    C2 = O.locatenew("C2", l1 * N.z + q[1] * F2.x)
    P3 = C2.locatenew("P3", l2 * F2.x + l3 * F3.x)
    for P in (C1, C2, P3):
        P.set_vel(N, P.pos_from(O).dt(N))
    I_tube = me.inertia(F1, m1 * (R1 ** 2 / 2 + l1 ** 2 / 12), m1 * (R1 ** 2 / 2 + l1 ** 2 / 12),
                        m1 * R1 ** 2)
    L2 = 2 * l2
    I_bar = me.inertia(F2, m2 * (a2 ** 2 + a2 ** 2) / 12, m2 * (L2 ** 2 + a2 ** 2) / 12,
                       m2 * (L2 ** 2 + a2 ** 2) / 12)
    tube = me.RigidBody("tube", C1, F1, m1, (I_tube, C1))
    bar = me.RigidBody("bar", C2, F2, m2, (I_bar, C2))
    load = me.Particle("load", P3, m3)
    for b, c in ((tube, C1), (bar, C2), (load, P3)):
        b.potential_energy = b.mass * g * c.pos_from(O).dot(N.z)
    Lag = me.Lagrangian(N, tube, bar, load)
    lm = me.LagrangesMethod(Lag, q, frame=N)
    lm.form_lagranges_equations()
    # back to plain symbols: q_i(t) → q_i, q̇_i(t) → qd_i
    qs = [sym["q1"], sym["q2"], sym["q3"]]
    qds = sp.symbols("qd1:4", real=True)
    rep = dict(zip(qd, qds))
    rep2 = dict(zip(q, qs))
    Mm = lm.mass_matrix.subs(rep).subs(rep2)
    forcing = lm.forcing.subs(rep).subs(rep2)
    return Mm, forcing, qds


def test_mass_matrix_against_lagranges_method(arm, lagrange):
    Mm, _, _ = lagrange
    assert sp.simplify(lelib.M(arm) - Mm) == sp.zeros(3, 3)


def test_forcing_against_lagranges_method(arm, lagrange, sym):
    """Mechanics' forcing (M q̈ = forcing) is Q_G − S q̇² − 2K q̇_lq̇_t with no drives."""
    _, forcing, qd = lagrange
    S, K, QG = lelib.S(arm), lelib.K(arm), lelib.Q_G(arm)
    sq = sp.Matrix([v ** 2 for v in qd])
    pp = sp.Matrix([qd[l - 1] * qd[t - 1] for l, t in lelib.pairs(3)])
    assert sp.simplify(QG - S * sq - 2 * K * pp - forcing) == sp.zeros(3, 1)
    # lelib's own velocity terms and Christoffel C say the same
    assert sp.simplify(lelib.velocity_terms(arm, qd=qd) - S * sq - 2 * K * pp) == sp.zeros(3, 1)
    assert sp.simplify(lelib.C(arm, qd=qd) * sp.Matrix(qd) - S * sq - 2 * K * pp) == sp.zeros(3, 1)


def test_equations_23_as_printed(arm, lagrange, sym):
    """Eq. (23) written with the printed coefficients is Lagrange's equation of the arm, and
    lelib's inverse dynamics Q_D is its left-hand side minus Q_G."""
    Mm, forcing, qd = lagrange
    pr = printed(sym)
    qdd = sp.symbols("qdd1:4", real=True)
    QD = sp.symbols("QD1:4")
    QG3 = paper_printed.PRINTED["QG3"]
    eq23 = sp.Matrix([
        (pr["m111"] + pr["m211"] + pr["m311"]) * qdd[0] + 2 * (pr["k211"] + pr["k311"]) * qd[0] * qd[1]
        + 2 * pr["k312"] * qd[0] * qd[2] - QD[0],
        (pr["m222"] + pr["m322"]) * qdd[1] + pr["m323"] * qdd[2] + (pr["s221"] + pr["s321"]) * qd[0] ** 2
        + pr["s323"] * qd[2] ** 2 - QD[1],
        pr["m332"] * qdd[1] + pr["m333"] * qdd[2] + pr["s331"] * qd[0] ** 2 - QD[2] - QG3,
    ])
    lagrange_eq = Mm * sp.Matrix(qdd) - forcing - sp.Matrix(QD)
    assert sp.simplify(eq23 - lagrange_eq) == sp.zeros(3, 1)
    QD_lelib = lelib.Q_D(arm, qd=qd, qdd=qdd)
    assert sp.simplify(eq23.subs(dict(zip(QD, QD_lelib)))) == sp.zeros(3, 1)


def test_numeric_model_agrees_with_printed_values(arm, sym):
    """The numeric path at the documented defaults reproduces the printed formulas."""
    import numpy as np

    num = arm.numeric()
    vals = {sym[k]: v for k, v in lelib.paper.PARAMETERS.items()}
    q = np.array([[0.3, 0.2, 0.7], [-1.0, 0.5, -0.4]])
    Ml, Sl, Kl = lelib.M_links(num, q), lelib.S_links(num, q), lelib.K_links(num, q)
    arrays = {"m": Ml, "s": Sl, "k": Kl}
    for name, expr in printed(sym).items():
        f = sp.lambdify([sym["q1"], sym["q2"], sym["q3"]], expr.subs(vals))
        ref = np.broadcast_to(f(*q.T), (len(q),))
        k, i, j = int(name[1]) - 1, int(name[2]) - 1, int(name[3]) - 1
        np.testing.assert_allclose(arrays[name[0]][:, k, i, j], ref, rtol=1e-12, atol=1e-14,
                                   err_msg=name)
