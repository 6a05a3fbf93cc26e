"""The family of arms a variant is drawn from: structures, and the bodies each link may carry.

Every structure is an open chain whose coefficients a student derives by the paper's route
(section 1–2: ``A_(i-1),i``, D-insertion, ``m_kij``, ``s_kij``, ``k_kih`` of eqs. (2)–(4),
Q_G): the joint's own motion is always the last factor of ``A_(i-1),i`` (``∂A/∂q = A·D``).

=========  ======  ==========================================================================
``rpr``    R–P–R   the paper's arm (section 4): column about z₀, slide along x₁ at height l₁,
                   wrist about −y₂ at l₂ beyond the slide's frame
``rrp``    R–R–P   column about z₀, shoulder about −y₁ at height l₁, boom sliding along x₂
``rrr``    R–R–R   a planar arm in the vertical plane x₀z₀, every axis −y (q > 0 lifts)
``rrpr``   R–R–P–R SCARA-like: two arms turning about vertical axes, a quill moving down
                   along −z₂, a tool turning about the quill's axis
=========  ======  ==========================================================================

Each link offers bodies built from :mod:`lelib.bodies` (``tube`` or solid ``cylinder``
columns, a square ``bar`` centred on its frame or hung from one end, a ``point`` mass, a
``rod``, a ``sphere``).  Parameters are named as in the paper (``m1``, ``R1``, ``l1``, ``a2``
…, a sphere's radius ``r3``) and are positive sympy symbols until a variant gives them values.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ...i18n import N_, gettext as _
from ...bodies import box, point_mass, slender_rod, solid_cylinder, sphere, thin_tube
from ...model import Link, Model
from ...transforms import trans

__all__ = ["Phrase", "BodyOption", "LinkSpec", "Structure", "STRUCTURES", "PAPER_BODIES", "structure",
           "parameter_symbols", "parameter_kind"]


def parameter_kind(name: str) -> str:
    """'mass' (m…), 'length' (l…), 'radius' (R…, r…) or 'section' (a…) — from the name."""
    kinds = {"m": "mass", "l": "length", "R": "radius", "r": "radius", "a": "section"}
    if name[:1] not in kinds or not name[1:].isdigit():
        raise ValueError(f"parameter {name!r}: expected m<k>, l<k>, R<k>, r<k> or a<k>")
    return kinds[name[0]]


def parameter_symbols(names):
    """``{name: Symbol(name, positive=True)}`` — the symbols of :func:`lelib.load_model`'s arms."""
    return {n: sp.Symbol(n, positive=True) for n in names}


class Phrase(str):
    """A phrase put into another message (``'its frame'``, ``' at the base'``): a message
    itself, said in the reader's language where the other is (plain strings — an axis,
    LaTeX — stay as they are)."""


def _words(pairs) -> dict:
    return {k: _(v) if isinstance(v, Phrase) else v for k, v in pairs}


@dataclass(frozen=True)
class BodyOption:
    """A body a link may carry.

    ``params`` are the body's own parameters (beyond the structure's lengths) as
    ``(name, bound)``: a radius or section ``bound`` by a length is drawn at most half of it.
    ``make(p)`` builds the :class:`lelib.Body` from a mapping name → symbol or number;
    ``text`` describes it — a message (:mod:`lelib.i18n`) whose placeholders ``fill`` maps:
    ``(placeholder, parameter name)`` pairs, replaced by the values or the symbols, and
    ``words``, ``(placeholder, value)`` pairs of fixed indices, axes and phrases (:class:`Phrase`).
    """

    key: str
    label: str
    params: tuple
    make: object
    text: str
    fill: tuple = ()
    words: tuple = ()

    @property
    def names(self):
        return tuple(n for n, _x in self.params)

    @property
    def used(self):
        """The parameter names the text mentions, in its order."""
        return tuple(n for _p, n in self.fill)

    def describe(self, show) -> str:
        """The text in the current language, each parameter written as ``show(name)``."""
        return _(self.text).format(**_words(self.words), **{ph: show(n) for ph, n in self.fill})


@dataclass(frozen=True)
class LinkSpec:
    """One link of a structure: its joint, the fixed transform before the joint's motion, the
    bodies it may carry (the first is the paper's or the simplest), how the text names it."""

    name: str
    joint: str                 # 'revolute' | 'prismatic'
    axis: str                  # local axis of the motion: 'z', '-y', 'x', '-z'
    before: object             # p -> 4×4 sympy Matrix
    before_tex: str            # the fixed factor in LaTeX ('' for none)
    motion: str                # the joint's motion in words (a message)
    options: tuple
    motion_words: tuple = ()   # (placeholder, value) of the motion's message (a Phrase is one too)

    def motion_text(self) -> str:
        """The joint's motion in words, in the current language."""
        return _(self.motion).format(**_words(self.motion_words))

    def option(self, key) -> BodyOption:
        for o in self.options:
            if o.key == key:
                return o
        raise ValueError(f"body: {key!r} is not a body of the {self.name}; choose one of "
                         f"{', '.join(o.key for o in self.options)}")


@dataclass(frozen=True)
class Structure:
    """A kinematic structure of the family: its links, lengths and how to picture it.

    ``lengths`` — the lengths of the chain (drawn first); ``pose(v)`` — a configuration
    that shows the arm well, from the numeric values; ``dimensions(p, bodies)`` — the
    dimension lines of the figure as ``(parameter, (frame, point), (frame, point))``,
    frame 0 the base and k the frame of link k.
    """

    key: str
    joints: str
    title: str
    summary: str
    lengths: tuple
    links: tuple
    gravity_tex: str
    pose: object
    dimensions: object
    view: tuple = (22, -58)          # (elevation, azimuth) of the figure's 3-D view

    @property
    def n(self):
        return len(self.links)

    def check_bodies(self, bodies):
        """The body keys as a tuple, each valid for its link."""
        if isinstance(bodies, str) or len(tuple(bodies)) != self.n:
            raise ValueError(f"bodies: the {self.key} arm needs {self.n} body choices (one per link), "
                             f"got {bodies!r}")
        bodies = tuple(bodies)
        for spec, key in zip(self.links, bodies):
            spec.option(key)
        return bodies

    def parameters(self, bodies):
        """Every parameter name of the arm with these bodies, in drawing order: the lengths,
        then link by link the bodies' own parameters."""
        bodies = self.check_bodies(bodies)
        names = list(self.lengths)
        for spec, key in zip(self.links, bodies):
            names += [n for n in spec.option(key).names if n not in names]
        return tuple(names)

    def bound(self, bodies, name):
        """The length that bounds parameter ``name`` (a radius or section), or None."""
        for spec, key in zip(self.links, self.check_bodies(bodies)):
            for n, b in spec.option(key).params:
                if n == name:
                    return b
        return None

    def model(self, bodies, values=None, *, name=None) -> Model:
        """The lelib :class:`~lelib.Model` of this arm: parameters replaced by ``values``
        (name → number; exact rationals stay exact) where given, symbols elsewhere; gravity
        ``−g`` along z₀ with ``g`` a symbol (default 9.81 for numeric work)."""
        bodies = self.check_bodies(bodies)
        names = self.parameters(bodies)
        p = dict(parameter_symbols(names))
        for k, v in (values or {}).items():
            if k not in p:
                raise ValueError(f"values: {k!r} is not a parameter of this {self.key} arm; "
                                 f"its parameters are {', '.join(names)}")
            p[k] = sp.nsimplify(v) if not isinstance(v, sp.Basic) else v
        g = sp.Symbol("g", positive=True)
        links = [Link.explicit(spec.joint, spec.axis, before=spec.before(p),
                               body=spec.option(key).make(p), name=spec.name)
                 for spec, key in zip(self.links, bodies)]
        return Model(links, gravity=(0, 0, -g), name=name or f"{self.key} arm",
                     defaults={"g": 9.81}, description=self.title)


# ---------------------------------------------------------------------------------------
# bodies
# ---------------------------------------------------------------------------------------
def _column(k):
    m, R, l = f"m{k}", f"R{k}", f"l{k}"
    fill = (("m", m), ("R", R), ("l", l))
    return (
        BodyOption("tube", N_("thin-walled tube"), ((m, None), (R, l)),
                   lambda p: thin_tube(p[m], p[R], p[l], axis="z", origin="start"),
                   N_("a thin-walled tube of mass {m}, radius {R} and length {l}, its axis on the "
                      "joint axis, its frame at its lower end"), fill),
        BodyOption("cylinder", N_("solid cylinder"), ((m, None), (R, l)),
                   lambda p: solid_cylinder(p[m], p[R], p[l], axis="z", origin="start"),
                   N_("a solid cylinder of mass {m}, radius {R} and length {l}, its axis on the "
                      "joint axis, its frame at its lower end"), fill),
    )


def _bar(k, centred_on=Phrase(N_("its frame"))):
    m, a, l = f"m{k}", f"a{k}", f"l{k}"
    fill, words = (("m", m), ("a", a), ("l", l)), (("k", k), ("on", centred_on))
    return (
        BodyOption("bar-centred", N_("bar centred on its frame"), ((m, None), (a, l)),
                   lambda p: box(p[m], (2 * p[l], p[a], p[a])),
                   N_("a bar of mass {m}, square section {a} × {a} and total length twice {l}, "
                      "along x{k}, centred on {on}"), fill, words),
        BodyOption("bar-end", N_("bar hung at one end"), ((m, None), (a, l)),
                   lambda p: box(p[m], (p[l], p[a], p[a]), center=(p[l] / 2, 0, 0)),
                   N_("a bar of mass {m}, square section {a} × {a} and length {l}, along x{k} "
                      "from {on} outward (its centre at {l}/2)"), fill, words),
    )


def _point(k):
    m, l = f"m{k}", f"l{k}"
    return BodyOption("point", N_("point mass"), ((m, None),),
                      lambda p: point_mass(p[m], (p[l], 0, 0)),
                      N_("a point mass {m} at distance {l} along x{k} from the origin of frame {k}"),
                      (("m", m), ("l", l)), (("k", k),))


def _rod(k, axis="x"):
    m, l = f"m{k}", f"l{k}"
    return BodyOption("rod", N_("slender rod"), ((m, None),),
                      lambda p: slender_rod(p[m], p[l], axis=axis, origin="start"),
                      N_("a slender rod of mass {m} and length {l} along {axis}{k}, from the origin "
                         "of frame {k}"), (("m", m), ("l", l)), (("k", k), ("axis", axis)))


def _sphere(k):
    m, r, l = f"m{k}", f"r{k}", f"l{k}"
    return BodyOption("sphere", N_("solid sphere"), ((m, None), (r, l)),
                      lambda p: sphere(p[m], p[r], center=(p[l], 0, 0)),
                      N_("a solid sphere of mass {m} and radius {r}, its centre at distance {l} "
                         "along x{k} from the origin of frame {k}"),
                      (("m", m), ("r", r), ("l", l)), (("k", k),))


def _quill(k):
    m, r, l = f"m{k}", f"r{k}", f"l{k}"
    return (
        BodyOption("rod", N_("slender rod"), ((m, None),),
                   lambda p: slender_rod(p[m], p[l], axis="z", origin="start"),
                   N_("a slender rod of mass {m} and length {l} along z{k}, its frame at the "
                      "rod's lower end"), (("m", m), ("l", l)), (("k", k),)),
        BodyOption("cylinder", N_("solid cylinder"), ((m, None), (r, l)),
                   lambda p: solid_cylinder(p[m], p[r], p[l], axis="z", origin="start"),
                   N_("a solid cylinder of mass {m}, radius {r} and length {l} along z{k}, its "
                      "frame at the cylinder's lower end"), (("m", m), ("r", r), ("l", l)),
                   (("k", k),)),
    )


# ---------------------------------------------------------------------------------------
# structures
# ---------------------------------------------------------------------------------------
def _rpr():
    return Structure(
        key="rpr", joints="RPR", title=N_("R–P–R arm (the paper's structure, section 4)"),
        summary=N_("a column turning about the vertical axis, a slide moving horizontally, a wrist "
                   "turning in the vertical plane of the slide"),
        lengths=("l1", "l2", "l3"),
        links=(
            LinkSpec(N_("column"), "revolute", "z", lambda p: sp.eye(4), "",
                     N_("turns by $q_1$ about the vertical axis $z_0$"), _column(1)),
            LinkSpec(N_("slide"), "prismatic", "x", lambda p: trans(0, 0, p["l1"]), "T_z(l_1)",
                     N_("slides by $q_2$ along the horizontal axis $x_1$ at height $l_1$: the origin "
                     "of frame 2 is at distance $q_2$ from the vertical axis"), _bar(2)),
            LinkSpec(N_("wrist"), "revolute", "-y", lambda p: trans(p["l2"], 0, 0), "T_x(l_2)",
                     N_("turns by $q_3$ about the horizontal axis $-y_2$, at $l_2$ beyond the origin "
                     "of frame 2; $q_3 = 0$ points $x_3$ horizontally outward, $q_3 > 0$ lifts it"),
                     (_point(3), _rod(3), _sphere(3))),
        ),
        gravity_tex=N_("$g$ along $-z_0$"),
        pose=lambda v: (0.5, 0.5 * float(v["l2"]), 0.6),
        dimensions=lambda p, b: [
            ("l1", (0, (0, 0, 0)), (0, (0, 0, p["l1"]))),
            ("l2", (2, (0, 0, 0)), (2, (p["l2"], 0, 0))),
            ("l3", (3, (0, 0, 0)), (3, (p["l3"], 0, 0))),
            ("R1", (1, (0, 0, p["l1"])), (1, (p["R1"], 0, p["l1"]))),
        ] + ([("r3", (3, (p["l3"], 0, 0)), (3, (p["l3"], 0, p["r3"])))] if b[2] == "sphere" else []),
    )


def _rrp():
    return Structure(
        key="rrp", joints="RRP", title=N_("R–R–P arm (column, shoulder, telescopic boom)"),
        summary=N_("a column turning about the vertical axis, a shoulder tilting the boom in its "
                   "vertical plane, a boom sliding along its own axis"),
        lengths=("l1", "l2", "l3"),
        links=(
            LinkSpec(N_("column"), "revolute", "z", lambda p: sp.eye(4), "",
                     N_("turns by $q_1$ about the vertical axis $z_0$"), _column(1)),
            LinkSpec(N_("shoulder"), "revolute", "-y", lambda p: trans(0, 0, p["l1"]), "T_z(l_1)",
                     N_("turns by $q_2$ about the horizontal axis $-y_1$ at height $l_1$; $q_2 = 0$ "
                     "points $x_2$ horizontally, $q_2 > 0$ lifts it"),
                     _bar(2, Phrase(N_("the shoulder axis")))),
            LinkSpec(N_("boom"), "prismatic", "x", lambda p: sp.eye(4), "",
                     N_("slides by $q_3$ along $x_2$: the origin of frame 3 is at distance $q_3$ from "
                     "the shoulder axis"),
                     (_point(3), _rod(3), _sphere(3))),
        ),
        gravity_tex=N_("$g$ along $-z_0$"),
        pose=lambda v: (0.5, 0.4, 0.5 * float(v["l2"]) + 0.25),
        dimensions=lambda p, b: [
            ("l1", (0, (0, 0, 0)), (0, (0, 0, p["l1"]))),
            ("l2", (2, (0, 0, 0)), (2, (p["l2"] if b[1] == "bar-end" else -p["l2"], 0, 0))),
            ("l3", (3, (0, 0, 0)), (3, (p["l3"], 0, 0))),
            ("R1", (1, (0, 0, p["l1"])), (1, (p["R1"], 0, p["l1"]))),
        ] + ([("r3", (3, (p["l3"], 0, 0)), (3, (p["l3"], 0, p["r3"])))] if b[2] == "sphere" else []),
    )


def _rrr():
    plane = N_("turns by $q_{i}$ about $-y$ (horizontal, normal to the vertical plane $x_0z_0$ of "
               "the arm){where}; $q_{i} = 0$ points $x_{i}$ along {ref}, $q_{i} > 0$ lifts it")
    return Structure(
        key="rrr", joints="RRR", title=N_("planar R–R–R arm in a vertical plane"),
        summary=N_("three links turning about parallel horizontal axes, in the vertical plane x₀z₀"),
        lengths=("l1", "l2", "l3"),
        links=(
            LinkSpec(N_("upper arm"), "revolute", "-y", lambda p: sp.eye(4), "",
                     plane, (_rod(1), _point(1)),
                     (("i", 1), ("where", Phrase(N_(" at the base"))),
                      ("ref", Phrase(N_("$x_0$ (horizontal)"))))),
            LinkSpec(N_("forearm"), "revolute", "-y", lambda p: trans(p["l1"], 0, 0), "T_x(l_1)",
                     plane, (_rod(2), _point(2)),
                     (("i", 2), ("where", Phrase(N_(" at $l_1$ along $x_1$"))), ("ref", "$x_1$"))),
            LinkSpec(N_("hand"), "revolute", "-y", lambda p: trans(p["l2"], 0, 0), "T_x(l_2)",
                     plane, (_rod(3), _point(3), _sphere(3)),
                     (("i", 3), ("where", Phrase(N_(" at $l_2$ along $x_2$"))), ("ref", "$x_2$"))),
        ),
        gravity_tex=N_("$g$ along $-z_0$"),
        pose=lambda v: (0.7, -0.9, -0.6),
        view=(12, -78),
        dimensions=lambda p, b: [
            ("l1", (1, (0, 0, 0)), (1, (p["l1"], 0, 0))),
            ("l2", (2, (0, 0, 0)), (2, (p["l2"], 0, 0))),
            ("l3", (3, (0, 0, 0)), (3, (p["l3"], 0, 0))),
        ] + ([("r3", (3, (p["l3"], 0, 0)), (3, (p["l3"], 0, p["r3"])))] if b[2] == "sphere" else []),
    )


def _rrpr():
    return Structure(
        key="rrpr", joints="RRPR", title=N_("SCARA-like R–R–P–R arm"),
        summary=N_("two arms turning about vertical axes, a quill moving vertically, a tool turning "
                   "about the quill's axis"),
        lengths=("l1", "l2", "l3", "l4"),
        links=(
            LinkSpec(N_("inner arm"), "revolute", "z", lambda p: sp.eye(4), "",
                     N_("turns by $q_1$ about the vertical axis $z_0$"), (_rod(1), _point(1))),
            LinkSpec(N_("outer arm"), "revolute", "z", lambda p: trans(p["l1"], 0, 0), "T_x(l_1)",
                     N_("turns by $q_2$ about the vertical axis $z_1$ at $l_1$ along $x_1$"),
                     (_rod(2), _point(2))),
            LinkSpec(N_("quill"), "prismatic", "-z", lambda p: trans(p["l2"], 0, 0), "T_x(l_2)",
                     N_("moves down by $q_3$ along $-z_2$ at $l_2$ along $x_2$ (the origin of frame 3 "
                     "is $q_3$ below the plane of the arms)"), _quill(3)),
            LinkSpec(N_("tool"), "revolute", "z", lambda p: sp.eye(4), "",
                     N_("turns by $q_4$ about the quill's axis $z_3$"), (_point(4), _sphere(4), _rod(4))),
        ),
        gravity_tex=N_("$g$ along $-z_0$"),
        pose=lambda v: (0.5, 0.9, 0.5 * float(v["l3"]), 0.8),
        dimensions=lambda p, b: [
            ("l1", (1, (0, 0, 0)), (1, (p["l1"], 0, 0))),
            ("l2", (2, (0, 0, 0)), (2, (p["l2"], 0, 0))),
            ("l3", (3, (0, 0, 0)), (3, (0, 0, p["l3"]))),
            ("l4", (4, (0, 0, 0)), (4, (p["l4"], 0, 0))),
        ] + ([("r3", (3, (0, 0, 0)), (3, (p["r3"], 0, 0)))] if b[2] == "cylinder" else [])
          + ([("r4", (4, (p["l4"], 0, 0)), (4, (p["l4"], 0, p["r4"])))] if b[3] == "sphere" else []),
    )


#: the structures of the family, by key
STRUCTURES = {s.key: s for s in (_rpr(), _rrp(), _rrr(), _rrpr())}

#: the bodies of the paper's arm (section 4): tube, bar centred on its frame, point mass
PAPER_BODIES = ("tube", "bar-centred", "point")


def structure(key) -> Structure:
    """The structure called ``key`` (``'rpr'``, ``'rrp'``, ``'rrr'``, ``'rrpr'``)."""
    if not isinstance(key, str) or key not in STRUCTURES:
        raise ValueError(f"structure: {key!r} is not a structure of the family; choose one of "
                         f"{', '.join(STRUCTURES)}")
    return STRUCTURES[key]
