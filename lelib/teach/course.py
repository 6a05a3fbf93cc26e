"""The exercises of the course notebooks (``course/00-start-here.ipynb`` … ``11-real-arm-ur5``),
notebook by notebook: the name a notebook checks an answer by, its number there, its
reference — computed by lelib when it is needed, like every exercise of
:mod:`lelib.teach.exercises` — and its hints, in the steps ``check(name, answer, hint=True)``
gives them.

Names: ``ex<notebook>.<number>`` (``ex3.1``), except where the course asks the same thing as an
assignment — the paper's coefficients in notebook 05 are ``m111`` … ``QG3`` (as in
``ps3-coefficients``), ``D3``, ``d2A03_q3q3``, ``dA02_q3`` (``ps1-transforms``), ``H_point``,
``Izz_tube``, ``H_box`` (``ps2-pseudo-inertia``), ``dominant_D3`` and ``D2_s0_error``
(``ps4-drive-forces``).  A course notebook tags each exercise cell with its name (cell metadata
``lelib.exercise``), so that the progress view and the tests find every exercise and its cell.

>>> [e.name for e in exercises_of("03-pseudo-inertia")]
['H_point', 'Izz_tube', 'H_box', 'ex3.4']
"""
from __future__ import annotations

import dataclasses
from functools import lru_cache

import sympy as sp

from .. import paper
from ..i18n import N_

__all__ = ["NOTEBOOKS", "exercises", "exercises_of", "notebook_of", "reading_b_arm", "HAND_DIGITS"]

#: the course notebooks, in order (file stems in ``course/``)
NOTEBOOKS = ("00-start-here", "01-homogeneous-transforms", "02-d-matrix", "03-pseudo-inertia",
             "04-equation-of-motion-2r", "05-three-dof-example", "06-trajectory-inverse-dynamics",
             "07-ablation", "08-extremum-analysis", "09-design-and-trajectory",
             "10-beyond-the-paper", "11-real-arm-ur5")

#: a value worked out by hand passes when right to this many significant digits
HAND_DIGITS = 3


# =======================================================================================
# the models the exercises are about
# =======================================================================================
@lru_cache(maxsize=None)
def _model(name):
    from ..models import load_model
    return load_model(name)


@lru_cache(maxsize=None)
def _paper_numeric(**values):
    return _model("paper-3dof").numeric(values or None)


@lru_cache(maxsize=None)
def _point_mass_2r():
    """Notebook 04's exercise arm: the planar 2R arm with point masses at the link ends."""
    from ..bodies import point_mass
    from ..model import Link, Model
    r2 = _model("planar-2r")
    m1, m2, l1, l2, g = (r2.symbol(s) for s in ("m1", "m2", "l1", "l2", "g"))
    return Model([Link.dh(a=l1, body=point_mass(m1)), Link.dh(a=l2, body=point_mass(m2))],
                 gravity=(0, -g, 0), name="planar-2r, point masses")


@lru_cache(maxsize=None)
def reading_b_arm():
    """The paper's arm under the other reading of its bar (notebook 03): link 2 a bar of length
    l2 that starts at distance q2 from the vertical axis, joint 3 at its end."""
    from ..bodies import box, point_mass, thin_tube
    from ..model import Link, Model
    from ..transforms import trans
    m1, m2, m3, R1, l1, l2, l3, a2, g = sp.symbols("m1 m2 m3 R1 l1 l2 l3 a2 g", positive=True)
    links = [
        Link.explicit("revolute", "z", body=thin_tube(m1, R1, l1, axis="z", origin="start")),
        Link.explicit("prismatic", "x", before=trans(0, 0, l1),
                      body=box(m2, (l2, a2, a2), center=(l2 / 2, 0, 0))),
        Link.explicit("revolute", "-y", before=trans(l2, 0, 0), body=point_mass(m3, (l3, 0, 0))),
    ]
    return Model(links, gravity=(0, 0, -g), name="paper-3dof (reading B)")


def _trajectory(duration=paper.DURATION, phase=None):
    """The paper's line (notebooks 06, 07, 09) traversed in ``duration``, 301 samples."""
    from ..analysis.trajectory import paper_trajectory
    return paper_trajectory(_paper_numeric(), phase=phase, duration=duration)


def _peak(drive, duration, phase=None):
    """max_t |Q_D,drive| of the default arm along the paper's line in ``duration``."""
    import numpy as np
    from ..analysis.ablation import drive_forces
    return float(np.abs(drive_forces(_paper_numeric(), _trajectory(duration, phase)).QD[:, drive - 1]).max())


# =======================================================================================
# references
# =======================================================================================
def _rho():
    from .. import kinematics as kin
    arm = _model("paper-3dof")
    p = kin.A(arm, 3) * sp.Matrix([arm.symbol("l3"), 0, 0, 1])
    return sp.simplify(p[0].subs(arm.q[0], 0))            # along the arm when q1 = 0


def _peak_speed():
    import numpy as np
    return float(np.linalg.norm(_trajectory().pd, axis=1).max())


def _qd3_at_rest():
    from ..analysis.ablation import drive_forces
    return float(drive_forces(_paper_numeric(), _trajectory()).QD[0, 2])


def _coriolis_growth():
    import numpy as np
    from ..analysis.ablation import drive_forces
    arm = _paper_numeric()
    slow = drive_forces(arm, _trajectory(paper.DURATION, "acceleration")).QK[:, 0]
    fast = drive_forces(arm, _trajectory(paper.DURATION / 2, "acceleration")).QK[:, 0]
    return float(np.abs(fast).max() / np.abs(slow).max())


def _q2_star_82():
    from ..analysis import extrema
    arm = _paper_numeric()          # the paper's values: m2 = 4, m3 = 2, l2 = 0.3, l3 = 0.25
    return float(extrema.newton(arm, "m11", [0.0, 0.05, 3.0], joints=(2, 3)).x[0])


def _kind_s31_83():
    from ..analysis import extrema
    arm, d = _paper_numeric(), paper.PARAMETERS
    return extrema.classify(extrema.hessian(arm, "s31", [0.0, -d["l2"] - d["l3"], 0.0], joints=(2, 3)))


def _half_peak_duration():
    from scipy.optimize import brentq
    target = _peak(2, paper.DURATION) / 2
    return float(brentq(lambda T: _peak(2, T) - target, paper.DURATION, 3 * paper.DURATION, xtol=1e-12))


def _m_traces_puma():
    n = _model("puma560").n            # m_kij with i, j ≤ k (zero patterns), i ≤ j (symmetry)
    return sum(1 for k in range(1, n + 1) for i in range(1, k + 1) for j in range(i, k + 1))


def _kinetic_energy_puma():
    import numpy as np
    from ..dynamics import kinetic_energy
    q0 = np.array([0.3, -0.6, 0.5, 0.0, 0.6, 0.0])
    qd0 = np.array([1.0, -0.5, 0.8, 0.0, 0.3, -1.0])
    return float(kinetic_energy(_model("puma560"), q0, qd0))


# =======================================================================================
# the course, notebook by notebook
# =======================================================================================
# (notebook, label, name, hints, new): ``new`` holds a new exercise's fields, or is None (or a
# few fields to override) for an exercise the course shares with an assignment, ``coef(...)``
# for a coefficient of the paper's arm (with what it means, as the notebook says it).  Hints and
# descriptions are messages (N_), said in the reader's language where they are shown.
def _table():
    from .. import kinematics as kin
    from ..dynamics import coefficient
    from ..analysis import extrema
    from .exercises import ranges_of
    r2, pm = _model("planar-2r"), _point_mass_2r
    paper_r = ranges_of(_model("paper-3dof"))
    r2_r = ranges_of(r2)
    expr = lambda build, desc, ranges=paper_r: dict(kind="expression", build=build, description=desc,
                                                    ranges=ranges)
    num = lambda build, desc, unit="", digits=None: dict(kind="number", build=build, description=desc,
                                                         rtol=1e-6, unit=unit, digits=digits)
    coef = lambda desc: dict(coefficient=True, description=desc)     # a coefficient of paper-3dof
    nb = dict(zip(range(len(NOTEBOOKS)), NOTEBOOKS))
    return [
        # 00 -----------------------------------------------------------------------------
        (nb[0], "0.1", "ex0.1", (
            N_("Start on the vertical axis and walk outward along the arm: the bar's centre is "
            "q2 out, and the wrist sits l2 beyond the centre."),
            N_("From the wrist the mass is l3 away, tilted up by q3 from the horizontal: its "
            "horizontal part is l3·cos(q3) — write `sp.cos(q3)`.")),
         expr(_rho, N_("ρ, the horizontal distance of the point mass from the vertical axis"))),
        # 01 -----------------------------------------------------------------------------
        (nb[1], "1.1", "ex1.1", (
            N_("Standard DH with θ = q1, d = 0, a = l1, α = 0: A_0,1 = R_z(q1)·T_x(l1)."),
            N_("`rotz(q1) * trans(l1, 0, 0)`: the rotation block turns by q1, and the translation "
            "column is the rotated vector (l1, 0, 0).")),
         expr(lambda: kin.A(r2, 1), N_("A_0,1 of the planar 2R arm"), r2_r)),
        (nb[1], "1.2", "ex1.2", (
            N_("Eq. (5): A_0,2 = A_0,1 A_1,2, and A_1,2 has the form of A_0,1 with q2 and l2."),
            N_("Multiply in the order of the chain: `rotz(q1)*trans(l1, 0, 0)*rotz(q2)*trans(l2, 0, 0)`.")),
         expr(lambda: kin.A(r2, 2), N_("A_0,2 of the planar 2R arm"), r2_r)),
        (nb[1], "1.3", "ex1.3", (
            N_("The tip is the origin of frame 2: the last column of A_0,2; y is its second row."),
            N_("Each link adds its length times the sine of its angle from x0 — link 2's angle is "
            "q1 + q2.")),
         expr(lambda: kin.A(r2, 2)[1, 3], N_("y0 coordinate of the tip of the 2R arm"), r2_r)),
        # 02 -----------------------------------------------------------------------------
        (nb[2], "2.1", "D3", (
            N_("The axis is u = (0, −1, 0) in frame 2; the upper-left block of D is [u]×, the "
            "matrix with [u]× v = u × v."),
            N_("[u]× = [[0, −uz, uy], [uz, 0, −ux], [−uy, ux, 0]]; the fourth row and column of a "
            "revolute joint's D are zero.")), None),
        (nb[2], "2.2", "d2A03_q3q3", (
            N_("Joint 3's motion is the last factor of A_2,3, so ∂²A_2,3/∂q3² = A_2,3·D3·D3; "
            "nothing before it depends on q3."),
            N_("Put A_0,2 in front: `lelib.A(arm, 2) * lelib.link_transform(arm, 3) * D3 * D3` — "
            "your `D3` from 2.1, or `lelib.D(arm, 3)`.")), None),
        (nb[2], "2.3", "dA02_q3", (
            N_("Does A_0,2 = A_0,1 A_1,2 contain q3 at all?"),
            N_("An index above k gives zero: the answer is the 4×4 zero matrix, `sp.zeros(4, 4)`.")),
         dict(description=N_("∂A_0,2/∂q3"))),          # the assignment's own description tells why
        # 03 -----------------------------------------------------------------------------
        (nb[3], "3.1", "H_point", (
            N_("H = ∫ r rᵀ dm, and a point mass has all of its mass at one r."),
            N_("r = (l3, 0, 0, 1)ᵀ, so H3 = m3·r·rᵀ — a column times a row: "
            "`sp.Matrix([l3, 0, 0, 1]) * sp.Matrix([[l3, 0, 0, 1]])`.")), None),
        (nb[3], "3.2", "Izz_tube", (
            N_("I_zz = ∫(x² + y²) dm: which two diagonal entries of H1 are ∫x² dm and ∫y² dm?"),
            N_("Add `H1[0, 0]` and `H1[1, 1]` (shown above); every element of the wall is at distance "
            "R1 from the axis.")), None),
        (nb[3], "3.3", "H_box", (
            N_("Integrate over 0 ≤ x ≤ a (not centred): ∫x² dm = m a²/3, and the first moment "
            "m·x̄ = m a/2 goes in the last column and row."),
            N_("x, y, z are independent and uniform, so the products factor: ∫xy dm = m·(a/2)·(b/2) "
            "= m a b/4, likewise for xz and yz.")), None),
        (nb[3], "3.4", "ex3.4", (
            N_("Parallel-axis theorem: the bar's own moment about a vertical axis through its "
            "centre, plus m2 times the squared distance of that centre from axis 1."),
            N_("Under reading (B) the bar is l2 long with section a2: its own moment is "
            "m2(l2² + a2²)/12, and its centre is at q2 + l2/2.")),
         expr(lambda: coefficient(reading_b_arm(), "m211"), N_("m211 under reading (B) of the bar"),
              ranges_of(reading_b_arm()))),
        # 04 -----------------------------------------------------------------------------
        (nb[4], "4.1", "ex4.1", (
            N_("m11 = Σ m |∂p/∂q1|²: turning q1 moves each point mass on a circle about the "
            "shoulder."),
            N_("Mass 1 is at distance l1 from the shoulder, mass 2 at |p2| = √(l1² + 2 l1 l2 cos q2 "
            "+ l2²): m11 = m1 l1² + m2 |p2|².")),
         expr(lambda: coefficient(pm(), "m11"), N_("m11 of the 2R arm with point masses"), r2_r)),
        (nb[4], "4.2", "ex4.2", (
            N_("m12 = m2 ∂p2/∂q1 · ∂p2/∂q2 — mass 1 does not move with q2."),
            N_("∂p2/∂q2 is l2 times the unit vector perpendicular to link 2; ∂p2/∂q1 is "
            "perpendicular to p2: the dot product is l2² + l1 l2 cos q2.")),
         expr(lambda: coefficient(pm(), "m12"), N_("m12 of the 2R arm with point masses"), r2_r)),
        (nb[4], "4.3", "ex4.3", (
            N_("s12 = m2 ∂p2/∂q1 · ∂²p2/∂q2²; ∂²p2/∂q2² is the centripetal acceleration of mass 2 "
            "turning about the elbow, per unit q̇2²: l2 long, pointing back along link 2."),
            N_("Project −l2·(cos(q1+q2), sin(q1+q2)) on ∂p2/∂q1 = (−y2, x2): only the l1 part of "
            "p2 contributes, with sin q2.")),
         expr(lambda: coefficient(pm(), "s12"), N_("s12 of the 2R arm with point masses"), r2_r)),
        (nb[4], "4.4", "ex4.4", (
            N_("k11 = m2 ∂p2/∂q1 · ∂²p2/∂q1∂q2 — for n = 2 the only pair h = 1 is (1, 2)."),
            N_("∂²p2/∂q1∂q2 is ∂/∂q1 of ∂p2/∂q2 = l2(−sin(q1+q2), cos(q1+q2)): the same vector as "
            "in s12 — compare the two results.")),
         expr(lambda: coefficient(pm(), "k11"), N_("k11 of the 2R arm with point masses"), r2_r)),
        (nb[4], "4.5", "ex4.5", (
            N_("Q_G,i = −∂V/∂q_i with V = g (m1 y1 + m2 y2), gravity −g along y0."),
            N_("y1 = l1 sin q1 and y2 = l1 sin q1 + l2 sin(q1 + q2); differentiate by q1.")),
         expr(lambda: coefficient(pm(), "QG1"), N_("Q_G1 of the 2R arm with point masses"), r2_r)),
        # 05 — the paper's coefficients ------------------------------------------------------
        (nb[5], "m111", "m111", (
            N_("Every element of a thin wall is at the same distance from axis 1."),
            N_("The moment of inertia of a thin tube about its own axis is its mass times its "
            "radius squared.")),
         coef(N_("moment of inertia of the tube (link 1) about axis 1"))),
        (nb[5], "m211", "m211", (
            N_("Parallel-axis theorem: the bar's moment about a vertical axis through its centre, "
            "plus m2 times the squared distance of the centre from axis 1."),
            N_("About a vertical axis the bar spans 2·l2 along the slide and a2 across: its own "
            "moment is m2((2 l2)² + a2²)/12, and its centre is q2 from axis 1.")),
         coef(N_("moment of inertia of the bar (link 2) about axis 1"))),
        (nb[5], "m311", "m311", (
            N_("A point mass at horizontal distance ρ from the vertical axis has the moment of "
            "inertia m3 ρ² about it."),
            N_("ρ = l2 + q2 + l3 cos q3 (exercise 0.1, or notebook 01).")),
         coef(N_("moment of inertia of the point mass (link 3) about axis 1"))),
        (nb[5], "m222", "m222", (
            N_("Hold q1 and q3 and move q2: which of link 2's mass moves, and how?"),
            N_("A body in pure translation resists q̈2 with its whole mass.")),
         coef(N_("inertial force on link 2 from its own translation, per unit q̈2"))),
        (nb[5], "m322", "m322", (
            N_("The point mass rides on link 2: it translates with the slide, along the same "
            "direction."),
            N_("The same kind of term as m222, for link 3's mass.")),
         coef(N_("inertial force on link 2 from the point mass carried with it, per unit q̈2"))),
        (nb[5], "m323", "m323", (
            N_("m323 = m3 ∂p3/∂q2 · ∂p3/∂q3: the slide's direction dotted with the velocity of the "
            "mass per unit q̇3."),
            N_("∂p3/∂q2 is the horizontal unit vector along the arm; ∂p3/∂q3 is l3 long and "
            "perpendicular to the wrist link, and its part along the arm is −l3 sin q3.")),
         coef(N_("projection on link 2's axis of the inertial force as the mass turns about axis 3"))),
        (nb[5], "m333", "m333", (
            N_("Turning q3 moves the mass on a circle of radius l3 about axis 3."),
            N_("A point mass's moment of inertia about an axis is its mass times the squared "
            "radius.")),
         coef(N_("moment of inertia of the point mass about axis 3"))),
        (nb[5], "s221", "s221", (
            N_("Link 2's centre turns about axis 1 at radius q2: the centrifugal force m2 q2 q̇1² "
            "points outward, along +q2."),
            N_("The sign convention of this notebook: an inertial force pushing along +q2 enters S "
            "with a minus sign.")),
         coef(N_("centrifugal force on link 2 from the rotation about axis 1, along the slide"))),
        (nb[5], "s321", "s321", (
            N_("The point mass turns about axis 1 at radius ρ: the centrifugal force m3 ρ q̇1² is "
            "horizontal, outward, along the slide."),
            N_("Same reasoning as s221, with m3 and ρ = l2 + q2 + l3 cos q3.")),
         coef(N_("centrifugal force on the point mass from the rotation about axis 1, along the slide"))),
        (nb[5], "s323", "s323", (
            N_("The mass turning about axis 3 feels m3 l3 q̇3², directed from the wrist to the mass."),
            N_("Its part along the slide is the horizontal part of that direction, cos q3 — and the "
            "sign convention makes an outward push negative.")),
         coef(N_("centrifugal force of the mass turning about axis 3, along the slide"))),
        (nb[5], "s331", "s331", (
            N_("The centrifugal force m3 ρ q̇1² is horizontal; about the horizontal wrist axis its "
            "lever is the mass's height above the wrist, l3 sin q3."),
            N_("That outward force turns the mass down, towards q3 = 0: its generalized force on "
            "q3 is −m3 ρ l3 sin q3 q̇1², and S carries it with the opposite sign.")),
         coef(N_("moment about axis 3 of the centrifugal force on the mass turning with link 1"))),
        (nb[5], "k211", "k211", (
            N_("Coriolis force 2m ω × v_rel: the transport rotation q̇1 about the vertical, the "
            "relative velocity q̇2 along the slide."),
            N_("For link 2 that force is horizontal, across the arm, at lever q2 from axis 1; K "
            "carries it per 2 q̇1 q̇2.")),
         coef(N_("moment about axis 1 of the Coriolis force on link 2"))),
        (nb[5], "k311", "k311", (
            N_("The point mass moves with link 2 (relative velocity q̇2 along the arm) while the "
            "column turns."),
            N_("The same as k211 for the mass m3, whose lever about axis 1 is ρ.")),
         coef(N_("moment about axis 1 of the Coriolis force on the point mass moving with link 2"))),
        (nb[5], "k312", "k312", (
            N_("Only the horizontal, radial part of the relative velocity makes a moment about the "
            "vertical axis: ∂ρ/∂q3·q̇3."),
            N_("∂ρ/∂q3 = −l3 sin q3; otherwise it is k311 with the radial rate ∂ρ/∂q3 in place of "
            "1.")),
         coef(N_("moment about axis 1 of the Coriolis force as the mass turns about axis 3"))),
        (nb[5], "QG3", "QG3", (
            N_("Only the point mass changes height with q3: V = m3 g (l1 + l3 sin q3)."),
            N_("Q_G,3 = −∂V/∂q3, and the derivative of sin q3 is cos q3.")),
         coef(N_("generalized force of gravity on joint 3"))),
        # 06 -----------------------------------------------------------------------------
        (nb[6], "6.1", "ex6.1", (
            N_("The speed of the point is ṡ times the length of the line, "
               "`np.linalg.norm(np.subtract(end, start))`."),
            N_("ṡ is largest at t = T/2, where ṡ_max = 2/T.")),
         num(_peak_speed, N_("peak speed of the point mass along the line"), "m/s", HAND_DIGITS)),
        (nb[6], "6.2", "ex6.2", (
            N_("At rest q̇ = 0: in the third equation of (23) only the m-terms and gravity remain."),
            N_("Q_D3 = m332 q̈2 + m333 q̈3 − Q_G3 with m332 = −m3 l3 sin q3, m333 = m3 l3², "
               "Q_G3 = −m3 g l3 cos q3 — all at `tr.q[0]`, with `tr.qdd[0]`.")),
         num(_qd3_at_rest, N_("Q_D3 at t = 0, from eq. (23)"), "N·m", 4)),
        (nb[6], "6.3", "ex6.3", (
            N_("`lelib.Q_D(arm, q, qd, qdd)` takes whole arrays: pass `acc.q, acc.qd, acc.qdd`."),
            N_("Drive 2 is column 1 (arrays are 0-based); take `np.abs(...).max()`.")),
         num(lambda: _peak(2, paper.DURATION, "acceleration"),
             N_("peak |Q_D2| on the acceleration phase"), "N")),
        # 07 -----------------------------------------------------------------------------
        (nb[7], "7.1", "ex7.1", (
            N_("On the same path in half the time every q̇ doubles and every q̈ is four times as "
               "large — at the same configurations q."),
            N_("Q_K = 2K q̇_l q̇_t: K depends on q only, and the product of two rates is quadratic "
               "in the speed.")),
         num(_coriolis_growth, N_("growth of drive 1's Coriolis peak when T is halved"))),
        (nb[7], "7.2", "dominant_D3", (
            N_("Compare sizes: gravity holds the mass with m3 g l3 cos q3, while every inertial "
               "part scales as 1/T²."),
            N_("At T = 1.5 s the wrist turns by about one radian: is the drive mostly moving the "
               "mass, or holding it up?")), None),
        (nb[7], "7.3", "D2_s0_error", (
            N_("`ablate(arm, acc, [])` is the full drive force; `ablate(arm, acc, ['s21', 's23'])` the "
               "one without the centrifugal terms. Column 1 is drive 2."),
            N_("err = max|D2 − D2*| / max|D2| — `np.abs(D2 - D2s).max() / np.abs(D2).max()`, a "
               "fraction, not per cent.")), None),
        # 08 -----------------------------------------------------------------------------
        (nb[8], "8.1", "ex8.1", (
            N_("m311 = m3 ρ² with ρ = l2 + q2 + l3 cos q3: use the chain rule."),
            N_("∂ρ/∂q3 = −l3 sin q3, so ∂m311/∂q3 = 2 m3 ρ ∂ρ/∂q3.")),
         expr(lambda: extrema.gradient(_model("paper-3dof"), "m311")[2], N_("∂m311/∂q3"))),
        (nb[8], "8.2", "ex8.2", (
            N_("Only m211 and m311 depend on q2: ∂m11/∂q2 = 2 m2 q2 + 2 m3 ρ."),
            N_("At q3 = π, ρ = l2 + q2 − l3: solve m2 q2 + m3 (l2 + q2 − l3) = 0 for q2 and put in "
               "the numbers.")),
         num(_q2_star_82, N_("q2* of the minimum of m11 (m2 = 4, m3 = 2, l2 = 0.3, l3 = 0.25)"),
             "m", HAND_DIGITS)),
        (nb[8], "8.3", "ex8.3", (
            N_("The determinant of [[0, m3 l3], [m3 l3, *]] is −(m3 l3)², whatever * is."),
            N_("The product of the two eigenvalues is the determinant: a negative one means "
               "eigenvalues of opposite signs.")),
         dict(kind="choice", build=_kind_s31_83, choices=("minimum", "maximum", "saddle", "degenerate"),
              description=N_("kind of s31's critical point at q2 = −l2 − l3, q3 = 0"))),
        # 09 -----------------------------------------------------------------------------
        (nb[9], "9.1", "ex9.1", (
            N_("Drive 2 carries no gravity, so all of its force is inertial and scales as 1/T²."),
            N_("Half the peak means (T0/T)² = 1/2: solve that for T.")),
         num(_half_peak_duration, N_("duration that halves drive 2's peak"), "s", HAND_DIGITS)),
        (nb[9], "9.2", "ex9.2", (
            N_("As T → ∞ every q̇ and q̈ → 0 along the same path, so Q_D → −Q_G."),
            N_("`lelib.Q_G(base['arm'], base['traj'].q)` is Q_G at every sample; take drive 3's "
               "column and the largest |·|.")),
         num(lambda: _peak(3, 1e4), N_("quasi-static peak of |Q_D3|"), "N·m")),
        # 10 -----------------------------------------------------------------------------
        (nb[10], "10.1", "ex10.1", (
            N_("m_kij can be non-zero only for i ≤ k and j ≤ k; symmetry lets you keep i ≤ j."),
            N_("Link k then needs k(k + 1)/2 traces; add them up for k = 1 … 6.")),
         dict(kind="number", build=_m_traces_puma, rtol=0.0,
              description=N_("traces m_kij the PUMA 560 needs per configuration"))),
        (nb[10], "10.2", "ex10.2", (
            N_("`lelib.M(puma, q0)` is a 6×6 array; T = ½ q̇ᵀ M q̇."),
            N_("Put the pieces together: `0.5 * qd0 @ lelib.M(puma, q0) @ qd0`.")),
         num(_kinetic_energy_puma, N_("kinetic energy of the PUMA at q0, q̇0"), "J")),
        # 11 -----------------------------------------------------------------------------
        (nb[11], "11.1", "ur5_m5_pattern", (
            N_("m_5ij sums over link 5's body only: eq. (2) with k = 5, so it can be non-zero only "
               "where i ≤ 5 and j ≤ 5 — row and column 6 are zero."),
            N_("Inside that block a zero means the traces tr(D_i A H Aᵀ D_jᵀ) cancel for every pose: "
               "`zp.m.nonzero[4]` is link 5's pattern (index 4 = link 5), `.astype(int)` makes it 0/1.")),
         None),
        (nb[11], "11.2", "ur5_share_g_D2", (
            N_("`influence(ur5, tr)` returns one row per drive; drive 2 is index 1."),
            N_("Its `share_peak` maps each effect (QM, QS, QK, QG) to its peak over the sum of the "
               "four peaks; gravity's key is 'QG'.")),
         None),
        (nb[11], "11.3", "ur5_dominant_D1", (
            N_("Compare the four peak shares of drive 1 (`influence(ur5, tr)[0]['share_peak']`)."),
            N_("Drive 1 turns about the vertical axis: gravity does no work along it, so Q_G1 ≡ 0 — "
               "one of the other three is the largest.")),
         None),
        (nb[11], "11.4", "ur5_m11_max", (
            N_("`find_extrema(...)` returns a search whose `.extrema` are the classified critical "
               "points; keep those whose `kind` is 'maximum'."),
            N_("m11 is the base's inertia about the vertical axis: largest where the bodies are "
               "farthest from that axis. Take the largest `value` of the maxima.")),
         None),
    ]


def exercises(registry):
    """Every course exercise as an :class:`~lelib.teach.exercises.Exercise` with its notebook,
    label and hints; ``registry`` holds the exercises the course shares with the assignments."""
    from .exercises import Exercise, coefficient_exercise
    out = []
    for notebook, label, name, hints, new in _table():
        extra = dict(notebook=notebook, label=label, hints=tuple(hints))
        if new is not None and new.get("coefficient"):
            ex = coefficient_exercise(name, description=new["description"], **extra)
        elif new is None or "build" not in new:       # shared with an assignment (new: overrides)
            ex = dataclasses.replace(registry[name], **(new or {}), **extra)
        else:
            ex = Exercise(name, assignment="", **new, **extra)
        out.append(ex)
    return out


@lru_cache(maxsize=None)
def _order():
    return tuple((notebook, name) for notebook, _, name, _, _ in _table())


def exercises_of(notebook=None):
    """The course exercises in order — of one notebook (its stem, or its number '03') or all."""
    from .exercises import get
    stems = NOTEBOOKS if notebook is None else (notebook_of(notebook),)
    return [get(name) for nb, name in _order() if nb in stems]


def notebook_of(key):
    """The notebook stem named by ``key``: the stem itself, its file name or its number."""
    if isinstance(key, int) and not isinstance(key, bool):
        key = f"{key:02d}"
    if not isinstance(key, str):
        raise TypeError(f"notebook: expected a name such as '03-pseudo-inertia' or a number, "
                        f"got {type(key).__name__}")
    k = key.removesuffix(".ipynb")
    found = [s for s in NOTEBOOKS if s == k or s.split("-", 1)[0] == k.zfill(2)]
    if not found:
        raise ValueError(f"notebook {key!r}: not a course notebook; use one of {', '.join(NOTEBOOKS)} "
                         "or its number")
    return found[0]
