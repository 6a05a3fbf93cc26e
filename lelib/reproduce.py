"""``lelib reproduce`` — the analysis of section 4 end to end, headless, for the paper's arm or a
real one.

    lelib reproduce [--model paper-3dof|ur5|FILE] [--out DIR] [--params FILE] [--quiet]

A *study* (:class:`Study`) says what to compute for one arm: the motion, the coefficient
histories, the drive figures with their ablations, the coefficient surfaces whose critical
points are searched.  Two are built in (:data:`STUDIES`):

* ``paper-3dof`` (the default, :data:`PAPER`) — section 4 of the paper with the documented
  choices of :mod:`lelib.paper`: ``fig04`` … ``fig15`` (:data:`lelib.paper.FIGURES`), the
  paper's ablations on the acceleration phase;
* ``ur5`` (:data:`UR5`) — the UR5 of :mod:`lelib.ur5`: a pick-and-place transfer in joint
  space with the paper's time law, its coefficient histories, six drive figures with each
  effect set to zero, four surfaces over the shoulder and the elbow.

``--model`` takes a study's name or a model file whose model has one (e.g.
``examples/models/ur5.urdf``, whose robot is ``ur5``).  Each run writes to DIR (default
``lelib-reproduce``) the figures as PNG and SVG and ``report.json`` / ``report.md``: the
parameters and the links' masses, the motion and the joint ranges, the peak drive forces,
the share of each inertial effect per drive (whole motion and acceleration phase), which
links load each drive, the ablations, the zero patterns of the per-link coefficients, and
the critical points of the surfaces' coefficients with their class.

The run's parameters are the study's :attr:`Study.defaults`; ``--params FILE`` (JSON or
YAML) overrides any of them, e.g. for the paper
``{"parameters": {"m3": 5.0}, "duration": 1.0, "line": {"end": [0.3, 0.4, 0.7]}}``, for the
UR5 ``{"joints": {"end": [0.5, -1.4, 1.7, -1.9, -1.571, 1.68]}, "surface": {"q4": 0.0}}``.
A motion is ``"line"`` (a point of the last link on a straight line, with inverse
kinematics) or ``"joints"`` (joint space, ``q(t) = q_start + s(t)(q_end − q_start)``);
``"surface"`` gives two joints a ``[low, high]`` range and the others a value.

>>> sorted(DEFAULTS)[:4]
['accel_fraction', 'branch', 'dpi', 'duration']
>>> sorted(STUDIES)
['paper-3dof', 'ur5']
"""
from __future__ import annotations

import copy
import json
import os
import re
import sys
import time
from dataclasses import dataclass, field, replace

import numpy as np

from . import paper, ur5
from .i18n import gettext as _, ngettext, unit as unit_symbol

__all__ = ["Study", "STUDIES", "PAPER", "UR5", "DEFAULTS", "study_for", "reproduce", "load_params",
           "register"]

_OUTPUT = {"extrema": {"grid": 61}, "formats": ["png", "svg"], "dpi": 110}


@dataclass(frozen=True)
class Study:
    """What ``lelib reproduce`` computes for one arm.

    ``defaults`` — the run's parameters (overridable by ``--params``): ``model``,
    ``parameters`` (values of the model's symbols), the motion (``line`` with ``start``,
    ``end`` and an IK ``branch``, or ``joints`` with ``start``, ``end`` and the ``point`` of
    the last link whose path is reported), ``duration``, ``profile``, ``accel_fraction``,
    ``samples``, ``surface`` (``qJ: [low, high]`` for two joints, ``qJ: value`` for the others,
    ``resolution``), ``extrema`` (``grid``), ``formats``, ``dpi``;
    ``figures`` — file stem → figure spec (:func:`lelib.viz.plots.spec_figure`);
    ``surfaces`` — the coefficients whose critical points are searched on the surface box;
    ``ablations`` — key → ``dict(drive, zero, label)`` (:func:`lelib.analysis.ablation.ablations`);
    ``phase`` — the part of the motion the drive figures and the ablations show (the paper's
    ``'acceleration'``) or None for the whole motion; ``title``, ``intro``, ``units`` (of the
    parameters) and ``headings`` (section headings with the paper's figure numbers) for
    ``report.md``.
    """

    key: str
    title: str
    intro: str
    defaults: dict
    figures: dict
    surfaces: tuple
    ablations: dict
    phase: str | None = None
    units: dict = field(default_factory=dict)
    headings: dict = field(default_factory=dict)

    def heading(self, key, default):
        return self.headings.get(key, default)


PAPER = Study(
    key="paper-3dof",
    title="Section 4 of Krakhmalev (2012), reproduced by lelib",
    intro="The paper prints no numbers: every value below follows from the parameters stated here "
          "(`lelib reproduce --params FILE` changes them).",
    defaults={
        "model": "paper-3dof",
        "parameters": {},                      # overrides of lelib.paper.PARAMETERS
        "line": {"start": list(paper.LINE_START), "end": list(paper.LINE_END)},
        "duration": paper.DURATION,
        "profile": paper.PROFILE,
        "accel_fraction": paper.ACCEL_FRACTION,
        "samples": paper.SAMPLES,
        "branch": dict(paper.BRANCH),
        "surface": {"q2": list(paper.SURFACE_BOX["q2"]), "q3": list(paper.SURFACE_BOX["q3"]),
                    "q1": paper.SURFACE_Q1, "resolution": paper.SURFACE_RESOLUTION},
        **copy.deepcopy(_OUTPUT),
    },
    figures={f"fig{num:02d}": spec for num, spec in paper.FIGURES.items()},
    surfaces=tuple(paper.SURFACE_COEFFICIENTS),
    ablations=paper.ABLATIONS,
    phase="acceleration",
    units=dict(m1="kg", m2="kg", m3="kg", R1="m", l1="m", l2="m", l3="m", a2="m", g="m/s²"),
    headings={"motion": "Motion (Figs. 2–3)",
              "ablations": "The paper's ablations on the acceleration phase (Figs. 9–11)",
              "surfaces": " (Figs. 12–15)"},
)

UR5 = Study(
    key="ur5",
    title="The method on a real arm: the UR5, analysed by lelib",
    intro="The analysis of the paper's section 4 applied to the UR5 as its URDF describes it "
          "(lelib.ur5 states the choices): a pick-and-place transfer with the paper's time law, "
          "the inertial effects on every drive, the links that load them and the extrema of four "
          "coefficients over the shoulder and the elbow.",
    defaults={
        "model": ur5.MODEL,
        "parameters": {},
        "joints": {"start": list(ur5.PICK), "end": list(ur5.PLACE)},
        "point": list(ur5.TOOL),
        "duration": ur5.DURATION,
        "profile": ur5.PROFILE,
        "accel_fraction": ur5.ACCEL_FRACTION,
        "samples": ur5.SAMPLES,
        "surface": {**{k: list(v) for k, v in ur5.SURFACE_BOX.items()}, **ur5.SURFACE_FIXED,
                    "resolution": ur5.SURFACE_RESOLUTION},
        **copy.deepcopy(_OUTPUT),
    },
    figures=ur5.FIGURES,
    surfaces=tuple(ur5.SURFACE_COEFFICIENTS),
    ablations=ur5.ABLATIONS,
    phase=None,
    headings={"motion": "Motion: a pick-and-place transfer",
              "ablations": "Each effect set to zero, drive by drive (whole motion)"},
)

#: the built-in studies by name
STUDIES = {s.key: s for s in (PAPER, UR5)}

#: the paper's run parameters (:attr:`PAPER.defaults <Study.defaults>`)
DEFAULTS = PAPER.defaults


def study_for(model) -> Study:
    """The study of ``model``: a study's name (``'paper-3dof'``, ``'ur5'``) or a model file whose
    model carries one (its ``name``); the study's ``model`` is then that file."""
    if model in STUDIES:
        return STUDIES[model]
    if isinstance(model, (str, os.PathLike)) and os.path.exists(model):
        import warnings
        from .models import load_model
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            name = load_model(model).name
        if name in STUDIES:
            s = STUDIES[name]
            return replace(s, defaults={**copy.deepcopy(s.defaults), "model": str(model)})
        raise ValueError(_("--model: {file} holds model {model}, which has no study; the studies are "
                           "{studies} (lelib.reproduce.STUDIES)").format(file=repr(str(model)), model=repr(name),
                                                                         studies=", ".join(STUDIES)))
    from .models import builtin_models
    if model in builtin_models():
        raise ValueError(_("--model: the built-in model {model} has no study; the studies are {studies} "
                           "(lelib.reproduce.STUDIES)").format(model=repr(model), studies=", ".join(STUDIES)))
    raise ValueError(_("--model: {model} is neither a study ({studies}) nor an existing model file").format(
        model=repr(str(model)), studies=", ".join(STUDIES)))


# =======================================================================================
# parameters
# =======================================================================================
def _merge(base, over, path=""):
    out = copy.deepcopy(base)
    for k, v in over.items():
        where = f"{path}{k}"
        if k not in base:
            raise ValueError(_("params: unknown key {key}; allowed here: {allowed}").format(
                key=repr(where), allowed=", ".join(sorted(base))))
        if isinstance(base[k], dict) and k != "parameters":
            if not isinstance(v, dict):
                raise ValueError(_("params: {key} must be a mapping like {example}").format(
                    key=repr(where), example=json.dumps(base[k])))
            out[k] = _merge(base[k], v, where + ".")
        else:
            out[k] = v
    return out


def load_params(path=None, overrides=None, *, study=PAPER):
    """The run's parameters: ``study.defaults``, updated by a JSON/YAML file and ``overrides``."""
    p = copy.deepcopy(study.defaults)
    if path is not None:
        if not os.path.exists(path):
            raise ValueError(_("--params: file {path} does not exist").format(path=repr(str(path))))
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        try:
            if str(path).endswith((".yaml", ".yml")):
                import yaml
                data = yaml.safe_load(text)
            else:
                data = json.loads(text)
        except Exception as e:  # the parser's own message, on one line
            raise ValueError(_("--params: cannot read {path}: {error}").format(  # the parser's words after it
                path=repr(str(path)), error=str(e).splitlines()[0])) from None
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ValueError(_("--params: {path} must hold a mapping of parameter names to values").format(
                path=repr(str(path))))
        p = _merge(p, data)
    if overrides:
        p = _merge(p, overrides)
    if not isinstance(p["parameters"], dict):
        raise ValueError(_("params: 'parameters' must map model parameter names to numbers, e.g. {example}").format(
            example='{"m3": 5}'))
    for key, lo in (("samples", 2), ("dpi", 1), ("surface.resolution", 2), ("extrema.grid", 3)):
        parent, _dot, leaf = key.rpartition(".")
        v = (p[parent] if parent else p)[leaf]
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ValueError(_("params: {key} must be an integer >= {lo}, got {value}").format(
                key=repr(key), lo=lo, value=repr(v)))
    fm = p["formats"]
    if isinstance(fm, str) or not fm or any(f not in ("png", "svg", "pdf") for f in fm):
        raise ValueError(_("params: 'formats' must be a list from png, svg, pdf; got {value}").format(value=repr(fm)))
    return p


def _surface_box(surface, n):
    """(box, joints, q_fixed) of a ``surface`` parameter: two joints with [low, high], the others
    with a value (unnamed joints at 0)."""
    free, q_fixed = [], np.zeros(n)
    for k, v in surface.items():
        if k == "resolution":
            continue
        m = re.fullmatch(r"q(\d+)", k)
        if not m or not 1 <= int(m.group(1)) <= n:
            raise ValueError(ngettext("params: {key} is not a joint of this model of {n} joint; use q1 … q{n}",
                                      "params: {key} is not a joint of this model of {n} joints; use q1 … q{n}",
                                      n).format(key=repr(f"surface.{k}"), n=n))
        j = int(m.group(1))
        if isinstance(v, (list, tuple)):
            if len(v) != 2:
                raise ValueError(_("params: {key} must be a [low, high] pair or one value, got {value}").format(
                    key=repr(f"surface.{k}"), value=repr(v)))
            free.append((j, tuple(float(x) for x in v)))
        else:
            try:
                q_fixed[j - 1] = float(v)
            except (TypeError, ValueError):
                raise ValueError(_("params: {key} must be a number or a [low, high] pair, got {value}").format(
                    key=repr(f"surface.{k}"), value=repr(v))) from None
    if len(free) != 2:
        raise ValueError(_("params: 'surface' needs exactly two joints with a [low, high] range, got {joints}").format(
            joints=[f"q{j}" for j, _b in free]))
    free.sort()
    return [b for _j, b in free], tuple(j for j, _b in free), q_fixed


# =======================================================================================
# the run
# =======================================================================================
class _Progress:
    def __init__(self, total, enabled):
        self.total, self.k, self.enabled = total, 0, enabled
        self.t0 = time.perf_counter()

    def step(self, what):
        self.k += 1
        if self.enabled:
            print(f"[{self.k:2d}/{self.total}] {time.perf_counter() - self.t0:5.1f} {unit_symbol('s')}  {what}",
                  file=sys.stderr, flush=True)


def _clean(x):
    """JSON-friendly copy: numpy arrays/floats to lists/floats, NaN to None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.floating, float)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _trajectory(model, P):
    """The motion of the parameters ``P``: a line of a point (inverse kinematics) or joint space."""
    from .analysis.trajectory import joint_trajectory, line_trajectory
    law = dict(profile=P["profile"], accel_fraction=P["accel_fraction"], samples=P["samples"])
    if "line" in P:
        return line_trajectory(model, P["line"]["start"], P["line"]["end"], P["duration"],
                               **P.get("branch", {}), **law)
    return joint_trajectory(model, P["joints"]["start"], P["joints"]["end"], P["duration"], **law)


def _motion(model, P, tr):
    """The report's account of the motion: its law, the point's path, its speed."""
    from .analysis.trajectory import point_bias, point_jacobian, point_position
    acc = list(tr.phases.get("acceleration", (None, None)))
    common = dict(duration=float(P["duration"]), profile=P["profile"],
                  accel_fraction=float(P["accel_fraction"]), samples=len(tr), acceleration_phase=acc)
    if "line" in P:
        return dict(kind="line", start=list(map(float, P["line"]["start"])),
                    end=list(map(float, P["line"]["end"])), branch=P.get("branch", {}),
                    point=tr.info["point"], point_link=tr.info["link"], ik=tr.info["ik"],
                    peak_speed=float(np.linalg.norm(tr.pd, axis=1).max()),
                    peak_acceleration=float(np.linalg.norm(tr.pdd, axis=1).max()), **common)
    point = [float(x) for x in P["point"]]
    J = point_jacobian(model, tr.q, point, model.n)
    v = np.einsum("nij,nj->ni", J, tr.qd)
    a = np.einsum("nij,nj->ni", J, tr.qdd) + point_bias(model, tr.q, tr.qd, point, model.n)
    p = point_position(model, tr.q, point, model.n)
    return dict(kind="joints", q_start=list(map(float, P["joints"]["start"])),
                q_end=list(map(float, P["joints"]["end"])), point=point, point_link=model.n,
                start=p[0].tolist(), end=p[-1].tolist(),
                point_height=[float(p[:, 2].min()), float(p[:, 2].max())],
                peak_speed=float(np.linalg.norm(v, axis=1).max()),
                peak_acceleration=float(np.linalg.norm(a, axis=1).max()),
                peak_joint_speed=np.abs(tr.qd).max(axis=0).tolist(), **common)


def _links(model):
    """Each link's joint and body, in numbers."""
    out = []
    for k, L in enumerate(model.links, 1):
        b = L.body
        out.append(dict(link=k, name=L.name or f"link {k}", joint=L.kind, mass=float(b.mass),
                        com=[float(x) for x in b.com] if float(b.mass) > 0 else None))
    return out


def _zero_patterns(model, sym):
    """Per kind: the non-zero per-link names and the count of zeros for each reason; exact from
    the symbolic coefficients when the model has symbolic parameters (they are quick then),
    sampled for a numeric arm."""
    from .patterns import zero_patterns
    zp = zero_patterns(sym if not sym.is_numeric else model)
    return {p.kind: dict(exact=p.exact, samples=p.samples, nonzero=p.names(), counts=p.counts(),
                         per_link=[p.counts(k) for k in range(1, model.n + 1)]) for p in zp}


def reproduce(out="lelib-reproduce", params=None, *, model="paper-3dof", progress=False):
    """Run a study and write its figures and reports to ``out``; returns the report dict.

    ``model``: the study (:func:`study_for`: ``'paper-3dof'``, ``'ur5'`` or a model file);
    ``params``: a dict of overrides of its defaults or a path to a JSON/YAML file;
    ``progress``: print one line per step to stderr.
    """
    from . import __version__
    from .analysis.ablation import ablations, drive_forces, force_unit, influence, link_shares
    from .analysis.extrema import find_extrema
    from .models import load_model
    from .viz.plots import save_figure, spec_figure, spec_title

    t_start = time.perf_counter()
    study = model if isinstance(model, Study) else study_for(model)
    P = load_params(params, study=study) if (params is None or isinstance(params, (str, os.PathLike))) \
        else load_params(None, params, study=study)
    os.makedirs(out, exist_ok=True)
    pr = _Progress(4 + len(study.figures) + 1, progress)

    sym = load_model(P["model"])
    arm = sym if (sym.is_numeric and not P["parameters"]) else sym.numeric(P["parameters"])
    values = {s.name: float(v) for s, v in (sym.defaults or {}).items()}
    values.update({k: float(v) for k, v in P["parameters"].items()})
    tr = _trajectory(arm, P)
    shown = tr.phase(study.phase) if study.phase else tr
    pr.step(ngettext("trajectory: {count} sample, {kind}", "trajectory: {count} samples, {kind}", len(tr)).format(
        count=len(tr), kind=_("a line, IK {ik}").format(ik=tr.info["ik"]) if "line" in P else _("joint space")))

    infl = dict(whole_motion=influence(arm, tr))
    if "acceleration" in tr.phases:
        infl["acceleration_phase"] = influence(arm, tr.phase("acceleration"))
    abl = ablations(arm, shown, study.ablations)
    ks = drive_forces(arm, tr)
    shares = link_shares(arm, tr, ks=ks)
    pr.step(_("drive forces, influence, link shares, ablations"))

    sf = P["surface"]
    box, joints, q_fixed = _surface_box(sf, arm.n)
    searches = {nm: find_extrema(arm, nm, box, joints=joints, q_fixed=q_fixed,
                                 grid=int(P["extrema"]["grid"])) for nm in study.surfaces}
    pr.step(_("critical points of {names}").format(names=", ".join(study.surfaces)))

    patterns = _zero_patterns(arm, sym)
    pr.step(_("zero patterns"))

    figures = {}
    for stem, spec in study.figures.items():
        fig = spec_figure(spec, arm, shown if spec["kind"] == "drive" else tr, box=box, joints=joints,
                          q_fixed=q_fixed, resolution=int(sf["resolution"]),
                          search=searches.get(spec.get("name")))
        files = save_figure(fig, os.path.join(out, stem), tuple(P["formats"]), dpi=int(P["dpi"]))
        figures[stem] = dict(title=spec_title(spec, translate=False), files=[os.path.basename(f) for f in files])
        pr.step(f"{stem}: {spec_title(spec)}")

    acc_mask = tr.t <= tr.phases["acceleration"][1] if "acceleration" in tr.phases else None
    peaks = []
    for i in range(arm.n):
        k = int(np.argmax(np.abs(ks.QD[:, i])))
        d = dict(drive=i + 1, unit=force_unit(arm, i + 1), peak=float(abs(ks.QD[k, i])),
                 value=float(ks.QD[k, i]), t=float(tr.t[k]))
        if acc_mask is not None:
            d["peak_acceleration_phase"] = float(np.abs(ks.QD[acc_mask, i]).max())
        peaks.append(d)
    report = dict(
        lelib_version=__version__, study=study.key, model=arm.name, model_source=str(P["model"]),
        parameters=values, links=_links(arm), motion=_motion(arm, P, tr),
        joint_ranges={f"q{j + 1}": [float(tr.q[:, j].min()), float(tr.q[:, j].max())]
                      for j in range(arm.n)},
        peak_drive_forces=peaks, influence=infl, link_shares=shares,
        ablations={k: {kk: vv for kk, vv in v.items() if kk not in ("QD", "full")} for k, v in abl.items()},
        ablation_phase=study.phase or "whole motion",
        zero_patterns=patterns,
        surface=dict(joints=list(joints), box={f"q{j}": list(b) for j, b in zip(joints, box)},
                     fixed={f"q{j + 1}": float(q_fixed[j]) for j in range(arm.n) if j + 1 not in joints},
                     resolution=int(sf["resolution"])),
        extrema={nm: s.to_dict() for nm, s in searches.items()},
        figures=figures,
    )
    report["seconds"] = round(time.perf_counter() - t_start, 2)
    report = _clean(report)
    with open(os.path.join(out, "report.json"), "w", encoding="utf-8") as fh:
        json.dump(report, fh, indent=2, ensure_ascii=False)
    with open(os.path.join(out, "report.md"), "w", encoding="utf-8") as fh:
        fh.write(_markdown(report, study, arm))
    pr.step("report.json, report.md")
    return report


# =======================================================================================
# report.md
# =======================================================================================
def _z(x):
    """Rounding noise (|x| < 1e-12) shown as 0."""
    return round(float(x), 12) + 0.0


def _pct(x):
    return "—" if x is None else f"{round(100 * x, 1) + 0.0:.1f} %"     # no "-0.0 %"


def _vec(v, fmt="{:.4g}"):
    return "(" + ", ".join(fmt.format(_z(x)) for x in v) + ")"


def _markdown(r, study, model):
    L = []
    w = L.append
    unit = lambda j: "m" if model.kinds[j - 1] == "prismatic" else "rad"
    w(f"# {study.title}\n")
    w(f"lelib {r['lelib_version']}, model `{r['model']}` ({r['model_source']}); {r['seconds']} s. "
      f"{study.intro}\n")
    w("## Parameters\n")
    if r["parameters"]:
        w("| parameter | value |\n|---|---|")
        for k, v in sorted(r["parameters"].items()):
            w(f"| {k} | {v:g} {study.units.get(k, '')} |")
        w("")
    else:
        w("The model is numeric: its parameters are the links' masses and inertias.\n")
    w("| link | name | joint | mass [kg] | centre of mass [m] |\n|---|---|---|---|---|")
    for b in r["links"]:
        w(f"| {b['link']} | {b['name']} | {b['joint']} | {b['mass']:.4g} | "
          f"{'—' if b['com'] is None else _vec(b['com'])} |")
    m = r["motion"]
    w(f"\n## {study.heading('motion', 'Motion')}\n")
    acc = m["acceleration_phase"]
    law = (f"constant acceleration on [{acc[0]:g}, {acc[1]:g}] s, then constant deceleration to rest"
           if m["profile"] == "accel-decel" and acc[0] is not None else f"the time law `{m['profile']}`")
    if m["kind"] == "line":
        w(f"The point {_vec(m['point'])} of link {m['point_link']} moves on a straight line from "
          f"{m['start']} m to {m['end']} m in {m['duration']:g} s: {law} (profile `{m['profile']}`). "
          f"Peak speed {m['peak_speed']:.3g} m/s, acceleration {m['peak_acceleration']:.3g} m/s². "
          f"Inverse kinematics: {m['ik']}, branch {m['branch']}; {m['samples']} samples.\n")
    else:
        w(f"Every joint moves from q = {_vec(m['q_start'])} to {_vec(m['q_end'])} in "
          f"{m['duration']:g} s, q(t) = q_start + s(t) (q_end − q_start): {law} (profile "
          f"`{m['profile']}`); peak joint speeds {_vec(m['peak_joint_speed'], '{:.3g}')}. The point "
          f"{_vec(m['point'])} of link {m['point_link']} goes from {_vec(m['start'])} m to "
          f"{_vec(m['end'])} m at heights {m['point_height'][0]:.3g} … {m['point_height'][1]:.3g} m; "
          f"peak speed {m['peak_speed']:.3g} m/s, acceleration {m['peak_acceleration']:.3g} m/s². "
          f"{m['samples']} samples.\n")
    w("| joint | min | max |\n|---|---|---|")
    for k, (a, b) in r["joint_ranges"].items():
        w(f"| {k} | {a:.4g} | {b:.4g} |")
    w("\n## Peak drive forces\n")
    has_acc = all("peak_acceleration_phase" in d for d in r["peak_drive_forces"])
    w("| drive | peak over the motion | at t |" + (" peak on the acceleration phase |" if has_acc else "")
      + "\n|---|---|---|" + ("---|" if has_acc else ""))
    for d in r["peak_drive_forces"]:
        w(f"| Q_D{d['drive']} | {d['value']:.4g} {d['unit']} | {d['t']:.3g} s |"
          + (f" {d['peak_acceleration_phase']:.4g} {d['unit']} |" if has_acc else ""))
    for key, title in (("whole_motion", "whole motion"), ("acceleration_phase", "acceleration phase")):
        if key not in r["influence"]:
            continue
        w(f"\n## Share of each effect per drive — {title}\n")
        w("Share of peaks: max|Q_c,i| / Σ_c max|Q_c,i| over the five terms of (7); "
          "neglect error: max|Q_c,i| / max|Q_D,i| (the error of dropping effect c).\n")
        w("| drive | tangential Q_M | centrifugal Q_S | Coriolis Q_K | gravity Q_G | "
          "neglect Q_M | neglect Q_S | neglect Q_K | neglect Q_G |\n|---|---|---|---|---|---|---|---|---|")
        for d in r["influence"][key]:
            s, e = d["share_peak"], d["neglect_error_peak"]
            w(f"| {d['drive']} | {_pct(s['QM'])} | {_pct(s['QS'])} | {_pct(s['QK'])} | {_pct(s['QG'])} | "
              f"{_pct(e['QM'])} | {_pct(e['QS'])} | {_pct(e['QK'])} | {_pct(e['QG'])} |")
    w("\n## Which links load each drive\n")
    w("The kinetostatic balance (7) per link: link k's part of Q_D,i at the instant of the drive's "
      "peak, as a fraction of it (negative: the link relieves the drive). Link k loads drive i "
      "only if k ≥ i (section 2).\n")
    w("| drive | peak | at t | " + " | ".join(f"link {b['link']}" for b in r["links"]) + " |\n|---|---|---|"
      + "---|" * len(r["links"]))
    for d in r["link_shares"]:
        w(f"| {d['drive']} | {d['peak']:.4g} {d['unit']} | {d['t_peak']:.3g} s | "
          + " | ".join(_pct(x) for x in d["at_peak"]) + " |")
    w(f"\n## {study.heading('ablations', 'Ablations')}\n")
    w("| curve | drive | set to zero | peak error | RMS error |\n|---|---|---|---|---|")
    for k, a in r["ablations"].items():
        w(f"| {a['label']} | {a['drive']} | {', '.join(a['zero'])} | {_pct(a['error_peak'])} | "
          f"{_pct(a['error_rms'])} |")
    w("\n## Zero patterns of the per-link coefficients (section 2)\n")
    zp = r["zero_patterns"]
    how = ("exact, from the symbolic coefficients" if zp["m"]["exact"]
           else f"sampled: an entry is zero when it vanishes at {zp['m']['samples']} random configurations")
    w(f"Entries of [m_kij], [s_kij], [k_kih] that vanish, by reason ({how}; `lelib coefficients` "
      "prints the patterns, lelib.patterns says why).\n")
    w("| kind | non-zero | by section 2 | by identities | by prismatic joints | by this arm |\n"
      "|---|---|---|---|---|---|")
    for kind in ("m", "s", "k"):
        c = zp[kind]["counts"]
        w(f"| {kind} | {c['nonzero']} | {c['index']} | {c['identity']} | {c['prismatic']} | {c['arm']} |")
    sb = r["surface"]
    js = sb["joints"]
    boxtxt = ", ".join(f"q{j} ∈ [{sb['box'][f'q{j}'][0]:.4g}, {sb['box'][f'q{j}'][1]:.4g}] {unit(j)}" for j in js)
    fixed = ", ".join(f"{k} = {v:.4g}" for k, v in sb["fixed"].items())
    w(f"\n## Critical points in the box {boxtxt}{study.heading('surfaces', '')}\n")
    if fixed:
        w(f"The other joints: {fixed}.\n")
    for nm, s in r["extrema"].items():
        crit = s["critical"]
        w(f"### {nm}\n")
        if s["constant"]:
            w(f"{nm} is constant over the box.\n")
            continue
        if s.get("independent"):
            w(f"{nm} does not depend on " + ", ".join(f"q{j}" for j in s["independent"]) + ".\n")
        free = set(s.get("independent") or ())           # critical along the whole line of these
        iso = [c for c in crit if c["kind"] != "degenerate"]
        deg = [c for c in crit if c["kind"] == "degenerate"]
        if iso:
            w("| class | " + " | ".join(f"q{j} [{unit(j)}]" for j in js)
              + " | value | Hessian eigenvalues |\n|---|" + "---|" * len(js) + "---|---|")
            for c in iso:
                w(f"| {c['kind']} | " + " | ".join("any" if j in free else f"{_z(c['q'][j - 1]):.6g}"
                                                    for j in js)
                  + f" | {_z(c['value']):.6g} | {', '.join(f'{_z(x):.4g}' for x in c['eigenvalues'])} |")
        if deg:
            vals = sorted({round(c['value'], 12) for c in deg})
            w(f"\n{len(deg)} degenerate critical points (a curve of critical points, not isolated "
              f"extrema; {nm} = {', '.join(f'{v:.4g}' for v in vals[:3])} there).")
        if not crit:
            w("No critical point inside the box: the extremes lie on its edge.")
        gmin, gmax = s["grid_min"], s["grid_max"]
        at = lambda q: "(" + ", ".join(f"{q[j - 1]:.4g}" for j in js) + ")"
        names = "(" + ", ".join(f"q{j}" for j in js) + ")"
        w(f"\nOn the box: smallest {gmin['value']:.6g} at {names} = {at(gmin['q'])}, "
          f"largest {gmax['value']:.6g} at {at(gmax['q'])}.\n")
    w("## Figures\n")
    for k, f in r["figures"].items():
        w(f"* {f['title']}: " + ", ".join(f"[{x}]({x})" for x in f["files"]))
    return "\n".join(L) + "\n"


# =======================================================================================
# command line
# =======================================================================================
def _cmd(args):
    from .cli import UsageError

    if args.params is not None and not os.path.exists(args.params):
        raise UsageError(_("--params: file {path} does not exist").format(path=repr(args.params)))
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise UsageError(_("--out: {path} is a file, not a directory").format(path=repr(args.out)))
    study = study_for(args.model)
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        raise UsageError(_("--out: cannot create the directory {path}: {error}").format(  # the system's words
            path=repr(args.out), error=e.strerror)) from None
    progress = (not args.quiet) and sys.stderr.isatty()
    r = reproduce(args.out, args.params, model=study, progress=progress)
    n = sum(len(f["files"]) for f in r["figures"].values()) + 2
    print(ngettext("lelib reproduce: wrote {n} file to {out} ({seconds} s)",
                   "lelib reproduce: wrote {n} files to {out} ({seconds} s)", n).format(
        n=n, out=args.out, seconds=r["seconds"]))
    return 0


def register(subparsers):
    """Add ``lelib reproduce`` to the command line (called by :mod:`lelib.cli`)."""
    p = subparsers.add_parser("reproduce", help=_("the paper's section 4 (Figs. 4–15) or a real arm's "
                                                  "analysis: figures and a report, headless"),
                              description=_("Compute section 4 of the paper for paper-3dof with documented "
                                            "default parameters (fig04…fig15), or the same analysis for "
                                            "the UR5 (--model ur5); write the figures (PNG, SVG), "
                                            "report.md and report.json."))
    p.add_argument("--model", default="paper-3dof", metavar="STUDY",
                   help=_("what to analyse: {studies}, or a model file of one of them (e.g. "
                          "examples/models/ur5.urdf); default paper-3dof").format(studies=", ".join(STUDIES)))
    p.add_argument("--out", default="lelib-reproduce", metavar="DIR", help=_("output directory"))
    p.add_argument("--params", default=None, metavar="FILE",
                   help=_("JSON/YAML overrides of the study's defaults (lelib.reproduce.STUDIES[...].defaults)"))
    p.add_argument("--quiet", action="store_true", help=_("no progress lines on stderr"))
    p.set_defaults(func=_cmd)
