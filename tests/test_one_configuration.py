"""One configuration at a time (a slider, a simulation step): the lean N = 1 paths give
the numbers of the batched paths, and bad input still gets its clear error.

* the direct engine's one-configuration chain (:func:`lelib._numeric._chain_one`, fewest
  numpy calls) against the batched chain of the same configurations, for several arms —
  the paper's (a prismatic joint), PUMA 560, random chains with prismatic joints and
  mixed conventions, a single joint — every field, the per-link parts, the loads and Q_D
  served from the same one-configuration chain;
* the compiled model's one-configuration entry against its batched call (C and numpy);
* the simulation's stages straight into the generated code (parameters as arguments
  included) against the direct path;
* the forward-dynamics kernel's totals built without the velocity products.

The batched paths themselves are checked against Pinocchio, sympy.physics.mechanics and the
paper in tests/test_ref_*.py.  No test here asserts a time.
"""
from __future__ import annotations

import os
import tempfile

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib import _numeric, _symbolic
from lelib.analysis.simulation import simulate
from lelib.compiled import compile_model
from lelib.compiled import native
from lelib.dynamics import dynamics_terms
from lelib.models import load_model

FIELDS = ("M", "S", "K", "QG", "h")
LINK_FIELDS = ("M_links", "S_links", "K_links", "QG_links", "h_links")


def _with_prismatic(rng, chain, n, convention="mixed"):
    """A random chain of ``convention`` with at least one prismatic and one revolute joint."""
    while True:
        model, spec = chain(rng, n, convention)
        kinds = {L["kind"] for L in spec["links"]}
        if kinds == {"revolute", "prismatic"}:
            return model


def _arms(rng, chain):
    one_joint = lelib.Model([lelib.Link.dh(a=0.4, alpha=0.3, d=0.1, joint="revolute",
                                           body=lelib.point_mass(1.5, (0.2, 0.1, 0.0)))],
                            name="one-joint")
    # 18 joints: past _numeric.ONE_DOT_MAX_N, the stacked products of one configuration
    return [load_model("paper-3dof").numeric(), load_model("puma560"),
            _with_prismatic(rng, chain, 5), _with_prismatic(rng, chain, 7, "explicit"),
            one_joint, _with_prismatic(rng, chain, 18)]


@pytest.fixture
def counted(monkeypatch):
    """Counts the calls of the one-configuration chain (the lean path was taken)."""
    calls = []
    real = _numeric._chain_one
    monkeypatch.setattr(_numeric, "_chain_one", lambda arr, q: calls.append(1) or real(arr, q))
    return calls


def test_the_one_configuration_path_equals_the_batch(rng, chain, rel, counted):
    for m in _arms(rng, chain):
        Q, V, A = rng.uniform(-1.5, 1.5, (3, 9, m.n))
        batch = dynamics_terms(m, Q, per_link=True)
        assert not counted, "a batch of 9 went through the one-configuration chain"
        qd_batch = lelib.Q_D(m, Q, V, A)
        for i in (0, 4, 8):
            fresh = load_model(m.name) if m.name == "puma560" else m
            fresh.cache.pop("memo", None)
            one = dynamics_terms(fresh, Q[i])
            assert counted, m.name
            for k in FIELDS:
                assert getattr(one, k).shape == getattr(batch, k).shape[1:], (m.name, k)
                rel(getattr(one, k), getattr(batch, k)[i], rtol=1e-12, atol=1e-15)
            np.testing.assert_array_equal(one.M, one.M.T)       # symmetric as it stands
            # the caller's arrays: the next call at the same configuration is not touched
            one.M[:] = 0.0
            rel(dynamics_terms(fresh, Q[i]).M, batch.M[i], rtol=1e-12, atol=1e-15)
            assert not fresh.cache.get("memo")
            # M, S, K, Q_G one by one: the memo's one-configuration chain, shared
            n_chains = len(counted)
            for k, f in (("M", lelib.M), ("S", lelib.S), ("K", lelib.K), ("QG", lelib.Q_G)):
                rel(f(fresh, Q[i]), getattr(batch, k)[i], rtol=1e-12, atol=1e-15)
            assert len(counted) == n_chains + 1, m.name
            # the per-link parts, Q_D and the loads from the same remembered configuration
            for k in LINK_FIELDS[:4]:
                f = getattr(lelib, k.replace("QG", "Q_G"))
                rel(f(fresh, Q[i]), getattr(batch, k)[i], rtol=1e-12, atol=1e-15)
            rel(dynamics_terms(fresh, Q[i], per_link=True).h_links, batch.h_links[i],
                rtol=1e-12, atol=1e-15)
            rel(lelib.Q_D(fresh, Q[i], V[i], A[i]), qd_batch[i], rtol=1e-12, atol=1e-15)
            rel(lelib.C(fresh, Q[i], V[i]), lelib.C(m, Q, V)[i], rtol=1e-12, atol=1e-15)
            load = lelib.Load(link=m.n, force=(1.0, -2.0, 3.0), moment=(0.1, 0.2, -0.3),
                              point=(0.05, 0.0, 0.1))
            rel(lelib.Q_F(fresh, Q[i], load), lelib.Q_F(m, Q, load)[i], rtol=1e-12, atol=1e-15)
            counted.clear()


def test_the_one_configuration_path_reproduces_the_papers_printed_coefficients(rng):
    """m311, s331, k312 and QG3 of the paper (section 4) at one configuration — numbers lelib
    did not compute, through the lean path."""
    arm = load_model("paper-3dof")
    vals = {s.name: float(v) for s, v in arm.defaults.items()}
    num = arm.numeric()
    m3, l2, l3, g = vals["m3"], vals["l2"], vals["l3"], vals["g"]
    for q in rng.uniform(-1, 1, (4, 3)):
        t = dynamics_terms(num, q)
        r = q[1] + l2 + l3 * np.cos(q[2])
        m1, R1, m2, a2 = vals["m1"], vals["R1"], vals["m2"], vals["a2"]
        m11 = m1 * R1 ** 2 + m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q[1] ** 2) + m3 * r ** 2
        np.testing.assert_allclose(t.M[0, 0], m11, rtol=1e-12)
        np.testing.assert_allclose(t.S[2, 0], m3 * l3 * r * np.sin(q[2]), rtol=1e-12)
        np.testing.assert_allclose(t.K[0, 1], -m3 * l3 * r * np.sin(q[2]), rtol=1e-12)
        np.testing.assert_allclose(t.QG[2], -m3 * g * l3 * np.cos(q[2]), rtol=1e-12)


@pytest.mark.parametrize("q, error, words", [
    ([0.1, 0.2], ValueError, "expected 3 values"),
    ([0.1, np.nan, 0.2], ValueError, "finite"),
    ([0.1, np.inf, 0.2], ValueError, "finite"),
    (np.array([1, 2, 3]), None, None),                 # integers are numbers
    ("0.1 0.2 0.3", TypeError, "q"),
    ([True, False, True], TypeError, "q"),
])
def test_bad_input_at_one_configuration_is_still_named(q, error, words):
    arm = load_model("paper-3dof").numeric()
    for f in (lambda x: dynamics_terms(arm, x), lambda x: lelib.M(arm, x),
              lambda x: lelib.Q_D(arm, x, np.zeros(3), np.zeros(3))):
        if error is None:
            r = f(q)
            assert all(np.all(np.isfinite(a)) for a in
                       (r.arrays().values() if hasattr(r, "arrays") else [r]))
            continue
        with pytest.raises(error, match=words):
            f(q)


# ---------------------------------------------------------------------------------------
# the compiled model at one configuration
# ---------------------------------------------------------------------------------------
@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("LELIB_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _backends():
    return ["numpy"] + (["c"] if native.compiler() is not None else [])


@pytest.mark.parametrize("backend", _backends())
def test_compiled_one_configuration_equals_its_batch(backend, rng, chain, rel, cache):
    for m in (load_model("paper-3dof").numeric(), _with_prismatic(rng, chain, 4)):
        cm = compile_model(m, outputs=("M", "S", "K", "QG", "QD", "FD"), backend=backend)
        assert cm.backend == backend
        Q, V, A = rng.uniform(-1.5, 1.5, (3, 5, m.n))
        batch = cm.terms(Q)
        ref = dynamics_terms(m, Q)
        for i in range(5):
            one = cm.terms(Q[i])
            for k in ("M", "S", "K", "QG"):
                assert getattr(one, k).shape == getattr(batch, k).shape[1:]
                rel(getattr(one, k), getattr(batch, k)[i], rtol=1e-12, atol=1e-15)
                rel(getattr(one, k), getattr(ref, k)[i], rtol=1e-10, atol=1e-13)
                rel(getattr(cm, k.replace("QG", "Q_G"))(Q[i]), getattr(batch, k)[i],
                    rtol=1e-12, atol=1e-15)
            rel(cm.Q_D(Q[i], V[i], A[i]), cm.Q_D(Q, V, A)[i], rtol=1e-12, atol=1e-15)
            rel(cm.forward_dynamics(Q[i], V[i]), cm.forward_dynamics(Q, V)[i], rtol=1e-12,
                atol=1e-15)
        # the results are the caller's: changing one leaves the next call alone
        one = cm.terms(Q[0])
        one.M[:] = 0.0
        assert np.abs(cm.terms(Q[0]).M).max() > 0
        with pytest.raises(ValueError, match="finite"):
            cm.terms(np.full(m.n, np.nan))
        with pytest.raises(ValueError, match=f"expected {m.n} values"):
            cm.terms(np.zeros(m.n + 1))
        with pytest.raises(TypeError, match="q"):
            cm.M("0 0 0")


# ---------------------------------------------------------------------------------------
# the simulation's stages straight into the generated code
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("backend", _backends())
def test_compiled_simulation_stages_equal_the_direct_path(backend, rng, chain, rel, cache):
    """The RK4 stages of a compiled model go straight into the generated code — the whole
    integration in C for a constant drive, stage by stage for a drive function — and give
    the direct path's motion."""
    m = _with_prismatic(rng, chain, 4)
    cm = compile_model(m, outputs=("FD",), backend=backend)
    q0, qd0, tau = rng.uniform(-1, 1, (3, m.n))
    ref = simulate(m, q0, qd0, 0.05, 0.01, drive=tau)
    for drive in (tau, lambda t, q, qd: tau):
        sim = simulate(cm, q0, qd0, 0.05, 0.01, drive=drive)
        rel(sim.q, ref.q, rtol=1e-10, atol=1e-13)
        rel(sim.qdd, ref.qdd, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("backend", _backends())
def test_accelerations_without_values_take_the_defaults(backend, rng, rel, cache):
    """With parameters as arguments, the unchecked step (``accelerations``, ``integrate``)
    uses the defaults when given no values — never what a previous call left behind."""
    arm = load_model("paper-3dof")
    num = arm.numeric()
    cm = compile_model(arm, outputs=("FD",), params="arguments", backend=backend)
    q, qd, tau = rng.uniform(-1, 1, (3, 1, 3))
    cm.forward_dynamics(q[0], qd[0], tau[0], m3=7.0)         # other values first
    ref = lelib.forward_dynamics(num, q, qd, tau)
    rel(cm.accelerations(q, qd, tau), ref, rtol=1e-10, atol=1e-13)
    run = cm.integrate(q, qd, tau, np.full(3, 0.01))
    if backend == "c":
        rel(run[0][-1, 0], simulate(num, q[0], qd[0], 0.03, 0.01, drive=tau[0]).q[-1],
            rtol=1e-10, atol=1e-13)
    else:
        assert run is None


@pytest.mark.parametrize("backend", _backends())
def test_a_diverging_compiled_simulation_says_so(backend, cache):
    arm = load_model("planar-2r", numeric=True)
    cm = compile_model(arm, outputs=("FD",), backend=backend)
    with pytest.raises(ValueError, match="not finite"):
        simulate(cm, [0.1, 0.2], [0.0, 0.0], 1.0, 0.1, drive=lambda t, q, qd: np.full(2, 1e300))


def test_a_c_build_without_cache_leaves_no_directory(tmp_path, monkeypatch, rng, rel):
    if native.compiler() is None:
        pytest.fail("no C compiler on this machine: install gcc (.ci/run does)")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    arm = load_model("planar-2r", numeric=True)
    cm = compile_model(arm, cache=False, backend="c")
    assert cm.backend == "c"
    assert not [p for p in os.listdir(tmp_path) if p.startswith("lelib-native-")]
    q = rng.uniform(-1, 1, (3, 2))
    rel(cm.M(q), lelib.M(arm, q), rtol=1e-12, atol=1e-15)


def test_forward_dynamics_totals_without_velocity_products():
    """M alone (the forward dynamics' kernel) builds no velocity products; it is the M of
    the full totals."""
    p = load_model("puma560")
    qs = tuple(p.q)
    only = _symbolic.composite_totals(p, qs, parts=("M",))
    assert only.h is None and only.QG is None
    full = _symbolic.composite_totals(load_model("puma560"), qs)
    f = sp.lambdify(qs, [only.M, full.M], "numpy")
    a, b = f(*np.linspace(-1, 1, 6))
    np.testing.assert_allclose(np.asarray(a, float), np.asarray(b, float), rtol=1e-13, atol=1e-14)
