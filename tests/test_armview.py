"""lelib.viz.armview: the 3-D drawing's geometry against closed forms of the bodies and the arm."""
from __future__ import annotations

import doctest

import numpy as np
import pytest

import lelib.viz.armview as av
from lelib import bodies
from lelib.models import PAPER_3DOF_DEFAULTS as P, load_model


def edges(V):
    """Edge lengths of a box given by its 8 vertices (sorted)."""
    c = V.mean(axis=0)
    _, s, _ = np.linalg.svd(V - c)
    # for a box, the singular values of the centred vertices are √8·(edge/2)
    return np.sort(2 * s / np.sqrt(8))


def H(body):
    return np.array(body.H.evalf().tolist(), dtype=float)


def test_equivalent_box_of_a_box_is_the_box():
    V = av.equivalent_box(H(bodies.box(3.0, (0.4, 0.1, 0.2), center=(0.1, -0.2, 0.3))))
    np.testing.assert_allclose(edges(V), [0.1, 0.2, 0.4], rtol=1e-12)
    np.testing.assert_allclose(V.mean(axis=0), [0.1, -0.2, 0.3], atol=1e-15)


def test_equivalent_box_of_the_tube_and_the_point_mass():
    R, l = 0.08, 0.6
    V = av.equivalent_box(H(bodies.thin_tube(8.0, R, l, axis="z", origin="start")))
    # a thin wall: ∫x² dm = m R²/2 → edge √(12 · R²/2) = √6 R; along the axis the length itself
    np.testing.assert_allclose(edges(V), sorted([np.sqrt(6) * R, np.sqrt(6) * R, l]), rtol=1e-12)
    assert V[:, 2].min() == pytest.approx(0.0, abs=1e-15) and V[:, 2].max() == pytest.approx(l)
    Vp = av.equivalent_box(H(bodies.point_mass(2.0, (0.25, 0, 0))))
    np.testing.assert_allclose(Vp, np.tile([0.25, 0, 0], (8, 1)), atol=1e-15)
    with pytest.raises(ValueError, match="mass"):
        av.equivalent_box(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="4×4"):
        av.equivalent_box(np.eye(3))


def test_arm_geometry_of_the_paper_arm():
    arm = load_model("paper-3dof").numeric()
    rng = np.random.default_rng(7)
    Q = rng.uniform([-3, 0, -3], [3, 0.6, 3], (20, 3))
    g = av.arm_geometry(arm, Q)
    q1, q2, q3 = Q.T
    u = np.stack([np.cos(q1), np.sin(q1), np.zeros_like(q1)], -1)
    # joint 2 at height l1 on the axis, frame 2 (the bar's centre) q2 out, joint 3 l2 beyond it
    np.testing.assert_allclose(g["joints"][:, 1], np.tile([0, 0, P["l1"]], (20, 1)), atol=1e-12)
    np.testing.assert_allclose(g["frames"][:, 1, :3, 3], q2[:, None] * u + [0, 0, P["l1"]], atol=1e-12)
    np.testing.assert_allclose(g["joints"][:, 2], (q2 + P["l2"])[:, None] * u + [0, 0, P["l1"]], atol=1e-12)
    rho = P["l2"] + q2 + P["l3"] * np.cos(q3)
    np.testing.assert_allclose(g["coms"][:, 2], rho[:, None] * u + np.outer(P["l1"] + P["l3"] * np.sin(q3), [0, 0, 1]),
                               atol=1e-12)
    # joint axes: z0, the slide direction, and the wrist axis −y2 (horizontal, ⟂ the arm)
    np.testing.assert_allclose(g["axes"][:, 0], np.tile([0, 0, 1.0], (20, 1)), atol=1e-12)
    np.testing.assert_allclose(g["axes"][:, 1], u, atol=1e-12)
    np.testing.assert_allclose(g["axes"][:, 2], -np.stack([-np.sin(q1), np.cos(q1), 0 * q1], -1), atol=1e-12)
    one = av.arm_geometry(arm, Q[3])
    for k in g:
        np.testing.assert_allclose(one[k], g[k][3])
    centre, half = av.view_box(arm, q=Q)
    pts = np.concatenate([g["skeleton"].reshape(-1, 3), g["boxes"].reshape(-1, 3)])
    assert np.all(np.abs(pts - centre) <= half + 1e-12)


def test_joint_ranges_and_errors():
    arm = load_model("paper-3dof").numeric()
    rg = av.joint_ranges(arm, {"q2": (0, 0.6)})
    assert rg[0] == (-np.pi, np.pi) and rg[1] == (0.0, 0.6)
    with pytest.raises(ValueError, match="q7"):
        av.joint_ranges(arm, {"q7": (0, 1)})
    with pytest.raises(ValueError, match="symbolic|numbers"):
        av.arm_geometry(load_model("paper-3dof"), [0, 0, 0])


def test_docstring_examples():
    res = doctest.testmod(av)
    assert res.attempted > 0 and res.failed == 0
