"""Built-in models and the model registry.

=============  =====================================================================
``paper-3dof``  the paper's worked example (section 4): R (vertical) – P (horizontal)
                – R (wrist, horizontal axis); symbols ``m1 m2 m3 R1 l1 l2 l3 a2 g``
``planar-2r``   two slender rods in a vertical plane; symbols ``m1 m2 l1 l2 g``
``scara``       a SCARA arm (R R P R), standard DH, numeric
``puma560``     PUMA 560, standard DH, Corke/Armstrong rigid-body parameters (no motor
                inertia), numeric
``ur5``         Universal Robots UR5, read from its URDF (example-robot-data's
                ``ur5_robot.urdf``, shipped as ``lelib/data/ur5.urdf`` with its BSD licence),
                6 revolute joints, numeric; ``tip=`` as for any URDF
=============  =====================================================================

``load_model(name_or_path)`` also reads model files (YAML or JSON, see
:mod:`lelib.modelfile`) and URDF files or text (see :mod:`lelib.urdf`).

The ``paper-3dof`` geometry follows the reading of docs/method.md (section 4), which
reproduces every printed coefficient: link 1 a thin-walled tube (mass m1, radius R1,
length l1) rotating about the vertical axis z0; link 2 a bar of square section a2 × a2
and total length 2·l2, centred on its own frame, sliding along the horizontal x1 at height l1, its centre at
distance q2 from the vertical axis; joint 3 sits l2 beyond that centre, its axis
horizontal and perpendicular to the arm (−y2), so q3 = 0 points the point mass m3
(at distance l3) horizontally outward and q3 > 0 lifts it; gravity is −g along z0.

Numeric defaults (the paper prints none): :data:`lelib.paper.PARAMETERS`.

>>> load_model('paper-3dof').parameters
[R1, a2, g, l1, l2, l3, m1, m2, m3]
"""
from __future__ import annotations

import os

import sympy as sp

from . import paper as _paper
from .bodies import Body, box, point_mass, slender_rod, solid_cylinder, thin_tube
from .i18n import N_, gettext as _
from .model import Link, Model
from .transforms import trans

__all__ = ["load_model", "builtin_models", "paper_3dof", "planar_2r", "scara", "puma560", "ur5",
           "PAPER_3DOF_DEFAULTS", "URDF_MODELS"]

#: the paper-3dof defaults (the same dict as :data:`lelib.paper.PARAMETERS`; this name is kept
#: for released notebooks)
PAPER_3DOF_DEFAULTS = _paper.PARAMETERS


def paper_3dof() -> Model:
    """The paper's 3-DOF example (section 4, eqs. (19)–(23)), fully symbolic."""
    m1, m2, m3, R1, l1, l2, l3, a2, g = sp.symbols("m1 m2 m3 R1 l1 l2 l3 a2 g", positive=True)
    links = [
        Link.explicit("revolute", "z", body=thin_tube(m1, R1, l1, axis="z", origin="start"),
                      name=N_("column")),
        Link.explicit("prismatic", "x", before=trans(0, 0, l1), body=box(m2, (2 * l2, a2, a2)),
                      name=N_("arm")),
        Link.explicit("revolute", "-y", before=trans(l2, 0, 0), body=point_mass(m3, (l3, 0, 0)),
                      name=N_("wrist")),
    ]
    return Model(links, gravity=(0, 0, -g), name="paper-3dof", defaults=PAPER_3DOF_DEFAULTS,
                 description=N_("Krakhmalev (2012), section 4: R–P–R arm with a point load"))


def planar_2r() -> Model:
    """Planar 2R arm in the vertical x–y plane (gravity −g along y), links as slender rods.

    Standard DH (a = l1, l2); each rod's far end carries its link frame.  Defaults
    ``m1 = m2 = 1 kg, l1 = l2 = 1 m, g = 9.81``.
    """
    m1, m2, l1, l2, g = sp.symbols("m1 m2 l1 l2 g", positive=True)
    links = [Link.dh(a=l1, body=slender_rod(m1, l1, axis="x", origin="end"), name=N_("upper arm")),
             Link.dh(a=l2, body=slender_rod(m2, l2, axis="x", origin="end"), name=N_("forearm"))]
    return Model(links, gravity=(0, -g, 0), name="planar-2r",
                 defaults={"m1": 1.0, "m2": 1.0, "l1": 1.0, "l2": 1.0, "g": 9.81},
                 description=N_("two slender rods, vertical plane"))


def scara() -> Model:
    """SCARA (R R P R), standard DH, numeric: reach 0.4 + 0.3 m, a vertical quill."""
    pi = sp.pi
    links = [
        Link.dh(a=0.4, d=0.3, body=Body.from_inertia(6.0, (-0.2, 0, 0), [0.02, 0.10, 0.10, 0, 0, 0]),
                name=N_("inner arm")),
        Link.dh(a=0.3, alpha=pi, body=Body.from_inertia(4.0, (-0.15, 0, 0), [0.01, 0.04, 0.04, 0, 0, 0]),
                name=N_("outer arm")),
        Link.dh(joint="prismatic", body=solid_cylinder(1.0, 0.02, 0.4, axis="z", origin="end"),
                name=N_("quill")),
        Link.dh(d=0.05, body=solid_cylinder(0.5, 0.04, 0.05, axis="z"), name=N_("tool flange")),
    ]
    return Model(links, gravity=(0, 0, -9.81), name="scara", description=N_("SCARA, R R P R"))


def puma560() -> Model:
    """PUMA 560 (standard DH) with Corke/Armstrong rigid-body parameters, no motor inertia.

    The published parameters are not all physically realisable: link 1 has mass 0 and
    only I_yy = 0.35 (its moment about the joint axis, the only one that enters the
    dynamics), and link 3's principal moments (0.066, 0.086, 0.0125) violate the
    triangle inequality.  The reference values in the literature are computed from these
    numbers, so they are kept verbatim with the realisability check off (``check=False``).
    """
    pi = sp.pi
    # the published decimals as exact rationals ("0.4318" is 2159/5000): symbolic results
    # cancel exactly (no 1e-18 residues) and the floats of the numeric path are unchanged
    R = sp.Rational
    data = [  # a, alpha, d, mass, com, [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]
        ("0", pi / 2, "0", "0", ("0", "0", "0"), ["0", "0.35", "0", "0", "0", "0"]),
        ("0.4318", 0, "0", "17.4", ("-0.3638", "0.006", "0.2275"), ["0.13", "0.524", "0.539", "0", "0", "0"]),
        ("0.0203", -pi / 2, "0.15005", "4.8", ("-0.0203", "-0.0141", "0.070"),
         ["0.066", "0.086", "0.0125", "0", "0", "0"]),
        ("0", pi / 2, "0.4318", "0.82", ("0", "0.019", "0"), ["1.8e-3", "1.3e-3", "1.8e-3", "0", "0", "0"]),
        ("0", -pi / 2, "0", "0.34", ("0", "0", "0"), ["0.3e-3", "0.4e-3", "0.3e-3", "0", "0", "0"]),
        ("0", 0, "0", "0.09", ("0", "0", "0.032"), ["0.15e-3", "0.15e-3", "0.04e-3", "0", "0", "0"]),
    ]
    links = []
    for i, (a, alpha, d, m, c, I) in enumerate(data):
        body = Body.from_inertia(R(m), [R(x) for x in c], [R(x) for x in I],
                                 label=f"puma link {i + 1}", check=False)
        links.append(Link.dh(a=R(a), alpha=alpha, d=R(d), body=body, name=f"link {i + 1}"))
    return Model(links, gravity=(0, 0, R("-9.81")), name="puma560",
                 description=N_("PUMA 560, Corke/Armstrong parameters, standard DH"))


#: built-in arms that are URDF files shipped with lelib (``lelib/data``): name -> file
URDF_MODELS = {"ur5": os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "ur5.urdf")}


def ur5(tip=None) -> Model:
    """The UR5 of Universal Robots from its URDF (``lelib/data/ur5.urdf``, a verbatim copy of
    example-robot-data's ``ur5_robot.urdf``; ``examples/models/ur5.urdf`` links to it):
    six revolute joints, numeric, chain ``world → wrist_3_link`` (``tip`` chooses another
    last link, see :func:`lelib.urdf.read_urdf`)."""
    from .urdf import read_urdf
    m = read_urdf(URDF_MODELS["ur5"], tip=tip)
    if tip is not None:                    # another chain: read_urdf's description names it
        return m
    return Model(m.links, m.gravity, m.name, {s.name: v for s, v in m.defaults.items()}, _UR5_DESCRIPTION)


#: the built-in UR5's description (``lelib models``), in the catalog: read_urdf's own names the
#: chain in English
_UR5_DESCRIPTION = N_("UR5 (Universal Robots), URDF of example-robot-data: chain 'world' → 'wrist_3_link', "
                      "joints shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, "
                      "wrist_2_joint, wrist_3_joint")


_BUILTIN = {"paper-3dof": paper_3dof, "planar-2r": planar_2r, "scara": scara, "puma560": puma560,
            "ur5": ur5}


def builtin_models():
    """Names of the built-in models."""
    return sorted(_BUILTIN)


def load_model(spec, *, numeric=False, tip=None, **values) -> Model:
    """A built-in model by name (``ur5`` is a URDF shipped with lelib), a model file
    (``.yaml``/``.yml``/``.json``) by path, or a URDF file (``.urdf``) or URDF text.

    ``numeric=True`` substitutes the model's documented defaults (overridden by ``values``).
    ``tip``: a URDF chain's last link (:func:`lelib.urdf.read_urdf`).
    """
    from .urdf import is_urdf_text, read_urdf
    builtin_urdf = isinstance(spec, str) and spec in URDF_MODELS
    urdf = builtin_urdf or is_urdf_text(spec) or (isinstance(spec, (str, os.PathLike))
                                                  and str(spec).lower().endswith((".urdf", ".xacro")))
    if tip is not None and not urdf:
        raise ValueError(_("tip: only a URDF model has a tip; {model} is not a URDF file").format(model=repr(str(spec))))
    if builtin_urdf:                       # its function gives it its description
        m = _BUILTIN[spec](tip=tip)
    elif urdf:
        m = read_urdf(spec, tip=tip)
    elif isinstance(spec, Model):
        m = spec
    elif not isinstance(spec, (str, os.PathLike)):
        raise TypeError(_("model: expected a built-in name or a file path, got {type}").format(type=type(spec).__name__))
    elif str(spec) in _BUILTIN:
        m = _BUILTIN[str(spec)]()
    elif os.path.exists(spec):
        from .modelfile import read_model_file
        m = read_model_file(spec)
    else:
        raise ValueError(_("model: {model} is neither a built-in model ({names}) nor an existing file").format(
            model=repr(str(spec)), names=", ".join(builtin_models())))
    if numeric or values:
        m = m.numeric(values) if numeric else m.subs(values)
    return m
