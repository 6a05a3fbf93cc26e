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

PNG = b"\x89PNG\r\n\x1a\n"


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
    png0, n0 = ex.png(), ex.updates
    assert png0[:8] == PNG
    np.testing.assert_allclose(ex.data["coms"][2], mass_position([0.0, 0.1, 0.0]), atol=1e-12)
    q = [0.7, 0.35, -0.6]
    set_q(ex, q)
    assert ex.updates == n0 + 3                       # one redraw per slider change
    assert ex.png() != png0
    assert ex.live.full_draws == 1                    # the axes were drawn once: the arm is blitted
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
    png = ex.png()
    ex.origin.value = "center"
    assert ex.data["H"][2, 3] == pytest.approx(0.0, abs=1e-15)
    assert ex.data["H"][2, 2] == pytest.approx(3.0 * 0.5 ** 2 / 12)
    assert ex.png() != png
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
    assert "different joints" in ex.status.value and ex.updates == ok and ex.live.stale
    ex.x.value = "q2"
    assert ex.status.value == "" and ex.updates == ok + 1 and not ex.live.stale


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
    png = ex.png()
    ex.measure.value = "rms"
    assert ex.data["measure"] == "rms" and ex.png() != png
    # the title reads as one text: its static part and the animated duration
    title = lambda: ex.title.get_text() + ex.title_value.get_text()
    assert title() == f"Influence of the inertial forces on the drives — acceleration phase, T = {T / 2:.3g} s"
    full = ex.live.full_draws
    ex.phase.value = "all"
    assert len(ex.data["traj"]) > len(inf1) and ex.data["traj"].duration == pytest.approx(T / 2)
    assert title() == f"Influence of the inertial forces on the drives — whole motion, T = {T / 2:.3g} s"
    assert ex.live.full_draws == full + 1                   # the static part changed: drawn again
    blits = ex.live.blits
    ex.duration.value = T
    assert title().endswith(f"whole motion, T = {T:.3g} s") and ex.live.blits == blits + 1
    x0, x1 = ex.title.get_window_extent(ex.canvas.get_renderer()).x1, \
        ex.title_value.get_window_extent(ex.canvas.get_renderer()).x0
    assert abs(x1 - x0) < 1.5                                # side by side, as one line
    ex.duration.value = T / 2
    # an unreachable line is reported in the status line, not raised; the last figure stays
    n = ex.updates
    ex.param_sliders["l3"].value = ex.param_sliders["l3"].min
    assert "out of reach" in ex.status.value and ex.updates == n and ex.live.stale
    ex.param_sliders["l3"].value = 0.25
    assert ex.status.value == "" and ex.updates == n + 1 and not ex.live.stale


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


# =======================================================================================
# explorers never go stale: every error is shown, the figure is veiled, numbers are right
# =======================================================================================
import lelib  # noqa: E402
from lelib import bodies  # noqa: E402
from lelib.analysis import extrema  # noqa: E402
from lelib.analysis.ablation import influence, paper_ablations  # noqa: E402
from lelib.models import load_model  # noqa: E402
from lelib.teach.widgets import (AblationExplorer, DesignExplorer, TrajectoryExplorer,  # noqa: E402
                                 format_number)

#: every model the course passes to an explorer, and the other built-in ones
MODELS = ["paper-3dof", "planar-2r", "scara", "puma560"]


def numeric(name):
    return load_model(name).numeric() if not load_model(name).is_numeric else load_model(name)


def close(a, b, scale):
    return abs(a - b) <= 1e-9 * max(scale, 1e-300) + 1e-12


def test_an_error_in_a_callback_is_shown_and_veils_the_figure(monkeypatch):
    ex = CoefficientExplorer("paper-3dof", "m11", "q2")
    good = ex.data["y"].copy()

    def broken():
        raise RuntimeError("boom")

    monkeypatch.setattr(ex, "_compute", broken)
    ex.sliders[2].value = 0.4                           # the callback fails: nothing escapes
    assert "RuntimeError: boom" in ex.status.value and "Not updated" in ex.status.value
    assert ex.live.stale and ex.live._veil.get_visible()
    assert "NOT CURRENT" in ex.live._veil_text.get_text()
    np.testing.assert_array_equal(ex.data["y"], good)   # the last good data stay
    monkeypatch.undo()
    ex.sliders[2].value = 0.5
    assert ex.status.value == "" and not ex.live.stale and not ex.live._veil.get_visible()


def test_every_coefficient_of_the_2r_arm_is_shown():
    # notebook 04: m212, m222, s212, m12, m22, s12 raised "h must be between 1 and C(2,2)"
    ex = CoefficientExplorer("planar-2r", "m11", "q2", params=("m2", "l2"))
    arm = numeric("planar-2r")
    for name in ex.name.options:
        ex.name.value = name
        assert ex.status.value == "", (name, ex.status.value)
        q = ex.q.copy()
        x = ex.data["x"]
        Q = np.tile(q, (len(x), 1))
        Q[:, 1] = x
        np.testing.assert_allclose(ex.data["y"], lelib.coefficient(arm, name, Q), rtol=1e-9, atol=1e-12)


def test_rounding_residues_print_as_zero():
    assert format_number(-1.967e-16, 0.3) == "0" and format_number(1e-3, 0.3) == "0.001"
    ex = CoefficientExplorer("paper-3dof", "k312", "q3")         # k312 = −m3 l3 ρ sin q3, q3 = 0
    assert ex.q[2] == 0.0
    assert "<b>k312</b> = 0 kg·m²" in ex.readout.value
    assert "e-1" not in ex.readout.value
    pose = PoseExplorer("paper-3dof", q=[0.0, 0.1, 0.0], readout=("S", "K"))
    assert "e-1" not in pose.table.value                          # S, K at q3 = 0: exact zeros


def test_surface_explorer_disables_the_axes_joints_and_classifies_in_what_it_depends_on():
    ex = SurfaceExplorer("paper-3dof", "k12", "q1", "q3", resolution=21)
    assert [s.disabled for s in ex.sliders] == [True, False, True]
    ex.x.value = "q2"
    assert [s.disabled for s in ex.sliders] == [False, True, True]
    ex.x.value = "q1"
    d = ex.data
    assert d["independent"] == ["q1"]                # k12 = −m3 l3 ρ sin q3 has no q1 in it
    arm = numeric("paper-3dof")
    assert len(d["critical"]) == 2
    for kind, (x, y), v in d["critical"]:
        q = np.array([x, ex.q[1], y])
        g = extrema.gradient(arm, "k12", q, joints=(3,))
        h = float(extrema.hessian(arm, "k12", q, joints=(3,))[0, 0])
        assert abs(g[0]) < 1e-9
        assert kind == ("maximum" if h < 0 else "minimum")        # in q3 alone
        assert v == pytest.approx(lelib.coefficient(arm, "k12", q), abs=1e-12)
    assert "does not depend on q1" in ex.readout.value and "maximum in q3" in ex.readout.value
    assert "(every q1)" in ex.readout.value
    # in (q2, q3) it depends on both: plain classification, no line
    ex.x.value = "q2"
    assert ex.data["independent"] == []


def _check_pose(ex, arm):
    q = ex.q
    n = arm.n
    for k in ex.link.options:
        ex.link.value = k[1]
        assert ex.status.value == ""
        A = lelib.A(arm, k[1], q)
        for x in np.asarray(A, float).ravel():
            assert format_number(x, np.abs(A).max()) in ex.table.value
    if "M" in ex.data:
        np.testing.assert_allclose(ex.data["M"], lelib.M(arm, q), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(ex.data["QG"], lelib.Q_G(arm, q), rtol=1e-10, atol=1e-12)
    assert ex.data["frames"].shape == (n, 4, 4)


@pytest.mark.parametrize("model", MODELS)
def test_every_dropdown_of_every_explorer(model):
    """Every choice of every explorer's drop-downs on every model: nothing escapes, the status
    line is empty, the numbers shown are lelib's own (direct path, at the explorer's pose)."""
    arm = numeric(model)
    n = arm.n
    # -- PoseExplorer: every frame, the toggles
    pose = PoseExplorer(model, readout=("A", "M", "S", "K", "QG"), velocities=True)
    pose.sliders[0].value = 0.4
    _check_pose(pose, arm)
    for flag in (pose.velocities, pose.triads):
        flag.value = not flag.value
        assert pose.status.value == ""
    assert (pose.plane is not None) == (model == "planar-2r")
    # -- CoefficientExplorer: every coefficient against every joint
    params = {"paper-3dof": ("m3", "l3"), "planar-2r": ("m2", "l2")}.get(model, ())
    coef = CoefficientExplorer(model, "m11", "q1", params=params, samples=31)
    for s in coef.param_sliders.values():
        s.value = 1.3 * s.value
    values = {k: s.value for k, s in coef.param_sliders.items()}
    armp = load_model(model).numeric(values) if params else arm
    names = list(coef.name.options)
    if not load_model(model).is_numeric:
        assert names == list(lelib.coefficients(load_model(model)))   # the same set, same order
    for var in coef.variable.options:
        coef.variable.value = var
        for name in (names if var == "q1" else names[:: max(1, len(names) // 12)]):
            coef.name.value = name
            assert coef.status.value == "", (model, var, name, coef.status.value)
            d = coef.data
            Q = np.tile(coef.q, (len(d["x"]), 1))
            Q[:, int(var[1:]) - 1] = d["x"]
            ref = lelib.coefficient(armp, name, Q)
            np.testing.assert_allclose(d["y"], ref, rtol=1e-9, atol=1e-11 * d["scale"])
            here = lelib.coefficient(armp, name, coef.q)
            assert close(d["value"], here, d["scale"])
            assert f"= {format_number(d['value'], d['scale'])} " in coef.readout.value
            if d["parts"]:
                np.testing.assert_allclose(sum(d["parts"].values()), d["y"], rtol=1e-9,
                                           atol=1e-11 * d["scale"])
    # -- SurfaceExplorer: every coefficient (critical points on a sample), every pair of axes
    surf = SurfaceExplorer(model, "m11", "q1", "q2", resolution=9, critical=False)
    for name in names:
        surf.name.value = name
        assert surf.status.value == "", (model, name, surf.status.value)
        d = surf.data
        k = len(d["X"]) // 2
        q = surf.q.copy()
        q[d["ix"]], q[d["iy"]] = d["X"][k, 3], d["Y"][k, 3]
        assert close(d["Z"][k, 3], lelib.coefficient(arm, name, q), d["scale"])
    surf.critical.value = True
    for name in names[:: max(1, len(names) // 6)]:
        surf.name.value = name
        assert surf.status.value == "", (model, name, surf.status.value)
        for kind, (x, y), v in surf.data["critical"]:
            q = surf.q.copy()
            q[surf.data["ix"]], q[surf.data["iy"]] = x, y
            assert close(v, lelib.coefficient(arm, name, q), surf.data["scale"])
    surf.name.value = "m11"
    for x in surf.x.options:
        for y in surf.y.options:
            surf.x.value, surf.y.value = x, y
            if x == y:
                assert "different joints" in surf.status.value and surf.live.stale
            else:
                assert surf.status.value == "", (model, x, y, surf.status.value)
                assert [s.disabled for s in surf.sliders] == [f"q{i + 1}" in (x, y) for i in range(n)]
    # -- the motion explorers: every time law, part and measure
    traj = TrajectoryExplorer(model, samples=41)
    for prof in traj.profile.options:
        traj.profile.value = prof[1]
        assert traj.status.value == "", (model, prof, traj.status.value)
        tr = traj.data["traj"]
        np.testing.assert_allclose(traj.data["QD"], lelib.Q_D(arm, tr.q, tr.qd, tr.qdd), rtol=1e-9, atol=1e-9)
        for i, p in enumerate(traj.data["peak"]):
            assert format_number(p, traj.data["peak"].max()) in traj.table.value
    abl = AblationExplorer(model, params=params, samples=41)
    for phase in abl.phase.options:
        for measure in abl.measure.options:
            abl.phase.value, abl.measure.value = phase[1], measure[1]
            assert abl.status.value == "", (model, phase, measure, abl.status.value)
            ref = influence(abl.data["model"] if not params else load_model(model).numeric(
                {k: s.value for k, s in abl.param_sliders.items()}), abl.data["traj"])
            for got, want in zip(abl.data["influence"], ref):
                for c in ("QD", "QM", "QS", "QK", "QG"):
                    assert got["peak"][c] == pytest.approx(want["peak"][c], rel=1e-9, abs=1e-9)
            np.testing.assert_allclose(abl.data["shares"].sum(axis=1), 1.0, atol=1e-9)
    des = DesignExplorer(model, params=params, samples=41)
    for prof in des.profile.options:
        des.profile.value = prof[1]
        assert des.status.value == "", (model, prof, des.status.value)
        alt = des.data["alt"]
        tr = alt["traj"]
        QD = lelib.Q_D(load_model(model).numeric({k: s.value for k, s in des.param_sliders.items()})
                       if params else arm, tr.q, tr.qd, tr.qdd)
        np.testing.assert_allclose(alt["QD"], QD, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(des.data["change"]["peak"],
                                   np.abs(QD).max(0) / des.data["base"]["peak"] - 1, rtol=1e-9, atol=1e-12)


def test_every_body_and_frame_choice():
    ex = BodyExplorer("tube")
    m, R, l = 3.0, 0.1, 0.5
    for _label, kind in ex.kind.options:           # (label in the reader's language, value)
        ex.kind.value = kind
        for _label, origin in ex.origin.options:
            ex.origin.value = origin
            assert ex.status.value == "", (kind, origin, ex.status.value)
            v = ex.data["values"]
            H = ex.data["H"]
            assert H[3, 3] == pytest.approx(v["m"])              # the mass
            # the centre of mass where the body's definition puts it
            com = H[:3, 3] / H[3, 3]
            half = v.get("l", 0.0) / 2
            want = {"point": (v.get("x", 0), 0, 0), "bar": (v.get("x", 0), 0, 0), "sphere": (0, 0, 0),
                    "rod": ({"center": 0, "start": half, "end": -half}[origin], 0, 0),
                    "tube": (0, 0, {"center": 0, "start": half, "end": -half}[origin]),
                    "cylinder": (0, 0, {"center": 0, "start": half, "end": -half}[origin])}[kind]
            np.testing.assert_allclose(com, want, atol=1e-12)
    del m, R, l


def test_arrow_labels_do_not_overlap():
    # notebook 02's pose: the labels of ∂p/∂q1..3 and of the joints stay apart
    ex = PoseExplorer("paper-3dof", q=[0.3, 0.2, 0.5], velocities=True, triads=False, readout=("A",))
    r = ex.canvas.get_renderer()
    boxes = ex.labels.extents(r)
    assert len(boxes) == 6                            # q1 (R), q2 (P), q3 (R), ∂p/∂q1..3
    for a in range(len(boxes)):
        for b in range(a + 1, len(boxes)):
            assert not boxes[a].overlaps(boxes[b]), (a, b)


# =======================================================================================
# a new duration retimes the motion: the numbers are those of a fresh computation
# =======================================================================================
def _fresh_line(arm, start, end, T, samples, profile="accel-decel", fraction=0.5):
    from lelib.analysis.trajectory import line_trajectory
    return line_trajectory(arm, start, end, T, profile=profile, accel_fraction=fraction, samples=samples)


def _rel(a, b):
    """max |a − b| relative to the size of b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def test_trajectory_explorer_retimes_exactly():
    arm = numeric("paper-3dof")
    ex = TrajectoryExplorer("paper-3dof", samples=61)
    for T, prof in ((0.7, "accel-decel"), (2.3, "accel-decel"), (4.1, "trapezoid"), (1.5, "quintic")):
        ex.profile.value = prof
        ex.duration.value = T
        tr = ex.data["traj"]
        fresh = _fresh_line(arm, ex.start, ex.data["end"], T, 61, prof)
        assert len(tr) == len(fresh)
        for f in ("t", "q", "qd", "qdd"):
            assert _rel(getattr(tr, f), getattr(fresh, f)) < 1e-12, (T, prof, f)
        QD = lelib.Q_D(arm, fresh.q, fresh.qd, fresh.qdd)           # afresh, the direct path
        assert _rel(ex.data["QD"], QD) < 1e-12, (T, prof)
    # the joint path was solved once per time law: later durations reuse it
    assert len(ex._paths) == 3


def test_ablation_explorer_reuses_the_path_exactly():
    ex = AblationExplorer("paper-3dof", samples=61)
    for T, m3, phase in ((0.9, None, "acceleration"), (3.3, None, "all"), (2.2, 2.6, "acceleration"),
                         (0.9, 2.6, "all")):
        ex.phase.value = phase
        if m3 is not None:
            ex.param_sliders["m3"].value = m3
        ex.duration.value = T
        assert ex.status.value == ""
        vals = {k: s.value for k, s in ex.param_sliders.items()}
        arm = load_model("paper-3dof").numeric(vals)
        fresh = _fresh_line(arm, ex.start, ex.end, T, 61)
        seg = fresh.phase("acceleration") if phase == "acceleration" else fresh
        assert len(ex.data["traj"]) == len(seg)
        want = influence(arm, seg)
        for got, ref in zip(ex.data["influence"], want):
            for c in ("QD", "QM", "QS", "QK", "QG"):
                assert got["peak"][c] == pytest.approx(ref["peak"][c], rel=1e-12, abs=1e-12), (T, m3, phase, c)
                assert got["rms"][c] == pytest.approx(ref["rms"][c], rel=1e-12, abs=1e-12), (T, m3, phase, c)
        abl = paper_ablations(arm, seg)
        for k, v in abl.items():
            assert _rel(ex.data["ablations"][k]["QD"], v["QD"]) < 1e-12, (T, m3, phase, k)


def test_design_explorer_reuses_the_path_exactly():
    ex = DesignExplorer("paper-3dof", samples=61)
    for T, dx, m3 in ((0.8, 0.0, None), (2.7, 0.0, None), (2.7, -0.1, 3.1), (1.2, -0.1, 3.1)):
        if m3 is not None:
            ex.param_sliders["m3"].value = m3
        ex.dx.value = dx
        ex.duration.value = T
        assert ex.status.value == ""
        vals = {k: s.value for k, s in ex.param_sliders.items()}
        arm = load_model("paper-3dof").numeric(vals)
        shift = np.array([dx, 0.0, 0.0])
        fresh = _fresh_line(arm, ex.start + shift, ex.end + shift, T, 61)
        QD = lelib.Q_D(arm, fresh.q, fresh.qd, fresh.qdd)
        alt = ex.data["alt"]
        assert _rel(alt["QD"], QD) < 1e-12, (T, dx, m3)
        np.testing.assert_allclose(alt["peak"], np.abs(QD).max(0), rtol=1e-12)
        np.testing.assert_allclose(alt["power"], np.abs(QD * fresh.qd).max(0), rtol=1e-12)
