"""Pseudo-inertia matrices against their definition H = ∫ r rᵀ dm and textbook inertias."""
import numpy as np
import pytest
import sympy as sp

from lelib import bodies


def _H_by_sampling(points, masses):
    """H = Σ m r rᵀ for a cloud of point masses (an independent discretisation)."""
    r = np.hstack([points, np.ones((len(points), 1))])
    return np.einsum("n,ni,nj->ij", masses, r, r)


def test_box_against_a_fine_point_cloud():
    sx, sy, sz, m = 0.4, 0.2, 0.1, 3.0
    c = np.array([0.1, -0.2, 0.05])
    k = 40
    g = [(np.arange(k) + 0.5) / k - 0.5 for _ in range(3)]
    X, Y, Z = np.meshgrid(g[0] * sx, g[1] * sy, g[2] * sz, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1) + c
    H_ref = _H_by_sampling(pts, np.full(len(pts), m / len(pts)))
    H = np.array(bodies.box(m, (sx, sy, sz), c).H.evalf(), dtype=float)
    # midpoint rule: second moments exact up to O(1/k²) relative
    np.testing.assert_allclose(H, H_ref, rtol=2e-3, atol=1e-12)


def test_thin_tube_and_rod_against_point_clouds():
    m, R, L = 2.0, 0.1, 0.6
    k = 400
    th = 2 * np.pi * (np.arange(k) + 0.5) / k
    z = L * ((np.arange(k) + 0.5) / k)            # origin='start': tube along +z from the frame
    T, Zg = np.meshgrid(th, z, indexing="ij")
    pts = np.stack([R * np.cos(T).ravel(), R * np.sin(T).ravel(), Zg.ravel()], 1)
    H_ref = _H_by_sampling(pts, np.full(len(pts), m / len(pts)))
    H = np.array(bodies.thin_tube(m, R, L, axis="z", origin="start").H.evalf(), dtype=float)
    np.testing.assert_allclose(H, H_ref, rtol=1e-4, atol=1e-12)
    x = L * ((np.arange(k) + 0.5) / k) - L        # origin='end': rod along -x up to the frame
    pts = np.stack([x, 0 * x, 0 * x], 1)
    H_ref = _H_by_sampling(pts, np.full(k, m / k))
    H = np.array(bodies.slender_rod(m, L, axis="x", origin="end").H.evalf(), dtype=float)
    np.testing.assert_allclose(H, H_ref, rtol=1e-5, atol=1e-12)


def test_textbook_moments_of_primitives():
    m, R, L = sp.symbols("m R L", positive=True)
    assert sp.simplify(bodies.solid_cylinder(m, R, L).inertia - sp.diag(m * (3 * R**2 + L**2) / 12,
                                                                       m * (3 * R**2 + L**2) / 12,
                                                                       m * R**2 / 2)) == sp.zeros(3)
    assert sp.simplify(bodies.sphere(m, R).inertia - sp.eye(3) * 2 * m * R**2 / 5) == sp.zeros(3)
    assert sp.simplify(bodies.sphere(m, R, hollow=True).inertia - sp.eye(3) * 2 * m * R**2 / 3) == sp.zeros(3)
    assert sp.simplify(bodies.thin_tube(m, R, L, axis="z").inertia[2, 2] - m * R**2) == 0
    # the paper's tube: only m R² about its axis enters m111
    H = bodies.point_mass(m, (L, 0, 0)).H
    assert H == sp.Matrix([[m * L**2, 0, 0, m * L], [0, 0, 0, 0], [0, 0, 0, 0], [m * L, 0, 0, m]])


def test_round_trip_mass_com_inertia():
    rng = np.random.default_rng(3)
    for _ in range(20):
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        a, b = rng.uniform(0.1, 1.0, 2)
        p = np.array([a, b, rng.uniform(abs(a - b) + 0.01, a + b - 0.01)])  # triangle inequality
        I = Q @ np.diag(p) @ Q.T
        m, c = rng.uniform(0.5, 5), rng.normal(size=3)
        H = bodies.pseudo_inertia(m, c, I)
        m2, c2, I2 = bodies.inertia_from_pseudo(H)
        assert abs(float(m2) - m) < 1e-12
        np.testing.assert_allclose(np.array(c2, dtype=float).ravel(), c, atol=1e-12)
        np.testing.assert_allclose(np.array(I2, dtype=float), I, atol=1e-12)
        # definition: upper block = ∫ r rᵀ = tr(I_o)/2 − I_o
        Io = I + m * (c @ c * np.eye(3) - np.outer(c, c))
        np.testing.assert_allclose(np.array(H[:3, :3], dtype=float), np.trace(Io) / 2 * np.eye(3) - Io,
                                   atol=1e-12)


def test_symbolic_round_trip():
    m, x, Ixx = sp.symbols("m x Ixx", positive=True)
    H = bodies.pseudo_inertia(m, (x, 0, 0), [Ixx, 2 * Ixx, 2 * Ixx, 0, 0, 0])
    mm, c, I = bodies.inertia_from_pseudo(H)
    assert mm == m and c == sp.Matrix([x, 0, 0]) and sp.simplify(I - sp.diag(Ixx, 2 * Ixx, 2 * Ixx)) == sp.zeros(3)


@pytest.mark.parametrize("kw, match", [
    (dict(mass=-1, com=(0, 0, 0), inertia=[1, 1, 1, 0, 0, 0]), "mass must be > 0"),
    (dict(mass=1, com=(0, 0, 0), inertia=[1, 1, 3, 0, 0, 0]), "triangle inequality"),
    (dict(mass=1, com=(0, 0, 0), inertia=[-1, 1, 1, 0, 0, 0]), "positive semi-definite"),
    (dict(mass=1, com=(0, 0), inertia=[1, 1, 1, 0, 0, 0]), "com: expected 3 components"),
    (dict(mass=1, com=(0, 0, 0), inertia=[1, 1, 1]), "inertia: expected a 3×3 matrix"),
    (dict(mass=float("nan"), com=(0, 0, 0), inertia=[1, 1, 1, 0, 0, 0]), "finite"),
    (dict(mass=0, com=(0, 0, 0), inertia=[1, 1, 1, 0, 0, 0]), "mass must be > 0"),
])
def test_invalid_bodies_are_rejected_with_the_field(kw, match):
    with pytest.raises(ValueError, match=match):
        bodies.Body.from_inertia(**kw)


def test_non_symmetric_explicit_pseudo_inertia():
    H = np.eye(4)
    H[0, 1] = 0.5
    with pytest.raises(ValueError, match=r"symmetric.*H\[1,2\]"):
        bodies.Body.from_pseudo_inertia(H)
    with pytest.raises(ValueError, match="4×4"):
        bodies.Body.from_pseudo_inertia(np.eye(3))
    m = sp.Symbol("m", positive=True)
    with pytest.raises(ValueError, match="symmetric"):
        bodies.Body.from_pseudo_inertia(sp.Matrix(4, 4, lambda i, j: m * (i + 2 * j)))


def test_symbolic_body_is_validated_once_numbers_are_given():
    m = sp.Symbol("m", positive=True)
    Ix = sp.Symbol("Ix", positive=True)
    b = bodies.Body.from_inertia(m, (0, 0, 0), [Ix, 1, 1, 0, 0, 0])
    with pytest.raises(ValueError, match="triangle inequality"):
        b.subs({Ix: 5, m: 2})
    assert b.subs({Ix: 1, m: 2}).mass == 2


def test_off_diagonal_inertia_is_the_tensor_entry():
    """``Ixy`` is the inertia-tensor entry −∫xy dm (URDF, Pinocchio), not the product of inertia:
    two point masses m/2 at ±(a, b, 0) have ∫xy dm = m a b, so Ixy = −m a b."""
    a, b, m = 0.3, 0.2, 2.0
    cloud = bodies.point_mass(m / 2, (a, b, 0)).H + bodies.point_mass(m / 2, (-a, -b, 0)).H
    body = bodies.Body.from_inertia(m, (0, 0, 0), [m * b * b, m * a * a, m * (a * a + b * b), -m * a * b, 0, 0])
    assert (body.H - cloud).norm() < 1e-14
    assert float(body.H[0, 1]) == pytest.approx(m * a * b)
