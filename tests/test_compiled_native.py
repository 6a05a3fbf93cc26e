"""The compiled fast paths against the references: the C backend, the O(n) inverse dynamics
and the forward dynamics of the generated code, the RK4 integration in C, the direct engine
beyond the generated-code limit, and the fall-back when no C compiler exists.

Each fast path is checked against numbers it did not compute: Pinocchio's own ``rnea`` and
``aba`` on the same chain, and the direct path (itself checked against Pinocchio and the
paper in tests/test_ref_*.py).  The suite's default backend is numpy (tests/conftest.py);
the tests here ask for C explicitly and need a C compiler (``.ci/run`` installs gcc); without
one they fail saying so rather than pass unseen.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")   # the peer; installed by the test extra

import lelib
from lelib.analysis.simulation import simulate
from lelib.compiled import compile_model
from lelib.compiled import model as compiled_model
from lelib.compiled import native
from lelib.models import load_model

@pytest.fixture
def _cc():
    assert native.compiler() is not None, "no C compiler on this machine: install gcc (.ci/run does)"


needs_cc = pytest.mark.usefixtures("_cc")
FAST = ("M", "S", "K", "QG", "QD", "FD")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("LELIB_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _states(rng, N, n):
    return rng.uniform(-2, 2, (N, n)), rng.uniform(-2, 2, (N, n)), rng.uniform(-3, 3, (N, n))


def _pinocchio(pm, q, v, a):
    pd = pm.createData()
    tau = np.array([pin.rnea(pm, pd, *s).copy() for s in zip(q, v, a)])
    acc = np.array([pin.aba(pm, pd, *s).copy() for s in zip(q, v, tau)])
    return tau, acc


@needs_cc
@pytest.mark.parametrize("conv", ["dh", "mixed"])
def test_c_backend_matches_pinocchio_and_the_direct_path(conv, rng, chain, to_pinocchio, rel,
                                                         cache):
    """C kernels: Q_D against Pinocchio's rnea, q̈ against its aba, M S K Q_G against the
    direct path — in a batch and for one configuration (the scalar entry point)."""
    model, spec = chain(rng, 5, conv)
    pm = to_pinocchio(spec)
    cm = compile_model(model, outputs=FAST + ("M_links",), backend="c")
    assert cm.backend == "c" and cm.native_error is None
    q, v, a = _states(rng, 6, 5)
    tau, acc = _pinocchio(pm, q, v, a)
    rel(cm.Q_D(q, v, a), tau, rtol=1e-10)
    rel(cm.forward_dynamics(q, v, tau), a, rtol=1e-8)
    for f in ("M", "S", "K", "Q_G", "M_links"):
        rel(getattr(cm, f)(q), getattr(lelib, f)(model, q), rtol=1e-12)
        rel(getattr(cm, f)(q[2]), getattr(lelib, f)(model, q[2]), rtol=1e-12)
    rel(cm.Q_D(q[3], v[3], a[3]), tau[3], rtol=1e-10)
    rel(cm.forward_dynamics(q[3], v[3], tau[3]), a[3], rtol=1e-8)


@needs_cc
def test_c_and_numpy_backends_agree_on_puma560(rng, rel, cache):
    """Both printings of the same program agree to rounding (no -ffast-math), and with the
    direct path's O(n) inverse dynamics."""
    m = load_model("puma560")
    c = compile_model(m, outputs="all", backend="c")
    py = compile_model(m, outputs="all", backend="numpy")
    assert (c.backend, py.backend) == ("c", "numpy")
    q, v, a = _states(rng, 40, 6)
    for f in ("M", "S", "K", "Q_G", "M_links", "S_links", "K_links", "Q_G_links"):
        rel(getattr(c, f)(q), getattr(py, f)(q), rtol=1e-13)
    rel(c.Q_D(q, v, a), py.Q_D(q, v, a), rtol=1e-13)
    rel(c.Q_D(q, v, a), lelib.Q_D(m, q, v, a), rtol=1e-12)
    rel(c.forward_dynamics(q, v, a), py.forward_dynamics(q, v, a), rtol=1e-11)


@needs_cc
def test_c_parameters_as_arguments(rng, rel, cache):
    """Parameters kept as arguments reach the C kernels: scalar and one value per
    configuration, each row as the direct path of that numeric model."""
    sym = load_model("paper-3dof")
    cm = compile_model(sym, outputs=("M", "QD", "FD"), params="arguments", backend="c")
    q, v, a = _states(rng, 4, 3)
    rel(cm.Q_D(q, v, a, m3=2.5), lelib.Q_D(sym.numeric(m3=2.5), q, v, a), rtol=1e-12)
    m3 = np.array([1.0, 2.0, 3.0, 4.0])
    got = cm.M(q, m3=m3)
    for s in range(4):
        rel(got[s], lelib.M(sym.numeric(m3=float(m3[s])), q[s]), rtol=1e-12)
    tau = lelib.Q_D(sym.numeric(m3=2.5), q, v, a)
    rel(cm.forward_dynamics(q, v, tau, m3=2.5), a, rtol=1e-9)


@needs_cc
def test_rk4_in_c_is_the_python_integration(rng, rel, cache):
    """simulate() with a C-compiled model (constant drive: the whole integration in C) gives
    the trajectory of the direct model stepped in Python."""
    m = load_model("puma560")
    cm = compile_model(m, outputs=("FD",), backend="c")
    q0 = rng.uniform(-1, 1, (3, 6))
    qd0 = rng.uniform(-0.3, 0.3, (3, 6))
    tau = -lelib.Q_G(m, q0) + rng.uniform(-0.05, 0.05, (3, 6))    # held near its start
    fast = simulate(cm, q0, qd0, 0.2, 0.01, drive=tau)
    slow = simulate(m, q0, qd0, 0.2, 0.01, drive=tau)
    np.testing.assert_array_equal(fast.t, slow.t)
    for k in ("q", "qd", "qdd"):
        rel(getattr(fast, k), getattr(slow, k), rtol=1e-9)


def test_no_compiler_falls_back_to_numpy_said_once(rng, rel, cache, monkeypatch):
    """Without a C compiler 'auto' uses the numpy code (one RuntimeWarning per process, not
    one per model), 'c' is refused with the fix, and the numbers are the same."""
    monkeypatch.setenv("CC", "/nonexistent/lelib-test-cc")
    monkeypatch.setattr(compiled_model, "_fallback_said", False)
    assert native.compiler() is None
    m = load_model("paper-3dof").numeric()
    with pytest.warns(RuntimeWarning, match="no C compiler.*numpy code.*said once"):
        cm = compile_model(m, outputs=("M", "QD"), backend="auto")
    assert cm.backend == "numpy" and "no C compiler" in cm.native_error
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = compile_model(m, outputs=("QG",), backend="auto", cache=False)
    assert again.backend == "numpy"
    with pytest.raises(RuntimeError, match="backend='c': no C compiler .*set CC"):
        compile_model(m, outputs=("M",), backend="c")
    q, v, a = _states(rng, 5, 3)
    rel(cm.Q_D(q, v, a), lelib.Q_D(m, q, v, a), rtol=1e-12)
    rel(cm.M(q[0]), lelib.M(m, q[0]), rtol=1e-12)


@needs_cc
def test_a_failing_compiler_falls_back_too(rng, rel, tmp_path, cache, monkeypatch):
    """A compiler that exists but fails (here: one that always exits 1) is a fall-back with
    its message, not a traceback."""
    fake = tmp_path / "badcc"
    fake.write_text("#!/bin/sh\necho 'badcc: internal error' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    monkeypatch.setattr(compiled_model, "_fallback_said", False)
    m = load_model("paper-3dof").numeric()
    with pytest.warns(RuntimeWarning, match="badcc: internal error"):
        cm = compile_model(m, outputs=("M",), backend="auto", cache=False)
    assert cm.backend == "numpy"
    q = rng.uniform(-1, 1, (3, 3))
    rel(cm.M(q), lelib.M(m, q), rtol=1e-12)
    with pytest.raises(RuntimeError, match="backend='c': .*badcc: internal error"):
        compile_model(m, outputs=("M",), backend="c", cache=False)


def test_backend_from_the_environment(cache, monkeypatch):
    m = load_model("paper-3dof").numeric()
    monkeypatch.setenv(compiled_model.BACKEND_VARIABLE, "numpy")
    assert compile_model(m, outputs=("QG",)).backend == "numpy"
    monkeypatch.setenv(compiled_model.BACKEND_VARIABLE, "fortran")
    with pytest.raises(ValueError, match="LELIB_COMPILED_BACKEND: expected one of"):
        compile_model(m, outputs=("QG",))


def test_beyond_the_generated_code_limit_the_direct_engine(rng, chain, to_pinocchio, rel, cache,
                                                          monkeypatch):
    """A chain of more joints than MAX_GENERATED_JOINTS is evaluated by the direct engine:
    no code generated, the same methods, Pinocchio's numbers; one value per configuration is
    refused there with the reason."""
    monkeypatch.setattr(compiled_model, "MAX_GENERATED_JOINTS", {"c": 2, "numpy": 2})
    model, spec = chain(rng, 5, "mixed")
    pm = to_pinocchio(spec)
    cm = compile_model(model, outputs="all")
    assert cm.backend == "direct" and cm.source is None and "n = 5 > 2" in cm.native_error
    q, v, a = _states(rng, 4, 5)
    tau, acc = _pinocchio(pm, q, v, a)
    rel(cm.Q_D(q, v, a), tau, rtol=1e-10)
    rel(cm.forward_dynamics(q, v, tau), a, rtol=1e-8)
    for f in ("M", "S", "K", "Q_G", "M_links", "S_links", "K_links", "Q_G_links"):
        rel(getattr(cm, f)(q), getattr(lelib, f)(model, q), rtol=1e-13)
    t = cm.terms(q[1], per_link=True)
    rel(t.M, lelib.M(model, q[1]), rtol=1e-13)
    rel(t.K_links, lelib.K_links(model, q[1]), rtol=1e-13)
    sim = simulate(cm, q[0], v[0], 0.05, 0.01)
    ref = simulate(model, q[0], v[0], 0.05, 0.01)
    rel(sim.q, ref.q, rtol=1e-12)
    # parameters as arguments: scalar values are the numeric model's, arrays are refused
    sym = load_model("paper-3dof")
    cs = compile_model(sym, outputs=("M", "QD"), params="arguments")
    assert cs.backend == "direct" and "m3" in cs.parameters
    rel(cs.M(q[:, :3], m3=2.5), lelib.M(sym.numeric(m3=2.5), q[:, :3]), rtol=1e-13)
    with pytest.raises(ValueError, match="one value per configuration needs generated code"):
        cs.M(q[:, :3], m3=np.ones(4))
