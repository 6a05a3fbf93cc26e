"""``lelib reproduce``: every file written, every figure visibly drawn, the report consistent
with an independent recomputation, and bad input rejected with exit code 2 and one line."""
from __future__ import annotations

import json
from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import lelib
from lelib.cli import main
from lelib.reproduce import DEFAULTS, load_params, reproduce

FIGS = [f"fig{k:02d}" for k in range(4, 16)]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    rc = main(["reproduce", "--out", str(out), "--quiet"])
    assert rc == 0
    return out, json.loads((out / "report.json").read_text(encoding="utf-8"))


@pytest.mark.slow
def test_every_file_is_written(run):
    out, report = run
    for f in FIGS:
        assert (out / f"{f}.png").stat().st_size > 10_000, f
        root = ET.parse(out / f"{f}.svg").getroot()        # well-formed SVG
        assert root.tag.endswith("svg")
    assert (out / "report.md").read_text(encoding="utf-8").startswith("# Section 4")
    assert set(report["figures"]) == set(FIGS)
    assert all(len(v["files"]) == 2 for v in report["figures"].values())


@pytest.mark.slow
def test_every_figure_has_visible_content(run):
    import matplotlib.image as mpimg

    out, _ = run
    for f in FIGS:
        img = mpimg.imread(out / f"{f}.png")[..., :3]
        background = np.all(img > 0.97, axis=-1)          # white figure background
        ink = 1 - background.mean()
        assert ink > 0.03, (f, ink)                        # lines, text, surfaces drawn
        assert img.std() > 0.05, f
        # colour: the curves / the surface are not only grey text
        chroma = img.max(-1) - img.min(-1)
        assert (chroma > 0.2).mean() > 0.002, f


@pytest.mark.slow
def test_report_agrees_with_an_independent_recomputation(run):
    _, r = run
    assert r["parameters"] == {k: float(v) for k, v in lelib.models.PAPER_3DOF_DEFAULTS.items()}
    m = r["motion"]
    assert m["start"] == DEFAULTS["line"]["start"] and m["duration"] == DEFAULTS["duration"]
    # peak drive forces: recompute with lelib.Q_D on the same line
    arm = lelib.load_model("paper-3dof").numeric()
    tr = lelib.analysis.trajectory.line_trajectory(arm, m["start"], m["end"], m["duration"], samples=301)
    QD = lelib.Q_D(arm, tr.q, tr.qd, tr.qdd)
    for d in r["peak_drive_forces"]:
        assert d["peak"] == pytest.approx(np.abs(QD[:, d["drive"] - 1]).max(), rel=1e-12)
    # shares per drive sum to one; drive 3 is dominated by gravity
    for key in ("whole_motion", "acceleration_phase"):
        for d in r["influence"][key]:
            assert sum(d["share_peak"].values()) == pytest.approx(1.0)
    assert r["influence"]["whole_motion"][2]["share_peak"]["QG"] > 0.5
    # the six ablations, with their errors
    assert set(r["ablations"]) == {"D1*", "D1**", "D2*", "D2**", "D3*", "D3**"}
    # the m11 minimum derived by hand: q2 = −m3 (l2 − l3)/(m2 + m3), q3 = π
    crit = r["extrema"]["m11"]["critical"]
    mins = [c for c in crit if c["kind"] == "minimum"]
    assert len(mins) == 1 and mins[0]["q"][1] == pytest.approx(-2 * 0.05 / 6, abs=1e-9)
    assert mins[0]["q"][2] == pytest.approx(np.pi, abs=1e-9)
    assert [c["kind"] for c in r["extrema"]["s31"]["critical"]] == ["saddle"]
    assert r["joint_ranges"]["q2"][0] >= DEFAULTS["surface"]["q2"][0]


def _one_line_error(capsys):
    """Run the CLI on argv, assert exit code 2 and one line on stderr, return the line."""
    def err(argv):
        rc = main(argv)
        e = capsys.readouterr().err.strip()
        assert rc == 2 and len(e.splitlines()) == 1, e
        return e
    return err


def test_params_file_and_bad_input(tmp_path, capsys):
    err = _one_line_error(capsys)
    out = str(tmp_path / "o")
    assert "does not exist" in err(["reproduce", "--out", out, "--params", str(tmp_path / "nope.json")])
    bad = tmp_path / "bad.json"
    bad.write_text('{"duration": 0}')
    assert "duration: must be a positive" in err(["reproduce", "--out", out, "--params", str(bad)])
    bad.write_text('{"line": {"end": [0.3, 0.3, 0.95]}}')
    e = err(["reproduce", "--out", out, "--params", str(bad)])
    assert "out of reach" in e and "at t = " in e
    bad.write_text('{"speed": 3}')
    assert "unknown key 'speed'" in err(["reproduce", "--out", out, "--params", str(bad)])
    bad.write_text('{"line": {"stop": [0, 0, 0]}}')
    assert "unknown key 'line.stop'" in err(["reproduce", "--out", out, "--params", str(bad)])
    bad.write_text('{"surface": {"q3": [2.0, 1.0]}}')
    assert "box: joint q3 has low 2 >= high 1" in err(["reproduce", "--out", out, "--params", str(bad)])
    bad.write_text("{not json")
    assert "cannot read" in err(["reproduce", "--out", out, "--params", str(bad)])
    yml = tmp_path / "p.yaml"
    yml.write_text("parameters:\n  m3: 5.0\nduration: 1.0\n")
    p = load_params(str(yml))
    assert p["parameters"] == {"m3": 5.0} and p["duration"] == 1.0 and p["samples"] == DEFAULTS["samples"]
    with pytest.raises(ValueError, match="formats"):
        load_params(None, {"formats": ["gif"]})
    # integers: named, not int()'s "invalid literal" or matplotlib's "dpi must be positive"
    bad.write_text('{"surface": {"resolution": "x"}}')
    assert "params: 'surface.resolution' must be an integer >= 2, got 'x'" in err(
        ["reproduce", "--out", out, "--params", str(bad)])
    for over, key in (({"dpi": 0}, "dpi"), ({"samples": 2.5}, "samples"), ({"extrema": {"grid": True}},
                                                                              "extrema.grid")):
        with pytest.raises(ValueError, match=f"params: '{key}' must be an integer"):
            load_params(None, over)
    # --out: an existing file, or a directory that cannot be made — one line, no traceback
    f = tmp_path / "a-file"
    f.write_text("")
    assert "--out: " in err(["reproduce", "--out", str(f)]) and "is a file" in err(["reproduce", "--out", str(f)])
    assert "--out: cannot create the directory" in err(["reproduce", "--out", str(f / "sub")])


@pytest.mark.slow
def test_params_change_the_result(tmp_path):
    """A heavier load on a quicker, coarser run: the peak wrist torque grows with m3."""
    over = {"parameters": {"m3": 4.0}, "samples": 61, "surface": {"resolution": 40},
            "extrema": {"grid": 21}, "formats": ["png"]}
    r = reproduce(str(tmp_path), over)
    assert r["parameters"]["m3"] == 4.0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([f"{f}.png" for f in FIGS]
                                                                  + ["report.json", "report.md"])
    arm = lelib.load_model("paper-3dof").numeric(m3=4.0)
    m = r["motion"]
    tr = lelib.analysis.trajectory.line_trajectory(arm, m["start"], m["end"], m["duration"], samples=61)
    assert r["peak_drive_forces"][2]["peak"] == pytest.approx(np.abs(lelib.Q_D(arm, tr.q, tr.qd, tr.qdd)[:, 2]).max())


# ---------------------------------------------------------------------------------------
# a real arm: lelib reproduce --model ur5, checked against Pinocchio reading the URDF itself
# ---------------------------------------------------------------------------------------
from lelib.reproduce import STUDIES, UR5, study_for          # noqa: E402

UR5_URDF = str(lelib.models.URDF_MODELS["ur5"])


@pytest.fixture(scope="module")
def run_ur5(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce-ur5")
    rc = main(["reproduce", "--model", "ur5", "--out", str(out), "--quiet"])
    assert rc == 0
    return out, json.loads((out / "report.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def pin_ur5():
    pytest.importorskip("pinocchio")
    import pinocchio_links as pl
    return pl, pl.pin_model(UR5_URDF)


def _ur5_motion(r):
    m = r["motion"]
    arm = lelib.load_model("ur5")
    return arm, lelib.analysis.trajectory.joint_trajectory(
        arm, m["q_start"], m["q_end"], m["duration"], profile=m["profile"],
        accel_fraction=m["accel_fraction"], samples=UR5.defaults["samples"])


@pytest.mark.slow
def test_ur5_every_file_is_written_and_drawn(run_ur5):
    import matplotlib.image as mpimg
    out, r = run_ur5
    assert set(r["figures"]) == set(UR5.figures) and len(UR5.figures) == 14
    for stem in UR5.figures:
        assert ET.parse(out / f"{stem}.svg").getroot().tag.endswith("svg")
        img = mpimg.imread(out / f"{stem}.png")[..., :3]
        assert 1 - np.all(img > 0.97, axis=-1).mean() > 0.03, stem          # something is drawn
        assert ((img.max(-1) - img.min(-1)) > 0.2).mean() > 0.002, stem     # in colour
    md = (out / "report.md").read_text(encoding="utf-8")
    assert md.startswith("# The method on a real arm: the UR5")
    for heading in ("## Motion: a pick-and-place transfer", "## Which links load each drive",
                    "## Zero patterns", "### m11", "q2 ∈ [-2.5, 0.5] rad, q3 ∈ [-2.5, 2.5] rad"):
        assert heading in md, heading
    assert r["study"] == "ur5" and r["model"] == "ur5" and len(r["links"]) == 6
    # m22 does not depend on q2: its maximum is a line, its q2 is any
    m22 = md.split("### m22")[1].split("###")[0]
    assert "m22 does not depend on q2." in m22 and "| maximum | any | 0 |" in m22


@pytest.mark.slow
def test_ur5_drive_forces_and_shares_are_pinocchios(run_ur5, pin_ur5):
    """Peak drive forces, the share of each effect and each link's part at the peak, from
    Pinocchio's RNEA, CRBA, Coriolis matrix and body forces along the same motion."""
    pl, pm = pin_ur5
    _, r = run_ur5
    arm, tr = _ur5_motion(r)
    assert r["motion"]["samples"] == len(tr)
    ref = pl.effects(pm, tr.q, tr.qd, tr.qdd)
    for d in r["peak_drive_forces"]:
        i = d["drive"] - 1
        assert d["peak"] == pytest.approx(np.abs(ref["QD"][:, i]).max(), rel=1e-8)
        assert d["t"] == pytest.approx(tr.t[np.argmax(np.abs(ref["QD"][:, i]))])
    for d in r["influence"]["whole_motion"]:
        i = d["drive"] - 1
        peaks = {c: np.abs(ref[c][:, i]).max() for c in ("QM", "QS", "QK", "QG")}
        total = sum(peaks.values())
        for c, v in peaks.items():
            assert d["share_peak"][c] == pytest.approx(v / total, rel=1e-6, abs=1e-9), (d["drive"], c)
    # the tangential effect rules the base, gravity the shoulder and the elbow
    share = lambda i, c: r["influence"]["whole_motion"][i - 1]["share_peak"][c]
    assert share(1, "QM") > 0.8 and share(2, "QG") > 0.8 and share(3, "QG") > 0.8
    for d in r["link_shares"]:
        i = d["drive"] - 1
        k = int(np.argmin(np.abs(tr.t - d["t_peak"])))
        L = pl.link_drive_forces(pm, tr.q[k], tr.qd[k], tr.qdd[k])[:, i]
        np.testing.assert_allclose(d["at_peak"], L / L.sum(), atol=1e-7)
        assert all(abs(x) < 1e-12 for x in d["at_peak"][:i])           # links before the drive


@pytest.mark.slow
def test_ur5_extrema_and_zero_patterns_are_pinocchios(run_ur5, pin_ur5):
    pl, pm = pin_ur5
    _, r = run_ur5
    fixed = r["surface"]["fixed"]
    assert r["surface"]["joints"] == [2, 3]

    def m11(q2, q3):
        q = np.array([fixed["q1"], q2, q3, fixed["q4"], fixed["q5"], fixed["q6"]])
        return pl.M(pm, q)[0, 0]

    crit = {c["kind"]: c for c in r["extrema"]["m11"]["critical"]}
    mx, mn = crit["maximum"], crit["minimum"]
    assert (mx["q"][1], mx["q"][2]) == pytest.approx((0.0, 0.0), abs=1e-9)        # stretched out
    assert (mn["q"][1], mn["q"][2]) == pytest.approx((-np.pi / 2, 0.0), abs=1e-6)  # straight up
    h = 1e-4
    for c, sign in ((mx, -1), (mn, 1)):
        x, y = c["q"][1], c["q"][2]
        assert c["value"] == pytest.approx(m11(x, y), rel=1e-8)
        grad = [(m11(x + h, y) - m11(x - h, y)) / (2 * h), (m11(x, y + h) - m11(x, y - h)) / (2 * h)]
        assert np.abs(grad).max() < 1e-6
        for dx, dy in ((h, 0), (0, h), (h, h), (h, -h)):     # a strict extremum of Pinocchio's m11
            assert sign * (m11(x + 50 * dx, y + 50 * dy) - c["value"]) > 0
    assert r["extrema"]["m22"]["independent"] == [2]      # m_ii depends on the joints after i only
    # zero patterns: the counts agree with Pinocchio's per-link parts at random configurations
    Q = np.random.default_rng(4).uniform(-np.pi, np.pi, (8, 6))
    parts = [np.abs(np.array(a)).max(axis=0) for a in zip(*(pl.link_parts(pm, q) for q in Q))]
    scale = max(p.max() for p in parts)
    for kind, ref in zip("msk", parts):
        assert r["zero_patterns"][kind]["counts"]["nonzero"] == int((ref > 1e-7 * scale).sum()), kind


@pytest.mark.slow
def test_ur5_from_its_urdf_file_is_the_same_study(tmp_path):
    over = {"samples": 41, "surface": {"resolution": 12}, "extrema": {"grid": 15}, "formats": ["png"]}
    a = reproduce(str(tmp_path / "a"), over, model="ur5")
    b = reproduce(str(tmp_path / "b"), over, model=str(Path(__file__).parents[1] / "examples/models/ur5.urdf"))
    assert b["model_source"].endswith("examples/models/ur5.urdf") and a["model_source"] == "ur5"
    for key in ("peak_drive_forces", "influence", "extrema", "joint_ranges", "zero_patterns"):
        assert json.dumps(a[key]) == json.dumps(b[key]), key
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == sorted(
        [f"{s}.png" for s in UR5.figures] + ["report.json", "report.md"])


def test_ur5_params_and_bad_input(tmp_path, capsys):
    err = _one_line_error(capsys)
    out = str(tmp_path / "o")
    assert "neither a study (paper-3dof, ur5) nor an existing model file" in err(
        ["reproduce", "--model", "kuka", "--out", out])
    assert "the built-in model 'puma560' has no study; the studies are paper-3dof, ur5" in err(
        ["reproduce", "--model", "puma560", "--out", out])
    other = str(Path(__file__).parents[1] / "examples/models/stanford.yaml")
    assert "which has no study; the studies are paper-3dof, ur5" in err(
        ["reproduce", "--model", other, "--out", out])
    bad = tmp_path / "bad.json"
    bad.write_text('{"line": {"start": [0, 0, 0]}}')
    assert "unknown key 'line'" in err(["reproduce", "--model", "ur5", "--out", out, "--params", str(bad)])
    bad.write_text('{"surface": {"q4": [0, 1]}}')
    assert "'surface' needs exactly two joints with a [low, high] range, got ['q2', 'q3', 'q4']" in err(
        ["reproduce", "--model", "ur5", "--out", out, "--params", str(bad)])
    bad.write_text('{"joints": {"end": [0, 0]}}')
    assert "q_end: expected 6 finite joint values" in err(
        ["reproduce", "--model", "ur5", "--out", out, "--params", str(bad)])
    p = load_params(None, {"joints": {"end": [0.5, -1.4, 1.7, -1.9, -1.571, 1.68]}}, study=UR5)
    assert p["joints"]["start"] == list(lelib.ur5.PICK) and p["joints"]["end"][0] == 0.5
    assert study_for("paper-3dof") is STUDIES["paper-3dof"]
