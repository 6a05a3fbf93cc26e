"""Shared fixtures for the reference tests: random physically valid chains and their
Pinocchio twins, built independently of lelib's numeric path (only the fixed transforms
and the link parameters are shared, never a computed quantity)."""
from __future__ import annotations

import os

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.bodies import Body
from lelib.model import Link, Model
# The Pinocchio twin is built from the parameters alone (lelib.peers); Pinocchio's own
# recursive algorithms then compute everything the tests compare with.
from lelib.peers import model_spec as spec_from_model
from lelib.peers import pinocchio_from_spec as pinocchio_model

# The course's nbgrader_config.py gives ps1–ps3 per-student variants, which need the course
# secret; the tests of the paper's arm run with variants off (the variant tests switch them on).
os.environ.setdefault("LELIB_VARIANTS", "off")



def pytest_configure(config):
    """Compiled models in the suite use the generated numpy code (kernels started by the
    tests inherit it): a C build into each test's private cache would add seconds to every
    test; tests/test_compiled_native.py asks for the C backend explicitly.  Set here, not at
    import: benchmarks/peers.py imports this module and must keep the machine's backend."""
    os.environ.setdefault("LELIB_COMPILED_BACKEND", "numpy")


# ---------------------------------------------------------------------------------------
# random chains
# ---------------------------------------------------------------------------------------
def random_rotation(rng):
    """A uniformly random rotation matrix (QR of a Gaussian matrix, sign-fixed)."""
    Q, R = np.linalg.qr(rng.standard_normal((3, 3)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


def random_transform(rng, reach=0.4):
    T = np.eye(4)
    T[:3, :3] = random_rotation(rng)
    T[:3, 3] = rng.uniform(-reach, reach, 3)
    return T


def random_unit(rng):
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


def random_body(rng):
    """Mass, centre of mass and inertia about the centre of mass of a physical body.

    The principal moments come from positive second moments (x̄², ȳ², z̄²) of some mass
    distribution, ``I1 = ȳ² + z̄²`` etc., so they are positive and satisfy the triangle
    inequalities; a random rotation makes the tensor full.
    """
    m = rng.uniform(0.3, 5.0)
    c = rng.uniform(-0.3, 0.3, 3)
    s = m * rng.uniform(0.001, 0.05, 3)
    I_principal = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    R = random_rotation(rng)
    return m, c, R @ np.diag(I_principal) @ R.T


def random_chain(rng, n, convention="mixed", gravity=None, massless=()):
    """A random n-joint chain: revolute/prismatic joints, links by ``convention``.

    ``convention``: ``'dh'`` (standard), ``'mdh'`` (modified), ``'explicit'`` (arbitrary
    fixed transforms before and after a motion about/along an arbitrary unit axis) or
    ``'mixed'`` (each link drawn from the three).  Links listed in ``massless`` (1-based)
    carry no body.  Returns ``(model, spec)``: ``spec`` lists, per link, the joint kind,
    the unit axis, the fixed transforms before/after the motion and (m, c, I_c).
    """
    if gravity is None:
        gravity = rng.uniform(-10, 10, 3)
    links, spec = [], []
    for i in range(n):
        kind = "revolute" if rng.random() < 0.6 else "prismatic"
        conv = rng.choice(["dh", "mdh", "explicit"]) if convention == "mixed" else convention
        body = None if (i + 1) in massless else random_body(rng)
        lbody = (Body.from_inertia(body[0], body[1], body[2]) if body is not None
                 else lelib.massless())
        if conv in ("dh", "mdh"):
            a, d = rng.uniform(-0.5, 0.5, 2)
            alpha, theta = rng.uniform(-np.pi, np.pi, 2)
            L = getattr(Link, conv)(a=a, alpha=alpha, d=d, theta=theta, joint=kind, body=lbody)
            # the same link, written out independently of lelib's constructors
            Rz, Rx = _rz(theta), _rx(alpha)
            Tz, Tx = _tr(0, 0, d), _tr(a, 0, 0)
            if conv == "dh":        # A = Rz(θ+q) Tz(d+q) Tx(a) Rx(α): motion first
                before, after = np.eye(4), Rz @ Tz @ Tx @ Rx
            else:                   # A = Rx(α) Tx(a) Rz(θ+q) Tz(d+q): motion last
                before, after = Rx @ Tx @ Rz @ Tz, np.eye(4)
            axis = np.array([0.0, 0.0, 1.0])
        else:
            before, after = random_transform(rng), random_transform(rng)
            axis = random_unit(rng)
            L = Link.explicit(kind, tuple(axis), before=before, after=after, body=lbody)
        links.append(L)
        spec.append(dict(kind=kind, axis=axis, before=before, after=after, body=body))
    model = Model(links, gravity=tuple(gravity), name=f"random-{n}-{convention}")
    return model, dict(links=spec, gravity=np.asarray(gravity, float))


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def _rx(t):
    c, s = np.cos(t), np.sin(t)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def _tr(x, y, z):
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


def assert_rel(actual, reference, rtol=1e-9, atol=1e-12):
    """``|actual − reference| ≤ rtol · max|reference| + atol`` elementwise: relative to the
    scale of the reference array, so entries that are zero by structure are held to it too;
    ``atol`` only covers arrays that are zero as a whole (e.g. C of a single joint)."""
    actual, reference = np.asarray(actual, float), np.asarray(reference, float)
    assert actual.shape == reference.shape, (actual.shape, reference.shape)
    scale = float(np.abs(reference).max(initial=0.0))
    err = float(np.abs(actual - reference).max(initial=0.0))
    assert err <= rtol * scale + atol, f"max error {err:.3e} > {rtol:g} × scale {scale:.3e} + {atol:g}"


@pytest.fixture
def chain():
    """Factory ``chain(rng, n, convention='mixed', gravity=None, massless=())``."""
    return random_chain


@pytest.fixture
def to_pinocchio():
    """Factory ``to_pinocchio(spec) -> pinocchio.Model``."""
    return pinocchio_model


@pytest.fixture
def spec_of():
    """Factory ``spec_of(model)``: a numeric model's parameters for ``to_pinocchio``."""
    return spec_from_model


@pytest.fixture
def rel():
    """``rel(actual, reference, rtol=1e-9)``: assert closeness relative to the reference's scale."""
    return assert_rel


@pytest.fixture
def rng(request):
    """A numpy RNG seeded from the test's name: deterministic, different per test."""
    seed = sum(ord(ch) * (i + 1) for i, ch in enumerate(request.node.name)) % 2 ** 32
    return np.random.default_rng(seed)


@pytest.fixture(autouse=True, scope="session")
def private_progress_record(tmp_path_factory):
    """Self-checks that the tests run in notebook kernels keep their progress record
    (lelib.teach.progress) in a temporary directory — never in the user's own data directory.
    Set in the environment, so that every kernel and subprocess inherits it."""
    import os
    path = tmp_path_factory.mktemp("lelib-data")
    old = os.environ.get("LELIB_DATA_DIR")
    os.environ["LELIB_DATA_DIR"] = str(path)
    yield path
    if old is None:
        os.environ.pop("LELIB_DATA_DIR", None)
    else:
        os.environ["LELIB_DATA_DIR"] = old
