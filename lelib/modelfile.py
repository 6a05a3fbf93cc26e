"""Model files: a manipulator described in YAML (or JSON).

.. code-block:: yaml

    name: two-link
    convention: dh            # dh (standard, motion first) | mdh (modified/Craig, motion last)
    gravity: [0, -g, 0]       # base frame; a string is a symbol or expression
    parameters: {g: 9.81, m1: 1.0}   # optional numeric defaults of the symbols
    links:
      - joint: revolute       # revolute: q adds to theta; prismatic: q adds to d
        a: l1
        alpha: 0
        d: 0
        theta: 0
        mass: m1
        com: [-l1/2, 0, 0]    # link frame
        inertia: [0, m1*l1**2/12, m1*l1**2/12, 0, 0, 0]   # about the com: 3×3 or Ixx Iyy Izz Ixy Iyz Ixz
                              # (tensor entries: Ixy = −∫ x y dm, as in URDF)
      - joint: revolute
        a: l2
        primitive: {type: slender_rod, mass: m2, length: l2, axis: x, origin: end}
      - joint: prismatic
        pseudo_inertia: [[...], [...], [...], [...]]   # or an explicit 4×4 H

A string value is a sympy expression; its names become positive real symbols
(``pi`` is π).  Decimals, in numbers and in expressions, are read as the exact rationals
they denote (``0.4318`` → ``2159/5000``), so symbolic coefficients cancel exactly.  Every
error names the file, the link (1-based) and the field.
"""
from __future__ import annotations

import inspect
import json
import os

import sympy as sp

from . import bodies
from .decimals import exact     # decimals are the rationals they denote: exact cancellations
from .expressions import ExpressionError, parse
from .i18n import gettext as _, ngettext
from .model import Link, Model
from .notation import link_name

__all__ = ["read_model_file", "model_from_dict", "ModelFileError"]

_TOP = {"name", "convention", "gravity", "links", "parameters", "description"}
_LINK = {"joint", "a", "alpha", "d", "theta", "mass", "com", "inertia", "primitive",
         "pseudo_inertia", "name", "check"}
_PRIMITIVES = {
    "point_mass": (bodies.point_mass, {"mass", "position"}),
    "slender_rod": (bodies.slender_rod, {"mass", "length", "axis", "origin", "offset"}),
    "thin_tube": (bodies.thin_tube, {"mass", "radius", "length", "axis", "origin", "offset"}),
    "solid_cylinder": (bodies.solid_cylinder, {"mass", "radius", "length", "axis", "origin", "offset"}),
    "box": (bodies.box, {"mass", "size", "center"}),
    "sphere": (bodies.sphere, {"mass", "radius", "center", "hollow"}),
}


class ModelFileError(ValueError):
    """A malformed model file; the message names the file, the link and the field."""


def _field(where, name):
    """``<where>: field 'mass'`` — where a value of the file is, as the messages say it."""
    return _("{where}: field '{field}'").format(where=where, field=name)


def _expr(value, where, symbols):
    """A number or an expression of the file, parsed as data (:mod:`lelib.expressions`):
    names become positive symbols shared across the file, ``pi`` is π, decimals exact."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if value != value or value in (float("inf"), float("-inf")):
            raise ModelFileError(_("{where}: must be finite, got {value}").format(where=where, value=value))
        return sp.Integer(value) if isinstance(value, int) else exact(value)
    if not isinstance(value, (str, bool)):
        raise ModelFileError(_("{where}: expected a number or an expression string, got {type}").format(
            where=where, type=type(value).__name__))

    def declare(name):
        return symbols.setdefault(name, sp.Symbol(name, positive=True))

    try:
        return parse(value, symbols, where=where, declare=declare)
    except ExpressionError as e:
        raise ModelFileError(str(e)) from None


def _vector(value, n, where, symbols):
    if not isinstance(value, (list, tuple)):
        raise ModelFileError(ngettext("{where}: expected a list of {n} value, got {type}",
                                      "{where}: expected a list of {n} values, got {type}", n).format(
            where=where, n=n, type=type(value).__name__))
    if len(value) != n:
        raise ModelFileError(ngettext("{where}: expected {n} value, got {count}",
                                      "{where}: expected {n} values, got {count}", n).format(
            where=where, n=n, count=len(value)))
    return [_expr(v, f"{where}[{i}]", symbols) for i, v in enumerate(value)]


def _matrix(value, n, where, symbols):
    if not isinstance(value, (list, tuple)) or len(value) != n or \
            any(not isinstance(r, (list, tuple)) or len(r) != n for r in value):
        raise ModelFileError(_("{where}: expected a {n}×{n} matrix (a list of {n} rows of {n})").format(where=where, n=n))
    return sp.Matrix([[_expr(v, f"{where}[{i}][{j}]", symbols) for j, v in enumerate(r)]
                      for i, r in enumerate(value)])


def _body(spec, where, symbols):
    check = spec.get("check", True)
    if not isinstance(check, bool):
        raise ModelFileError(_("{where}: field 'check': expected true or false").format(where=where))
    given = [k for k in ("mass", "primitive", "pseudo_inertia") if k in spec]
    if len(given) > 1:
        raise ModelFileError(_("{where}: give the body as one of mass/com/inertia, primitive, or pseudo_inertia "
                               "— not {given}").format(where=where, given=_(" and ").join(given)))
    if not given:
        if "com" in spec or "inertia" in spec:
            raise ModelFileError(_("{where}: field 'mass' is missing (com/inertia need a mass)").format(where=where))
        return bodies.massless()
    try:
        if "pseudo_inertia" in spec:
            H = _matrix(spec["pseudo_inertia"], 4, _field(where, "pseudo_inertia"), symbols)
            return bodies.Body.from_pseudo_inertia(H, check=check, label=where)
        if "primitive" in spec:
            p = spec["primitive"]
            if not isinstance(p, dict) or "type" not in p:
                raise ModelFileError(_("{where}: field 'primitive': expected a mapping with 'type' (one of "
                                       "{kinds})").format(where=where, kinds=sorted(_PRIMITIVES)))
            kind = p["type"]
            if kind not in _PRIMITIVES:
                raise ModelFileError(_("{where}: field 'primitive.type': unknown primitive {kind}; use one of "
                                       "{kinds}").format(where=where, kind=repr(kind), kinds=sorted(_PRIMITIVES)))
            fn, allowed = _PRIMITIVES[kind]
            extra = set(p) - allowed - {"type"}
            if extra:
                raise ModelFileError(_("{where}: field 'primitive': unknown field(s) {fields} for {kind}; allowed "
                                       "{allowed}").format(where=where, fields=sorted(extra), kind=kind,
                                                           allowed=sorted(allowed)))
            kw = {}
            for k, v in p.items():
                if k == "type":
                    continue
                if k in ("axis", "origin"):
                    kw[k] = v
                elif k == "hollow":
                    if not isinstance(v, bool):      # bool("no") would be True
                        raise ModelFileError(_("{where}: field 'primitive.hollow': expected true or false, got "
                                               "{value}").format(where=where, value=repr(v)))
                    kw[k] = v
                elif k in ("position", "size", "center", "offset"):
                    kw[k] = _vector(v, 3, _field(where, f"primitive.{k}"), symbols)
                else:
                    kw[k] = _expr(v, _field(where, f"primitive.{k}"), symbols)
            missing = [a for a, prm in inspect.signature(fn).parameters.items()
                       if prm.default is inspect.Parameter.empty and a not in kw]
            if missing:
                raise ModelFileError(_("{where}: field 'primitive': {kind} needs {fields} (missing)").format(
                    where=where, kind=kind, fields=", ".join(repr(a) for a in missing)))
            return fn(**kw)
        mass = _expr(spec["mass"], _field(where, "mass"), symbols)
        com = _vector(spec.get("com", [0, 0, 0]), 3, _field(where, "com"), symbols)
        inertia = spec.get("inertia", [0, 0, 0, 0, 0, 0])
        if isinstance(inertia, (list, tuple)) and len(inertia) == 6 and \
                not any(isinstance(r, (list, tuple)) for r in inertia):
            I = _vector(inertia, 6, _field(where, "inertia"), symbols)
        else:
            I = _matrix(inertia, 3, _field(where, "inertia") + " " + _("(3×3 or [Ixx, Iyy, Izz, Ixy, Iyz, Ixz])"),
                        symbols)
        return bodies.Body.from_inertia(mass, com, I, check=check, label=where)
    except ModelFileError:
        raise
    except (ValueError, TypeError) as e:
        raise ModelFileError(f"{where}: {e}") from None


def model_from_dict(data, *, source="<model>") -> Model:
    """Build a :class:`~lelib.model.Model` from the parsed contents of a model file."""
    if not isinstance(data, dict):
        raise ModelFileError(_("{source}: expected a mapping with 'name', 'convention', 'gravity', "
                               "'links'").format(source=source))
    extra = set(data) - _TOP
    if extra:
        raise ModelFileError(_("{source}: unknown top-level field(s) {fields}; allowed {allowed}").format(
            source=source, fields=sorted(extra), allowed=sorted(_TOP)))
    for req in ("links",):
        if req not in data:
            raise ModelFileError(_("{source}: field '{field}' is missing").format(source=source, field=req))
    conv = data.get("convention", "dh")
    if conv not in ("dh", "mdh"):
        raise ModelFileError(_("{source}: field 'convention': expected 'dh' or 'mdh', got {value}").format(
            source=source, value=repr(conv)))
    symbols = {}
    gravity = _vector(data.get("gravity", [0, 0, -9.81]), 3, _field(source, "gravity"), symbols)
    links_spec = data["links"]
    if not isinstance(links_spec, list) or not links_spec:
        raise ModelFileError(_("{source}: field 'links': expected a non-empty list of links").format(source=source))
    links = []
    for i, spec in enumerate(links_spec, 1):
        where = f"{source}: " + link_name(i)
        if not isinstance(spec, dict):
            raise ModelFileError(_("{where}: expected a mapping of fields, got {type}").format(
                where=where, type=type(spec).__name__))
        extra = set(spec) - _LINK
        if extra:
            raise ModelFileError(_("{where}: unknown field(s) {fields}; allowed {allowed}").format(
                where=where, fields=sorted(extra), allowed=sorted(_LINK)))
        joint = spec.get("joint")
        if joint is None:
            raise ModelFileError(_("{where}: field 'joint' is missing (revolute or prismatic)").format(where=where))
        if joint not in ("revolute", "prismatic"):
            raise ModelFileError(_("{where}: field 'joint': unknown joint type {value}; use 'revolute' or "
                                   "'prismatic'").format(where=where, value=repr(joint)))
        dh = {k: _expr(spec.get(k, 0), _field(where, k), symbols) for k in ("a", "alpha", "d", "theta")}
        body = _body(spec, where, symbols)
        name = str(spec.get("name", f"link {i}"))
        ctor = Link.dh if conv == "dh" else Link.mdh
        links.append(ctor(joint=joint, body=body, name=name, **dh))
    params = data.get("parameters") or {}
    if not isinstance(params, dict):
        raise ModelFileError(_("{source}: field 'parameters': expected a mapping name -> number").format(source=source))
    defaults = {}
    for k, v in params.items():
        if k not in symbols:
            raise ModelFileError(_("{source}: field 'parameters': {name} is not a symbol used in the file").format(
                source=source, name=repr(k)))
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ModelFileError(_("{where}: expected a number, got {value}").format(
                where=_field(source, f"parameters.{k}"), value=repr(v)))
        defaults[symbols[k]] = float(v)
    name = str(data.get("name", os.path.splitext(os.path.basename(source))[0]))
    return Model(links, gravity=gravity, name=name, defaults=defaults,
                 description=str(data.get("description", "")))


def read_model_file(path) -> Model:
    """Read a YAML (``.yaml``/``.yml``) or JSON model file."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(_("model file {path} does not exist").format(path=repr(path)))
    if os.path.isdir(path):
        raise ModelFileError(_("{path}: is a directory; give a model file (.yaml, .yml or .json)").format(path=path))
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as e:
        raise ModelFileError(_("{path}: cannot read the model file ({error})").format(path=path, error=e)) from None
    ext = os.path.splitext(path)[1].lower()
    try:
        if ext == ".json":
            data = json.loads(text)
        else:
            import yaml
            data = yaml.safe_load(text)
    except Exception as e:  # the parsers' messages carry line and column
        first = str(e).strip().splitlines()
        raise ModelFileError(_("{path}: not valid {format}: {error}").format(
            path=path, format="JSON" if ext == ".json" else "YAML",
            error=" ".join(x.strip() for x in first[:3]))) from None
    return model_from_dict(data, source=path)
