"""The paper's worked example (section 4) as data — the one place that holds it.

Krakhmalev (2012) analyses an R–P–R arm (``lelib.load_model('paper-3dof')``) moving its
point load m3 along a straight line, first with constant acceleration, then with constant
deceleration to rest (Figs. 2–3), and plots its coefficients (Figs. 4–8), its drive forces
with ablations (Figs. 9–11) and four coefficient surfaces (Figs. 12–15).  The paper prints
no numbers (masses, lengths, the line, the duration), so the values below are a documented
choice: a plausible bench-top arm whose motion stays clear of every singularity.

* :data:`PARAMETERS` — ``m1 = 8 kg, R1 = 0.08 m, l1 = 0.6 m, m2 = 4 kg, l2 = 0.3 m,
  a2 = 0.06 m, m3 = 2 kg, l3 = 0.25 m, g = 9.81 m/s²``;
* :data:`LINE_START`, :data:`LINE_END` — the point mass from (0.60, −0.20, 0.50) m to
  (0.25, 0.50, 0.75) m: 0.82 m, turning the column by 1.43 rad, lifting the wrist from
  −0.41 to +0.64 rad and moving the slide through q2 ∈ [−0.10, 0.10] m;
* :data:`DURATION`, :data:`PROFILE`, :data:`ACCEL_FRACTION` — constant acceleration for
  half of 1.5 s, then constant deceleration to rest (peak speed 1.1 m/s, ±1.46 m/s²);
  :data:`BRANCH` — the inverse-kinematics branch (``wrist='out'``: cos q3 ≥ 0,
  ``reach='front'``);
* :data:`SURFACE_BOX` — Figs. 12–15 over q2 ∈ [−0.2, 0.2] m (the 0.6 m bar still spans the
  column) and q3 ∈ [−π/2, 3π/2] (both q3 = 0 and q3 = π inside), q1 = 0;
* :data:`ABLATIONS` — the dashed curves of Figs. 9–11, exactly as printed;
* :data:`FIGURES` — what each of Figs. 4–15 shows;
* :data:`NEWTON_START` — where the Newton step of the extremum exercise starts.

>>> round(math.hypot(*(e - s for s, e in zip(LINE_START, LINE_END))), 2)
0.82
"""
from __future__ import annotations

import math

from .i18n import N_

__all__ = ["SYMBOLS", "PARAMETERS", "LINE_START", "LINE_END", "DURATION", "PROFILE",
           "ACCEL_FRACTION", "SAMPLES", "BRANCH", "SURFACE_BOX", "SURFACE_Q1", "SURFACE_RESOLUTION",
           "SURFACE_COEFFICIENTS", "ABLATIONS", "FIGURES", "NEWTON_START", "EXPLORER_RANGES"]

#: the symbols of the example (joint coordinates first)
SYMBOLS = "q1 q2 q3 m1 m2 m3 R1 l1 l2 l3 a2 g"

#: numeric values of the arm's parameters (SI units)
PARAMETERS = {"m1": 8.0, "R1": 0.08, "l1": 0.6, "m2": 4.0, "l2": 0.3, "a2": 0.06,
              "m3": 2.0, "l3": 0.25, "g": 9.81}

# the motion of Figs. 2–3
LINE_START = (0.60, -0.20, 0.50)
LINE_END = (0.25, 0.50, 0.75)
DURATION = 1.5
PROFILE = "accel-decel"
ACCEL_FRACTION = 0.5
SAMPLES = 301
BRANCH = {"wrist": "out", "reach": "front"}

# the surfaces of Figs. 12–15
SURFACE_BOX = {"q2": (-0.2, 0.2), "q3": (-math.pi / 2, 3 * math.pi / 2)}
SURFACE_Q1 = 0.0
SURFACE_RESOLUTION = 200
SURFACE_COEFFICIENTS = ("m311", "m11", "s31", "k12")

#: the paper's ablations (Figs. 9–11), exactly as printed: the drive and the zeroed coefficients
ABLATIONS = {
    "D1*": dict(drive=1, zero=("k11", "k12"), label="D₁*(k = 0)", figure=9),
    "D1**": dict(drive=1, zero=("m11",), label="D₁**(m = 0)", figure=9),
    "D2*": dict(drive=2, zero=("s21", "s23"), label="D₂*(s = 0)", figure=10),
    "D2**": dict(drive=2, zero=("m22", "m23"), label="D₂**(m = 0)", figure=10),
    "D3*": dict(drive=3, zero=("s31",), label="D₃*(s = 0)", figure=11),
    "D3**": dict(drive=3, zero=("m32", "m33"), label="D₃**(m = 0)", figure=11),
}

#: Figs. 4–15: what each shows
FIGURES = {
    4: dict(kind="coefficients", names=["m11", "m211", "m311"],
            title=N_("Fig. 4. Inertia coefficients m11 = m111 + m211 + m311, m211, m311")),
    5: dict(kind="coefficients", names=["s21", "s221", "s321"],
            title=N_("Fig. 5. Centrifugal coefficient s21 = s221 + s321 and its parts")),
    6: dict(kind="coefficients", names=["s23", "s31"],
            title=N_("Fig. 6. Centrifugal coefficients s23 = s323, s31 = s331")),
    7: dict(kind="coefficients", names=["k11", "k211", "k311"],
            title=N_("Fig. 7. Coriolis coefficient k11 = k211 + k311 and its parts")),
    8: dict(kind="coefficients", names=["k12"], title=N_("Fig. 8. Coriolis coefficient k12 = k312")),
    9: dict(kind="drive", drive=1, title=N_("Fig. 9. Drive force Q_D1 on the acceleration phase: full (D1) and ablations")),
    10: dict(kind="drive", drive=2, title=N_("Fig. 10. Drive force Q_D2 on the acceleration phase: full (D2) and ablations")),
    11: dict(kind="drive", drive=3, title=N_("Fig. 11. Drive force Q_D3 on the acceleration phase: full (D3) and ablations")),
    12: dict(kind="surface", name="m311", title=N_("Fig. 12. Inertia coefficient m311(q2, q3)")),
    13: dict(kind="surface", name="m11", title=N_("Fig. 13. Inertia coefficient m11(q2, q3) = m111 + m211 + m311")),
    14: dict(kind="surface", name="s31", title=N_("Fig. 14. Centrifugal coefficient s31(q2, q3) = s331")),
    15: dict(kind="surface", name="k12", title=N_("Fig. 15. Coriolis coefficient k12(q2, q3) = k312")),
}

#: where the Newton step of the extremum exercise starts, (q2, q3) with q1 = 0
NEWTON_START = (0.05, 2.8)

#: joint ranges of the course's explorers for this arm (the slide's travel)
EXPLORER_RANGES = {"q2": (0.0, 0.6)}
