"""The compiled path (lelib.compiled): generated numpy code against the direct path, the
disk cache, parameters as arguments, input validation.

The direct path is itself checked against Pinocchio and the paper's printed coefficients
(tests/test_ref_*.py); here the compiled code must reproduce it to 1e-12 relative on every
quantity, per link and in total, for random chains (revolute and prismatic, every link
convention), PUMA 560 and the paper's arm with its parameters kept as arguments.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.compiled import OUTPUTS, compile_model, model_key
from lelib.dynamics import dynamics_terms
from lelib.models import load_model

RTOL = 1e-12


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A private cache directory through the environment variable (as a user sets it)."""
    d = tmp_path / "cache"
    monkeypatch.setenv("LELIB_CACHE_DIR", str(d))
    return d


def _close(got, ref, scale):
    """``|got − ref| ≤ 1e-12 · max(max|ref|, scale)``: relative to the quantity, or to the
    inertia scale for quantities that are zero up to rounding (S of a single joint)."""
    got, ref = np.asarray(got, float), np.asarray(ref, float)
    assert got.shape == ref.shape, (got.shape, ref.shape)
    tol = RTOL * max(float(np.abs(ref).max(initial=0.0)), scale)
    err = float(np.abs(got - ref).max(initial=0.0))
    assert err <= tol, f"max error {err:.3e} > {tol:.3e}"


def _same_as_direct(cm, model, Q, values=None):
    values = values or {}
    ref = dynamics_terms(model, Q, per_link=True)
    got = cm.terms(Q, per_link=True, **values)
    sM = float(np.abs(ref.M).max())
    sG = sM * float(np.abs(model.arrays.gravity).max())
    for key in ("M", "S", "K", "M_links", "S_links", "K_links", "h_links"):
        _close(getattr(got, key), getattr(ref, key), sM)
    for key in ("QG", "QG_links"):
        _close(getattr(got, key), getattr(ref, key), sG)
    # the single-output kernels agree with the combined ones
    for f, key, s in (("M", "M", sM), ("S", "S", sM), ("K", "K", sM), ("Q_G", "QG", sG),
                      ("M_links", "M_links", sM), ("S_links", "S_links", sM),
                      ("K_links", "K_links", sM), ("Q_G_links", "QG_links", sG)):
        _close(getattr(cm, f)(Q, **values), getattr(ref, key), s)
    return sM


@pytest.mark.parametrize("n, conventions", [(1, ("dh", "mdh", "explicit")),
                                            (2, ("dh", "mdh", "explicit")),
                                            (3, ("dh", "mdh", "explicit", "mixed")),
                                            (5, ("mixed",))])
def test_random_chains_match_direct_path(n, conventions, rng, chain, cache):
    for conv in conventions:
        model, _ = chain(rng, n, conv)
        cm = compile_model(model, outputs="all")
        Q = rng.uniform(-np.pi, np.pi, (40, n))
        sM = _same_as_direct(cm, model, Q)
        qd, qdd = rng.uniform(-2, 2, (2, 40, n))
        _close(cm.Q_D(Q, qd, qdd), lelib.Q_D(model, Q, qd, qdd), sM)


def test_prismatic_and_massless_links(rng, chain, cache):
    model, _ = chain(rng, 4, "explicit", massless=(2,))
    # force prismatic joints (explicit and DH) so the test never degenerates
    from lelib.model import Link, Model
    links = list(model.links)
    links[1] = Link.explicit("prismatic", (0.0, 0.6, 0.8), before=np.eye(4), body=links[1].body)
    links[3] = Link.dh(a=0.2, d=0.1, joint="prismatic", body=links[3].body)
    model = Model(links, gravity=(0.5, -1.0, -9.81), name="prismatic-mix")
    cm = compile_model(model, outputs="all")
    Q = rng.uniform(-1, 1, (25, 4))
    _same_as_direct(cm, model, Q)
    # link 2 carries no body: its per-link parts are exactly zero
    assert np.all(cm.M_links(Q)[:, 1] == 0) and np.all(cm.Q_G_links(Q)[:, 1] == 0)


def test_puma560_matches_direct_path(rng, cache):
    model = load_model("puma560")
    cm = compile_model(model, outputs="all")
    Q = rng.uniform(-np.pi, np.pi, (60, 6))
    sM = _same_as_direct(cm, model, Q)
    qd, qdd = rng.uniform(-2, 2, (2, 60, 6))
    _close(cm.Q_D(Q, qd, qdd), lelib.Q_D(model, Q, qd, qdd), sM)
    # one configuration: the direct path's shapes, without the batch axis
    assert cm.M(Q[0]).shape == (6, 6) and cm.K(Q[0]).shape == (6, 15)
    assert cm.Q_D(Q[0], qd[0], qdd[0]).shape == (6,)
    _close(cm.M(Q[0]), lelib.M(model, Q[0]), sM)


def test_paper_3dof_parameters_as_arguments(rng, cache):
    sym = load_model("paper-3dof")
    cm = compile_model(sym, outputs="all", params="arguments")
    assert cm.parameters == tuple(s.name for s in sym.parameters)
    assert "m3" in cm.parameters and cm.params == "arguments"
    Q = rng.uniform(-1, 1, (30, 3))
    # defaults: the documented numbers
    _same_as_direct(cm, sym.numeric(), Q)
    # scalar overrides
    vals = dict(m3=3.5, l2=0.45, g=9.7)
    sM = _same_as_direct(cm, sym.numeric(**vals), Q, vals)
    qd, qdd = rng.uniform(-2, 2, (2, 30, 3))
    _close(cm.Q_D(Q, qd, qdd, **vals), lelib.Q_D(sym.numeric(**vals), Q, qd, qdd), sM)
    # one value per configuration: each row equals the direct path with that value
    m3 = np.linspace(0.5, 4.0, 30)
    Mb = cm.M(Q, m3=m3)
    for i in (0, 13, 29):
        _close(Mb[i], lelib.M(sym.numeric(m3=m3[i]), Q[i]), sM)


def test_paper_3dof_printed_coefficients_from_compiled_code(rng, cache):
    """An independent check: the paper's printed m311, s331, k312, Q_G3 (section 4)."""
    cm = compile_model(load_model("paper-3dof"), outputs="all", params="arguments")
    p = dict(m1=2.0, m2=3.0, m3=1.5, R1=0.1, l1=0.7, l2=0.4, l3=0.3, a2=0.05, g=9.81)
    Q = rng.uniform(-1, 1, (20, 3))
    q2, q3 = Q[:, 1], Q[:, 2]
    r = p["l2"] + q2 + p["l3"] * np.cos(q3)
    Ml, Sl, Kl = cm.M_links(Q, **p), cm.S_links(Q, **p), cm.K_links(Q, **p)
    np.testing.assert_allclose(Ml[:, 2, 0, 0], p["m3"] * r ** 2, rtol=1e-12)
    np.testing.assert_allclose(Ml[:, 1, 0, 0], p["m2"] * (p["l2"] ** 2 / 3 + p["a2"] ** 2 / 12
                                                          + q2 ** 2), rtol=1e-12)
    np.testing.assert_allclose(Sl[:, 2, 2, 0], p["m3"] * p["l3"] * r * np.sin(q3), rtol=1e-12)
    np.testing.assert_allclose(Kl[:, 2, 0, 1], -p["m3"] * p["l3"] * r * np.sin(q3), rtol=1e-12)
    np.testing.assert_allclose(cm.Q_G(Q, **p)[:, 2], -p["m3"] * p["g"] * p["l3"] * np.cos(q3),
                               rtol=1e-12, atol=1e-15)


def test_cache_hit_returns_the_same_code_and_results(rng, cache):
    model = load_model("puma560")
    a = compile_model(model)
    assert not a.from_cache and a.path is not None and a.path.exists()
    assert a.path.parent == cache
    b = compile_model(load_model("puma560"))          # a fresh but identical model
    assert b.from_cache and b.path == a.path and b.source == a.source
    Q = rng.uniform(-3, 3, (15, 6))
    for f in ("M", "S", "K", "Q_G"):
        np.testing.assert_array_equal(getattr(a, f)(Q), getattr(b, f)(Q))
    # the file is plain Python with the key in it: a corrupted file is regenerated
    a.path.write_text("# not the generated code\n")
    c = compile_model(model)
    assert not c.from_cache and c.source == a.source


def test_cache_key_changes_with_the_model(cache):
    base = load_model("paper-3dof")
    k0 = model_key(base.numeric())
    assert model_key(load_model("paper-3dof").numeric()) == k0            # deterministic
    assert model_key(base.numeric(m3=2.5)) != k0                          # a body changed
    assert model_key(base.numeric(l2=0.31)) != k0                         # a length changed
    g = base.numeric()
    from lelib.model import Model
    assert model_key(Model(g.links, (0, 0, -9.80), g.name)) != k0          # gravity changed
    assert model_key(g, outputs=("M",)) != k0                             # other outputs
    assert model_key(base, params="arguments") != model_key(base, params="substitute")
    # different models land in different files
    p1 = compile_model(base.numeric(), outputs=("M",)).path
    p2 = compile_model(base.numeric(m3=2.5), outputs=("M",)).path
    assert p1 != p2 and p1.exists() and p2.exists()


def test_cache_can_be_disabled_and_redirected(tmp_path, cache):
    m = load_model("planar-2r").numeric()
    cm = compile_model(m, cache=False)
    assert cm.path is None and not cache.exists()
    d = tmp_path / "elsewhere"
    cm2 = compile_model(m, cache_dir=d)
    assert cm2.path.parent == d and cm2.source == cm.source


def test_generated_code_uses_common_subexpressions(cache):
    cm = compile_model(load_model("puma560"), outputs=("M",))
    src = cm.source
    assert "def kernel_M(" in src and "x0 = " in src and "sin(qT[1])" in src
    # temporaries are released after their last use (bounded working set)
    assert "\n    del " in src


def test_memory_bounded_by_chunks(rng, cache):
    m = load_model("scara")
    cm = compile_model(m, chunk=7)                    # 45 = 6 full chunks and a partial one
    Q = rng.uniform(-1, 1, (45, 4))
    whole = compile_model(m, chunk=1000).terms(Q)
    for key, v in cm.terms(Q).arrays().items():
        np.testing.assert_array_equal(v, getattr(whole, key))
    sM = float(np.abs(whole.M).max())
    _close(cm.terms(Q).K, dynamics_terms(m, Q).K, sM)
    qd, qdd = rng.uniform(-1, 1, (2, 45, 4))
    cq = compile_model(m, outputs=("QD",), chunk=7)
    _close(cq.Q_D(Q, qd, qdd), lelib.Q_D(m, Q, qd, qdd), sM)
    # an empty batch is refused as by the direct path (same validation)
    with pytest.raises(ValueError, match="empty batch"):
        cm.M(np.empty((0, 4)))


def test_outputs_not_compiled_name_the_fix(cache):
    cm = compile_model(load_model("planar-2r").numeric(), outputs=("M",))
    with pytest.raises(ValueError, match=r"not compiled.*outputs="):
        cm.S(np.zeros(2))
    with pytest.raises(ValueError, match="not compiled"):
        cm.Q_D(np.zeros(2), np.zeros(2), np.zeros(2))


def test_bad_input_errors(cache):
    sym = load_model("planar-2r")
    with pytest.raises(ValueError, match="params"):
        compile_model(sym, params="inline")
    with pytest.raises(ValueError, match="outputs"):
        compile_model(sym, outputs=("M", "T"))
    with pytest.raises(TypeError, match="model"):
        compile_model("planar-2r")
    with pytest.raises(ValueError, match="chunk"):
        compile_model(sym, chunk=0)
    cm = compile_model(sym, params="arguments")
    with pytest.raises(ValueError, match="q: expected 2 values"):
        cm.M(np.zeros((3, 5)))
    with pytest.raises(TypeError, match="sympy"):
        cm.M(sp.Matrix([1, 2]))
    with pytest.raises(ValueError, match="finite"):
        cm.M([np.nan, 0.0])
    with pytest.raises(ValueError, match="'m9' is not a parameter"):
        cm.M([0.0, 0.0], m9=1.0)
    with pytest.raises(ValueError, match=r"m1: expected a number or shape \(4,\)"):
        cm.M(np.zeros((4, 2)), m1=np.ones(3))
    cqd = compile_model(sym, outputs=("QD",), params="arguments")
    with pytest.raises(ValueError, match="qd"):
        cqd.Q_D(np.zeros(2), np.zeros(3), np.zeros(2))
    sub = compile_model(sym.numeric())
    with pytest.raises(ValueError, match="substituted"):
        sub.M([0.0, 0.0], m1=2.0)
    # a symbolic model without values cannot be substituted: the message says what is missing
    from lelib.model import Link, Model
    from lelib.bodies import point_mass
    m_, l_ = sp.symbols("m_ l_", positive=True)
    bare = Model([Link.dh(a=l_, body=point_mass(m_))], name="bare")
    with pytest.raises(ValueError, match="no value for"):
        compile_model(bare)
    cmb = compile_model(bare, params="arguments")
    with pytest.raises(ValueError, match="no value for"):
        cmb.M([0.1])
    np.testing.assert_allclose(cmb.M([0.1], m_=2.0, l_=0.5), [[2.0 * 0.25]], rtol=1e-14)


def test_outputs_all_and_repr(cache):
    cm = compile_model(load_model("planar-2r").numeric(), outputs="all")
    assert set(cm.outputs) == set(OUTPUTS)
    assert "planar-2r" in repr(cm)
    # a cold compile reports the time it took; the second call is a cache hit
    assert not cm.from_cache and cm.seconds > 0
    again = compile_model(load_model("planar-2r").numeric(), outputs="all")
    assert again.from_cache and again.key == cm.key


def test_docstring_examples(cache):
    import doctest
    import lelib.compiled
    res = doctest.testmod(lelib.compiled, optionflags=doctest.ELLIPSIS)
    assert res.attempted > 0 and res.failed == 0, res


def test_unwritable_cache_warns_and_still_compiles(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    m = load_model("planar-2r").numeric()
    with pytest.warns(UserWarning, match="LELIB_CACHE_DIR"):
        cm = compile_model(m, cache_dir=blocker / "sub")
    np.testing.assert_allclose(cm.M([0.3, 0.4]), lelib.M(m, [0.3, 0.4]), rtol=1e-12)
