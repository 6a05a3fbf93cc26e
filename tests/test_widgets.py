"""The course's explorers: setting a control recomputes the data and redraws the figure.

Reference values are closed forms of the paper's arm (section 4, METHOD.md), not lelib output:
the point mass at (ρ cos q1, ρ sin q1, l1 + l3 sin q3) with ρ = l2 + q2 + l3 cos q3, and the
printed coefficients.
"""
from __future__ import annotations

import numpy as np
import pytest

from lelib.models import PAPER_3DOF_DEFAULTS as P
from lelib.teach.widgets import BodyExplorer, CoefficientExplorer, PoseExplorer, SurfaceExplorer


def rho(q2, q3):
    return P["l2"] + q2 + P["l3"] * np.cos(q3)


def mass_position(q):
    q1, q2, q3 = q
    r = rho(q2, q3)
    return np.array([r * np.cos(q1), r * np.sin(q1), P["l1"] + P["l3"] * np.sin(q3)])


def set_q(ex, q):
    for s, v in zip(ex.sliders, q):
        s.value = v


def test_pose_explorer_follows_the_sliders():
    ex = PoseExplorer("paper-3dof", q=[0.0, 0.1, 0.0], readout=("A", "M", "S", "K", "QG"))
    png0, n0 = ex.image.value, ex.updates
    assert png0[:8] == b"\x89PNG\r\n\x1a\n"
    np.testing.assert_allclose(ex.data["coms"][2], mass_position([0.0, 0.1, 0.0]), atol=1e-12)
    q = [0.7, 0.35, -0.6]
    set_q(ex, q)
    assert ex.updates == n0 + 3                       # one redraw per slider change
    assert ex.image.value != png0
    np.testing.assert_allclose(ex.q, q)
    np.testing.assert_allclose(ex.data["coms"][2], mass_position(q), atol=1e-12)
    # A_0,3 origin: the wrist, l2 + q2 out along the arm, at height l1
    w = P["l2"] + q[1]
    np.testing.assert_allclose(ex.data["frames"][2][:3, 3], [w * np.cos(q[0]), w * np.sin(q[0]), P["l1"]],
                               atol=1e-12)
    # the readout at the new pose: printed m11, m23, s31, k12, QG3
    r = rho(q[1], q[2])
    m11 = (P["m1"] * P["R1"] ** 2 + P["m2"] * (P["l2"] ** 2 / 3 + P["a2"] ** 2 / 12 + q[1] ** 2)
           + P["m3"] * r ** 2)
    d = ex.data
    assert d["M"][0, 0] == pytest.approx(m11, rel=1e-12)
    assert d["M"][1, 2] == pytest.approx(-P["m3"] * P["l3"] * np.sin(q[2]), rel=1e-12)
    assert d["S"][2, 0] == pytest.approx(P["m3"] * P["l3"] * r * np.sin(q[2]), rel=1e-12)
    assert d["K"][0, 1] == pytest.approx(-P["m3"] * P["l3"] * r * np.sin(q[2]), rel=1e-12)
    assert d["QG"][2] == pytest.approx(-P["m3"] * P["g"] * P["l3"] * np.cos(q[2]), rel=1e-12)
    assert "A<sub>0,3</sub>" in ex.table.value and "<b>M</b>" in ex.table.value


def test_pose_explorer_frame_choice_and_velocity_arrows():
    ex = PoseExplorer("paper-3dof", q=[0.3, 0.2, 0.5], velocities=False)
    assert "dp" not in ex.data
    ex.velocities.value = True
    q1, q2, q3 = ex.q
    dp = ex.data["dp"]
    # ∂p/∂q1 horizontal, tangential, of length ρ; ∂p/∂q2 the unit slide direction; |∂p/∂q3| = l3
    np.testing.assert_allclose(dp[0], rho(q2, q3) * np.array([-np.sin(q1), np.cos(q1), 0]), atol=1e-12)
    np.testing.assert_allclose(dp[1], [np.cos(q1), np.sin(q1), 0], atol=1e-12)
    assert np.linalg.norm(dp[2]) == pytest.approx(P["l3"], rel=1e-12)
    html = ex.table.value
    ex.link.value = 1
    assert ex.table.value != html and "A<sub>0,1</sub>" in ex.table.value


def test_pose_explorer_parameters_and_other_models():
    heavy = PoseExplorer("paper-3dof", readout=("M",), m3=6.0)
    light = PoseExplorer("paper-3dof", readout=("M",))
    assert heavy.data["M"][1, 1] == pytest.approx(P["m2"] + 6.0)
    assert light.data["M"][1, 1] == pytest.approx(P["m2"] + P["m3"])
    puma = PoseExplorer("puma560", readout=("M",))
    m0 = puma.data["M"].copy()
    puma.sliders[2].value = 1.0
    assert not np.allclose(puma.data["M"], m0)
    assert puma.data["skeleton"].shape == (13, 3)
    with pytest.raises(ValueError, match="readout"):
        PoseExplorer("paper-3dof", readout=("X",))
    with pytest.raises(ValueError, match="ranges"):
        PoseExplorer("paper-3dof", ranges={"q2": (1.0, 0.0)})


def test_body_explorer_H():
    ex = BodyExplorer("tube")
    s = ex.sliders
    s["m"].value, s["R"].value, s["l"].value = 3.0, 0.1, 0.5
    ex.origin.value = "start"
    H = ex.data["H"]
    # thin-walled tube: ∫x² dm = m R²/2, ∫z² dm = m l²/3 from its end, m z̄ = m l/2
    assert H[0, 0] == pytest.approx(3.0 * 0.1 ** 2 / 2)
    assert H[2, 2] == pytest.approx(3.0 * 0.5 ** 2 / 3)
    assert H[2, 3] == pytest.approx(3.0 * 0.5 / 2)
    png = ex.image.value
    ex.origin.value = "center"
    assert ex.data["H"][2, 3] == pytest.approx(0.0, abs=1e-15)
    assert ex.data["H"][2, 2] == pytest.approx(3.0 * 0.5 ** 2 / 12)
    assert ex.image.value != png
    ex.kind.value = "point"
    s["m"].value, s["x"].value = 2.0, 0.25
    r = np.array([0.25, 0, 0, 1.0])
    np.testing.assert_allclose(ex.data["H"], 2.0 * np.outer(r, r), atol=1e-15)
    assert [c.description for c in ex.box.children] == ["m [kg]", "x [m]"]
    assert "\\left[" in ex.H_sym.value


def test_coefficient_explorer():
    ex = CoefficientExplorer("paper-3dof", "m311", "q3", params=("m3", "l3"))
    x = ex.data["x"]
    q2 = ex.q[1]
    np.testing.assert_allclose(ex.data["y"], P["m3"] * rho(q2, x) ** 2, rtol=1e-12)
    y0 = ex.data["y"].copy()
    ex.param_sliders["m3"].value = 2 * P["m3"]
    np.testing.assert_allclose(ex.data["y"], 2 * y0, rtol=1e-12)
    ex.name.value = "m11"
    parts = ex.data["parts"]
    assert set(parts) == {"m111", "m211", "m311"}
    np.testing.assert_allclose(sum(parts.values()), ex.data["y"], rtol=1e-12)
    ex.variable.value = "q2"
    assert ex.data["variable"] == "q2" and ex.data["x"][0] == 0.0 and ex.data["x"][-1] == pytest.approx(0.6)
    assert "m_{11}" in ex.expr.value
    with pytest.raises(ValueError, match="name"):
        CoefficientExplorer("paper-3dof", "m999")


def test_surface_explorer():
    ex = SurfaceExplorer("paper-3dof", "m311", "q2", "q3", resolution=21)
    X, Y, Z = ex.data["X"], ex.data["Y"], ex.data["Z"]
    np.testing.assert_allclose(Z, P["m3"] * rho(X, Y) ** 2, rtol=1e-12)
    # m311 peaks at the far end of the slide with the mass horizontal outward (q3 = 0)
    gx, gy, gz = ex.data["grid_max"]
    assert (gx, gy) == (pytest.approx(0.6), pytest.approx(0.0, abs=1e-12))
    ex.name.value = "k12"
    k12 = -P["m3"] * P["l3"] * rho(X, Y) * np.sin(Y)
    np.testing.assert_allclose(ex.data["Z"], k12, rtol=1e-12, atol=1e-15)
    ex.y.value = "q1"                              # k12 does not depend on q1
    assert np.ptp(ex.data["Z"], axis=0).max() < 1e-12
    ok = ex.updates
    ex.x.value = "q1"                              # same joint on both axes: reported, not raised
    assert "different joints" in ex.status.value and ex.updates == ok
    ex.x.value = "q2"
    assert ex.status.value == "" and ex.updates == ok + 1


def test_surface_explorer_marks_the_critical_points():
    # s31 = m3 l3 ρ sin q3 has saddles where sin q3 = 0 and ρ = 0: (−l2 − l3, 0) and (l3 − l2, π)
    ex = SurfaceExplorer("paper-3dof", "s31", "q2", "q3", ranges={"q2": (-0.6, 0.6), "q3": (-1.0, 4.0)},
                         resolution=31)
    got = sorted((k, round(float(x[0]), 9), round(float(x[1]), 9)) for k, x, _ in ex.data["critical"])
    assert got == [("saddle", round(-P["l2"] - P["l3"], 9), 0.0),
                   ("saddle", round(P["l3"] - P["l2"], 9), round(np.pi, 9))]
    ex.critical.value = False
    assert ex.data["critical"] == []


def test_trajectory_explorer():
    from lelib.teach.widgets import TrajectoryExplorer
    ex = TrajectoryExplorer("paper-3dof")
    tr = ex.data["traj"]
    # the point mass follows the line: the closed-form position of q(t) is p(t)
    pos = np.array([mass_position(q) for q in tr.q])
    np.testing.assert_allclose(pos, tr.p, atol=1e-12)
    np.testing.assert_allclose(tr.p[-1], ex.data["end"], atol=1e-12)
    ex.end_sliders[2].value = ex.end_sliders[2].value - 0.1
    np.testing.assert_allclose(ex.data["traj"].p[-1], ex.data["end"], atol=1e-12)
    assert ex.data["end"][2] == pytest.approx(ex.end[2] - 0.1)
    # drive 2 (horizontal slide) carries no gravity: its force is purely inertial, ∝ 1/T²
    p2 = ex.data["peak"][1]
    ex.duration.value = 2 * ex.duration.value
    assert ex.data["peak"][1] == pytest.approx(p2 / 4, rel=1e-9)
    assert "peak |Q<sub>D</sub>|" in ex.table.value


def test_ablation_explorer_updates_live():
    from lelib.teach.widgets import AblationExplorer
    ex = AblationExplorer("paper-3dof")
    inf0 = ex.data["influence"]
    shares0 = ex.data["shares"].copy()
    np.testing.assert_allclose(ex.data["shares"].sum(axis=1), 1.0, atol=1e-12)   # no external loads
    assert set(ex.data["ablations"]) == {"D1*", "D1**", "D2*", "D2**", "D3*", "D3**"}
    T = ex.duration.value
    ex.duration.value = T / 2                  # the same path twice as fast
    inf1 = ex.data["influence"]
    for i in range(3):
        for c in ("QM", "QS", "QK"):          # every inertial part ×4, gravity unchanged
            assert inf1[i]["peak"][c] == pytest.approx(4 * inf0[i]["peak"][c], rel=1e-9, abs=1e-12)
        assert inf1[i]["peak"]["QG"] == pytest.approx(inf0[i]["peak"]["QG"], rel=1e-12, abs=1e-12)
    assert ex.data["shares"][2, 3] < shares0[2, 3]          # gravity's share of drive 3 falls
    g0 = inf1[2]["peak"]["QG"]
    ex.param_sliders["m3"].value = 2 * ex.param_sliders["m3"].value
    assert ex.data["influence"][2]["peak"]["QG"] == pytest.approx(2 * g0, rel=1e-9)  # QG3 = −m3 g l3 cos q3
    png = ex.image.value
    ex.measure.value = "rms"
    assert ex.data["measure"] == "rms" and ex.image.value != png
    ex.phase.value = "all"
    assert len(ex.data["traj"]) > len(inf1) and ex.data["traj"].duration == pytest.approx(T / 2)
    # an unreachable line is reported in the status line, not raised; the last figure stays
    n = ex.updates
    ex.param_sliders["l3"].value = ex.param_sliders["l3"].min
    assert "out of reach" in ex.status.value and ex.updates == n
    ex.param_sliders["l3"].value = 0.25
    assert ex.status.value == "" and ex.updates == n + 1


def test_design_explorer_compares_with_the_baseline():
    from lelib.teach.widgets import DesignExplorer
    ex = DesignExplorer("paper-3dof")
    for key in ("peak", "rms", "power"):
        np.testing.assert_allclose(ex.data["change"][key], 0.0, atol=1e-12)
    ex.duration.value = ex.duration.value / 2
    # drive 2 is purely inertial: peak ×4 → +300 %; drive 3 carries gravity: less than that
    assert ex.data["change"]["peak"][1] == pytest.approx(3.0, rel=1e-9)
    assert 0 < ex.data["change"]["peak"][2] < 3.0
    base = ex.data["base"]["peak"].copy()
    ex.dx.value = -0.1                        # the whole line 0.1 m closer to the column
    np.testing.assert_allclose(ex.data["base"]["peak"], base)      # the baseline stays
    assert ex.data["alt"]["traj"].p[0][0] == pytest.approx(ex.start[0] - 0.1)
    assert "baseline peak" in ex.table.value


def test_bad_input_names_the_field():
    from lelib.teach.widgets import AblationExplorer
    cases = [
        (lambda: PoseExplorer("paper-3dof", q=[0.1, 0.2]), "q: expected 3"),
        (lambda: PoseExplorer("paper-3dof", m9=1.0), "parameters"),
        (lambda: PoseExplorer("no-such-arm"), "model"),
        (lambda: BodyExplorer("cone"), "kind"),
        (lambda: CoefficientExplorer("paper-3dof", "m311", "q4"), "variable"),
        (lambda: CoefficientExplorer("paper-3dof", "m311", params=("m7",)), "params"),
        (lambda: SurfaceExplorer("paper-3dof", "m311", "q2", "q5"), "y"),
        (lambda: AblationExplorer("paper-3dof", params=("mass",)), "params"),
    ]
    for make, field in cases:
        with pytest.raises(ValueError, match=field):
            make()


def test_start_values_are_kept_not_clipped():
    from lelib.teach.widgets import AblationExplorer, TrajectoryExplorer
    ex = TrajectoryExplorer("paper-3dof", duration=9.0)
    assert ex.duration.value == 9.0 and ex.data["traj"].duration == pytest.approx(9.0)
    pose = PoseExplorer("paper-3dof", q=[0.0, 0.9, 0.0])           # beyond the default q2 range
    assert pose.q[1] == 0.9
    with pytest.raises(ValueError, match="duration"):
        AblationExplorer("paper-3dof", duration=0)
