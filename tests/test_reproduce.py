"""``lelib reproduce``: every file written, every figure visibly drawn, the report consistent
with an independent recomputation, and bad input rejected with exit code 2 and one line."""
from __future__ import annotations

import json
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


def test_params_file_and_bad_input(tmp_path, capsys):
    def err(argv):
        rc = main(argv)
        e = capsys.readouterr().err.strip()
        assert rc == 2 and len(e.splitlines()) == 1, e
        return e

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
