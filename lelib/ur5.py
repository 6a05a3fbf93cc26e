"""The UR5 as a worked example of the method — the one place that holds the choices made for it
(course notebook 11, ``lelib reproduce --model ur5``, the exercises ``ur5_…``).

The arm is ``lelib.load_model('ur5')``: Universal Robots' UR5 as its URDF describes it (six
revolute joints, the masses and inertias of example-robot-data's ``ur5_robot.urdf``).  As the
paper does for its arm (section 4), a motion is chosen and the coefficients, the drive forces
and their parts along it, and four coefficient surfaces are computed.

* :data:`PICK`, :data:`PLACE` — a pick-and-place transfer in joint space: the tool flange
  (:data:`TOOL`, 0.0823 m beyond the last joint) points down, 0.10 m above the floor at
  (0.45, −0.30) m at the pick, 0.30 m up at (0.30, 0.45) m at the place; the base turns by
  +π/2 and the last joint by −π/2, so that the part turns by half a turn about the vertical
  on its way;
* :data:`DURATION`, :data:`PROFILE`, :data:`ACCEL_FRACTION` — the paper's time law (constant
  acceleration for half of 1.5 s, then constant deceleration to rest), every joint moving
  ``q(t) = PICK + s(t) (PLACE − PICK)``: peak joint speed 2.09 rad/s, inside the URDF's
  limits (3.15 rad/s for the arm, 3.2 for the wrist);
* :data:`SURFACE_BOX`, :data:`SURFACE_FIXED` — the surfaces over the shoulder and the elbow,
  q2 ∈ [−2.5, 0.5], q3 ∈ [−2.5, 2.5] rad (the arm from folded back to stretched horizontally
  and below), the wrist held tool-down (q4 = q5 = −π/2), q1 = q6 = 0;
* :data:`SURFACE_COEFFICIENTS` — ``m11`` (the largest value any inertia coefficient
  reaches: the whole arm turning about the vertical axis), ``m22`` (the largest one along
  the motion), ``s21`` and ``k12`` — the counterparts of the paper's Figs. 12–15;
* :data:`FIGURES` — what each figure of the reproduction shows; :data:`ABLATIONS` — per
  drive, each inertial effect and gravity set to zero in turn.

>>> import numpy as np, lelib
>>> from lelib.analysis.trajectory import point_position
>>> arm = lelib.load_model('ur5')
>>> point_position(arm, [PICK, PLACE], TOOL, link=6).round(2).tolist()
[[0.45, -0.3, 0.1], [0.3, 0.45, 0.3]]
"""
from __future__ import annotations

import math

from .i18n import N_

__all__ = ["MODEL", "TOOL", "PICK", "PLACE", "DURATION", "PROFILE", "ACCEL_FRACTION", "SAMPLES",
           "SURFACE_BOX", "SURFACE_FIXED", "SURFACE_RESOLUTION", "SURFACE_COEFFICIENTS", "FIGURES",
           "ABLATIONS", "LARGEST_INERTIA"]

#: the built-in model
MODEL = "ur5"

#: the tool flange's centre in link 6's frame (the URDF's ``ee_link``), metres
TOOL = (0.0, 0.0823, 0.0)

#: joint values (rad) at the pick and at the place: tool down; the part turned by π about the vertical
PICK = (-0.791, -1.146, 1.993, -2.417, -1.571, 0.109)
PLACE = (0.780, -1.420, 1.749, -1.900, -1.571, -1.462)

# the motion: the paper's time law
DURATION = 1.5
PROFILE = "accel-decel"
ACCEL_FRACTION = 0.5
SAMPLES = 301

# the surfaces: over the shoulder (q2) and the elbow (q3), the wrist tool-down
SURFACE_BOX = {"q2": (-2.5, 0.5), "q3": (-2.5, 2.5)}
SURFACE_FIXED = {"q1": 0.0, "q4": -math.pi / 2, "q5": -math.pi / 2, "q6": 0.0}
SURFACE_RESOLUTION = 120
SURFACE_COEFFICIENTS = ("m11", "m22", "s21", "k12")
#: the inertia coefficient whose extremum the course finds (the largest value of any entry of M)
LARGEST_INERTIA = "m11"

#: per drive, the curves of its figure: each effect of (7) set to zero in turn
ABLATIONS = {f"D{i}({c} = 0)": dict(drive=i, zero=[c], label=f"D{i}({c} = 0)")
             for i in range(1, 7) for c in ("m", "s", "k", "g")}

#: the figures: coefficient histories (cf. Figs. 4–8), drive forces (Figs. 9–11), surfaces
#: (Figs. 12–15); file stem -> spec
FIGURES = {
    "inertia": dict(kind="coefficients", names=["m11", "m22", "m23", "m33"],
                    title=N_("Inertia coefficients m11, m22, m23, m33 along the transfer")),
    "inertia-m11": dict(kind="coefficients", names=["m11", "m211", "m311", "m411+m511+m611"],
                        title=N_("m11 and the links it comes from: m211, m311, the wrist m411 + m511 + m611")),
    "centrifugal": dict(kind="coefficients", names=["s21", "s23", "s32", "s12", "s31"],
                        title=N_("Centrifugal coefficients s21, s23, s32, s12, s31")),
    "coriolis": dict(kind="coefficients", names=["k11", "k12", "k26"],
                     title=N_("Coriolis coefficients k11 (q̇1q̇2), k12 (q̇1q̇3), k26 (q̇2q̇3 on drive 2)")),
    **{f"drive{i}": dict(kind="drive", drive=i,
                         ablations={ABLATIONS[f"D{i}({c} = 0)"]["label"]: [c] for c in ("m", "s", "k", "g")},
                         # a title with fields: translated, then filled (lelib.viz.plots.spec_title)
                         title=N_("Drive {i}: Q_D{i} along the transfer, and with each effect set to zero"),
                         title_fields={"i": i})
       for i in range(1, 7)},
    "surface-m11": dict(kind="surface", name="m11", title=N_("m11(q2, q3): the base's inertia")),
    "surface-m22": dict(kind="surface", name="m22", title=N_("m22(q2, q3): the shoulder's inertia")),
    "surface-s21": dict(kind="surface", name="s21", title=N_("s21(q2, q3): q̇1² on the shoulder")),
    "surface-k12": dict(kind="surface", name="k12", title=N_("k12(q2, q3): q̇1q̇3 on the base")),
}
