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
from .model import Link, Model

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


def _expr(value, where, symbols):
    """A number or an expression of the file, parsed as data (:mod:`lelib.expressions`):
    names become positive symbols shared across the file, ``pi`` is π, decimals exact."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if value != value or value in (float("inf"), float("-inf")):
            raise ModelFileError(f"{where}: must be finite, got {value}")
        return sp.Integer(value) if isinstance(value, int) else exact(value)
    if not isinstance(value, (str, bool)):
        raise ModelFileError(f"{where}: expected a number or an expression string, got "
                             f"{type(value).__name__}")

    def declare(name):
        return symbols.setdefault(name, sp.Symbol(name, positive=True))

    try:
        return parse(value, symbols, where=where, declare=declare)
    except ExpressionError as e:
        raise ModelFileError(str(e)) from None


def _vector(value, n, where, symbols):
    if not isinstance(value, (list, tuple)):
        raise ModelFileError(f"{where}: expected a list of {n} values, got {type(value).__name__}")
    if len(value) != n:
        raise ModelFileError(f"{where}: expected {n} values, got {len(value)}")
    return [_expr(v, f"{where}[{i}]", symbols) for i, v in enumerate(value)]


def _matrix(value, n, where, symbols):
    if not isinstance(value, (list, tuple)) or len(value) != n or \
            any(not isinstance(r, (list, tuple)) or len(r) != n for r in value):
        raise ModelFileError(f"{where}: expected a {n}×{n} matrix (a list of {n} rows of {n})")
    return sp.Matrix([[_expr(v, f"{where}[{i}][{j}]", symbols) for j, v in enumerate(r)]
                      for i, r in enumerate(value)])


def _body(spec, where, symbols):
    check = spec.get("check", True)
    if not isinstance(check, bool):
        raise ModelFileError(f"{where}: field 'check': expected true or false")
    given = [k for k in ("mass", "primitive", "pseudo_inertia") if k in spec]
    if len(given) > 1:
        raise ModelFileError(f"{where}: give the body as one of mass/com/inertia, primitive, "
                             f"or pseudo_inertia — not {' and '.join(given)}")
    if not given:
        if "com" in spec or "inertia" in spec:
            raise ModelFileError(f"{where}: field 'mass' is missing (com/inertia need a mass)")
        return bodies.massless()
    try:
        if "pseudo_inertia" in spec:
            H = _matrix(spec["pseudo_inertia"], 4, f"{where}: field 'pseudo_inertia'", symbols)
            return bodies.Body.from_pseudo_inertia(H, check=check, label=where)
        if "primitive" in spec:
            p = spec["primitive"]
            if not isinstance(p, dict) or "type" not in p:
                raise ModelFileError(f"{where}: field 'primitive': expected a mapping with 'type' "
                                     f"(one of {sorted(_PRIMITIVES)})")
            kind = p["type"]
            if kind not in _PRIMITIVES:
                raise ModelFileError(f"{where}: field 'primitive.type': unknown primitive {kind!r}; "
                                     f"use one of {sorted(_PRIMITIVES)}")
            fn, allowed = _PRIMITIVES[kind]
            extra = set(p) - allowed - {"type"}
            if extra:
                raise ModelFileError(f"{where}: field 'primitive': unknown field(s) {sorted(extra)} for "
                                     f"{kind}; allowed {sorted(allowed)}")
            kw = {}
            for k, v in p.items():
                if k == "type":
                    continue
                if k in ("axis", "origin"):
                    kw[k] = v
                elif k == "hollow":
                    if not isinstance(v, bool):      # bool("no") would be True
                        raise ModelFileError(f"{where}: field 'primitive.hollow': expected true or "
                                             f"false, got {v!r}")
                    kw[k] = v
                elif k in ("position", "size", "center", "offset"):
                    kw[k] = _vector(v, 3, f"{where}: field 'primitive.{k}'", symbols)
                else:
                    kw[k] = _expr(v, f"{where}: field 'primitive.{k}'", symbols)
            missing = [a for a, prm in inspect.signature(fn).parameters.items()
                       if prm.default is inspect.Parameter.empty and a not in kw]
            if missing:
                raise ModelFileError(f"{where}: field 'primitive': {kind} needs "
                                     f"{', '.join(repr(a) for a in missing)} (missing)")
            return fn(**kw)
        mass = _expr(spec["mass"], f"{where}: field 'mass'", symbols)
        com = _vector(spec.get("com", [0, 0, 0]), 3, f"{where}: field 'com'", symbols)
        inertia = spec.get("inertia", [0, 0, 0, 0, 0, 0])
        if isinstance(inertia, (list, tuple)) and len(inertia) == 6 and \
                not any(isinstance(r, (list, tuple)) for r in inertia):
            I = _vector(inertia, 6, f"{where}: field 'inertia'", symbols)
        else:
            I = _matrix(inertia, 3, f"{where}: field 'inertia' (3×3 or [Ixx, Iyy, Izz, Ixy, Iyz, Ixz])",
                        symbols)
        return bodies.Body.from_inertia(mass, com, I, check=check, label=where)
    except ModelFileError:
        raise
    except (ValueError, TypeError) as e:
        raise ModelFileError(f"{where}: {e}") from None


def model_from_dict(data, *, source="<model>") -> Model:
    """Build a :class:`~lelib.model.Model` from the parsed contents of a model file."""
    if not isinstance(data, dict):
        raise ModelFileError(f"{source}: expected a mapping with 'name', 'convention', 'gravity', 'links'")
    extra = set(data) - _TOP
    if extra:
        raise ModelFileError(f"{source}: unknown top-level field(s) {sorted(extra)}; allowed {sorted(_TOP)}")
    for req in ("links",):
        if req not in data:
            raise ModelFileError(f"{source}: field '{req}' is missing")
    conv = data.get("convention", "dh")
    if conv not in ("dh", "mdh"):
        raise ModelFileError(f"{source}: field 'convention': expected 'dh' or 'mdh', got {conv!r}")
    symbols = {}
    gravity = _vector(data.get("gravity", [0, 0, -9.81]), 3, f"{source}: field 'gravity'", symbols)
    links_spec = data["links"]
    if not isinstance(links_spec, list) or not links_spec:
        raise ModelFileError(f"{source}: field 'links': expected a non-empty list of links")
    links = []
    for i, spec in enumerate(links_spec, 1):
        where = f"{source}: link {i}"
        if not isinstance(spec, dict):
            raise ModelFileError(f"{where}: expected a mapping of fields, got {type(spec).__name__}")
        extra = set(spec) - _LINK
        if extra:
            raise ModelFileError(f"{where}: unknown field(s) {sorted(extra)}; allowed {sorted(_LINK)}")
        joint = spec.get("joint")
        if joint is None:
            raise ModelFileError(f"{where}: field 'joint' is missing (revolute or prismatic)")
        if joint not in ("revolute", "prismatic"):
            raise ModelFileError(f"{where}: field 'joint': unknown joint type {joint!r}; "
                                 "use 'revolute' or 'prismatic'")
        dh = {k: _expr(spec.get(k, 0), f"{where}: field '{k}'", symbols) for k in ("a", "alpha", "d", "theta")}
        body = _body(spec, where, symbols)
        name = str(spec.get("name", f"link {i}"))
        ctor = Link.dh if conv == "dh" else Link.mdh
        links.append(ctor(joint=joint, body=body, name=name, **dh))
    params = data.get("parameters") or {}
    if not isinstance(params, dict):
        raise ModelFileError(f"{source}: field 'parameters': expected a mapping name -> number")
    defaults = {}
    for k, v in params.items():
        if k not in symbols:
            raise ModelFileError(f"{source}: field 'parameters': {k!r} is not a symbol used in the file")
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ModelFileError(f"{source}: field 'parameters.{k}': expected a number, got {v!r}")
        defaults[symbols[k]] = float(v)
    name = str(data.get("name", os.path.splitext(os.path.basename(source))[0]))
    return Model(links, gravity=gravity, name=name, defaults=defaults,
                 description=str(data.get("description", "")))


def read_model_file(path) -> Model:
    """Read a YAML (``.yaml``/``.yml``) or JSON model file."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"model file {path!r} does not exist")
    if os.path.isdir(path):
        raise ModelFileError(f"{path}: is a directory; give a model file (.yaml, .yml or .json)")
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as e:
        raise ModelFileError(f"{path}: cannot read the model file ({e})") from None
    ext = os.path.splitext(path)[1].lower()
    try:
        if ext == ".json":
            data = json.loads(text)
        else:
            import yaml
            data = yaml.safe_load(text)
    except Exception as e:  # the parsers' messages carry line and column
        first = str(e).strip().splitlines()
        raise ModelFileError(f"{path}: not valid {'JSON' if ext == '.json' else 'YAML'}: "
                             f"{' '.join(x.strip() for x in first[:3])}") from None
    return model_from_dict(data, source=path)
