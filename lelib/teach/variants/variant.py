"""A variant: one arm of the family — structure, bodies, parameter values — with its references
(computed by lelib on the variant's own :class:`lelib.Model`), its check, text and figure.

The references are the paper's quantities of *this* arm: coefficients ``m_kij``, ``s_kij``,
``k_kih``, totals and ``Q_G,i`` (eqs. (2)–(4), :func:`lelib.coefficient`), the transforms
``A_(i-1),i`` and ``A_0,k`` (eq. (5)), the generators ``D_i``, derivatives by D-insertion
(``dA03_q1``, ``d2A03_q1q3``) and the pseudo-inertias ``H_k`` (section 1).  A drawn variant
has numbers for every parameter (exact fractions) and keeps ``g`` a symbol; the paper's arm
(:meth:`Variant.paper`) keeps every parameter a symbol, exactly as ``load_model('paper-3dof')``.
"""
from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import sympy as sp

from ...i18n import gettext as _, unit as _unit, without_edition
from .arms import PAPER_BODIES, parameter_kind, structure
from .draw import FAMILIES, draw_description, family, student_seed

__all__ = ["Variant", "draw", "student_variant", "CourseVariants", "describe_item", "value_text",
           "SCHEMA"]

#: version of :meth:`Variant.to_dict`'s layout
SCHEMA = 1

_UNITS = {"mass": "kg", "length": "m", "radius": "m", "section": "m"}


def _fraction(v, name):
    try:
        f = Fraction(str(v)) if not isinstance(v, Fraction) else v
    except (ValueError, ZeroDivisionError):
        raise ValueError(f"values: {name} = {v!r} is not a rational number such as '3/2'") from None
    if f <= 0:
        raise ValueError(f"values: {name} must be positive, got {v!r}")
    return f


@lru_cache(maxsize=64)
def _model(key, bodies, values):
    return structure(key).model(bodies, {n: sp.Rational(f.numerator, f.denominator)
                                         for n, f in values})


@dataclass(frozen=True)
class Variant:
    """One arm: ``structure`` (a key of :data:`~lelib.teach.variants.arms.STRUCTURES`), the
    body of each link, the parameter values (exact fractions, in the structure's parameter
    order; empty for the paper's symbolic arm), and how it was drawn (seed, family,
    difficulty)."""

    structure: str
    bodies: tuple
    values: tuple = ()
    seed: int | None = None
    family: str = ""
    difficulty: int = 2

    def __post_init__(self):
        st = structure(self.structure)
        bodies = st.check_bodies(self.bodies)
        object.__setattr__(self, "bodies", bodies)
        vals = dict(self.values) if not isinstance(self.values, dict) else self.values
        names = st.parameters(bodies)
        if vals:
            missing = [n for n in names if n not in vals]
            extra = [n for n in vals if n not in names]
            if missing or extra:
                raise ValueError(f"values: the {self.structure} arm with bodies {bodies} needs "
                                 f"exactly {', '.join(names)}"
                                 + (f"; missing {', '.join(missing)}" if missing else "")
                                 + (f"; unknown {', '.join(extra)}" if extra else ""))
            object.__setattr__(self, "values", tuple((n, _fraction(vals[n], n)) for n in names))
        else:
            object.__setattr__(self, "values", ())

    # -- construction ------------------------------------------------------------------
    @classmethod
    def paper(cls) -> "Variant":
        """The paper's arm (section 4) with symbolic parameters — the arm of everyone when an
        assignment's variants are switched off."""
        return cls("rpr", PAPER_BODIES, (), None, "paper", 3)

    @classmethod
    def from_dict(cls, d) -> "Variant":
        """The inverse of :meth:`to_dict` (validated)."""
        if not isinstance(d, dict):
            raise TypeError(f"variant: expected a dict, got {type(d).__name__}")
        if d.get("schema") != SCHEMA:
            raise ValueError(f"variant: schema {d.get('schema')!r} is not {SCHEMA}")
        for k in ("structure", "bodies", "values"):
            if k not in d:
                raise ValueError(f"variant: the field {k!r} is missing")
        seed = d.get("seed")
        return cls(d["structure"], tuple(d["bodies"]), dict(d["values"]),
                   None if seed is None else int(seed), d.get("family", ""),
                   int(d.get("difficulty", 2)))

    def to_dict(self) -> dict:
        """Plain JSON-able data (values as ``'3/2'`` strings, the seed as a decimal string)."""
        return {"schema": SCHEMA, "structure": self.structure, "bodies": list(self.bodies),
                "values": {n: str(f) for n, f in self.values},
                "seed": None if self.seed is None else str(self.seed),
                "family": self.family, "difficulty": self.difficulty}

    def to_json(self) -> str:
        """:meth:`to_dict` as canonical JSON (sorted keys, no spaces)."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    # -- identity ----------------------------------------------------------------------
    @property
    def is_paper(self) -> bool:
        """True for the paper's symbolic arm."""
        return not self.values

    @property
    def arm_id(self) -> str:
        """8 hex digits naming the arm (structure, bodies, values — not how it was drawn)."""
        key = json.dumps([self.structure, list(self.bodies), [[n, str(f)] for n, f in self.values]],
                         separators=(",", ":"))
        return hashlib.sha256(key.encode()).hexdigest()[:8]

    @property
    def spec(self):
        """The :class:`~lelib.teach.variants.arms.Structure`."""
        return structure(self.structure)

    @property
    def n(self) -> int:
        return self.spec.n

    @property
    def parameters(self) -> tuple:
        """The arm's parameter names (``l1 … m1 R1 …``), in drawing order."""
        return self.spec.parameters(self.bodies)

    @property
    def value_map(self) -> dict:
        """``{name: Fraction}`` (empty for the paper's arm)."""
        return dict(self.values)

    def label(self) -> str:
        """One line: structure, bodies, values."""
        bodies = "/".join(self.bodies)
        vals = ", ".join(f"{n}={f}" for n, f in self.values) or "symbolic"
        return f"{self.spec.joints} [{bodies}] {vals}"

    def __repr__(self):
        return f"Variant({self.arm_id}: {self.label()})"

    # -- the lelib model and its references ----------------------------------------------
    @property
    def model(self):
        """The variant's lelib :class:`~lelib.Model` (exact fractions; ``g`` a symbol)."""
        return _model(self.structure, self.bodies, self.values)

    @property
    def symbols(self) -> tuple:
        """Names an answer may use: the joint coordinates and ``g`` (and, for the paper's arm,
        its parameters)."""
        q = tuple(f"q{i + 1}" for i in range(self.n))
        return q + ("g",) + (self.parameters if self.is_paper else ())

    @property
    def ranges(self) -> dict:
        """Probe ranges of the checker: revolute q angles, prismatic q joint coordinates (either
        sign), masses masses, the rest positive."""
        r = {s: "mass" if s.startswith("m") else "positive" for s in self.symbols}
        for i, kind in enumerate(self.model.kinds):
            r[f"q{i + 1}"] = "angle" if kind == "revolute" else "coordinate"
        return r

    def reference(self, name):
        """The reference of item ``name`` for this arm, computed by lelib."""
        return _reference(self, name)

    def items(self, difficulty=None) -> tuple:
        """The per-link coefficients a drill asks at ``difficulty`` (default the variant's):
        1 the non-zero ``m_kij``; 2 those and the non-zero ``Q_G,i``; 3 every non-zero
        ``m_kij``, ``s_kij``, ``k_kih`` and ``Q_G,i`` — in the paper's order (eqs. (19)–(21))."""
        d = self.difficulty if difficulty is None else difficulty
        if d not in (1, 2, 3):
            raise ValueError(f"difficulty: expected 1, 2 or 3, got {d!r}")
        names = list(_coefficients(self))
        keep = {1: ("m",), 2: ("m", "Q"), 3: ("m", "s", "k", "Q")}[d]
        return tuple(n for n in names if n[0] in keep)

    def check(self, name, answer, *, reveal=False):
        """Check ``answer`` to item ``name`` against this arm's reference
        (:func:`lelib.teach.checker.check_expression`, the course's one checker).

        An answer written in the parameters' symbols (``m3*l3**2``) where the arm has numbers is
        not accepted — the problem is this arm, with its numbers — but the feedback says whether
        it would be right with the numbers put in, or what is still wrong then.
        """
        from ..checker import check_expression
        from ..checker.result import CheckResult
        ref = self.reference(name)
        syms = list(self.symbols)
        if not self.is_paper and isinstance(answer, (sp.Basic, sp.MatrixBase)):
            used = sorted({s.name for s in answer.free_symbols} & set(self.parameters),
                          key=self.parameters.index)
            if used:
                vals = self.value_map
                put = {s: sp.Rational(vals[s.name].numerator, vals[s.name].denominator)
                       for s in answer.free_symbols if s.name in vals}
                res = check_expression(answer.subs(put), ref, syms, ranges=self.ranges, name=name)
                given = ", ".join(f"{n} = {vals[n]}" for n in used)
                head = _("{name} is not right yet: it is written with {parameters}, which your arm "
                         "gives as numbers ({given}); write it with the numbers").format(
                             name=name, parameters=", ".join(used), given=given)
                if res.ok:
                    msg = head + _(" — with them put in, it is right.")
                else:
                    msg = head + _(". With them put in, it is still not right: {reason}").format(
                        reason=res.reason)
                details = {"kind": "parameters", "parameters": used,
                           "with_values": res.details.get("kind")}
                return CheckResult(False, msg, details, name)
        return check_expression(answer, ref, syms, ranges=self.ranges, name=name, reveal=reveal)

    # -- what the student sees -------------------------------------------------------------
    def text(self, items=None, *, title=None) -> str:
        """The problem text (Markdown with LaTeX): the arm, joint by joint, its bodies and
        values, what is asked and in which symbols."""
        from .text import problem_text
        return problem_text(self, items, title=title)

    def figure(self, q=None, **kw):
        """The arm drawn with its frames and dimensions (a matplotlib Figure)."""
        from .figure import variant_figure
        return variant_figure(self, q, **kw)


# ---------------------------------------------------------------------------------------
# references
# ---------------------------------------------------------------------------------------
_TRANSFORM = re.compile(r"A(\d)(\d)")
_GENERATOR = re.compile(r"D(\d)")
_PSEUDO = re.compile(r"H(\d)")
_IZZ = re.compile(r"Izz(\d)")
_DERIV = re.compile(r"d(2?)A0(\d)_q(\d)(?:q(\d))?")


def describe_item(variant, name) -> str:
    """What item ``name`` is, in words of the reader's language (for the problem text and the
    drill's question)."""
    from ...notation import coefficient_unit, pair_of, parse_name
    n = variant.n
    m = _TRANSFORM.fullmatch(name)
    if m:
        a, b = int(m.group(1)), int(m.group(2))
        if b == a + 1:
            return _("{A}, link {b}'s frame in frame {a}").format(A=f"$A_{{{a},{b}}}$", a=a, b=b)
        return _("{A} (eq. 5)").format(A=f"$A_{{0,{b}}} = A_{{0,1}}\\cdots A_{{{b - 1},{b}}}$")
    if _GENERATOR.fullmatch(name):
        return _("the special matrix {D} of joint {i}").format(D=f"$D_{{{name[1]}}}$", i=name[1])
    if _PSEUDO.fullmatch(name):
        return _("the pseudo-inertia {H} of link {k} in its own frame").format(
            H=f"$H_{{{name[1]}}}$", k=name[1])
    if _IZZ.fullmatch(name):
        k = name[3]
        return _("link {k}'s moment of inertia about the {z} axis of its frame, from {H}").format(
            k=k, z=f"$z_{{{k}}}$", H=f"$H_{{{k}}}$")
    m = _DERIV.fullmatch(name)
    if m:
        k, i, j = m.group(2), m.group(3), m.group(4)
        if m.group(1):
            wrt = f"\\partial q_{{{i}}}^2" if j is None or j == i else f"\\partial q_{{{i}}}\\partial q_{{{j}}}"
            return _("{derivative} by D-insertion").format(derivative=f"$\\partial^2 A_{{0,{k}}}/{wrt}$")
        return _("{derivative} by D-insertion").format(
            derivative=f"$\\partial A_{{0,{k}}}/\\partial q_{{{i}}}$")
    c = parse_name(name, n)
    unit = _unit(coefficient_unit(name, variant.model.kinds))
    if c.kind == "QG":
        return _("the gravity force of joint {i}, {Q} [{unit}]").format(
            i=c.i, Q=f"$Q_{{G,{c.i}}}$", unit=unit)
    if c.kind == "m":
        what = f"$M_{{{c.i}{c.j}}}$"
        text = _("{M} (eq. 2) [{unit}]")
    elif c.kind == "s":
        what = f"$S_{{{c.i}{c.j}}}$"
        text = _("{S}, multiplying {rate} in equation {i} (eq. 3) [{unit}]")
    else:
        l, t = pair_of(n, c.j)
        what = f"$K_{{{c.i}{c.j}}}$"
        text = _("{K}, multiplying {rate} in equation {i} (eq. 4) [{unit}]")
    if c.link:
        what = _("link {k}'s part of {coefficient}").format(k=c.link, coefficient=what)
    rate = (f"$\\dot q_{{{c.j}}}^2$" if c.kind == "s" else
            f"$2\\dot q_{{{l}}}\\dot q_{{{t}}}$" if c.kind == "k" else "")
    return text.format(M=what, S=what, K=what, rate=rate, i=c.i, unit=unit)


@lru_cache(maxsize=4096)
def _reference(variant, name):
    from ... import kinematics
    from ...dynamics import coefficient
    from ...notation import parse_name
    if not isinstance(name, str):
        raise TypeError(f"item name: expected a string such as 'm311', got {type(name).__name__}")
    model, n = variant.model, variant.n

    def index(i, what):
        i = int(i)
        if not 1 <= i <= n:
            raise ValueError(f"item {name!r}: {what} {i} is not one of 1 … {n} for this arm")
        return i

    m = _TRANSFORM.fullmatch(name)
    if m:
        a, b = int(m.group(1)), index(m.group(2), "link")
        if b == a + 1:
            return kinematics.link_transform(model, b)
        if a == 0:
            return kinematics.A(model, b)
        raise ValueError(f"item {name!r}: use A<i-1><i> (one link) or A0<k> (eq. 5)")
    m = _GENERATOR.fullmatch(name)
    if m:
        return kinematics.D(model, index(m.group(1), "joint"))
    m = _PSEUDO.fullmatch(name)
    if m:
        return model.links[index(m.group(1), "link") - 1].body.H
    m = _IZZ.fullmatch(name)
    if m:          # I_zz = ∫(x² + y²) dm = H[1,1] + H[2,2] (section 1)
        H = model.links[index(m.group(1), "link") - 1].body.H
        return H[0, 0] + H[1, 1]
    m = _DERIV.fullmatch(name)
    if m:
        k = index(m.group(2), "link")
        wrt = [index(m.group(3), "joint")]
        if m.group(1):
            wrt.append(index(m.group(4) or m.group(3), "joint"))
        elif m.group(4):
            raise ValueError(f"item {name!r}: a first derivative names one joint (dA0{k}_q{wrt[0]})")
        return kinematics.dA(model, k, wrt)
    try:
        parse_name(name, n)
    except ValueError as e:
        raise ValueError(f"item {name!r}: not an item of this arm — use a coefficient (m111, "
                         f"s221, k312, m11, QG{n} …), A01 … A0{n}, D1 … D{n}, H1 … H{n}, Izz1, "
                         f"dA0{n}_q1 or d2A0{n}_q1q{n} ({e})") from None
    return coefficient(model, name)


@lru_cache(maxsize=256)
def _coefficients(variant):
    from ...dynamics import coefficients
    return tuple(coefficients(variant.model, totals=False))


# ---------------------------------------------------------------------------------------
# drawing variants
# ---------------------------------------------------------------------------------------
def draw(seed, family_name="any", difficulty=None) -> Variant:
    """The variant that ``seed`` draws from a family (:data:`~lelib.teach.variants.FAMILIES`
    name, a structure key or a :class:`Family`), at ``difficulty`` (1–3, default the
    family's).  The same seed and family always give the same arm."""
    fam = family(family_name, difficulty)
    key, bodies, values = draw_description(seed, fam)
    return Variant(key, bodies, values, int(seed), fam.name, fam.difficulty)


def student_variant(course, assignment, student, secret, *, family_name=None, enabled=True) -> Variant:
    """The variant of ``student`` in ``assignment`` of ``course``: a pure function of the
    four (:func:`~lelib.teach.variants.draw.student_seed`).  ``enabled=False`` gives everyone
    the paper's arm; ``family_name`` defaults to the assignment's family in :data:`FAMILIES`."""
    seed = student_seed(course, assignment, student, secret)   # validates every field
    if not enabled:
        return Variant.paper()
    fam = family_name or assignment
    if isinstance(fam, str) and fam not in FAMILIES:
        raise ValueError(f"assignment {assignment!r} has no variant family; give family_name "
                         f"(one of {', '.join(FAMILIES)}) or switch its variants off")
    return draw(seed, fam)


@dataclass(frozen=True)
class CourseVariants:
    """The instructor's variant plan: the course id, the secret, and per assignment whether
    it has variants (``True``: its own family, a family name, or ``False``/``None``: off —
    everyone the paper's arm).  Assignments not listed have variants off.

    The editions of an assignment (``ps3-coefficients`` and its Russian edition
    ``ps3-coefficients-ru``) are one assignment here (:func:`lelib.i18n.without_edition`): the plan
    names it once, and a student has the same arm, drawn from the same seed, in either edition."""

    course: str
    secret: object
    assignments: tuple = ()
    #: assignments for self-study: their kernels may reveal references (every other is assessed)
    self_study: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "self_study", tuple(sorted({without_edition(a) for a in self.self_study})))
        items = self.assignments.items() if isinstance(self.assignments, dict) else self.assignments
        plan = {}
        for name, spec in sorted(items):
            a = without_edition(name)
            if spec is True:
                spec = a
            elif spec is False:
                spec = None
            if spec is not None:
                family(spec)
            if a in plan and plan[a] != spec:
                raise ValueError(f"assignments: {a!r} and its edition {name!r} are one assignment (the same "
                                 f"arms in both editions); name it once, e.g. {{{a!r}: True}}")
            plan[a] = spec
        object.__setattr__(self, "assignments", tuple(sorted(plan.items())))
        student_seed(self.course, "check", "check", self.secret)   # validates course and secret

    def family_of(self, assignment):
        """The family name of ``assignment`` (either edition), or None when its variants are off."""
        return dict(self.assignments).get(without_edition(assignment))

    def enabled(self, assignment) -> bool:
        return self.family_of(assignment) is not None

    def assessed(self, assignment) -> bool:
        """True unless ``assignment`` (either edition) is listed as self-study."""
        return without_edition(assignment) not in self.self_study

    def variant(self, assignment, student) -> Variant:
        """The variant of ``student`` in ``assignment`` (the paper's arm when off); the same in
        both editions of the assignment."""
        fam = self.family_of(assignment)
        return student_variant(self.course, without_edition(assignment), student, self.secret,
                               family_name=fam, enabled=fam is not None)

    def table(self, assignment, students):
        """``[(student, Variant), …]`` in the order given."""
        return [(s, self.variant(assignment, s)) for s in students]


def value_text(variant, name, *, tex=True) -> str:
    """``'$m_1 = \\tfrac{3}{2}$ kg'`` (or the bare symbol for the paper's arm)."""
    sym = f"{name[0]}_{{{name[1:]}}}" if tex else name
    f = variant.value_map.get(name)
    if f is None:
        return f"${sym}$" if tex else sym
    unit = _unit(_UNITS[parameter_kind(name)])
    if not tex:
        return f"{name} = {f} {unit}"
    num = str(f.numerator) if f.denominator == 1 else f"\\tfrac{{{f.numerator}}}{{{f.denominator}}}"
    return f"${sym} = {num}$ {unit}"

