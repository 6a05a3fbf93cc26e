"""The fast paths agree with the plain ones: batched == one configuration at a time,
chunked == unchunked, the small-batch memo never leaks, the unexpanded symbolic path ==
the tidied one, memory stays bounded at N = 10⁵ (peak RSS of a child process), and the
benchmark script runs and writes the JSON it promises.  No test here asserts a time.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib import _numeric
from lelib.dynamics import dynamics_terms
from lelib.kinematics import body_twists
from lelib.models import load_model

ROOT = Path(__file__).resolve().parent.parent
KEYS = ("M", "S", "K", "QG", "h")
LINK_KEYS = ("M_links", "S_links", "K_links", "QG_links", "h_links")


def _models(rng, chain):
    return [load_model("puma560"), load_model("paper-3dof").numeric(), chain(rng, 5)[0],
            chain(rng, 7, "explicit")[0]]


def test_batched_equals_one_configuration_at_a_time(rng, chain, rel):
    for m in _models(rng, chain):
        Q = rng.uniform(-np.pi, np.pi, (23, m.n))
        batch = dynamics_terms(m, Q, per_link=True)
        for i in (0, 7, 22):
            one = dynamics_terms(m, Q[i], per_link=True)
            for k in KEYS + LINK_KEYS:
                assert getattr(one, k).shape == getattr(batch, k).shape[1:]
                rel(getattr(one, k), getattr(batch, k)[i], rtol=1e-13, atol=1e-15)
        # the public single-quantity functions are the same batch
        rel(lelib.M(m, Q), batch.M, rtol=1e-13, atol=1e-15)
        rel(lelib.K_links(m, Q), batch.K_links, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("per_link", [False, True])
def test_chunked_equals_unchunked(rng, chain, monkeypatch, per_link):
    for m in _models(rng, chain)[:3]:
        Q = rng.uniform(-np.pi, np.pi, (41, m.n))
        whole = dynamics_terms(m, Q, per_link=per_link)
        # a budget of a few configurations per chunk: 41 = several chunks and a remainder
        per = _numeric.CHUNK_BYTES // _numeric.chunk_size(m.n, per_link)
        monkeypatch.setattr(_numeric, "CHUNK_BYTES", 3 * per)
        assert _numeric.chunk_size(m.n, per_link) == 3
        parts = dynamics_terms(m, Q, per_link=per_link)
        # the single quantities (M and Q_G skip the velocity products) and a reduction
        single = {"M": lelib.M(m, Q), "QG": lelib.Q_G(m, Q), "K": lelib.K(m, Q)}
        if per_link:
            single.update(M_links=lelib.M_links(m, Q), QG_links=lelib.Q_G_links(m, Q),
                          S_links=lelib.S_links(m, Q))
        qd = np.linspace(-1, 1, 41 * m.n).reshape(41, m.n)
        Ts = lelib.kinetic_energy(m, Q, qd)
        monkeypatch.undo()
        for k, v in whole.arrays().items():
            np.testing.assert_allclose(getattr(parts, k), v, rtol=1e-14, atol=1e-15)
        for k, v in single.items():
            np.testing.assert_allclose(v, getattr(whole, k), rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(Ts, 0.5 * np.einsum("ni,nij,nj->n", qd, whole.M, qd),
                                   rtol=1e-13)


def test_small_batch_memo_never_leaks(rng):
    m = load_model("puma560")
    q1, q2 = rng.uniform(-1, 1, (2, 6))
    M1 = lelib.M(m, q1)
    M1[:] = 0.0                                # the caller's copy, not the memo's
    assert np.abs(lelib.M(m, q1)).max() > 0.1
    np.testing.assert_array_equal(lelib.M(m, q1), dynamics_terms(m, q1).M)
    S2 = lelib.S(m, q2)                        # another configuration is computed afresh
    ref = _numeric.terms(m, q2[None])
    np.testing.assert_array_equal(S2, ref.S[0])
    # per-link parts after totals at the same q: computed, not served from the totals memo
    np.testing.assert_array_equal(lelib.M_links(m, q2), _numeric.terms(m, q2[None], per_link=True).M_links[0])
    d = dynamics_terms(m, q2)
    d.QG[:] = 7.0
    assert not np.any(lelib.Q_G(m, q2) == 7.0)


def test_unexpanded_symbolic_path_equals_tidied(rng):
    arm = load_model("paper-3dof")
    for raw, tidy_ in ((lelib.M(arm, simplify=False), lelib.M(arm)),
                       (lelib.S(arm, simplify=False), lelib.S(arm)),
                       (lelib.K(arm, simplify=False), lelib.K(arm)),
                       (lelib.Q_G(arm, simplify=False), lelib.Q_G(arm))):
        assert raw.shape == tidy_.shape
        assert all(sp.simplify(a - b) == 0 for a, b in zip(raw, tidy_))
    for f in (lelib.M_links, lelib.S_links, lelib.K_links, lelib.Q_G_links):
        for a, b in zip(f(arm, simplify=False), f(arm)):
            assert all(sp.simplify(x - y) == 0 for x, y in zip(a, b))
    E_raw = body_twists(arm, 3, expand=False)
    E = body_twists(arm, 3)
    assert all(sp.expand(x - y) == 0 for P, R in zip(E_raw, E) for x, y in zip(P, R))


def test_unexpanded_puma_symbolic_totals_match_numeric(rng, rel):
    p = load_model("puma560")
    Ms, Ss, Ks, Gs = (lelib.M(p, simplify=False), lelib.S(p, simplify=False),
                      lelib.K(p, simplify=False), lelib.Q_G(p, simplify=False))
    f = sp.lambdify(p.q, [Ms, Ss, Ks, Gs], "numpy")
    for q in rng.uniform(-np.pi, np.pi, (3, 6)):
        vals = f(*q)
        ref = dynamics_terms(p, q)
        for v, k in zip(vals, ("M", "S", "K", "QG")):
            rel(np.asarray(v, float).reshape(getattr(ref, k).shape), getattr(ref, k), rtol=1e-12, atol=1e-14)


_MEMORY_CHILD = textwrap.dedent("""
    import resource, tracemalloc
    import numpy as np
    import lelib
    from lelib.dynamics import dynamics_terms
    from lelib.models import load_model
    m = load_model('puma560')
    N = 100_000
    rng = np.random.default_rng(0)
    Q, Qd, Qdd = rng.uniform(-3, 3, (3, N, 6))
    tracemalloc.start()                    # numpy reports its buffers to tracemalloc

    def working(f):
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        r = f()
        peak = tracemalloc.get_traced_memory()[1]
        arrays = r.arrays().values() if hasattr(r, 'arrays') else [r]
        return peak - base - sum(a.nbytes for a in arrays), r

    w_terms, r = working(lambda: dynamics_terms(m, Q))
    del r
    w_qd, qd = working(lambda: lelib.Q_D(m, Q, Qd, Qdd))
    w_g, g = working(lambda: lelib.Q_G(m, Q))
    w_c, c = working(lambda: lelib.C(m, Q, Qd))
    del c
    from lelib.compiled import compile_model
    cm = compile_model(m, outputs=('M', 'S', 'K', 'QG', 'QD'))
    w_ct, ct = working(lambda: cm.terms(Q))
    del ct
    w_cd, cd = working(lambda: cm.Q_D(Q, Qd, Qdd))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(peak, w_terms, w_qd, w_g, w_c, w_ct, w_cd, qd.shape[0], g.shape[0], cd.shape[0])
""")


def test_memory_bounded_at_1e5_configurations(tmp_path):
    """PUMA 560, N = 10⁵: the peak RSS of the whole process (interpreter and sympy
    included) stays under 2 GB, and what each evaluation — direct and compiled — allocates
    beyond its own result is bounded by the chunks, not by N (Q_D and C never hold M, S, K
    for all N)."""
    env = dict(os.environ, LELIB_CACHE_DIR=str(tmp_path))
    r = subprocess.run([sys.executable, "-c", _MEMORY_CHILD], capture_output=True, text=True,
                       timeout=600, cwd=ROOT, env=env)
    assert r.returncode == 0, r.stderr
    peak, *work, nqd, ng, nc = (int(x) for x in r.stdout.split())
    assert nqd == ng == nc == 100_000
    assert peak < 2 * 2 ** 30, f"peak RSS {peak / 2 ** 30:.2f} GiB"
    for name, w in zip(("dynamics_terms", "Q_D", "Q_G", "C", "compiled terms", "compiled Q_D"),
                       work):
        assert w < 160 * 2 ** 20, f"{name}: {w / 2 ** 20:.0f} MiB beyond its result"


def test_benchmark_script_smoke(tmp_path):
    out = tmp_path / "bench.json"
    env = dict(os.environ, LELIB_CACHE_DIR=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--smoke",
                        "--json", str(out)], capture_output=True, text=True, timeout=600,
                       cwd=ROOT, env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "direct_vs_pinocchio" in r.stdout and "growth" in r.stdout
    rep = json.loads(out.read_text())
    assert rep["mode"] == "smoke"
    for k in ("cpu", "cores", "python", "numpy", "sympy", "pin", "roboticstoolbox_python"):
        assert k in rep["machine"], k
    assert set(rep["ratios"]) >= {"direct_vs_pinocchio", "compiled_vs_pinocchio"}
    assert rep["ratios"]["direct_vs_pinocchio"] > 0 and rep["ratios"]["compiled_vs_pinocchio"] > 0
    assert isinstance(rep["growth_exponent"], float) and np.isfinite(rep["growth_exponent"])
    rows = rep["results"]
    impls = {r["implementation"] for r in rows}
    assert {"lelib direct", "lelib compiled", "Pinocchio", "roboticstoolbox"} <= impls
    batch = [r for r in rows if r["section"] == "puma560 batch"]
    ops = {r["operation"] for r in batch}
    assert {"M", "S", "K", "Q_G", "M+S+K+Q_G", "Q_D (inverse dynamics)"} <= ops
    for row in batch:
        if row["status"] == "ok":
            s = row["us_per_config"]
            assert s["min"] <= s["q1"] <= s["median"] <= s["q3"] <= s["max"]
            assert s["repeats"] >= 2
    rtb = [r for r in batch if r["implementation"] == "roboticstoolbox"]
    from importlib.util import find_spec
    if find_spec("roboticstoolbox") is None:
        assert rtb and all(r["status"] == "not installed" for r in rtb)
    names = {t["name"] for t in rep["targets"]}
    assert {"direct_vs_pinocchio", "compiled_vs_pinocchio", "interactive_us", "trajectory_ms",
            "growth_exponent"} <= names


# ---------------------------------------------------------------------------------------
# the memo of recent batches: keyed on content, shared between calls, bounded
# ---------------------------------------------------------------------------------------
def test_memo_follows_the_callers_array_changed_in_place(rng):
    """A caller that changes its array in place gets the new configurations' terms: the
    memo is keyed on the array's content, never on its identity."""
    m = load_model("puma560")
    for N in (1, 300):
        Q = rng.uniform(-np.pi, np.pi, (N, 6))
        M0, S0 = lelib.M(m, Q), lelib.S(m, Q)
        Q[N // 2] += 0.7                                  # in place: same object, new content
        Q += 0.0
        fresh = load_model("puma560")
        for f in (lelib.M, lelib.S, lelib.K, lelib.Q_G):
            np.testing.assert_array_equal(f(m, Q), f(fresh, Q))
        assert np.abs(lelib.M(m, Q)[N // 2] - M0[N // 2]).max() > 1e-3
        np.testing.assert_array_equal(lelib.S(m, Q)[:N // 2], S0[:N // 2])


def test_memo_shares_one_chain_between_the_calls_a_user_writes(rng, monkeypatch):
    """M, S, K, Q_G at the same batch: one chain; M and Q_G alone never form the velocity
    products; Q_D at a batch the memo holds with M and h is served from them."""
    m = load_model("puma560")
    Q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, 500, 6))
    ref = _numeric.terms(load_model("puma560"), Q)
    calls = []
    real = _numeric._chain_jm
    monkeypatch.setattr(_numeric, "_chain_jm", lambda arr, q: calls.append(len(q)) or real(arr, q))
    G = lelib.Q_G(m, Q)
    M = lelib.M(m, Q)
    memo = next(iter(m.cache["memo"].values()))
    assert "h" not in memo.values and "S" not in memo.values
    S, K = lelib.S(m, Q), lelib.K(m, Q)
    assert sum(calls) == len(Q)                           # every chunk's chain once
    for got, key in ((M, "M"), (S, "S"), (K, "K"), (G, "QG")):
        np.testing.assert_allclose(got, getattr(ref, key), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(lelib.Q_D(m, Q, qd, qdd),
                               _numeric.drive_forces(ref.M, ref.h, ref.QG, qd, qdd),
                               rtol=1e-12, atol=1e-12)
    assert sum(calls) == len(Q)


def test_q_d_after_m_reuses_the_chain_the_memo_holds(rng, monkeypatch, rel):
    """Q_D at a batch whose M (not yet h) the memo holds builds no second chain, and gives
    the O(n) recursion's numbers on a fresh model."""
    m = load_model("puma560")
    Q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, 500, 6))
    ref = lelib.Q_D(load_model("puma560"), Q, qd, qdd)
    calls = []
    real = _numeric._chain_jm
    monkeypatch.setattr(_numeric, "_chain_jm", lambda arr, q: calls.append(len(q)) or real(arr, q))
    lelib.M(m, Q)
    assert sum(calls) == len(Q)
    rel(lelib.Q_D(m, Q, qd, qdd), ref, rtol=1e-13, atol=1e-13)
    assert sum(calls) == len(Q)                           # the M memo's chain, not a new one


def test_memo_is_bounded_in_entries_and_bytes(rng, monkeypatch):
    m = load_model("puma560")
    for _ in range(3 * _numeric.MEMO_ENTRIES):
        lelib.M(m, rng.uniform(-1, 1, (50, 6)))
    recent = m.cache["memo"]
    assert len(recent) <= _numeric.MEMO_ENTRIES
    # a tight budget: what is kept stays under it, a batch too large for it is not kept
    monkeypatch.setattr(_numeric, "MEMO_BYTES", 2 * 2 ** 20)
    small, big = rng.uniform(-1, 1, (20, 6)), rng.uniform(-1, 1, (5000, 6))
    lelib.S(m, small)
    lelib.S(m, big)
    assert (big.shape, big.tobytes()) not in recent
    assert sum(x.nbytes for x in recent.values()) <= 2 * 2 ** 20
    # what the memo holds is never what callers get: their copies are theirs
    K1 = lelib.K(m, small)
    K1[:] = 1e9
    assert np.abs(lelib.K(m, small)).max() < 1e3


def test_direct_inverse_dynamics_is_the_paper_equation(rng, chain, rel):
    """Q_D by the O(n) recursion equals M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G − Q_F formed from the
    terms, for chains of every convention (prismatic joints, massless links) and loads."""
    for model in (load_model("puma560"), load_model("paper-3dof").numeric(),
                  chain(rng, 6)[0], chain(rng, 4, "explicit", massless=(2,))[0]):
        n = model.n
        Q, qd, qdd = rng.uniform(-2, 2, (3, 40, n))
        t = _numeric.terms(model, Q)
        loads = [lelib.Load(link=n, force=(1.0, -2.0, 3.0), moment=(0.1, 0.2, -0.3),
                            point=(0.1, 0.0, 0.2))]
        ref = _numeric.drive_forces(t.M, t.h, t.QG, qd, qdd)
        rel(lelib.Q_D(model, Q, qd, qdd), ref, rtol=1e-12)
        rel(lelib.Q_D(model, Q, qd, qdd, loads), ref - lelib.Q_F(model, Q, loads), rtol=1e-12)


def test_one_configuration_is_validated_as_strictly_by_the_fast_check():
    m = load_model("puma560")
    for bad in ([np.nan] + [0.0] * 5, [0.0] * 5 + [np.inf]):
        with pytest.raises(ValueError, match="finite"):
            lelib.M(m, np.array(bad))
        with pytest.raises(ValueError, match="finite"):
            lelib.M(m, np.array([bad, [0.0] * 6]))
    # finite values whose sum overflows are still accepted
    big = np.array([1e308, 1e308, 0.0, 0.0, 0.0, 0.0])
    assert np.all(np.isfinite(lelib.M(m, big)))


# ---------------------------------------------------------------------------------------
# Model.numeric for float values
# ---------------------------------------------------------------------------------------
def test_numeric_copy_for_floats_is_the_substituted_model(rel):
    sym = load_model("paper-3dof")
    vals = dict(m3=2.5, l2=0.37)
    fast = sym.numeric(**vals)
    slow = sym.subs({**{k: v for k, v in sym.numeric().defaults.items()},
                     **{s.name: v for s, v in sym.defaults.items()}, **vals})
    assert fast.is_numeric and not fast.defaults and fast.name == sym.name
    for a, b in zip(fast.links, slow.links):
        for x, y in ((a.before, b.before), (a.after, b.after), (a.body.H, b.body.H)):
            assert not x.free_symbols
            np.testing.assert_allclose(np.array(x.tolist(), float), np.array(y.tolist(), float),
                                       rtol=1e-15, atol=0)
    q = np.array([0.3, 0.1, -0.4])
    for f in ("before", "after", "H", "gravity", "motion", "link_terms", "twist"):
        np.testing.assert_allclose(getattr(fast.arrays, f), getattr(slow.arrays, f),
                                   rtol=1e-15, atol=1e-17)
    rel(lelib.M(fast, q), lelib.M(slow, q), rtol=1e-14)
    assert sym.numeric(**vals) is fast                    # the last copies are kept
    # exact values stay exact
    ex = sym.numeric(m1=8, R1=sp.Rational(2, 25), l1=sp.Rational(3, 5), m2=4, l2=sp.Rational(3, 10),
                     a2=sp.Rational(3, 50), m3=2, l3=sp.Rational(1, 4), g=sp.Rational(981, 100))
    assert not any(M.atoms(sp.Float) for L in ex.links for M in (L.before, L.after, L.body.H))
    assert lelib.Q_G(ex)[2] == -sp.Rational(981, 100) * 2 * sp.Rational(1, 4) * sp.cos(ex.q[2])
    # a value that makes a body impossible is refused as by the exact path
    with pytest.raises(ValueError, match="link 1: .*mass must be > 0"):
        sym.numeric(m1=-1.0)
    with pytest.raises(ValueError, match="link 1: .*mass must be > 0"):
        sym.numeric(m1=-1)


def test_numeric_copies_along_a_slider_are_each_the_substituted_model(rel):
    """A slider moving one parameter, then another, then back past the remembered copies:
    the parts a copy shares with a recent one (matrices with the same entries, the chain's
    arrays when no fixed part changed) give every copy the substituted model's numbers."""
    from lelib.model import NUMERIC_RECENT
    sym = load_model("paper-3dof")
    base = {s.name: v for s, v in sym.defaults.items()}
    steps = ([dict(m3=v) for v in np.linspace(1.0, 3.0, NUMERIC_RECENT + 3)]
             + [dict(m3=2.0, l2=v) for v in (0.2, 0.45)]        # a fixed part (before) moves
             + [dict(m3=1.0), dict(m3=2.0, l2=0.2), dict(l3=0.31, g=9.7), dict(m3=-0.0)])
    q = np.array([[0.3, 0.1, -0.4], [-1.2, 0.5, 2.0]])
    for vals in steps:
        vals = {k: float(v) for k, v in vals.items()}
        fast = sym.numeric(**vals)
        slow = sym.subs({**base, **vals})
        for a, b in zip(fast.links, slow.links):
            for x, y in ((a.before, b.before), (a.after, b.after), (a.body.H, b.body.H)):
                assert not x.free_symbols
                np.testing.assert_allclose(np.array(x.tolist(), float), np.array(y.tolist(), float),
                                           rtol=1e-15, atol=0, err_msg=str(vals))
        for f in ("before", "after", "H", "gravity", "motion", "link_terms", "link_terms_csq1",
                  "twist", "twist_wv", "H_twist", "D", "axes"):
            np.testing.assert_allclose(getattr(fast.arrays, f), getattr(slow.arrays, f),
                                       rtol=1e-15, atol=1e-17, err_msg=f"{f} at {vals}")
        np.testing.assert_array_equal(fast.arrays.revolute, slow.arrays.revolute)
        for fn in (lelib.M, lelib.S, lelib.K, lelib.Q_G):
            rel(fn(fast, q), fn(slow, q), rtol=1e-13, atol=1e-14)
    # an impossible body is refused whatever was remembered before it
    with pytest.raises(ValueError, match="link 3: .*mass must be > 0"):
        sym.numeric(m3=-1.0)
    assert sym.numeric(m3=1.0).links[2].body.H[3, 3] == 1.0


# ---------------------------------------------------------------------------------------
# symbolic output of real arms: exact, part by part
# ---------------------------------------------------------------------------------------
def test_puma560_symbolic_coefficients_are_exact():
    """The published decimals are exact rationals: no float residue survives in M or Q_G,
    and numeric evaluation of the exact coefficients is the numeric path."""
    p = load_model("puma560")
    Ml, G = lelib.M_links(p), lelib.Q_G(p)
    assert not any(e.atoms(sp.Float) for Mk in Ml for e in Mk)
    assert not any(e.atoms(sp.Float) for e in G)
    q = np.array([0.3, -0.7, 1.1, 0.2, -0.4, 0.9])
    sub = dict(zip(p.q, q))
    np.testing.assert_allclose(np.array(Ml[5].subs(sub).evalf(), float), lelib.M_links(p, q)[5],
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.array(G.subs(sub).evalf(), float)[:, 0], lelib.Q_G(p, q),
                               rtol=1e-12, atol=1e-13)


def test_only_the_parts_asked_for_are_built():
    """M (or Q_G) alone never builds the velocity products h; progress names every link."""
    from lelib import _symbolic
    arm = load_model("paper-3dof")
    lelib.M(arm)
    lelib.Q_G_links(arm)
    built = {k[-1] for k in arm.cache["symbolic"] if k[0] == "links"}
    assert built == {"m", "QG"}
    said = []
    c = lelib.coefficients(arm, progress=said.append)
    assert len(said) == arm.n and all(f"link {k}/3" in s for k, s in enumerate(said, 1))
    assert {k[-1] for k in arm.cache["symbolic"] if k[0] == "links"} == set(_symbolic.PARTS)
    assert c["k312"] == lelib.K_links(arm)[2][0, 1]


def test_tidy_in_the_polynomial_ring_equals_tidy_by_expressions(rng):
    """The ring's expansion and sin² reduction agree with sympy's own on random trigonometric
    polynomials (with prismatic symbols, angle sums and multiples)."""
    from lelib._symbolic import TrigRing, tidy
    q1, q2, q3, a, b = sp.symbols("q1 q2 q3 a b", real=True)
    atoms = [sp.sin(q1), sp.cos(q1), sp.sin(q2), sp.cos(q2), sp.cos(q1 + q2), sp.sin(2 * q3),
             a, b, q3, sp.Rational(3, 7)]
    for _ in range(12):
        e = sp.Add(*[sp.Mul(*[atoms[i] ** int(rng.integers(1, 4))
                              for i in rng.choice(len(atoms), 3, replace=False)])
                     for _ in range(4)])
        ring = TrigRing.of(e)
        p = ring.polynomial(e)
        assert p is not None
        got, tidied = p.as_expr(), tidy(e)
        assert not any(isinstance(x.base, sp.sin) and x.exp >= 2 for x in got.atoms(sp.Pow))
        f = sp.lambdify((q1, q2, q3, a, b), [e, got, tidied])
        for x in rng.uniform(-2, 2, (5, 5)):
            ref, *others = f(*x)
            for v in others:
                assert abs(v - ref) <= 1e-12 * max(1.0, abs(ref))
