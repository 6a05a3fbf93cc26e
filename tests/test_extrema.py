"""Extremum analysis (section 3): gradients (12)–(14), Hessians (15)–(17), Newton, search.

References: ``sympy.diff`` of the symbolic coefficient, finite differences of
``lelib.coefficient`` (the dynamics path, not the trace path of lelib.analysis.extrema), and
critical points derived by hand for paper-3dof and planar-2r:

* m11 = m1 R1² + m2 (l2²/3 + a2²/12 + q2²) + m3 r², r = l2 + q2 + l3 cos q3:
  ∂/∂q2 = 2 m2 q2 + 2 m3 r, ∂/∂q3 = −2 m3 l3 r sin q3.  With sin q3 = 0:
  q3 = π, q2 = −m3 (l2 − l3)/(m2 + m3) — Hessian diag(2(m2 + m3), 2 m3 l3 r*), r* = (l2 − l3) m2/(m2 + m3)
  > 0: a minimum; q3 = 0, q2 = −m3 (l2 + l3)/(m2 + m3) — Hessian diag(2(m2 + m3), −2 m3 l3 r*),
  r* = (l2 + l3) m2/(m2 + m3): a saddle.
* s31 = m3 l3 r sin q3: critical only where sin q3 = 0 and r = 0, i.e. (q2, q3) = (−l2 − l3, 0)
  and (−l2 + l3, π); Hessian [[0, m3 l3 cos q3], [m3 l3 cos q3, 0]]: saddles, eigenvalues ±m3 l3.
* planar-2r: m11 = m1 l1²/3 + m2 (l1² + l2²/4 + l1 l2 cos q2) + m2 l2²/12: maximum at q2 = 0,
  minimum at q2 = π; ∂²m11/∂q2² = ∓ m2 l1 l2.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.analysis import extrema as ex

P = lelib.models.PAPER_3DOF_DEFAULTS
BOX = [(-0.2, 0.2), (-np.pi / 2, 3 * np.pi / 2)]


@pytest.fixture(scope="module")
def sym():
    return lelib.load_model("paper-3dof")


@pytest.fixture(scope="module")
def arm():
    return lelib.load_model("paper-3dof").numeric()


# ---------------------------------------------------------------------------------------
# gradients and Hessians
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["m311", "m11", "m211", "m323", "s331", "s21", "s323", "k312", "k11",
                                  "QG3", "m311+m211"])
def test_symbolic_derivatives_equal_sympy_diff(sym, name):
    d = ex.derivatives(sym, name)
    c = sum(lelib.coefficient(sym, part) for part in name.split("+"))
    q = sym.q
    assert sp.simplify(d.value - c) == 0
    for i in range(3):
        assert sp.simplify(d.gradient[i] - sp.diff(c, q[i])) == 0, (name, i)
        for j in range(3):
            assert sp.simplify(d.hessian[i, j] - sp.diff(c, q[i], q[j])) == 0, (name, i, j)


def test_printed_gradient_of_m311(sym):
    """Eq. (12) for m311 = m3 (l2 + q2 + l3 cos q3)²."""
    m3, l2, l3 = sym.symbol("m3"), sym.symbol("l2"), sym.symbol("l3")
    q1, q2, q3 = sym.q
    r = l2 + q2 + l3 * sp.cos(q3)
    g = ex.gradient(sym, "m311")
    assert [sp.simplify(a - b) for a, b in zip(g, [0, 2 * m3 * r, -2 * m3 * r * l3 * sp.sin(q3)])] == [0, 0, 0]


def _names(n):
    out = []
    for i in range(1, n + 1):
        for j in range(1, n + 1):
            out += [f"m{i}{j}", f"s{i}{j}"]
        out += [f"QG{i}"]
        for h in range(1, n * (n - 1) // 2 + 1):
            out.append(f"k{i}{h}")
    out += [f"m{n}11", f"s{n}{n}1", f"k{n}1{n * (n - 1) // 2}", f"m{n - 1}{n - 1}1"]
    return out


@pytest.mark.parametrize("n,convention", [(3, "mixed"), (4, "explicit"), (4, "dh"), (3, "mdh")])
def test_numeric_derivatives_against_finite_differences(chain, rng, n, convention):
    model, _ = chain(rng, n, convention)
    q = rng.uniform(-1.2, 1.2, (3, n))
    h = 1e-5
    E = np.eye(n)
    for name in _names(n):
        d = ex.derivatives(model, name, q)
        f = lambda x: lelib.coefficient(model, name, x)
        assert np.allclose(d.value, f(q), rtol=0, atol=1e-12), name
        fd_g = np.stack([(f(q + h * E[s]) - f(q - h * E[s])) / (2 * h) for s in range(n)], -1)
        scale = max(1.0, np.abs(fd_g).max())
        assert np.abs(d.gradient - fd_g).max() < 1e-7 * scale, name
        hh = 1e-4
        fd_h = np.empty((q.shape[0], n, n))
        for a in range(n):
            for b in range(n):
                fd_h[:, a, b] = (f(q + hh * (E[a] + E[b])) - f(q + hh * (E[a] - E[b]))
                                 - f(q - hh * (E[a] - E[b])) + f(q - hh * (E[a] + E[b]))) / (4 * hh ** 2)
        scale = max(1.0, np.abs(fd_h).max())
        assert np.abs(d.hessian - fd_h).max() < 1e-5 * scale, name
        assert np.allclose(d.hessian, np.swapaxes(d.hessian, 1, 2), atol=1e-13)


def test_symbolic_derivatives_on_a_random_chain_equal_sympy_diff(chain, rng):
    """A random 3-joint chain with float parameters: D-insertion vs sympy.diff, evaluated."""
    model, _ = chain(rng, 3, "explicit")
    qs = model.q
    pts = rng.uniform(-1, 1, (3, 3))
    for name in ("m12", "s231", "k13", "m33"):
        d = ex.derivatives(model, name)
        c = lelib.coefficient(model, name)
        f_ref = sp.lambdify(qs, sp.Matrix([[sp.diff(c, a, b) for b in qs] for a in qs]), "numpy")
        g_ref = sp.lambdify(qs, sp.Matrix([sp.diff(c, a) for a in qs]), "numpy")
        f_my = sp.lambdify(qs, d.hessian, "numpy")
        g_my = sp.lambdify(qs, d.gradient, "numpy")
        for p in pts:
            assert np.allclose(np.asarray(g_my(*p), float), np.asarray(g_ref(*p), float), atol=1e-10)
            assert np.allclose(np.asarray(f_my(*p), float), np.asarray(f_ref(*p), float), atol=1e-10)
        # and the numeric path agrees with the symbolic one
        assert np.allclose(ex.hessian(model, name, pts), np.stack([np.asarray(f_my(*p), float) for p in pts]),
                           atol=1e-10)


def test_joints_subset_and_batching(arm, rng):
    q = rng.uniform(-1, 1, (7, 3))
    full = ex.hessian(arm, "s331", q)
    sub = ex.hessian(arm, "s331", q, joints=(3, 2))
    assert np.allclose(sub, full[:, [2, 1]][:, :, [2, 1]], atol=0)
    one = ex.gradient(arm, "s331", q[0], joints=(2, 3))
    assert one.shape == (2,) and np.allclose(one, ex.gradient(arm, "s331", q, joints=(2, 3))[0])


# ---------------------------------------------------------------------------------------
# classification and Newton
# ---------------------------------------------------------------------------------------
def test_classify():
    assert ex.classify(np.diag([1.0, 2.0])) == "minimum"
    assert ex.classify(np.diag([-1.0, -2.0])) == "maximum"
    assert ex.classify(np.diag([1.0, -2.0])) == "saddle"
    assert ex.classify(np.diag([1.0, 0.0])) == "degenerate"
    assert ex.classify(np.diag([1.0, 0.0, -1.0])) == "saddle"
    assert ex.classify(np.zeros((2, 2))) == "degenerate"
    assert list(ex.classify(np.stack([np.eye(2), -np.eye(2)]))) == ["minimum", "maximum"]
    with pytest.raises(ValueError, match="square"):
        ex.classify(np.zeros((2, 3)))
    with pytest.raises(TypeError, match="hessian: expected a square matrix of numbers"):
        ex.classify("x")


def test_newton_finds_the_minimum_of_m11(arm):
    m2, m3, l2, l3 = P["m2"], P["m3"], P["l2"], P["l3"]
    q2s = -m3 * (l2 - l3) / (m2 + m3)
    rs = (l2 - l3) * m2 / (m2 + m3)
    r = ex.newton(arm, "m11", [0.4, 0.12, 2.5], joints=(2, 3))
    assert r.converged and r.kind == "minimum" and r.status == "converged"
    assert abs(r.x[0] - q2s) < 1e-10 and abs(r.x[1] - np.pi) < 1e-10
    assert r.q[0] == 0.4                                 # the fixed joint stays put
    assert np.allclose(np.sort(r.eigenvalues), np.sort([2 * (m2 + m3), 2 * m3 * l3 * rs]), rtol=1e-9)
    value = P["m1"] * P["R1"] ** 2 + m2 * (l2 ** 2 / 3 + P["a2"] ** 2 / 12 + q2s ** 2) + m3 * rs ** 2
    assert r.value == pytest.approx(value, rel=1e-12)
    s = ex.newton(arm, "m11", [0, -0.1, 0.3], joints=(2, 3))
    assert s.kind == "saddle"
    assert abs(s.x[0] + m3 * (l2 + l3) / (m2 + m3)) < 1e-10 and abs(s.x[1]) < 1e-10


def test_newton_saddles_of_s31_and_k12(arm):
    m3, l2, l3 = P["m3"], P["l2"], P["l3"]
    for name in ("s31", "k12", "s331"):
        r = ex.newton(arm, name, [[0, -0.1, 2.9], [0, -0.5, 0.2]], joints=(2, 3))
        assert [x.kind for x in r] == ["saddle", "saddle"]
        assert np.allclose(r[0].x, [-l2 + l3, np.pi], atol=1e-10)
        assert np.allclose(r[1].x, [-l2 - l3, 0.0], atol=1e-10)
        for x in r:
            assert np.allclose(np.sort(x.eigenvalues), [-m3 * l3, m3 * l3], rtol=1e-9)


def test_newton_maximum_of_planar_2r():
    p2 = lelib.load_model("planar-2r").numeric()
    mx = ex.newton(p2, "m11", [0.3, 0.4], joints=(2,))
    mn = ex.newton(p2, "m11", [0.3, 2.5], joints=(2,))
    # defaults m = l = 1: m11 = 1/3 + 1 + 1/4 + 1/12 + cos q2
    assert mx.kind == "maximum" and abs(mx.x[0]) < 1e-12 and mx.value == pytest.approx(5 / 3 + 1)
    assert mn.kind == "minimum" and abs(mn.x[0] - np.pi) < 1e-12 and mn.value == pytest.approx(5 / 3 - 1)
    assert mx.hessian[0, 0] == pytest.approx(-1.0) and mn.hessian[0, 0] == pytest.approx(1.0)


def test_newton_reports_failure_clearly(arm):
    r = ex.newton(arm, "m11", [0, 0.15, 1.2], joints=(2, 3), max_iter=1)
    assert not r.converged and r.status == "max_iter" and r.kind is None
    assert "did not converge in 1 iterations" in r.message
    # m311 grows with the reach: with q2 >= 0 the only critical set (r = 0) is outside the box
    b = ex.newton(arm, "m311", [0, 0.1, 0.3], joints=(2, 3), box=[(0, 0.2), (-1, 1)])
    assert not b.converged and b.status == "boundary" and "box" in b.message
    assert b.x[0] == 0.0


# ---------------------------------------------------------------------------------------
# global search, symbolic critical points, surfaces
# ---------------------------------------------------------------------------------------
def test_find_extrema_returns_every_distinct_critical_point(arm):
    m2, m3, l2, l3 = P["m2"], P["m3"], P["l2"], P["l3"]
    res = ex.find_extrema(arm, "m11", BOX, joints=(2, 3))
    got = [(r.kind, r.x[0], r.x[1]) for r in res.critical]
    assert len(got) == 2 and res.failed == 0
    assert got[0][0] == "saddle" and np.allclose(got[0][1:], [-m3 * (l2 + l3) / (m2 + m3), 0], atol=1e-9)
    assert got[1][0] == "minimum" and np.allclose(got[1][1:], [-m3 * (l2 - l3) / (m2 + m3), np.pi], atol=1e-9)
    assert [r.kind for r in res.extrema] == ["minimum"]
    # the largest value on the box: the longest reach, q2 = 0.2, q3 = 0
    assert np.allclose(res.grid_max[0][1:], [0.2, 0.0])
    s31 = ex.find_extrema(arm, "s31", BOX, joints=(2, 3))
    assert [(r.kind, *np.round(r.x, 9)) for r in s31.critical] == [("saddle", -0.05, round(np.pi, 9))]
    assert s31.extrema == []


def test_find_extrema_independent_and_constant(arm):
    r = ex.find_extrema(arm, "m211", BOX, joints=(2, 3))
    assert r.independent == [3] and [(c.kind, c.joints) for c in r.critical] == [("minimum", [2])]
    assert abs(r.critical[0].x[0]) < 1e-12
    c = ex.find_extrema(arm, "m111", BOX, joints=(2, 3))
    assert c.constant and c.critical == [] and "constant" in c.messages[0]


def test_symbolic_critical_points(sym):
    s = ex.critical_points_symbolic(sym, "s31", joints=(2, 3))
    l2, l3 = sym.symbol("l2"), sym.symbol("l3")
    pts = [(sp.simplify(x["point"][sym.q[1]]), x["point"][sym.q[2]]) for x in s]
    assert pts == [(-l2 - l3, 0), (-l2 + l3, sp.pi)]
    vals = {k: v for k, v in P.items()}
    m = ex.critical_points_symbolic(sym, "m11", joints=(2, 3), values=vals)
    kinds = sorted((x["kind"], float(x["point"][sym.q[2]])) for x in m)
    # acos(−l2/l3) is not real for l2 > l3: those solutions are dropped
    assert kinds == [("minimum", float(np.pi)), ("saddle", 0.0)]
    with pytest.raises(ValueError, match="identically zero"):
        ex.critical_points_symbolic(sym, "m111", joints=(2, 3))


def test_surface_matches_the_coefficient(arm):
    X, Y, Z = ex.surface(arm, "k12", BOX, resolution=30, q_fixed=[0.7, 0, 0])
    assert X.shape == Y.shape == Z.shape == (30, 30)
    Q = np.column_stack([np.full(X.size, 0.7), X.ravel(), Y.ravel()])
    assert np.abs(Z.ravel() - lelib.coefficient(arm, "k12", Q)).max() < 1e-13
    assert X[0, 0] == -0.2 and X[0, -1] == 0.2 and Y[-1, 0] == pytest.approx(3 * np.pi / 2)


def test_bad_input(arm, sym):
    with pytest.raises(ValueError, match="unknown coefficient 'x11'"):
        ex.gradient(arm, "x11", [0, 0, 0])
    with pytest.raises(ValueError, match="unknown coefficient 'mass'"):
        ex.newton(arm, "mass", [0, 0, 0])
    with pytest.raises(ValueError, match=r"box: joint q3 has low 2 >= high 1"):
        ex.find_extrema(arm, "m11", [(-0.2, 0.2), (2.0, 1.0)], joints=(2, 3))
    with pytest.raises(ValueError, match=r"box: expected 2 \(low, high\) pairs"):
        ex.newton(arm, "m11", [0, 0, 0], joints=(2, 3), box=[(0, 1)])
    with pytest.raises(ValueError, match="finite bounds"):
        ex.find_extrema(arm, "m11", [(-0.2, np.inf), (0, 1)], joints=(2, 3))
    with pytest.raises(ValueError, match="joints: expected joint numbers 1..3"):
        ex.hessian(arm, "m11", [0, 0, 0], joints=(0, 2))
    with pytest.raises(ValueError, match="needs a numeric model.*symbolic parameters"):
        ex.newton(sym, "m11", [0, 0, 0])
    with pytest.raises(ValueError, match="a batch .* needs a numeric model"):
        ex.gradient(sym, "m11", [[0, 0, 0], [0, 0.1, 0]])
    with pytest.raises(ValueError, match="exactly two joints"):
        ex.surface(arm, "m11", BOX, joints=(1, 2, 3))
    with pytest.raises(ValueError, match="order"):
        ex.derivatives(arm, "m11", [0, 0, 0], order=3)


@pytest.mark.parametrize("module", ["trajectory", "ablation", "extrema", "plots", "reproduce"])
def test_docstring_examples_of_the_analysis_modules(module):
    import doctest
    import importlib

    mod = importlib.import_module(f"lelib.{module}")
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert res.attempted > 0 and res.failed == 0, res
