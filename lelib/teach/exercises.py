"""The course's exercises by name: what each answer is checked against.

Every reference is *computed by lelib when it is needed* — nothing is stored — so the
assignments, the self-checks and the graders can never disagree with the library:

* coefficients of the paper's 3-DOF example, ``m111`` … ``k312``, totals ``m11`` …,
  ``QG1`` … ``QG3`` — :func:`lelib.coefficient` of ``load_model('paper-3dof')``;
* ``ps1-transforms`` — ``A01 A12 A23`` (``A_(i-1),i``), ``A03`` (``A_0,3``, eq. (5)),
  ``D1 D2 D3``, derivatives by D-insertion ``dA03_q1``, ``dA03_q2``, ``d2A03_q1q3``,
  ``d2A03_q3q3``, ``dA02_q3`` (an index above k: exactly zero);
* ``ps2-pseudo-inertia`` — ``H_tube H_bar H_point`` (the bodies of ``paper-3dof``),
  ``H_box`` (a box with a corner at the frame origin), ``Izz_tube``;
* ``ps4-drive-forces`` — along the paper's motion (:func:`paper_motion`, acceleration
  phase): ``QD`` (drive forces by eq. (23)), ``QD_peak``, the errors of the paper's
  ablations ``D1_k0_error`` (``D1*``), ``D2_s0_error`` (``D2*``), ``D3_m0_error``
  (``D3**``), ``share_m_D1`` (the tangential share of drive 1's peaks), ``dominant_D3``;
* ``ps5-extrema`` — ``grad_m11``, ``hess_m11`` (in q2, q3), ``q2_star`` (the critical
  q2 of m11 at q3 = π), ``kind_m11``, ``newton_step`` (from :data:`NEWTON_START`),
  ``kind_s31``;
* the course notebooks' exercises (``ex0.1``, ``ex1.1`` …, and the paper's coefficients in
  notebook 05) with their notebook, their number and their hints — :mod:`lelib.teach.course`.
* course notebook 11, the UR5 (:mod:`lelib.ur5`, :func:`ur5_motion`) — ``ur5_m5_pattern``
  (the zero pattern of [m_5ij], 1 where an entry is not identically zero),
  ``ur5_share_g_D2`` (gravity's share of drive 2's peaks along the pick-and-place),
  ``ur5_dominant_D1`` (the effect that dominates the base), ``ur5_m11_max`` (the largest
  value of m11 over the surfaces' box, the maximum that :func:`lelib.find_extrema` finds).

Symbols are matched by name; the probe domains follow the model: revolute coordinates
are angles and prismatic ones joint coordinates (either sign: ρ = l2 + q2 + l3·cos q3 is
negative inside the paper's workspace), masses and lengths positive.  A numeric exercise
states its tolerance; ``digits=3`` accepts a value rounded by hand to 3 significant digits.

>>> get('m311').kind, get('A01').kind
('expression', 'expression')
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from .. import paper
from ..i18n import N_

__all__ = ["Exercise", "get", "names", "reference", "EXERCISES", "PAPER_SYMBOLS", "paper_motion",
           "ur5_motion", "NEWTON_START", "EFFECT_CHOICES", "CRITICAL_CHOICES", "ranges_of", "coefficient_exercise"]

#: the symbols of the paper's example, as the assignments define them
PAPER_SYMBOLS = paper.SYMBOLS


@dataclass(frozen=True)
class Exercise:
    """One named exercise: the kind of answer, how to compute the reference, how to compare."""

    name: str
    kind: str                         # 'expression' | 'number' | 'array' | 'choice'
    build: object = field(repr=False)  # () -> reference
    assignment: str = ""
    description: str = ""             # a message (N_), translated where it is shown
    symbols: str = PAPER_SYMBOLS
    ranges: dict | None = None
    rtol: float = 1e-6
    atol: float = 0.0
    digits: int | None = None          # numbers: also accept a value rounded to this many digits
    unit: str = ""
    choices: tuple = ()
    notebook: str = ""                # the course notebook that asks it ('05-three-dof-example')
    label: str = ""                   # its number there ('3.1'), or its paper name
    hints: tuple = ()                 # the hints, in the order check(..., hint=True) gives them

    @property
    def reference(self):
        """The reference answer (computed by lelib, cached for the registry's exercises)."""
        try:
            return _reference(self.name)
        except ValueError:           # an exercise made outside the registry: its own build
            return self.build()

    def check(self, answer, *, reveal=False):
        """Check ``answer`` with :mod:`lelib.teach.checker`; returns a :class:`CheckResult`."""
        from . import checker
        ref = self.reference
        if self.kind == "expression":
            return checker.check_expression(answer, ref, self.symbols.split(), ranges=self.ranges,
                                            name=self.name, reveal=reveal)
        if self.kind == "number":
            return checker.check_number(answer, ref, rtol=self.rtol, atol=self.atol, name=self.name,
                                        unit=self.unit, reveal=reveal, digits=self.digits)
        if self.kind == "array":
            return checker.check_array(answer, ref, rtol=self.rtol, atol=self.atol, name=self.name,
                                       unit=self.unit, reveal=reveal, digits=self.digits)
        if self.kind == "choice":
            return checker.check_choice(answer, ref, self.choices, name=self.name, reveal=reveal)
        raise ValueError(f"exercise {self.name}: unknown kind {self.kind!r}")


# =======================================================================================
# the models
# =======================================================================================
@lru_cache(maxsize=None)
def _paper():
    from ..models import load_model
    return load_model("paper-3dof")


@lru_cache(maxsize=None)
def _paper_numeric():
    return _paper().numeric()


def paper_motion():
    """The paper's motion (Figs. 2–3) of the paper-3dof arm with its default parameters, the
    acceleration phase: a :class:`lelib.analysis.trajectory.Trajectory` (``t q qd qdd``)."""
    from ..analysis.trajectory import paper_trajectory
    return paper_trajectory(_paper_numeric(), phase="acceleration")


@lru_cache(maxsize=None)
def _ur5():
    from ..models import load_model
    return load_model("ur5")


def ur5_motion():
    """The UR5's pick-and-place transfer of :mod:`lelib.ur5` (course notebook 11): a
    :class:`lelib.analysis.trajectory.Trajectory` in joint space with the paper's time law."""
    from .. import ur5
    from ..analysis.trajectory import joint_trajectory
    return joint_trajectory(_ur5(), ur5.PICK, ur5.PLACE, ur5.DURATION, profile=ur5.PROFILE,
                            accel_fraction=ur5.ACCEL_FRACTION, samples=ur5.SAMPLES)


#: where the Newton step of ps5 starts, (q2, q3) with q1 = 0
NEWTON_START = paper.NEWTON_START
#: answers naming an inertial effect, and a kind of critical point
EFFECT_CHOICES = ("tangential", "centrifugal", "Coriolis", "gravity")
CRITICAL_CHOICES = ("minimum", "maximum", "saddle", "degenerate")


def ranges_of(model):
    """Probe domains of a model's symbols: revolute coordinates angles, prismatic ones joint
    coordinates (either sign), masses (``m…``) masses, ``g`` positive, other parameters lengths."""
    r = {s.name: "mass" if s.name.startswith("m") else "positive" if s.name == "g" else "length"
         for s in model.parameters}
    for q, kind in zip(model.q, model.kinds):
        r[q.name] = "angle" if kind == "revolute" else "coordinate"
    return r


def _paper_ranges():
    return ranges_of(_paper())


# =======================================================================================
# registry
# =======================================================================================
def _coefficient(name):
    from ..dynamics import coefficient
    return coefficient(_paper(), name)


def _transforms():
    from .. import kinematics as kin
    m = _paper()
    # one message per matrix (not one pattern): each description is a message of the catalog
    links = (N_("A_0,1: link 1 in the frame of link 0"), N_("A_1,2: link 2 in the frame of link 1"),
             N_("A_2,3: link 3 in the frame of link 2"))
    special = (N_("the special matrix D_1 of joint 1"), N_("the special matrix D_2 of joint 2"),
               N_("the special matrix D_3 of joint 3"))
    out = {f"A{i - 1}{i}": (lambda i=i: kin.link_transform(m, i), links[i - 1]) for i in (1, 2, 3)}
    out["A03"] = (lambda: kin.A(m, 3), N_("A_0,3 = A_0,1 A_1,2 A_2,3, eq. (5)"))
    out.update({f"D{i}": (lambda i=i: kin.D(m, i), special[i - 1]) for i in (1, 2, 3)})
    out["dA03_q1"] = (lambda: kin.dA(m, 3, [1]), N_("∂A_0,3/∂q1 by D-insertion"))
    out["dA03_q2"] = (lambda: kin.dA(m, 3, [2]), N_("∂A_0,3/∂q2 by D-insertion"))
    out["d2A03_q1q3"] = (lambda: kin.dA(m, 3, [1, 3]), N_("∂²A_0,3/∂q1∂q3 by D-insertion"))
    out["d2A03_q3q3"] = (lambda: kin.dA(m, 3, [3, 3]), N_("∂²A_0,3/∂q3²"))
    out["dA02_q3"] = (lambda: kin.dA(m, 2, [3]), N_("∂A_0,2/∂q3 (index above k)"))
    return out


def _box_corner():
    from ..bodies import box
    mm, a, b, c = sp.symbols("m a b c", positive=True)
    return box(mm, (a, b, c), center=(a / 2, b / 2, c / 2)).H


def _bodies():
    m = _paper()
    return {
        "H_tube": (lambda: m.links[0].body.H, N_("thin-walled tube m1, R1, l1 on the z axis, frame at its lower end")),
        "H_bar": (lambda: m.links[1].body.H, N_("bar m2, square section a2, total length 2·l2, frame at its centre")),
        "H_point": (lambda: m.links[2].body.H, N_("point mass m3 at (l3, 0, 0)")),
        "Izz_tube": (lambda: m.links[0].body.H[0, 0] + m.links[0].body.H[1, 1],
                     N_("the tube's moment of inertia about its axis, from H")),
    }


def _applied():
    """ps4 (drive forces, ablations) and ps5 (extrema) references."""
    import numpy as np
    from ..analysis import ablation
    from ..analysis import extrema
    arm, sym = _paper_numeric(), _paper()

    def influence():
        return ablation.influence(arm, paper_motion())

    def ab(key):
        return lambda: ablation.paper_ablations(arm, paper_motion(), which=[key])[key]["error_peak"]

    def dominant():
        share = influence()[2]["share_peak"]
        names = dict(zip(("QM", "QS", "QK", "QG"), EFFECT_CHOICES))
        return names[max(names, key=lambda c: share[c])]

    def qstar():
        sols = extrema.critical_points_symbolic(sym, "m11", joints=(2, 3))
        return next(s["point"][sym.q[1]] for s in sols if s["point"].get(sym.q[2]) == sp.pi)

    def kind_m11():
        q2 = float(qstar().subs({p: v for p, v in sym.defaults.items()}))
        return extrema.classify(extrema.hessian(arm, "m11", [0.0, q2, np.pi], joints=(2, 3)))

    def kind_s31():
        d = sym.defaults
        q2 = float(sym.symbol("l3").subs(d) - sym.symbol("l2").subs(d))
        return extrema.classify(extrema.hessian(arm, "s31", [0.0, q2, np.pi], joints=(2, 3)))

    def newton():
        d = extrema.derivatives(arm, "m11", [0.0, *NEWTON_START], joints=(2, 3))
        return np.asarray(NEWTON_START) - np.linalg.solve(d.hessian, d.gradient)

    ranges = _paper_ranges()
    E = Exercise
    a4, a5 = "ps4-drive-forces", "ps5-extrema"
    items = [
        E("QD", "array", lambda: ablation.drive_forces(arm, paper_motion()).QD, a4,
          N_("drive forces (N, 3) by eq. (23) along the acceleration phase"), rtol=1e-6, atol=1e-6),
        E("QD_peak", "array", lambda: np.abs(ablation.drive_forces(arm, paper_motion()).QD).max(axis=0),
          a4, N_("max |Q_D,i| per drive"), rtol=1e-6, atol=1e-9),
        E("D1_k0_error", "number", ab("D1*"), a4, N_("max|D1 − D1*(k = 0)| / max|D1|"), rtol=1e-5),
        E("D2_s0_error", "number", ab("D2*"), a4, N_("max|D2 − D2*(s = 0)| / max|D2|"), rtol=1e-5),
        E("D3_m0_error", "number", ab("D3**"), a4, N_("max|D3 − D3**(m = 0)| / max|D3|"), rtol=1e-5),
        E("share_m_D1", "number", lambda: influence()[0]["share_peak"]["QM"], a4,
          N_("tangential share of drive 1's peak forces"), rtol=1e-5),
        E("dominant_D3", "choice", dominant, a4, N_("the effect with the largest share on drive 3"),
          choices=EFFECT_CHOICES),
        E("grad_m11", "expression", lambda: extrema.gradient(sym, "m11", joints=(2, 3)), a5,
          N_("∇m11 in (q2, q3), eq. (12)"), ranges=ranges),
        E("hess_m11", "expression", lambda: extrema.hessian(sym, "m11", joints=(2, 3)), a5,
          N_("Hessian of m11 in (q2, q3)"), ranges=ranges),
        E("q2_star", "expression", qstar, a5, N_("critical q2 of m11 at q3 = π"), ranges=ranges),
        E("kind_m11", "choice", kind_m11, a5, N_("kind of that critical point (default parameters)"),
          choices=CRITICAL_CHOICES),
        E("newton_step", "array", newton, a5, N_("one Newton step for ∇m11 = 0 from NEWTON_START"),
          rtol=1e-8, atol=1e-10),
        E("kind_s31", "choice", kind_s31, a5, N_("kind of s31's critical point at q2 = l3 − l2, q3 = π"),
          choices=CRITICAL_CHOICES),
    ]
    return {e.name: e for e in items}


def _real_arm():
    """Course notebook 12: the UR5 (:mod:`lelib.ur5`)."""
    import numpy as np
    from .. import ur5
    from ..analysis import ablation, extrema
    from ..patterns import zero_patterns
    arm = _ur5()

    def share(drive, effect):
        return lambda: ablation.influence(arm, ur5_motion())[drive - 1]["share_peak"][effect]

    def dominant():
        s = ablation.influence(arm, ur5_motion())[0]["share_peak"]
        names = dict(zip(("QM", "QS", "QK", "QG"), EFFECT_CHOICES))
        return names[max(names, key=lambda c: s[c])]

    def m11_max():
        box = [ur5.SURFACE_BOX["q2"], ur5.SURFACE_BOX["q3"]]
        q = np.zeros(6)
        for k, v in ur5.SURFACE_FIXED.items():
            q[int(k[1:]) - 1] = v
        res = extrema.find_extrema(arm, ur5.LARGEST_INERTIA, box, joints=(2, 3), q_fixed=q)
        return max(r.value for r in res.extrema if r.kind == "maximum")

    E = Exercise
    nb = "course-11-real-arm-ur5"
    items = [
        E("ur5_m5_pattern", "array",
          lambda: zero_patterns(arm).m.nonzero[4].astype(float), nb,
          N_("zero pattern of [m_5ij] of the UR5 (6×6: 1 where not identically zero, 0 where it vanishes)"),
          rtol=0.0, atol=0.1),
        E("ur5_share_g_D2", "number", share(2, "QG"), nb,
          N_("gravity's share of drive 2's peak forces along the pick-and-place"), rtol=1e-5),
        E("ur5_dominant_D1", "choice", dominant, nb,
          N_("the effect with the largest share on drive 1 along the pick-and-place"), choices=EFFECT_CHOICES),
        E("ur5_m11_max", "number", m11_max, nb,
          N_("the largest value of m11 over the box of (q2, q3), the wrist tool-down"), rtol=1e-6,
          unit="kg·m²"),
    ]
    return {e.name: e for e in items}


def _build_registry():
    reg = {}
    ranges = _paper_ranges()
    for nm, (fn, desc) in _transforms().items():
        reg[nm] = Exercise(nm, "expression", fn, "ps1-transforms", desc, ranges=ranges)
    for nm, (fn, desc) in _bodies().items():
        reg[nm] = Exercise(nm, "expression", fn, "ps2-pseudo-inertia", desc, ranges=ranges)
    reg["H_box"] = Exercise("H_box", "expression", _box_corner, "ps2-pseudo-inertia",
                            N_("box m with edges a, b, c along x, y, z, one corner at the frame origin"),
                            symbols="m a b c")
    reg.update(_applied())
    reg.update(_real_arm())
    from . import course
    reg.update({e.name: e for e in course.exercises(reg)})
    return reg


_REGISTRY = None


def _registry():
    global _REGISTRY
    if _REGISTRY is None:
        _REGISTRY = _build_registry()
    return _REGISTRY


#: lazily built ``name -> Exercise`` (coefficient names are resolved on demand)
class _Lazy(dict):
    def __missing__(self, key):
        return get(key)

    def __iter__(self):
        return iter(_registry())

    def __len__(self):
        return len(_registry())

    def keys(self):
        return _registry().keys()


EXERCISES = _Lazy()


def get(name) -> Exercise:
    """The exercise called ``name`` (coefficient names of the 3-DOF example included).

    In a student's kernel whose released notebook registered its arm
    (:func:`lelib.teach.variants.my_arm`), an item of that assignment is the item of the
    student's own arm, and in an assessed assignment it reveals no reference
    (:func:`lelib.teach.variants.session.gate`).
    """
    from .variants.session import gate
    return gate(_lookup(name))


def _lookup(name) -> Exercise:
    if not isinstance(name, str):
        raise TypeError(f"exercise name: expected a string such as 'm311', got {type(name).__name__}")
    reg = _registry()
    if name in reg:
        return reg[name]
    from ..notation import parse_name
    try:
        parse_name(name, 3)
    except ValueError:
        raise ValueError(f"unknown exercise {name!r}: use a coefficient name of the 3-DOF example "
                         f"(m111, s221, k312, QG3, m11 …) or one of {', '.join(sorted(reg))}") from None
    return coefficient_exercise(name)


def coefficient_exercise(name, **fields):
    """The exercise 'coefficient ``name`` of the paper's 3-DOF example' (reference:
    :func:`lelib.coefficient`); ``fields`` add to it (notebook, label, hints, a description)."""
    fields.setdefault("description", f"coefficient {name} of the paper's 3-DOF example")
    return Exercise(name, "expression", lambda: _coefficient(name), "ps3-coefficients",
                    ranges=_paper_ranges(), **fields)


def names(assignment=None):
    """Registered exercise names (coefficients not listed), optionally of one assignment."""
    return sorted(n for n, e in _registry().items() if assignment in (None, e.assignment))


@lru_cache(maxsize=None)
def _reference(name):
    return _lookup(name).build()


def reference(name):
    """The reference answer of exercise ``name`` (refused, with the reason, for a graded item
    of an assessed assignment in a student's kernel)."""
    return get(name).reference
