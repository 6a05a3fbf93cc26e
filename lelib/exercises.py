"""The course's exercises by name: what each answer is checked against (issue 5).

Every reference is *computed by lelib when it is needed* — nothing is stored — so the
assignments, the self-checks and the graders can never disagree with the library:

* coefficients of the paper's 3-DOF example, ``m111`` … ``k312``, totals ``m11`` …,
  ``QG1`` … ``QG3`` — :func:`lelib.coefficient` of ``load_model('paper-3dof')``;
* ``ps1-transforms`` — ``A01 A12 A23`` (``A_(i-1),i``), ``A03`` (``A_0,3``, eq. (5)),
  ``D1 D2 D3``, derivatives by D-insertion ``dA03_q1``, ``dA03_q2``, ``d2A03_q1q3``,
  ``d2A03_q3q3``, ``dA02_q3`` (an index above k: exactly zero);
* ``ps2-pseudo-inertia`` — ``H_tube H_bar H_point`` (the bodies of ``paper-3dof``),
  ``H_box`` (a box with a corner at the frame origin), ``Izz_tube``;
* ``ps4-drive-forces`` and ``ps5-extrema`` — see :data:`EXERCISES`.

Symbols are matched by name; the probe ranges follow the model: revolute coordinates
are angles, prismatic ones lengths, every parameter positive.

>>> get('m311').kind, get('A01').kind
('expression', 'expression')
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

__all__ = ["Exercise", "get", "names", "reference", "EXERCISES", "PAPER_SYMBOLS"]

#: the symbols of the paper's example, as the assignments define them
PAPER_SYMBOLS = "q1 q2 q3 m1 m2 m3 R1 l1 l2 l3 a2 g"


@dataclass(frozen=True)
class Exercise:
    """One named exercise: the kind of answer, how to compute the reference, how to compare."""

    name: str
    kind: str                         # 'expression' | 'number' | 'array' | 'choice'
    build: object = field(repr=False)  # () -> reference
    assignment: str = ""
    description: str = ""
    symbols: str = PAPER_SYMBOLS
    ranges: dict | None = None
    rtol: float = 1e-6
    atol: float = 0.0
    unit: str = ""
    choices: tuple = ()

    @property
    def reference(self):
        """The reference answer (computed by lelib, cached)."""
        return _reference(self.name)

    def check(self, answer, *, reveal=False):
        """Check ``answer`` with :mod:`lelib.checker`; returns a :class:`CheckResult`."""
        from . import checker
        ref = self.reference
        if self.kind == "expression":
            return checker.check_expression(answer, ref, self.symbols.split(), ranges=self.ranges,
                                            name=self.name, reveal=reveal)
        if self.kind == "number":
            return checker.check_number(answer, ref, rtol=self.rtol, atol=self.atol, name=self.name,
                                        unit=self.unit, reveal=reveal)
        if self.kind == "array":
            return checker.check_array(answer, ref, rtol=self.rtol, atol=self.atol, name=self.name,
                                       unit=self.unit, reveal=reveal)
        if self.kind == "choice":
            return checker.check_choice(answer, ref, self.choices, name=self.name, reveal=reveal)
        raise ValueError(f"exercise {self.name}: unknown kind {self.kind!r}")


# =======================================================================================
# the models
# =======================================================================================
@lru_cache(maxsize=None)
def _paper():
    from .models import load_model
    return load_model("paper-3dof")


def _paper_ranges():
    m = _paper()
    r = {s.name: "positive" for s in m.parameters}
    for q, kind in zip(m.q, m.kinds):
        r[q.name] = "angle" if kind == "revolute" else "length"
    return r


# =======================================================================================
# registry
# =======================================================================================
def _coefficient(name):
    from .dynamics import coefficient
    return coefficient(_paper(), name)


def _transforms():
    from . import kinematics as kin
    m = _paper()
    out = {f"A{i - 1}{i}": (lambda i=i: kin.link_transform(m, i),
                            f"A_{i - 1},{i}: link {i} in the frame of link {i - 1}") for i in (1, 2, 3)}
    out["A03"] = (lambda: kin.A(m, 3), "A_0,3 = A_0,1 A_1,2 A_2,3, eq. (5)")
    out.update({f"D{i}": (lambda i=i: kin.D(m, i), f"the special matrix D_{i} of joint {i}")
                for i in (1, 2, 3)})
    out["dA03_q1"] = (lambda: kin.dA(m, 3, [1]), "∂A_0,3/∂q1 by D-insertion")
    out["dA03_q2"] = (lambda: kin.dA(m, 3, [2]), "∂A_0,3/∂q2 by D-insertion")
    out["d2A03_q1q3"] = (lambda: kin.dA(m, 3, [1, 3]), "∂²A_0,3/∂q1∂q3 by D-insertion")
    out["d2A03_q3q3"] = (lambda: kin.dA(m, 3, [3, 3]), "∂²A_0,3/∂q3²")
    out["dA02_q3"] = (lambda: kin.dA(m, 2, [3]), "∂A_0,2/∂q3 (index above k)")
    return out


def _box_corner():
    from .bodies import box
    mm, a, b, c = sp.symbols("m a b c", positive=True)
    return box(mm, (a, b, c), center=(a / 2, b / 2, c / 2)).H


def _bodies():
    m = _paper()
    return {
        "H_tube": (lambda: m.links[0].body.H, "thin-walled tube m1, R1, l1 on the z axis, frame at its lower end"),
        "H_bar": (lambda: m.links[1].body.H, "bar m2, square section a2, total length 2·l2, frame at its centre"),
        "H_point": (lambda: m.links[2].body.H, "point mass m3 at (l3, 0, 0)"),
        "Izz_tube": (lambda: m.links[0].body.H[0, 0] + m.links[0].body.H[1, 1],
                     "the tube's moment of inertia about its axis, from H"),
    }


def _build_registry():
    reg = {}
    ranges = _paper_ranges()
    for nm, (fn, desc) in _transforms().items():
        reg[nm] = Exercise(nm, "expression", fn, "ps1-transforms", desc, ranges=ranges)
    for nm, (fn, desc) in _bodies().items():
        reg[nm] = Exercise(nm, "expression", fn, "ps2-pseudo-inertia", desc, ranges=ranges)
    reg["H_box"] = Exercise("H_box", "expression", _box_corner, "ps2-pseudo-inertia",
                            "box m with edges a, b, c along x, y, z, one corner at the frame origin",
                            symbols="m a b c")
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
    """The exercise called ``name`` (coefficient names of the 3-DOF example included)."""
    if not isinstance(name, str):
        raise TypeError(f"exercise name: expected a string such as 'm311', got {type(name).__name__}")
    reg = _registry()
    if name in reg:
        return reg[name]
    from .notation import parse_name
    try:
        parse_name(name, 3)
    except ValueError:
        raise ValueError(f"unknown exercise {name!r}: use a coefficient name of the 3-DOF example "
                         f"(m111, s221, k312, QG3, m11 …) or one of {', '.join(sorted(reg))}") from None
    return Exercise(name, "expression", lambda: _coefficient(name), "ps3-coefficients",
                    f"coefficient {name} of the paper's 3-DOF example", ranges=_paper_ranges())


def names(assignment=None):
    """Registered exercise names (coefficients not listed), optionally of one assignment."""
    return sorted(n for n, e in _registry().items() if assignment in (None, e.assignment))


@lru_cache(maxsize=None)
def _reference(name):
    return get(name).build()


def reference(name):
    """The reference answer of exercise ``name``."""
    return _reference(name)
