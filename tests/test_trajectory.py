"""Trajectories: time laws, straight-line motion, inverse kinematics, exact joint rates.

References that lelib did not compute: the time laws' closed forms written out here,
the paper-3dof point position written by hand (x = r cos q1, y = r sin q1,
z = l1 + l3 sin q3, r = q2 + l2 + l3 cos q3), and finite differences of q obtained by
solving the inverse kinematics again at t ± h.
"""
from __future__ import annotations

import numpy as np
import pytest

import lelib
from lelib.analysis.trajectory import (ik_numeric, ik_paper_3dof, joint_trajectory, line_trajectory,
                              point_position, profile_phases, time_law)

P = lelib.models.PAPER_3DOF_DEFAULTS
START, END = (0.6, -0.2, 0.5), (0.25, 0.5, 0.75)


@pytest.fixture(scope="module")
def arm():
    return lelib.load_model("paper-3dof").numeric()


def hand_fk(q):
    """The point mass m3 of paper-3dof, written from the geometry (not from lelib)."""
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    r = q2 + P["l2"] + P["l3"] * np.cos(q3)
    return np.stack([r * np.cos(q1), r * np.sin(q1), P["l1"] + P["l3"] * np.sin(q3)], -1)


def dist_to_line(p, a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    u = (b - a) / np.linalg.norm(b - a)
    d = p - a
    return np.linalg.norm(d - (d @ u)[:, None] * u, axis=1)


# ---------------------------------------------------------------------------------------
# time laws
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("profile", ["accel-decel", "trapezoid", "quintic"])
def test_time_law_boundary_conditions_and_derivatives(profile):
    T = 1.7
    s, sd, sdd = time_law([0.0, T], T, profile, accel_fraction=0.3, blend=0.2)
    assert s.tolist() == [0.0, 1.0]
    assert np.abs(sd).max() < 1e-15
    # ṡ and s̈ against central differences of s, away from the switching times
    t = np.linspace(0.01, T - 0.01, 400)
    sw = [x for ab in profile_phases(T, profile, accel_fraction=0.3, blend=0.2).values() for x in ab]
    t = t[np.min(np.abs(t[:, None] - np.array(sw)[None]), axis=1) > 2e-3]
    h = 1e-4
    sp_, _, _ = time_law(t + h, T, profile, accel_fraction=0.3, blend=0.2)
    sm, _, _ = time_law(t - h, T, profile, accel_fraction=0.3, blend=0.2)
    s0, sd0, sdd0 = time_law(t, T, profile, accel_fraction=0.3, blend=0.2)
    assert np.abs((sp_ - sm) / (2 * h) - sd0).max() < 1e-7
    assert np.abs((sp_ - 2 * s0 + sm) / h ** 2 - sdd0).max() < 1e-4


def test_accel_decel_is_the_papers_motion():
    """Constant acceleration a1 on [0, f T], constant deceleration a2 to rest; peak ṡ = 2/T."""
    T, f = 2.0, 0.25
    ta = f * T
    a1, a2 = 2 / (T * ta), 2 / (T * (T - ta))
    t = np.array([0.0, 0.2, ta, 1.0, 1.9])
    s, sd, sdd = time_law(t, T, accel_fraction=f)
    assert np.allclose(sdd, [a1, a1, a1, -a2, -a2], rtol=0, atol=1e-12)
    assert np.isclose(sd[2], 2 / T)
    assert np.allclose(s[:3], 0.5 * a1 * t[:3] ** 2)
    assert np.allclose(s[3:], 1 - 0.5 * a2 * (T - t[3:]) ** 2)


def test_trapezoid_cruise_and_quintic_ends():
    T = 2.0
    s, sd, sdd = time_law([0.5, 1.0, 1.5], T, "trapezoid", blend=0.25)
    v = 1 / (T - 0.5)
    assert np.allclose(sd, v) and np.allclose(sdd[1], 0)
    _, _, sdd = time_law([0.0, T], T, "quintic")
    assert np.abs(sdd).max() < 1e-15


@pytest.mark.parametrize("bad", [0, 0.0, -1.0, float("nan"), float("inf")])
def test_bad_duration(arm, bad):
    with pytest.raises(ValueError, match="duration"):
        line_trajectory(arm, START, END, bad)
    with pytest.raises(ValueError, match="duration"):
        time_law([0.0], bad)


def test_bad_profile_arguments(arm):
    with pytest.raises(ValueError, match="profile"):
        line_trajectory(arm, START, END, 1.0, profile="sine")
    with pytest.raises(ValueError, match="accel_fraction"):
        line_trajectory(arm, START, END, 1.0, accel_fraction=1.0)
    with pytest.raises(ValueError, match="samples"):
        line_trajectory(arm, START, END, 1.0, samples=1)
    with pytest.raises(ValueError, match=r"t: times must lie in \[0, duration\]"):
        time_law([1.5], 1.0)


# ---------------------------------------------------------------------------------------
# the paper's line
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("profile", ["accel-decel", "trapezoid", "quintic"])
def test_line_meets_boundary_conditions_and_stays_on_line(arm, profile):
    tr = line_trajectory(arm, START, END, 1.5, profile=profile, samples=301)
    p = hand_fk(tr.q)
    assert np.abs(p[0] - START).max() < 1e-12 and np.abs(p[-1] - END).max() < 1e-12
    assert dist_to_line(p, START, END).max() < 1e-9
    assert np.abs(p - tr.p).max() < 1e-12
    assert np.abs(tr.qd[0]).max() < 1e-12 and np.abs(tr.qd[-1]).max() < 1e-12
    # the point's own velocity from the exact joint rates: J q̇ = ṗ along the line
    J = lelib.analysis.trajectory.point_jacobian(arm, tr.q)
    assert np.abs(np.einsum("nij,nj->ni", J, tr.qd) - tr.pd).max() < 1e-12
    assert tr.t[0] == 0 and tr.t[-1] == 1.5


def _q_at(arm, t, T, profile, **kw):
    s, _, _ = time_law(t, T, profile)
    pts = np.asarray(START) + s[:, None] * (np.asarray(END) - np.asarray(START))
    return ik_paper_3dof(arm, pts, **kw)


@pytest.mark.parametrize("branch", [dict(wrist="out", reach="front"), dict(wrist="in", reach="back")])
def test_rates_agree_with_finite_differences_of_q(arm, branch):
    T = 1.5
    tr = line_trajectory(arm, START, END, T, samples=41, **branch)
    t = tr.t[(np.abs(tr.t - 0.75) > 0.01) & (tr.t > 0.01) & (tr.t < T - 0.01)]
    sel = np.isin(tr.t, t)
    h = 1e-4
    qp, q0, qm = (_q_at(arm, t + d, T, "accel-decel", **branch) for d in (h, 0.0, -h))
    assert np.abs(q0 - tr.q[sel]).max() < 1e-12
    qd_fd = (qp - qm) / (2 * h)
    qdd_fd = (qp - 2 * q0 + qm) / h ** 2
    assert np.abs(qd_fd - tr.qd[sel]).max() < 1e-6 * max(1, np.abs(tr.qd).max())
    assert np.abs(qdd_fd - tr.qdd[sel]).max() < 1e-4 * max(1, np.abs(tr.qdd).max())


def test_branches_are_the_requested_ones(arm):
    out = line_trajectory(arm, START, END, 1.0, wrist="out", reach="front", samples=21)
    inn = line_trajectory(arm, START, END, 1.0, wrist="in", reach="back", samples=21)
    r = lambda q: q[:, 1] + P["l2"] + P["l3"] * np.cos(q[:, 2])
    assert np.all(np.cos(out.q[:, 2]) > 0) and np.all(r(out.q) > 0)
    assert np.all(np.cos(inn.q[:, 2]) < 0) and np.all(r(inn.q) < 0)
    assert np.abs(hand_fk(inn.q) - hand_fk(out.q)).max() < 1e-12


def test_closed_form_ik_round_trip_both_branches(arm, rng):
    q = np.column_stack([rng.uniform(-3, 3, 200), rng.uniform(-0.2, 0.4, 200),
                         rng.uniform(-1.4, 1.4, 200)])
    pts = hand_fk(q)
    for wrist in ("out", "in"):
        for reach in ("front", "back"):
            qi = ik_paper_3dof(arm, pts, wrist=wrist, reach=reach)
            assert np.abs(hand_fk(qi) - pts).max() < 1e-12
    # the 'out'/'front' branch recovers the generating configuration (cos q3 > 0, r > 0)
    qi = ik_paper_3dof(arm, pts)
    r = q[:, 1] + P["l2"] + P["l3"] * np.cos(q[:, 2])
    ok = r > 0
    assert np.abs(np.angle(np.exp(1j * (qi[ok, 0] - q[ok, 0])))).max() < 1e-10
    assert np.abs(qi[ok, 1:] - q[ok, 1:]).max() < 1e-10


def test_numeric_ik_round_trip_random_chain(chain, rng):
    model, _ = chain(rng, 3)
    q_true = rng.uniform(-1, 1, (50, 3))
    pts = point_position(model, q_true)
    q = ik_numeric(model, pts, q_true + rng.uniform(-0.05, 0.05, q_true.shape))
    assert np.abs(point_position(model, q) - pts).max() < 1e-11


def test_numeric_line_equals_closed_form(arm):
    a = line_trajectory(arm, START, END, 1.5, samples=61)
    b = line_trajectory(arm, START, END, 1.5, samples=61, ik="numeric", q_guess=a.q[0] + 0.05)
    assert b.info["ik"] == "numeric"
    assert np.abs(a.q - b.q).max() < 1e-10
    assert np.abs(a.qd - b.qd).max() < 1e-9 and np.abs(a.qdd - b.qdd).max() < 1e-8


def test_planar_and_pose_tasks_exact_rates():
    """Numeric IK on other models: planar-2r (x, y) and PUMA 560 (position + fixed orientation)."""
    p2 = lelib.load_model("planar-2r").numeric()
    tr = line_trajectory(p2, (1.2, 0.3, 0.0), (0.5, 1.2, 0.0), 1.0, components="xy",
                         q_guess=[0.0, 1.0], samples=41)
    assert dist_to_line(point_position(p2, tr.q), (1.2, 0.3, 0), (0.5, 1.2, 0)).max() < 1e-9
    # the point is link 2's centre of mass, l2/2 = 0.5 m before its frame (l1 = l2 = 1):
    # the law of cosines gives |p|² = l1² + (l2/2)² + l1 l2 cos q2
    r2 = (tr.p[:, :2] ** 2).sum(1)
    assert np.abs(np.cos(tr.q[:, 1]) - (r2 - 1.25)).max() < 1e-10
    pu = lelib.load_model("puma560")
    q0 = np.array([0.1, -0.5, 0.3, 0.2, 0.4, 0.1])
    tool = (0.0, 0.0, 0.1)
    p0 = point_position(pu, q0, point=tool)
    tq = line_trajectory(pu, p0, p0 + [0.1, 0.15, -0.1], 1.0, components="xyzrxryrz", q_guess=q0,
                         point=tool, profile="quintic", samples=41)
    assert dist_to_line(point_position(pu, tq.q, point=tool), p0, p0 + [0.1, 0.15, -0.1]).max() < 1e-9
    R = lelib.kinematics.frames(pu, tq.q)[:, 5, :3, :3]
    assert np.abs(R - R[0]).max() < 1e-9                     # the orientation is held
    # exact rates against finite differences: re-solve the IK at t ± h
    T, h = 1.0, 1e-4
    k = 17
    pts = []
    for d in (-h, h):
        s, _, _ = time_law([tq.t[k] + d], T, "quintic")
        pts.append(p0 + s[0] * np.array([0.1, 0.15, -0.1]))
    qm, qp = (ik_numeric(pu, p, tq.q[k], point=tool, components="xyzrxryrz", orientation=R[0])
              for p in pts)
    assert np.abs((qp - qm) / (2 * h) - tq.qd[k]).max() < 1e-6
    assert np.abs((qp - 2 * tq.q[k] + qm) / h ** 2 - tq.qdd[k]).max() < 1e-3


def test_phase_selection(arm):
    tr = line_trajectory(arm, START, END, 1.5, samples=30)   # 0.75 is added as a sample
    acc = tr.phase("acceleration")
    assert acc.t[0] == 0 and acc.t[-1] == 0.75 and len(acc) < len(tr)
    assert acc.phases == {"acceleration": (0.0, 0.75)}
    # constant acceleration along the line on this phase: a1 = 2/(T t_a) times the line vector
    d = np.asarray(END) - np.asarray(START)
    assert np.abs(acc.pdd - 2 / (1.5 * 0.75) * d).max() < 1e-12
    with pytest.raises(ValueError, match="unknown phase 'cruise'"):
        tr.phase("cruise")


@pytest.mark.parametrize("profile", ["accel-decel", "trapezoid", "quintic"])
def test_retimed_is_the_motion_made_for_that_duration(arm, profile):
    """The same line in another time: what line_trajectory computes afresh for that duration
    (its IK and rates), sample by sample; q̇ ∝ 1/T and q̈ ∝ 1/T² on the same path."""
    ref = line_trajectory(arm, START, END, 1.5, profile=profile, accel_fraction=0.4, samples=61)
    for T in (0.37, 1.1, 1.5, 2.9, 6.0):
        fresh = line_trajectory(arm, START, END, T, profile=profile, accel_fraction=0.4, samples=61)
        got = ref.retimed(T)
        assert len(got) == len(fresh) and got.duration == pytest.approx(T, rel=1e-15)
        for f in ("t", "q", "qd", "qdd", "p", "pd", "pdd"):
            a, b = getattr(got, f), getattr(fresh, f)
            assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max(), (profile, T, f)
        assert got.phases.keys() == fresh.phases.keys()
        for k in fresh.phases:
            np.testing.assert_allclose(got.phases[k], fresh.phases[k], rtol=1e-14, atol=0)
        assert got.info["duration"] == pytest.approx(T, rel=1e-15)
        # the acceleration phase of the retimed motion is the fresh one's
        acc, facc = got.phase("acceleration"), fresh.phase("acceleration")
        assert len(acc) == len(facc)
        np.testing.assert_allclose(acc.qdd, facc.qdd, rtol=1e-12, atol=1e-12 * np.abs(facc.qdd).max())
    # the time law by hand: constant acceleration 2/(T t_a) along the line on the first phase
    fast = ref.retimed(0.5) if profile == "accel-decel" else None
    if fast is not None:
        d = np.asarray(END) - np.asarray(START)
        first = fast.phase("acceleration")
        assert np.abs(first.pdd - 2 / (0.5 * 0.2) * d).max() < 1e-9
    with pytest.raises(ValueError, match="duration"):
        ref.retimed(0.0)


def test_joint_trajectory_exact():
    tr = joint_trajectory(3, [0, 0.1, -1], [1, 0.3, 1], 2.0, profile="trapezoid", samples=101)
    dq = np.array([1, 0.2, 2])
    s, sd, sdd = time_law(tr.t, 2.0, "trapezoid")
    assert np.allclose(tr.q, np.array([0, 0.1, -1]) + s[:, None] * dq)
    assert np.allclose(tr.qd, sd[:, None] * dq) and np.allclose(tr.qdd, sdd[:, None] * dq)
    with pytest.raises(ValueError, match="q_end: expected 3"):
        joint_trajectory(3, [0, 0, 0], [1, 2], 1.0)


# ---------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------
def test_unreachable_line_names_time_and_point(arm):
    # height 0.9 m > l1 + l3 = 0.85 m at the end of the line
    with pytest.raises(ValueError, match=r"out of reach.*l1 ± l3") as e:
        line_trajectory(arm, START, (0.3, 0.3, 0.9), 1.0, samples=11)
    msg = str(e.value)
    assert "at t = " in msg and "(0.3" in msg
    with pytest.raises(ValueError, match=r"point \(1\.616, 0\.3, 0\) m at t = 0\.4 s is out of reach"):
        p2 = lelib.load_model("planar-2r").numeric()
        line_trajectory(p2, (1.2, 0.3, 0.0), (2.5, 0.3, 0.0), 1.0, components="xy",
                        q_guess=[0.0, 1.0], samples=11)


def test_singular_pass_is_an_error(arm):
    # through the vertical axis: the column angle q1 is undefined at x = y = 0
    with pytest.raises(ValueError, match=r"singular pass at t = 0\.5 s.*point \(0, 0, 0\.6\)"):
        line_trajectory(arm, (0.4, 0.0, 0.6), (-0.4, 0.0, 0.6), 1.0, samples=11)
    with pytest.raises(ValueError, match=r"q1 jumps between t = "):
        # the axis is crossed between two samples: q1 turns by π in one step
        line_trajectory(arm, (0.4, 0.0, 0.6), (-0.4, 0.0, 0.6), 1.0, samples=10, accel_fraction=0.3)


def test_other_bad_input(arm):
    with pytest.raises(ValueError, match="start and end coincide"):
        line_trajectory(arm, START, START, 1.0)
    with pytest.raises(ValueError, match="line end: expected 3"):
        line_trajectory(arm, START, (1, 2), 1.0)
    with pytest.raises(ValueError, match="numeric model"):
        line_trajectory(lelib.load_model("paper-3dof"), START, END, 1.0)
    with pytest.raises(ValueError, match="components: model 'puma560' has 6 joints"):
        line_trajectory(lelib.load_model("puma560"), START, END, 1.0)
    with pytest.raises(ValueError, match="wrist"):
        line_trajectory(arm, START, END, 1.0, wrist="up")
    with pytest.raises(ValueError, match="closed form needs a point"):
        line_trajectory(arm, START, END, 1.0, point=(0.1, 0.05, 0), ik="closed-form")


def test_wrong_types_name_the_field(arm):
    """Strings and None where numbers belong: the field is named, no bare numpy/float() error."""
    with pytest.raises(ValueError, match="line start: expected 3 finite coordinates.*'origin'"):
        line_trajectory(arm, "origin", END, 1.0)
    with pytest.raises(ValueError, match="line end: expected 3 finite coordinates"):
        line_trajectory(arm, START, ["a", "b", "c"], 1.0)
    with pytest.raises(TypeError, match="accel_fraction: expected a number.*'half'"):
        line_trajectory(arm, START, END, 1.0, accel_fraction="half")
    with pytest.raises(TypeError, match="accel_fraction: expected a number.*None"):
        time_law([0.1], 1.0, accel_fraction=None)
    with pytest.raises(TypeError, match="blend: expected a number"):
        time_law([0.1], 1.0, "trapezoid", blend=[0.2])
    with pytest.raises(TypeError, match="t: expected times in seconds"):
        time_law(["soon"], 1.0)
    with pytest.raises(ValueError, match="q_start: expected 3 finite joint values"):
        joint_trajectory(arm, ["x", 0, 0], [1, 1, 1], 1.0)
    for bad in ("3", True, 0, None):
        with pytest.raises(TypeError, match="model: expected a lelib Model or the number of joints"):
            joint_trajectory(bad, [0, 0, 0], [1, 1, 1], 1.0)
    # a model, symbolic or numeric, and a plain joint count all work
    for m in (arm, lelib.load_model("paper-3dof"), 3, np.int64(3)):
        assert joint_trajectory(m, [0, 0, 0], [1, 2, 3], 1.0, samples=3).q[-1].tolist() == [1, 2, 3]


def test_coarse_sampling_is_not_mistaken_for_a_jump(arm):
    """Three samples of a regular motion: no 'jump' error, and the samples are those of a
    dense run at the same times (the closed-form IK does not depend on the sampling)."""
    coarse = line_trajectory(arm, START, END, 1.5, profile="quintic", samples=3)
    dense = line_trajectory(arm, START, END, 1.5, profile="quintic", samples=301)
    sel = np.isin(dense.t, coarse.t)
    assert sel.sum() == len(coarse)
    assert np.abs(coarse.q - dense.q[sel]).max() < 1e-12
    assert np.abs(coarse.qd - dense.qd[sel]).max() < 1e-12
    with pytest.raises(ValueError, match="or too few samples to follow the motion"):
        line_trajectory(arm, START, END, 1.5, samples=2)
