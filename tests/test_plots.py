"""The paper's figures (lelib.viz.plots): the curves drawn are the right numbers, with the paper's
labels, line styles and units, and the critical points sit where they were derived by hand.

References not computed by lelib.viz.plots: the printed coefficients of the paper's section 4,
written out here, and lelib.Q_D (the inverse-dynamics path, not the ablation one).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import lelib
from lelib.viz import plots
from lelib.analysis.trajectory import line_trajectory

P = lelib.models.PAPER_3DOF_DEFAULTS
BOX = [(-0.2, 0.2), (-np.pi / 2, 3 * np.pi / 2)]


@pytest.fixture(scope="module")
def arm():
    return lelib.load_model("paper-3dof").numeric()


@pytest.fixture(scope="module")
def traj(arm):
    return line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5, samples=61)


def _r(q):
    return P["l2"] + q[:, 1] + P["l3"] * np.cos(q[:, 2])


def _lines(fig):
    return [l for a in fig.axes for l in a.get_lines() if not l.get_label().startswith("_")]


def test_fig9_draws_the_drive_force_and_the_papers_ablations(arm, traj):
    fig = plots.paper_figure(9, arm, traj)
    acc = traj.phase("acceleration")
    q, qd, qdd = acc.q, acc.qd, acc.qdd
    r = _r(q)
    QD1 = lelib.Q_D(arm, q, qd, qdd)[:, 0]
    k11, k12 = P["m2"] * q[:, 1] + P["m3"] * r, -P["m3"] * P["l3"] * r * np.sin(q[:, 2])
    m11 = (P["m1"] * P["R1"] ** 2 + P["m2"] * (P["l2"] ** 2 / 3 + P["a2"] ** 2 / 12 + q[:, 1] ** 2)
           + P["m3"] * r ** 2)
    ref = {"-": QD1,                                                        # D1
           "--": QD1 - 2 * (k11 * qd[:, 0] * qd[:, 1] + k12 * qd[:, 0] * qd[:, 2]),   # D1*(k = 0)
           "-.": QD1 - m11 * qdd[:, 0]}                                     # D1**(m = 0)
    lines = _lines(fig)
    assert [l.get_linestyle() for l in lines] == ["-", "--", "-."]
    labels = [l.get_label() for l in lines]
    assert "D₁*(k = 0)" in labels[1] and "k11, k12 = 0" in labels[1]
    assert "D₁**(m = 0)" in labels[2] and "m11 = 0" in labels[2]
    for l in lines:
        x, y = l.get_data()
        assert np.array_equal(x, acc.t)                   # the acceleration phase only
        assert np.abs(y - ref[l.get_linestyle()]).max() < 1e-12 * np.abs(QD1).max()
    ax = fig.axes[0]
    assert ax.get_xlabel() == "time t [s]" and ax.get_ylabel().endswith("[N·m]")
    assert fig._suptitle.get_text().startswith("Fig. 9.")
    # drive 2 is a force along the slide
    assert plots.paper_figure(10, arm, traj).axes[0].get_ylabel().endswith("[N]")


def test_fig4_curves_and_units(arm, traj):
    fig = plots.paper_figure(4, arm, traj)
    r = _r(traj.q)
    ref = {"$m_{311}$": P["m3"] * r ** 2,
           "$m_{211}$": P["m2"] * (P["l2"] ** 2 / 3 + P["a2"] ** 2 / 12 + traj.q[:, 1] ** 2)}
    ref["$m_{11}$"] = P["m1"] * P["R1"] ** 2 + ref["$m_{211}$"] + ref["$m_{311}$"]
    lines = {l.get_label(): l for l in _lines(fig)}
    assert set(ref) <= set(lines)
    for lab, y in ref.items():
        assert np.abs(lines[lab].get_ydata() - y).max() < 1e-12
    assert fig.axes[0].get_ylabel() == "coefficient [kg·m²]"
    # coefficients of different units get their own axes (s21 in kg·m on a prismatic row)
    f2 = plots.coefficient_figure(arm, traj, ["m11", "m22", "s21"])
    assert [a.get_ylabel() for a in f2.axes] == ["coefficient [kg·m²]", "coefficient [kg]",
                                                 "coefficient [kg·m]"]


def test_surface_marks_the_hand_derived_minimum_of_m11(arm):
    search = lelib.analysis.extrema.find_extrema(arm, "m11", BOX, joints=(2, 3), grid=31)
    fig = plots.surface_figure(arm, "m11", BOX, resolution=40, search=search)
    ax = fig.axes[0]
    q2s = -P["m3"] * (P["l2"] - P["l3"]) / (P["m2"] + P["m3"])
    mins = [c for c in ax.collections if c.get_label() == "minimum"]
    assert len(mins) == 1
    x, y, z = (np.asarray(v, float) for v in mins[0]._offsets3d)
    assert abs(x[0] - q2s) < 1e-9 and abs(y[0] - np.pi) < 1e-9
    assert "$q_2$ [m]" == ax.get_xlabel() and "$q_3$ [rad]" == ax.get_ylabel()
    assert ax.get_zlabel() == "$m_{11}$ [kg·m²]"
    # joints=None means the paper's (q2, q3), as the labels already assumed
    assert plots.surface_figure(arm, "m11", BOX, joints=None, resolution=5).axes[0].get_xlabel() == "$q_2$ [m]"


def test_bad_input(arm, traj):
    with pytest.raises(TypeError, match=r"traj: expected a lelib Trajectory \(with times t\)"):
        plots.coefficient_figure(arm, traj.q, ["m11"])
    with pytest.raises(TypeError, match=r"traj: expected a lelib Trajectory"):
        plots.drive_figure(arm, (traj.q, traj.qd, traj.qdd), 1)
    # one key as a string: that key, not its characters
    fig = plots.drive_figure(arm, traj, 1, ablations="D1*")
    assert [l.get_linestyle() for l in _lines(fig)] == ["-", "--"]
    with pytest.raises(ValueError, match="ablations: D2\\* belongs to drive 2, not 1"):
        plots.drive_figure(arm, traj, 1, ablations=["D2*"])
    with pytest.raises(ValueError, match=r"drive: expected 1..3 \(1-based\), got 0"):
        plots.drive_figure(arm, traj, 0)
