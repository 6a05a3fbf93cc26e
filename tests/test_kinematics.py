"""Kinematics: A_(i-1),i, A_0,k (5) and the D-insertion derivatives against independent
references — textbook DH matrices, ``sympy.diff`` of lelib's A (diff only here, never in
the method) and finite differences of the numeric A."""
from __future__ import annotations

from itertools import combinations_with_replacement

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.bodies import point_mass
from lelib.kinematics import body_twists
from lelib.model import Link, Model
from lelib.models import load_model

R = sp.Rational


def multisets(n, order):
    return list(combinations_with_replacement(range(1, n + 1), order))


# ---------------------------------------------------------------------------------------
# the link transforms themselves
# ---------------------------------------------------------------------------------------
def test_standard_and_modified_dh_are_the_textbook_matrices():
    th, d, a, al = sp.symbols("theta d a alpha", real=True)
    c, s, ca, sa = sp.cos(th), sp.sin(th), sp.cos(al), sp.sin(al)
    standard = sp.Matrix([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s],
                          [0, sa, ca, d], [0, 0, 0, 1]])
    craig = sp.Matrix([[c, -s, 0, a], [s * ca, c * ca, -sa, -sa * d], [s * sa, c * sa, ca, ca * d],
                       [0, 0, 0, 1]])
    q = sp.Symbol("q", real=True)
    for kind, sub in (("revolute", {th: th + q}), ("prismatic", {d: d + q})):
        L = Link.dh(a=a, alpha=al, d=d, theta=th, joint=kind)
        assert sp.simplify(L.transform(q) - standard.subs(sub, simultaneous=True)) == sp.zeros(4, 4)
        L = Link.mdh(a=a, alpha=al, d=d, theta=th, joint=kind)
        assert sp.simplify(L.transform(q) - craig.subs(sub, simultaneous=True)) == sp.zeros(4, 4)


def test_generator_matrices_are_the_papers():
    """Section 1: revolute about z: D[0,1] = −1, D[1,0] = 1; prismatic along z: D[2,3] = 1."""
    Dr, Dp = sp.zeros(4, 4), sp.zeros(4, 4)
    Dr[0, 1], Dr[1, 0], Dp[2, 3] = -1, 1, 1
    assert lelib.generator("revolute", "z") == Dr
    assert lelib.generator("prismatic", "z") == Dp


@pytest.mark.parametrize("kind", ["revolute", "prismatic"])
def test_generator_is_the_derivative_of_the_motion_for_any_axis(kind, rng):
    u = rng.standard_normal(3)
    u /= np.linalg.norm(u)
    j = lelib.Joint(kind, tuple(u))
    h = 1e-5
    fd = (j.motion(h) - j.motion(-h)) / (2 * h)                # ∂exp(Dq)/∂q at q = 0
    np.testing.assert_allclose(np.array(j.D.evalf().tolist(), float), fd, atol=1e-9)
    for q in (0.4, -1.3):                                     # ∂exp(Dq)/∂q = exp(Dq) D
        fd = (j.motion(q + h) - j.motion(q - h)) / (2 * h)
        np.testing.assert_allclose(j.motion(q) @ np.array(j.D.evalf().tolist(), float), fd,
                                   atol=1e-9)


def test_link_derivative_sides_standard_vs_modified(rng):
    """Modified DH: ∂A/∂q = A·D (the paper's form); standard DH (motion first): ∂A/∂q = D·A."""
    a, alpha, d, theta = 0.3, 0.7, -0.2, 0.4
    for kind in ("revolute", "prismatic"):
        D = np.array(lelib.generator(kind, "z").tolist(), float)
        for conv, side in (("mdh", "right"), ("dh", "left")):
            L = getattr(Link, conv)(a=a, alpha=alpha, d=d, theta=theta, joint=kind,
                                    body=point_mass(1.0))
            m = Model([L], gravity=(0, 0, 0))
            q, h = 0.9, 1e-6
            T = lelib.link_transform(m, 1, [q])
            fd = (lelib.link_transform(m, 1, [q + h]) - lelib.link_transform(m, 1, [q - h])) / (2 * h)
            expect = T @ D if side == "right" else D @ T
            np.testing.assert_allclose(fd, expect, atol=1e-8)
            # and the wrong side is really wrong (the two forms differ)
            wrong = D @ T if side == "right" else T @ D
            assert np.abs(fd - wrong).max() > 1e-3


# ---------------------------------------------------------------------------------------
# exact models for the symbolic comparison
# ---------------------------------------------------------------------------------------
def _exact_rot(u, c, s):
    """Rodrigues' rotation with exact cos/sin and a rational unit axis."""
    ux, uy, uz = u
    K = sp.Matrix([[0, -uz, uy], [uz, 0, -ux], [-uy, ux, 0]])
    T = sp.eye(4)
    T[:3, :3] = c * sp.eye(3) + s * K + (1 - c) * (sp.Matrix(u) * sp.Matrix(u).T)
    return T


def _exact_transform(u, c, s, p):
    T = _exact_rot(u, c, s)
    T[:3, 3] = sp.Matrix(p)
    return T


def exact_chains():
    """Three small chains with exact (rational / π-fraction) parameters: standard DH,
    modified DH and explicit links with generic rational unit axes."""
    pm = lambda: point_mass(1)
    dh = Model([Link.dh(a=R(1, 2), alpha=sp.pi / 2, d=R(1, 3), body=pm()),
                Link.dh(a=R(2, 5), alpha=-sp.pi / 3, theta=sp.pi / 6, joint="prismatic", body=pm()),
                Link.dh(a=R(1, 4), alpha=sp.pi / 4, d=R(-1, 5), body=pm())], name="dh-exact")
    mdh = Model([Link.mdh(a=R(1, 2), alpha=sp.pi / 2, d=R(1, 3), body=pm()),
                 Link.mdh(a=R(2, 5), alpha=-sp.pi / 3, theta=sp.pi / 6, joint="prismatic", body=pm()),
                 Link.mdh(a=R(1, 4), alpha=sp.pi / 4, d=R(-1, 5), body=pm())], name="mdh-exact")
    ex = Model([
        Link.explicit("revolute", (R(2, 7), R(3, 7), R(6, 7)),
                      before=_exact_transform((R(1, 3), R(2, 3), R(2, 3)), R(3, 5), R(4, 5), (R(1, 2), 0, R(1, 5))),
                      after=_exact_transform((0, 0, 1), R(5, 13), R(12, 13), (R(1, 7), R(-1, 3), 0)),
                      body=pm()),
        Link.explicit("prismatic", (R(3, 5), 0, R(4, 5)),
                      before=_exact_transform((R(2, 3), R(-1, 3), R(2, 3)), R(8, 17), R(15, 17), (0, R(1, 4), R(1, 3))),
                      body=pm()),
        Link.explicit("revolute", (R(-1, 3), R(2, 3), R(2, 3)),
                      after=_exact_transform((R(6, 7), R(2, 7), R(-3, 7)), R(7, 25), R(24, 25), (R(1, 5), 0, R(-1, 2))),
                      body=pm()),
    ], name="explicit-exact")
    return [load_model("paper-3dof"), dh, mdh, ex]


@pytest.mark.parametrize("model", exact_chains(), ids=lambda m: m.name)
def test_dA_equals_sympy_diff_up_to_third_order(model):
    n = model.n
    q = model.q
    for k in range(1, n + 1):
        Ak = lelib.A(model, k)
        for order in (1, 2, 3):
            for wrt in multisets(n, order):
                got = lelib.dA(model, k, list(wrt))
                if max(wrt) > k:
                    assert got == sp.zeros(4, 4), (k, wrt)        # exact zero, not computed
                    continue
                ref = Ak.diff(*[q[i - 1] for i in wrt])
                assert sp.expand(got - ref) == sp.zeros(4, 4), (model.name, k, wrt)
        # order of the indices does not matter (mixed partials commute)
        if k >= 2:
            assert sp.expand(lelib.dA(model, k, [2, 1, 2]) - lelib.dA(model, k, [1, 2, 2])) == sp.zeros(4, 4)


def test_papers_product_form_of_the_mixed_derivative():
    """Section 1: ∂²A_0,k/∂q_i∂q_j (j>i) = A_0,(i-1) A_(i-1),i D_i A_i,(j-1) A_(j-1),j D_j A_j,k
    (paper-3dof: motion is the last factor of every link, so A_(i-1),i D_i is exact)."""
    arm = load_model("paper-3dof")
    q = arm.q
    T = [arm.links[i].transform(q[i]) for i in range(3)]
    D = [lelib.D(arm, i) for i in (1, 2, 3)]
    expect = T[0] * D[0] * T[1] * T[2] * D[2]            # i = 1, j = 3, k = 3
    assert sp.expand(lelib.dA(arm, 3, [1, 3]) - expect) == sp.zeros(4, 4)
    expect = T[0] * T[1] * D[1] * D[1] * T[2]            # ∂²/∂q2² inserts D_2 twice
    assert sp.expand(lelib.dA(arm, 3, [2, 2]) - expect) == sp.zeros(4, 4)
    assert expect.is_zero_matrix                           # prismatic: D_2 D_2 = 0


def test_body_twists_are_the_derivatives_in_link_frame():
    arm = load_model("paper-3dof")
    for k in (1, 2, 3):
        Ak = lelib.A(arm, k)
        for i, E in enumerate(body_twists(arm, k), start=1):
            assert sp.simplify(Ak * E - Ak.diff(arm.q[i - 1])) == sp.zeros(4, 4)


# ---------------------------------------------------------------------------------------
# numeric: finite differences of the numeric A
# ---------------------------------------------------------------------------------------
_STEPS = np.array([2.0, 1.0, -1.0, -2.0])
_WEIGHTS = np.array([-1.0, 8.0, -8.0, 1.0]) / 12.0          # 4th-order central difference
_H = {1: 1e-3, 2: 5e-3, 3: 1.5e-2}


def fd_derivative(model, q, wrt):
    """∂^r A_0,k/∂q_wrt (all k at once) by nested 4th-order central differences of the
    numeric frames — one batched evaluation of the 4^r stencil points."""
    r, n = len(wrt), model.n
    h = _H[r]
    grids = np.stack(np.meshgrid(*([np.arange(4)] * r), indexing="ij"), -1).reshape(-1, r)
    Q = np.repeat(q[None], len(grids), 0)
    w = np.ones(len(grids))
    for s, i in enumerate(wrt):
        Q[:, i - 1] += h * _STEPS[grids[:, s]]
        w *= _WEIGHTS[grids[:, s]] / h
    F = lelib.kinematics.frames(model, Q)                     # (4^r, n, 4, 4)
    return np.einsum("p,pkab->kab", w, F)


@pytest.mark.parametrize("conv", ["dh", "mdh", "explicit", "mixed"])
def test_dA_numeric_against_finite_differences(conv, rng, chain, rel):
    n = 4
    model, _ = chain(rng, n, conv)
    q = rng.uniform(-2, 2, n)
    for order in (1, 2, 3):
        for wrt in multisets(n, order):
            fd = fd_derivative(model, q, wrt)
            for k in range(1, n + 1):
                got = lelib.dA(model, k, list(wrt), q)
                if max(wrt) > k:
                    assert np.all(got == 0.0) and got.shape == (4, 4)
                    # A_0,k does not depend on q_j, j > k: the difference quotient vanishes
                    assert np.abs(fd[k - 1]).max() < 1e-8
                    continue
                rel(got, fd[k - 1], rtol=1e-6, atol=1e-8)


def test_dA_numeric_paper_3dof_against_finite_differences(rel):
    model = load_model("paper-3dof").numeric()
    q = np.array([0.4, 0.25, -0.6])
    for order in (1, 2, 3):
        for wrt in multisets(3, order):
            fd = fd_derivative(model, q, wrt)
            for k in range(max(wrt), 4):
                rel(lelib.dA(model, k, list(wrt), q), fd[k - 1], rtol=1e-6, atol=1e-8)


def test_dA_numeric_batched_and_symbolic_agree(rng, chain):
    """The batched numeric dA equals per-configuration calls and the symbolic dA evaluated."""
    model = exact_chains()[3]
    q = rng.uniform(-2, 2, (5, 3))
    for wrt in ([1], [1, 3], [2, 3, 3], [1, 2, 3]):
        batch = lelib.dA(model, 3, wrt, q)
        assert batch.shape == (5, 4, 4)
        f = sp.lambdify(model.q, lelib.dA(model, 3, wrt))
        for s in range(5):
            np.testing.assert_allclose(batch[s], lelib.dA(model, 3, wrt, q[s]), rtol=0, atol=1e-14)
            np.testing.assert_allclose(batch[s], np.array(f(*q[s]), float), rtol=0, atol=1e-12)


def test_frames_match_the_product_of_link_transforms(rng, chain):
    """A_0,k (5) is the ordered product of the A_(i-1),i."""
    model, spec = chain(rng, 6, "mixed")
    q = rng.uniform(-2, 2, 6)
    F = lelib.kinematics.frames(model, q)
    T = np.eye(4)
    for i, L in enumerate(spec["links"]):
        J = np.array(L_motion(L, q[i]))
        T = T @ L["before"] @ J @ L["after"]
        np.testing.assert_allclose(F[i], T, atol=1e-12)
        np.testing.assert_allclose(lelib.A(model, i + 1, q), T, atol=1e-12)


def L_motion(L, q):
    """exp(D q) written out: Rodrigues for revolute, a translation for prismatic."""
    u = L["axis"]
    T = np.eye(4)
    if L["kind"] == "revolute":
        K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
        T[:3, :3] = np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * K @ K
    else:
        T[:3, 3] = q * u
    return T


def test_exact_axis_stays_exact():
    """A rational unit axis is kept exact (it used to be turned into floats, which left
    1e-16 residues in symbolic results)."""
    j = lelib.Joint("revolute", (R(3, 5), R(4, 5), 0))
    assert j.axis == (R(3, 5), R(4, 5), 0)
    assert all(isinstance(c, sp.Rational) for c in j.axis)
    assert lelib.generator("prismatic", (R(3, 5), 0, R(4, 5)))[:3, 3] == sp.Matrix([R(3, 5), 0, R(4, 5)])
    with pytest.raises(ValueError, match="joint axis.*not a unit vector"):
        lelib.Joint("revolute", (R(1, 2), R(1, 2), 0))
    with pytest.raises(ValueError, match="joint axis.*zero vector"):
        lelib.Joint("revolute", (sp.Integer(0), 0, 0))
