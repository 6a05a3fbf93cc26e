"""Coefficient histories, drive forces and ablations along a trajectory.

The reference for the paper's ablations is eq. (23) written with the coefficients that
the paper prints (section 4; tests/paper_printed.py) — typed in by hand, not computed by lelib.
"""
from __future__ import annotations

import numpy as np
import pytest

import lelib
from lelib.paper import ABLATIONS as PAPER_ABLATIONS
from lelib.analysis.ablation import (ablate, coefficient_history, drive_forces, influence,
                            paper_ablations)
from lelib.analysis.trajectory import joint_trajectory, line_trajectory

import paper_printed

P = lelib.paper.PARAMETERS


@pytest.fixture(scope="module")
def arm():
    return lelib.load_model("paper-3dof").numeric()


@pytest.fixture(scope="module")
def traj(arm):
    return line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5, samples=121)


def printed(q):
    """The paper's printed coefficients and totals at q (N, 3) (tests/paper_printed.py)."""
    return paper_printed.values(q, P)


def eq23(q, qd, qdd):
    """Eq. (23) term by term: the drive forces and the six ablations."""
    return paper_printed.eq23(q, qd, qdd, P)


def test_coefficient_histories_match_the_printed_coefficients(arm, traj):
    names = ["m11", "m211", "m311", "s21", "s323", "s331", "k11", "k312", "QG3", "m22", "m323"]
    h = coefficient_history(arm, traj, names)
    ref = printed(traj.q)
    for nm in names:
        assert np.abs(h[nm] - ref[nm]).max() < 1e-12, nm
    # totals are sums of per-link coefficients, by name
    h2 = coefficient_history(arm, traj, ["m111+m211+m311", "s23", "k12", "s31"])
    assert np.abs(h2["m111+m211+m311"] - h["m11"]).max() < 1e-12
    assert np.abs(h2["s23"] - ref["s323"]).max() < 1e-12
    assert np.abs(h2["k12"] - ref["k312"]).max() < 1e-12
    assert np.abs(h2["s31"] - ref["s331"]).max() < 1e-12
    # one name gives one array
    assert coefficient_history(arm, traj.q, "m311").shape == (len(traj),)


def test_paper_ablations_are_eq23_with_coefficients_zeroed(arm, traj):
    D, ref = eq23(traj.q, traj.qd, traj.qdd)
    ab = paper_ablations(arm, traj)
    assert set(ab) == {"D1*", "D1**", "D2*", "D2**", "D3*", "D3**"}
    scale = np.abs(D).max(axis=0)
    for k, v in ab.items():
        i = v["drive"] - 1
        assert np.abs(v["full"] - D[:, i]).max() < 1e-12 * scale[i] + 1e-12
        assert np.abs(v["QD"] - ref[k]).max() < 1e-12 * scale[i] + 1e-12, k
        d = D[:, i] - ref[k]
        assert v["error_peak"] == pytest.approx(np.abs(d).max() / np.abs(D[:, i]).max(), rel=1e-10)
        assert v["error_rms"] == pytest.approx(np.sqrt((d ** 2).mean() / (D[:, i] ** 2).mean()), rel=1e-10)
    assert PAPER_ABLATIONS["D2**"]["zero"] == ("m22", "m23")
    assert PAPER_ABLATIONS["D3**"]["zero"] == ("m32", "m33")


def test_classes_equal_the_named_coefficients_for_the_paper_arm(arm, traj):
    """For paper-3dof, zeroing a whole class in row i equals the paper's named list."""
    kk = ablate(arm, traj, "k")
    mm = ablate(arm, traj, "m")
    ss = ablate(arm, traj, "s")
    ab = paper_ablations(arm, traj)
    assert np.abs(kk[:, 0] - ab["D1*"]["QD"]).max() < 1e-12
    assert np.abs(mm[:, 0] - ab["D1**"]["QD"]).max() < 1e-12
    assert np.abs(ss[:, 1] - ab["D2*"]["QD"]).max() < 1e-12
    assert np.abs(mm[:, 1] - ab["D2**"]["QD"]).max() < 1e-12
    assert np.abs(ss[:, 2] - ab["D3*"]["QD"]).max() < 1e-12
    assert np.abs(mm[:, 2] - ab["D3**"]["QD"]).max() < 1e-12


def test_names_are_per_equation(arm, traj):
    """'m23' removes m23 q̈3 from drive 2 only; drive 3's m32 q̈2 stays."""
    a = ablate(arm, traj, "m23")
    full = ablate(arm, traj, [])
    m323 = printed(traj.q)["m323"]
    assert np.abs(full[:, 1] - a[:, 1] - m323 * traj.qdd[:, 2]).max() < 1e-12
    assert np.abs(full[:, [0, 2]] - a[:, [0, 2]]).max() == 0
    # a per-link name removes only that link's share: m311 q̈1 from drive 1
    b = ablate(arm, traj, ["m311"])
    assert np.abs(full[:, 0] - b[:, 0] - printed(traj.q)["m311"] * traj.qdd[:, 0]).max() < 1e-12


@pytest.mark.parametrize("seed", [1, 2])
def test_parts_sum_to_the_full_drive_force(chain, seed):
    """Random chain with an external load: the per-coefficient terms rebuild Q_D exactly."""
    rng = np.random.default_rng(seed)
    model, _ = chain(rng, 4)
    tr = joint_trajectory(model, rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 4), 1.2, samples=31)
    loads = [lelib.Load(link=3, force=(1.0, -2.0, 0.5), moment=(0.1, 0.0, -0.3), point=(0.1, 0.2, 0.0))]
    full = ablate(model, tr, [], loads=loads)
    ref = lelib.Q_D(model, tr.q, tr.qd, tr.qdd, loads)             # lelib's inverse dynamics
    assert np.abs(full - ref).max() < 1e-10 * np.abs(ref).max()
    ks = drive_forces(model, tr, loads)
    for cls, part, sign in (("m", ks.QM, 1), ("s", ks.QS, 1), ("k", ks.QK, 1), ("g", ks.QG, -1),
                            ("f", ks.QF, -1)):
        assert np.abs(full - ablate(model, tr, cls, loads=loads) - sign * part).max() < 1e-10 * np.abs(ref).max()
    # every named total coefficient of row i, removed one at a time, adds up to Q_M + Q_S + Q_K
    n = model.n
    names = ([f"m{i}{j}" for i in range(1, n + 1) for j in range(1, n + 1)]
             + [f"s{i}{j}" for i in range(1, n + 1) for j in range(1, n + 1)]
             + [f"k{i}{h}" for i in range(1, n + 1) for h in range(1, 7)])
    total = sum(full - ablate(model, tr, nm, loads=loads) for nm in names)
    assert np.abs(total - (ks.QM + ks.QS + ks.QK)).max() < 1e-10 * np.abs(ref).max()
    # per-link names add up to the totals: zeroing m_k11 for every link = zeroing m11
    per_link = ablate(model, tr, [f"m{k}11" for k in range(1, n + 1)], loads=loads)
    assert np.abs(per_link - ablate(model, tr, "m11", loads=loads)).max() < 1e-12 * np.abs(ref).max()


def test_influence_figures(arm, traj):
    inf = influence(arm, traj)
    ks = drive_forces(arm, traj)
    assert [d["drive"] for d in inf] == [1, 2, 3] and [d["unit"] for d in inf] == ["N·m", "N", "N·m"]
    for d in inf:
        i = d["drive"] - 1
        assert sum(d["share_peak"].values()) == pytest.approx(1.0)
        assert sum(d["share_rms"].values()) == pytest.approx(1.0)
        assert d["peak"]["QD"] == pytest.approx(np.abs(ks.QD[:, i]).max())
        for cls, key in (("m", "QM"), ("s", "QS"), ("k", "QK"), ("g", "QG")):
            err = np.abs(ks.QD[:, i] - ablate(arm, traj, cls)[:, i]).max() / np.abs(ks.QD[:, i]).max()
            assert d["neglect_error_peak"][key] == pytest.approx(err, rel=1e-10, abs=1e-15)
    # structure of eq. (23): no centrifugal or gravity term on drive 1, no Coriolis on 2 and 3
    assert inf[0]["share_peak"]["QS"] < 1e-12 and inf[0]["share_peak"]["QG"] < 1e-12
    assert inf[1]["share_peak"]["QK"] < 1e-12 and inf[2]["share_peak"]["QK"] < 1e-12
    assert inf[2]["share_peak"]["QG"] > 0.5       # the wrist mostly holds m3 against gravity


def test_bad_input(arm, traj):
    with pytest.raises(ValueError, match="unknown coefficient 'x11'"):
        ablate(arm, traj, ["x11"])
    with pytest.raises(ValueError, match="i must be 1..3"):
        ablate(arm, traj, "m41")
    with pytest.raises(ValueError, match="unknown coefficient 'q9'"):
        coefficient_history(arm, traj, ["q9"])
    with pytest.raises(ValueError, match="empty term"):
        coefficient_history(arm, traj, "m11+")
    with pytest.raises(ValueError, match="at least one"):
        coefficient_history(arm, traj, [])
    with pytest.raises(ValueError, match="need q, q̇ and q̈"):
        drive_forces(arm, traj.q)
    with pytest.raises(ValueError, match="unknown ablation 'D4'"):
        paper_ablations(arm, traj, which=["D4"])
    with pytest.raises(TypeError, match="zero"):
        ablate(arm, traj, [3])


def test_more_bad_input_names_the_field(arm, traj):
    # an int instead of a name or a list: not "'int' object is not iterable"
    with pytest.raises(TypeError, match=r"zero: expected a class or coefficient name, or a list"):
        ablate(arm, traj, 3)
    # rates that do not match the configurations: not a numpy broadcast error
    with pytest.raises(ValueError, match=r"qd: 2 configurations do not match q's 3"):
        ablate(arm, (traj.q[:3], traj.qd[:2], traj.qdd[:3]), "m")
    # one key as a string is that key, not its characters 'D', '1', '*'
    one = paper_ablations(arm, traj, which="D1*")
    assert list(one) == ["D1*"]
    assert np.array_equal(one["D1*"]["QD"], paper_ablations(arm, traj)["D1*"]["QD"])


def test_one_rate_row_is_broadcast_like_lelib_Q_D(arm, traj):
    q, qd, qdd = traj.q[:5], traj.qd[7], traj.qdd[7]
    assert np.allclose(ablate(arm, (q, qd, qdd), []), lelib.Q_D(arm, q, qd, qdd), rtol=0, atol=1e-12)


def test_link_shares_are_the_printed_per_link_terms():
    """Each link's part of each drive force at the drive's peak, from the per-link coefficients
    printed after (19)–(21): link 2's part of drive 2 is m222 q̈2 + s221 q̇1², link 3's
    m322 q̈2 + m323 q̈3 + s321 q̇1² + s323 q̇3², and so on."""
    from lelib.analysis.ablation import link_shares
    from lelib.analysis.trajectory import paper_trajectory
    P = lelib.paper.PARAMETERS
    arm = lelib.load_model("paper-3dof").numeric()
    tr = paper_trajectory(arm)
    c = paper_printed.values(tr.q, P)
    (w1, w2, w3), (a1, a2, a3) = tr.qd.T, tr.qdd.T
    parts = {  # drive -> per link (1, 2, 3)
        1: [c["m111"] * a1, c["m211"] * a1 + 2 * c["k211"] * w1 * w2,
            c["m311"] * a1 + 2 * c["k311"] * w1 * w2 + 2 * c["k312"] * w1 * w3],
        2: [0 * a1, c["m222"] * a2 + c["s221"] * w1 ** 2,
            c["m322"] * a2 + c["m323"] * a3 + c["s321"] * w1 ** 2 + c["s323"] * w3 ** 2],
        3: [0 * a1, 0 * a1, c["m332"] * a2 + c["m333"] * a3 + c["s331"] * w1 ** 2 - c["QG3"]],
    }
    for d in link_shares(arm, tr):
        L = np.array(parts[d["drive"]])
        total = L.sum(axis=0)
        k = int(np.argmax(np.abs(total)))
        assert d["peak"] == pytest.approx(abs(total[k]), rel=1e-10)
        assert d["t_peak"] == tr.t[k]
        np.testing.assert_allclose(d["at_peak"], L[:, k] / total[k], atol=1e-10)
        pk = np.abs(L).max(axis=1)
        np.testing.assert_allclose(d["share_peak"], pk / pk.sum(), atol=1e-10)


def test_ablations_of_any_arm():
    """ablations() with the paper's specs is paper_ablations(); an effect class zeroed in one drive
    gives the neglect error of influence()."""
    from lelib.analysis.ablation import ablations
    from lelib.analysis.trajectory import paper_trajectory
    arm = lelib.load_model("paper-3dof").numeric()
    acc = paper_trajectory(arm, phase="acceleration")
    a, b = ablations(arm, acc, lelib.paper.ABLATIONS), lelib.paper_ablations(arm, acc)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k]["error_peak"] == b[k]["error_peak"] and np.array_equal(a[k]["QD"], b[k]["QD"])
    specs = {f"{i}{c}": dict(drive=i, zero=c, label="") for i in (1, 2, 3) for c in ("m", "s", "k", "g")}
    ab, infl = ablations(arm, acc, specs), lelib.influence(arm, acc)
    cls = dict(m="QM", s="QS", k="QK", g="QG")
    for key, e in ab.items():
        assert e["zero"] == [key[1]]
        ref = infl[e["drive"] - 1]["neglect_error_peak"][cls[key[1]]]
        assert e["error_peak"] == pytest.approx(ref, rel=1e-12, abs=1e-15), key
    with pytest.raises(ValueError, match=r"specs\['x'\]: 'drive' must be a joint number 1..3, got 4"):
        ablations(arm, acc, {"x": dict(drive=4, zero=["m"], label="")})
    with pytest.raises(TypeError, match="specs: expected a dict"):
        ablations(arm, acc, [])
