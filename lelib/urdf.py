"""URDF in and out: the arms of the field as lelib models (paper, section 1).

:func:`read_urdf` turns a URDF file (or a xacro-free URDF string) into a
:class:`~lelib.model.Model`; :func:`to_urdf` writes any numeric model as URDF.

Reading
-------
The file is read with the standard library's XML parser (``xml.etree.ElementTree``) and
the rules of the URDF specification, not with a URDF package from PyPI: yourdfpy and
urdf-parser-py both turn every number into a binary float on the way in, which is exactly
what must not happen here — every numeric attribute is read by a strict decimal parser
(:func:`lelib.decimals.parse_decimal`, no ``eval``) into the exact rational it denotes, so
symbolic coefficients of a real arm cancel exactly.  (yourdfpy also pulls in trimesh and
lxml for meshes lelib never looks at; urdf-parser-py has had no release since 2021.)

What the reader does with each element:

* ``<joint type="revolute|continuous|prismatic">`` on the chain: one lelib link each,
  the joint's ``<origin xyz rpy>`` as the fixed part *before* the motion, the motion about
  or along ``<axis xyz>`` (default ``1 0 0``; normalised, as urdfdom does), so
  ``A_(i-1),i = B_i · exp(D_i q_i)`` and frame i is the URDF frame of the joint's child
  link.  ``continuous`` is a revolute joint without limits — the method has no limits,
  so both read the same.
* ``type="fixed"``: its child link is rigidly part of its parent; bodies are merged by
  summing pseudo-inertias, ``H = Σ T_l H_l T_lᵀ`` with ``T_l`` the fixed transform from
  the moving link's frame to link l's frame.  Each ``<inertial>`` enters with its own
  ``<origin xyz rpy>`` (the inertia tensor is given in that rotated frame).
* The chain runs from the root link to the ``tip`` link; by default the tip is the end of
  the longest chain of movable joints (a tie is an error naming the candidates and the
  link where they branch).  Movable joints off the chain (a gripper's fingers below the
  chosen tip, a second arm) are *locked* at q = 0 and the bodies beyond them merged into
  the link they hang from (``branches='lock'``, as Pinocchio's ``buildReducedModel``),
  or left out (``branches='drop'``); either way a warning names them.  Bodies fixed to
  the root do not move and do not enter the dynamics.
* ``<mimic>``: a mimic joint couples two coordinates, which a chain of independent
  q_i cannot express — refused on the chain, locked/dropped like any branch off it.
* ``floating`` and ``planar`` joints (several DOF) are refused on the chain; any other
  type is an error.
* ``<limit>``, ``<safety_controller>``, ``<calibration>``, ``<dynamics damping friction>``
  (joint friction is not part of the method's equation (1)), ``<visual>``,
  ``<collision>``, meshes, ``<material>``, ``<transmission>`` and ``<gazebo>`` are
  ignored deliberately.
* A link without ``<inertial>`` is massless; numeric inertias are checked as physically
  realisable (``check=False`` reads published numbers that are not).
* A closed loop (a link that is the child of two joints, or a cycle), a second root, a
  joint naming a missing link, a duplicate name, a xacro macro and a malformed number are
  errors naming the joint or link, the attribute and the fix.

Angles in ``rpy`` that agree with a multiple of π/12 to 1e-9 rad (``1.57079632679``,
``3.141592653589793``, ``0.7853981633974483``) are read as that multiple of π, so the
rotations are exact (0, ±1, √2/2 …) and a symbolic result shows ``cos(q2)`` instead of
``cos(157079632679/100000000000)``.  The change is below 1e-9 rad; Pinocchio reading the
same file agrees to 1e-9.

Gravity is not part of URDF: ``gravity`` (default ``(0, 0, -9.81)``, Pinocchio's and
Gazebo's) is given in the root link's frame.

Writing
-------
:func:`to_urdf` writes joint i's placement ``F_(i-1) · B_i`` and body i in joint i's
frame (``F_i H_i F_iᵀ``), as :mod:`lelib.peers` does for Pinocchio.  Revolute joints are
written ``continuous`` (a lelib model has no limits), prismatic ones with a placeholder
``<limit>`` (the specification requires one).  Numbers are written as exact decimals where
they have one (:func:`lelib.decimals.decimal_string`), else with 30 significant digits;
angles that are multiples of π/12 come back exact.  So URDF → lelib → URDF → lelib
returns the same pseudo-inertias and transforms whenever each body's centre of mass is a
decimal (always, unless fixed links were merged into it: then the first export rounds the
combined centre of mass at the 30th digit, and the exported file is a fixed point).

>>> import lelib
>>> arm = read_urdf('''<robot name="pendulum">
...   <link name="base"/>
...   <link name="rod"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
...     <inertia ixx="0" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
...   <joint name="hinge" type="continuous"><parent link="base"/><child link="rod"/>
...     <axis xyz="0 1 0"/></joint>
... </robot>''')
>>> arm.n, arm.links[0].name, lelib.M(arm)
(1, 'rod', Matrix([[3/5]]))
"""
from __future__ import annotations

import os
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .bodies import Body, pseudo_inertia, validate_pseudo_inertia
from .decimals import decimal_string, exact, parse_decimal
from .i18n import gettext as _, ngettext
from .model import Link, Model
from .transforms import rotx, roty, rotz, trans

__all__ = ["read_urdf", "to_urdf", "is_urdf_text", "URDFError"]

_MOVABLE = ("revolute", "continuous", "prismatic")
_TYPES = _MOVABLE + ("fixed", "floating", "planar")
_XACRO_NS = ("{http://www.ros.org/wiki/xacro}", "{http://wiki.ros.org/xacro}")
_SNAP_TOL = 1e-9           # rad: rpy angles this close to k·π/12 are read as k·π/12


class URDFError(ValueError):
    """A URDF that lelib cannot read; the message names the element, attribute and fix."""


@dataclass(frozen=True)
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: sp.Matrix          # 4×4, parent link frame -> joint frame
    axis: tuple
    mimic: bool


def is_urdf_text(spec) -> bool:
    """True when ``spec`` is URDF text (a string whose first non-blank character is ``<``)."""
    return isinstance(spec, str) and spec.lstrip().startswith("<")


# ---------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------
def read_urdf(source, *, tip=None, gravity=(0, 0, -9.81), branches="lock", check=True,
              name=None) -> Model:
    """The serial chain of a URDF robot from its root link to ``tip`` as a lelib model.

    Parameters
    ----------
    source : path of a ``.urdf`` file, or URDF text (xacro already expanded)
    tip : name of the last link of the chain; default the end of the longest chain of
        movable joints (a tie is an error listing the candidates)
    gravity : 3-vector in the root link's frame (URDF does not carry gravity)
    branches : ``'lock'`` (movable joints off the chain held at q = 0, their bodies merged)
        or ``'drop'`` (their bodies left out)
    check : validate each ``<inertial>`` as a physically realisable body
    name : model name (default the robot's ``name``)

    Returns
    -------
    Model
        one link per movable joint of the chain, named after the joint's child link; the
        model's description lists the URDF joint names in order.
    """
    if branches not in ("lock", "drop"):
        raise ValueError(_("branches: expected 'lock' or 'drop', got {value}").format(value=repr(branches)))
    text, where = _source_text(source)
    robot = _parse_xml(text, where)
    links, joints = _elements(robot, where)
    parent_joint, child_joints, root = _tree(links, joints, where)
    tip = _choose_tip(tip, links, joints, parent_joint, root, where)

    path = []                                   # joints root -> tip
    link = tip
    while link != root:
        path.append(parent_joint[link])
        link = path[-1].parent
    path.reverse()
    chain = [j for j in path if j.type != "fixed"]
    for j in chain:
        if j.type not in _MOVABLE:
            raise URDFError(_("{where}: joint {joint} on the chain to {tip} is {type} (more than one degree of "
                              "freedom); lelib chains have revolute, continuous and prismatic joints — choose a "
                              "tip before it").format(where=where, joint=repr(j.name), tip=repr(tip), type=repr(j.type)))
        if j.mimic:
            raise URDFError(_("{where}: joint {joint} on the chain to {tip} is a <mimic> joint (its q follows "
                              "another joint's); lelib's q_i are independent — choose a tip before it").format(
                where=where, joint=repr(j.name), tip=repr(tip)))
    if not chain:
        raise URDFError(_("{where}: the path from {root} to tip {tip} has no movable joint (only fixed ones); "
                          "choose a tip below a revolute, continuous or prismatic joint").format(
            where=where, root=repr(root), tip=repr(tip)))
    on_chain = {j.name for j in chain}
    off_chain = []

    def rigid(start):
        """Links rigidly attached to ``start`` (through fixed, and locked, joints): name -> T."""
        frames, stack = {start: sp.eye(4)}, [start]
        while stack:
            ln = stack.pop()
            for j in child_joints[ln]:
                if j.name in on_chain:
                    continue
                if j.type != "fixed":
                    off_chain.append(j.name)
                    if branches == "drop":
                        continue
                frames[j.child] = _tidy(frames[ln] * j.origin)    # a locked joint: q = 0
                stack.append(j.child)
        return frames

    model_links = []
    frames = rigid(root)                        # the fixed base: carries no dynamics
    for i, j in enumerate(chain):
        before = _tidy(frames[j.parent] * j.origin)
        frames = rigid(j.child)
        H = sp.zeros(4, 4)
        for ln, T in frames.items():
            Hl = _inertial(links[ln], where, check)
            if Hl is not None:
                H += T * Hl * T.T
        body = Body.from_pseudo_inertia(_tidy(H), label=j.child, check=check)
        kind = "prismatic" if j.type == "prismatic" else "revolute"
        model_links.append(Link.explicit(kind, j.axis, before=before, body=body, name=j.child))
    if off_chain:
        fate = (_("locked at q = 0 and the bodies beyond them merged into the link they hang from "
                  "(branches='drop' leaves them out)") if branches == "lock"
                else _("left out with the bodies beyond them (branches='drop')"))
        warnings.warn(_("{where}: joint(s) {joints} are not on the chain {root} → {tip}: {fate}").format(
            where=where, joints=", ".join(sorted(off_chain)), root=root, tip=tip, fate=fate), stacklevel=2)
    robot_name = robot.get("name") or os.path.splitext(os.path.basename(where))[0]
    desc = _("URDF robot '{robot}', chain '{root}' → '{tip}'; joints {joints}").format(
        robot=robot_name, root=root, tip=tip, joints=", ".join(j.name for j in chain))
    if isinstance(gravity, (list, tuple, np.ndarray, sp.MatrixBase)):
        gravity = [exact(x) for x in gravity]      # −9.81 as −981/100: Q_G stays exact
    return Model(model_links, gravity=gravity, name=name or robot_name, description=desc)


def _source_text(source):
    if is_urdf_text(source):
        return source, "<urdf string>"
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError(_("urdf: expected a file path or URDF text, got {type}").format(type=type(source).__name__))
    path = os.fspath(source)
    if not os.path.exists(path):
        raise FileNotFoundError(_("URDF file {path} does not exist").format(path=repr(path)))
    if path.endswith(".xacro"):
        raise URDFError(_("{path}: is a xacro file; expand it first (xacro {name} > robot.urdf)").format(
            path=path, name=os.path.basename(path)))
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read(), path
    except (OSError, UnicodeDecodeError) as e:
        raise URDFError(_("{path}: cannot read the URDF file ({error})").format(path=path, error=e)) from None


def _parse_xml(text, where):
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as e:
        from xml.parsers.expat import ErrorString
        line, column = e.position
        raise URDFError(_("{where}: not well-formed XML (line {line}, column {column}: {error})").format(
            where=where, line=line, column=column, error=ErrorString(e.code))) from None
    if robot.tag != "robot":
        raise URDFError(_("{where}: the root element is <{tag}>; a URDF file is one <robot> element").format(
            where=where, tag=robot.tag))
    for el in robot.iter():
        if isinstance(el.tag, str) and el.tag.startswith(_XACRO_NS):
            raise URDFError(_("{where}: contains xacro element <xacro:{tag}>; expand it first (xacro "
                              "robot.urdf.xacro > robot.urdf)").format(where=where, tag=el.tag.split("}")[1]))
        for k, v in el.attrib.items():
            if "${" in v or "$(" in v:
                raise URDFError(_("{where}: <{tag}> attribute {attribute} is a xacro expression; expand it "
                                  "first (xacro robot.urdf.xacro > robot.urdf)").format(
                    where=where, tag=el.tag, attribute=f"{k}={v!r}"))
    return robot


def _elements(robot, where):
    links = {}
    for el in robot.findall("link"):
        n = el.get("name")
        if not n:
            raise URDFError(_("{where}: a <link> has no name attribute; give every link a name").format(where=where))
        if n in links:
            raise URDFError(_("{where}: two links are named {name}; link names must be unique").format(
                where=where, name=repr(n)))
        links[n] = el
    joints = {}
    for el in robot.findall("joint"):
        n = el.get("name")
        if not n:
            raise URDFError(_("{where}: a <joint> has no name attribute; give every joint a name").format(where=where))
        if n in joints:
            raise URDFError(_("{where}: two joints are named {name}; joint names must be unique").format(
                where=where, name=repr(n)))
        joints[n] = _joint(el, n, where)
    if not links:
        raise URDFError(_("{where}: the robot has no <link>").format(where=where))
    return links, joints


def _joint(el, name, where):
    w = _("{where}: joint {name}").format(where=where, name=repr(name))
    kind = el.get("type")
    if kind not in _TYPES:
        raise URDFError(_("{where}: type {type} is not a URDF joint type; use one of {types}").format(
            where=w, type=repr(kind), types=", ".join(_TYPES)))
    ends = {}
    for tag in ("parent", "child"):
        sub = el.find(tag)
        if sub is None or not sub.get("link"):
            raise URDFError((_('{where}: <parent link="..."/> is missing; name the parent link') if tag == "parent"
                             else _('{where}: <child link="..."/> is missing; name the child link')).format(where=w))
        ends[tag] = sub.get("link")
    axis = (1, 0, 0)
    if kind in ("revolute", "continuous", "prismatic", "planar"):
        ax = el.find("axis")
        if ax is not None:
            v = _numbers(ax, "xyz", 3, f"{w} <axis>", None)
            n2 = sum(c ** 2 for c in v)
            if n2 == 0:
                raise URDFError(_('{where} <axis>: attribute xyz: the axis must not be zero; '
                                  'write a direction such as xyz="0 0 1"').format(where=w))
            # urdfdom normalises the axis; so does lelib, exactly
            axis = tuple(v) if n2 == 1 else tuple(c / sp.sqrt(n2) for c in v)
    return _Joint(name, kind, ends["parent"], ends["child"], _origin(el, f"{w} <origin>"), axis,
                  el.find("mimic") is not None)


def _numbers(el, attr, n, where, default):
    text = el.get(attr)
    if text is None:
        if default is None:
            raise URDFError(ngettext('{where}: attribute {attr} is missing; write {n} number, e.g. {example}',
                                     '{where}: attribute {attr} is missing; write {n} numbers, e.g. {example}',
                                     n).format(where=where, attr=attr, n=n,
                                               example=f'{attr}="{" ".join(["0"] * n)}"'))
        return list(default)
    parts = text.split()
    if len(parts) != n:
        raise URDFError(ngettext("{where}: attribute {attr}={text}: expected {n} number separated by spaces, "
                                 "got {count}",
                                 "{where}: attribute {attr}={text}: expected {n} numbers separated by spaces, "
                                 "got {count}", n).format(where=where, attr=attr, text=repr(text), n=n,
                                                         count=len(parts)))
    try:
        return [parse_decimal(p, _("{where}: attribute {attr}").format(where=where, attr=attr)) for p in parts]
    except ValueError as e:
        raise URDFError(str(e)) from None


def _snap(a):
    """``a`` (rational, rad) as ``k π/12`` when within 1e-9 of it (see the module docstring)."""
    k = int(round(float(a) * 12 / np.pi))
    if k and abs(float(a) - k * np.pi / 12) < _SNAP_TOL:
        return sp.pi * k / 12
    return a


def _origin(parent, where):
    """The 4×4 transform of ``parent``'s ``<origin xyz rpy>`` (identity when absent)."""
    el = parent.find("origin")
    if el is None:
        return sp.eye(4)
    x, y, z = _numbers(el, "xyz", 3, where, (0, 0, 0))
    r, p, yaw = (_snap(a) for a in _numbers(el, "rpy", 3, where, (0, 0, 0)))
    # URDF's rpy: fixed-axis roll about x, then pitch about y, then yaw about z
    return _tidy(trans(x, y, z) * rotz(yaw) * roty(p) * rotx(r))


def _inertial(link_el, where, check):
    """Link's pseudo-inertia in its own frame, or None when it has no ``<inertial>``."""
    name = link_el.get("name")
    found = link_el.findall("inertial")
    if not found:
        return None
    w = _("{where}: link {name} <inertial>").format(where=where, name=repr(name))
    if len(found) > 1:
        raise URDFError(ngettext("{where}: {count} <inertial> element; a link has at most one",
                                 "{where}: {count} <inertial> elements; a link has at most one",
                                 len(found)).format(where=w, count=len(found)))
    el = found[0]
    m_el, i_el = el.find("mass"), el.find("inertia")
    if m_el is None:
        raise URDFError(_('{where}: <mass value="..."/> is missing').format(where=w))
    if i_el is None:
        raise URDFError(_('{where}: <inertia ixx=".." ixy=".." ixz=".." iyy=".." iyz=".." izz=".."/> '
                          "is missing").format(where=w))
    mass = _numbers(m_el, "value", 1, f"{w} <mass>", None)[0]
    I = {k: _numbers(i_el, k, 1, f"{w} <inertia>", None)[0]
         for k in ("ixx", "iyy", "izz", "ixy", "iyz", "ixz")}
    Hc = pseudo_inertia(mass, (0, 0, 0), [I["ixx"], I["iyy"], I["izz"], I["ixy"], I["iyz"], I["ixz"]],
                        check=False)
    if check:
        try:
            validate_pseudo_inertia(Hc, where=w)
        except ValueError as e:
            raise URDFError(_("{error} (pass check=False to read the file's numbers as they are)").format(
                error=e)) from None
    T = _origin(el, f"{w} <origin>")
    return T * Hc * T.T


def _tree(links, joints, where):
    parent_joint, child_joints = {}, {n: [] for n in links}
    for j in joints.values():
        for role, ln in (("parent", j.parent), ("child", j.child)):
            if ln not in links:
                raise URDFError((_("{where}: joint {joint}: parent link {link} is not a <link> of the robot; "
                                   "add the link or fix the name") if role == "parent" else
                                 _("{where}: joint {joint}: child link {link} is not a <link> of the robot; "
                                   "add the link or fix the name")).format(where=where, joint=repr(j.name),
                                                                           link=repr(ln)))
        if j.parent == j.child:
            raise URDFError(_("{where}: joint {joint} joins link {link} to itself (a closed loop); a URDF is "
                              "a tree").format(where=where, joint=repr(j.name), link=repr(j.child)))
        if j.child in parent_joint:
            raise URDFError(_("{where}: link {link} is the child of joints {first} and {second} (a closed "
                              "loop); a URDF is a tree — remove one of them").format(
                where=where, link=repr(j.child), first=repr(parent_joint[j.child].name), second=repr(j.name)))
        parent_joint[j.child] = j
        child_joints[j.parent].append(j)
    roots = [n for n in links if n not in parent_joint]
    if not roots:
        j = parent_joint[next(iter(links))]
        raise URDFError(_("{where}: every link has a parent joint: the joints form a closed loop (through "
                          "joint {joint}); a URDF is a tree").format(where=where, joint=repr(_cycle(j, parent_joint))))
    if len(roots) > 1:
        raise URDFError(_("{where}: links {links} have no parent joint; a URDF is one tree with one root "
                          "link — connect them with joints").format(where=where,
                                                                   links=", ".join(repr(r) for r in roots)))
    seen, stack = {roots[0]}, [roots[0]]
    while stack:
        for j in child_joints[stack.pop()]:
            seen.add(j.child)
            stack.append(j.child)
    lost = [n for n in links if n not in seen]
    if lost:
        raise URDFError(_("{where}: the joints form a closed loop (through joint {joint}); a URDF is a "
                          "tree").format(where=where, joint=repr(_cycle(parent_joint[lost[0]], parent_joint))))
    return parent_joint, child_joints, roots[0]


def _cycle(j, parent_joint):
    """A joint on the cycle reached by walking up from ``j`` (all links there have parents)."""
    seen = []
    while j.name not in seen:
        seen.append(j.name)
        j = parent_joint[j.parent]
    return j.name


def _choose_tip(tip, links, joints, parent_joint, root, where):
    if tip is not None:
        if tip not in links:
            raise URDFError(_("{where}: tip {tip} is not a link of the robot; its links are {links}").format(
                where=where, tip=repr(tip), links=", ".join(links)))
        return tip
    # per link: (number of movable joints from the root, the last of them)
    depth = {}

    def walk(ln):
        if ln in depth:
            return depth[ln]
        if ln == root:
            depth[ln] = (0, None)
        else:
            j = parent_joint[ln]
            n, last = walk(j.parent)
            depth[ln] = (n + 1, j) if j.type != "fixed" else (n, last)
        return depth[ln]

    for ln in links:
        walk(ln)
    best = max(n for n, _ in depth.values())
    if best == 0:
        raise URDFError(_("{where}: the robot has no revolute, continuous or prismatic joint; there is no "
                          "chain to analyse").format(where=where))
    ends = {}
    for ln, (n, last) in depth.items():
        if n == best:
            ends.setdefault(last.name, last.child)
    if len(ends) > 1:
        tips = list(ends.values())
        common = _common_ancestor(tips, parent_joint)
        raise URDFError(ngettext("{where}: {count} chains of {n} movable joint end at {tips}; choose one with "
                                 "tip= (--tip), or the link where they branch, {common}",
                                 "{where}: {count} chains of {n} movable joints end at {tips}; choose one with "
                                 "tip= (--tip), or the link where they branch, {common}", best).format(
            where=where, count=len(tips), n=best, tips=", ".join(repr(t) for t in tips), common=repr(common)))
    return next(iter(ends.values()))


def _common_ancestor(names, parent_joint):
    def up(ln):
        out = [ln]
        while ln in parent_joint:
            ln = parent_joint[ln].parent
            out.append(ln)
        return out
    paths = [up(n) for n in names]
    common = set(paths[0]).intersection(*map(set, paths[1:]))
    return next(ln for ln in paths[0] if ln in common)


def _tidy(M):
    return M.applyfunc(sp.expand)


# ---------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------
def to_urdf(model, *, name=None) -> str:
    """A URDF document (text) of a numeric model; see the module docstring.

    A model with symbolic parameters must be given values first
    (``model.numeric(...)``).  URDF has no gravity: the model's is written in a comment,
    and a warning says so when it is not URDF's usual ``(0, 0, -9.81)``.
    """
    if not isinstance(model, Model):
        raise TypeError(_("model: expected a lelib Model, got {type}").format(type=type(model).__name__))
    if not model.is_numeric:
        raise ValueError(_("model {model}: parameters {params} have no value, and a URDF holds numbers; "
                           "substitute them first (model.numeric(...), CLI --set NAME=VALUE)").format(
            model=repr(model.name), params=[s.name for s in model.parameters]))
    g = [decimal_string(x) for x in model.gravity]
    if [float(x) for x in model.gravity] != [0.0, 0.0, -9.81]:
        warnings.warn(_("model {model}: gravity ({gravity}) is not URDF's usual (0, 0, -9.81); URDF carries "
                        "no gravity — set it in the reader (read_urdf(..., gravity=...), pinocchio "
                        "model.gravity)").format(model=repr(model.name), gravity=", ".join(g)), stacklevel=2)
    robot = ET.Element("robot", name=name or model.name)
    robot.append(ET.Comment(f" written by lelib from model {model.name!r}: joint i moves link i "
                            f"of the Lagrange-Euler chain; gravity in the base frame: "
                            f"({', '.join(g)}) (URDF carries no gravity) "))
    names = _unique_names(["base"] + [L.name for L in model.links])
    ET.SubElement(robot, "link", name=names[0])
    F_prev = sp.eye(4)
    for i, L in enumerate(model.links, 1):
        P = F_prev * L.before
        j = ET.SubElement(robot, "joint", name=f"joint{i}",
                          type="continuous" if L.kind == "revolute" else "prismatic")
        ET.SubElement(j, "parent", link=names[i - 1])
        ET.SubElement(j, "child", link=names[i])
        ET.SubElement(j, "origin", xyz=_vec(P[:3, 3]), rpy=_vec(_rpy(P[:3, :3])))
        ET.SubElement(j, "axis", xyz=_vec(_axis_direction(L.joint.axis)))
        if L.kind == "prismatic":
            j.append(ET.Comment(" a lelib model has no joint limits: placeholder "))
            ET.SubElement(j, "limit", lower="-1000", upper="1000", effort="0", velocity="0")
        link = ET.SubElement(robot, "link", name=names[i])
        _write_inertial(link, L.after * L.body.H * L.after.T)
        F_prev = L.after
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def _unique_names(raw):
    out, used = [], set()
    for i, n in enumerate(raw):
        base = re.sub(r"[^A-Za-z0-9_.-]+", "_", n).strip("_") or f"link{i}"
        cand, k = base, 2
        while cand in used:
            cand, k = f"{base}_{k}", k + 1
        used.add(cand)
        out.append(cand)
    return out


def _vec(v):
    return " ".join(decimal_string(x) for x in v)


def _axis_direction(u):
    """A direction parallel to unit ``u`` with rational components where one exists
    (``(√2/2, √2/2, 0)`` → ``(1, 1, 0)``): read back and normalised, it is ``u`` exactly."""
    u = [sp.sympify(c) for c in u]
    big = max(u, key=lambda c: abs(float(c)))
    ratios = [sp.nsimplify(sp.simplify(c / big)) if not c.is_Float else c for c in u]
    if all(isinstance(r, sp.Rational) for r in ratios):
        return [r * sp.sign(big) for r in ratios]
    return u


def _rpy(R):
    """URDF roll, pitch, yaw of rotation R (``R = Rz(y) Ry(p) Rx(r)``), p in [−π/2, π/2]."""
    exact = not any(isinstance(x, sp.Float) or x.atoms(sp.Float) for x in R)
    if exact:
        # exact entries: sympy's atan2 returns π/2, π/4 … where the angle is one
        E = R
    else:
        E = R.applyfunc(lambda x: sp.Float(x, 50))
    cp = sp.sqrt(E[0, 0] ** 2 + E[1, 0] ** 2)
    if float(cp) < 1e-12:                                   # gimbal lock: p = ±π/2, yaw 0
        s = -sp.sign(E[2, 0])
        return [sp.atan2(s * E[0, 1], E[1, 1]), s * sp.pi / 2, sp.Integer(0)]
    return [sp.atan2(E[2, 1], E[2, 2]), sp.atan2(-E[2, 0], cp), sp.atan2(E[1, 0], E[0, 0])]


def _write_inertial(link, H):
    """``<inertial>`` of the body whose pseudo-inertia in the link frame is H."""
    if all(x == 0 for x in H):
        return                                                # massless: no <inertial>
    m = H[3, 3]
    J = H[:3, :3]
    I_o = J.trace() * sp.eye(3) - J
    if m == 0:      # a massless body with rotational inertia (the published PUMA link 1)
        c, I = sp.zeros(3, 1), I_o
    else:
        c = H[:3, 3] / m
        I = I_o - m * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)
    el = ET.SubElement(link, "inertial")
    ET.SubElement(el, "origin", xyz=_vec(c), rpy="0 0 0")
    ET.SubElement(el, "mass", value=decimal_string(m))
    ET.SubElement(el, "inertia", **{k: decimal_string(sp.expand(I[a, b])) for k, (a, b) in
                                     dict(ixx=(0, 0), ixy=(0, 1), ixz=(0, 2), iyy=(1, 1),
                                          iyz=(1, 2), izz=(2, 2)).items()})
