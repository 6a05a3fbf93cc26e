"""``lelib reproduce`` — the paper's section 4 end to end, headless.

    lelib reproduce [--out DIR] [--params FILE] [--quiet]

Computes the worked example of section 4 for ``paper-3dof`` and writes to DIR
(default ``lelib-reproduce``):

* ``fig04`` … ``fig15`` as PNG and SVG (:data:`lelib.paper.FIGURES`);
* ``report.json`` and ``report.md``: the parameters, the joint ranges, the peak drive
  forces, the share of each inertial effect per drive (whole motion and acceleration
  phase), the paper's ablations and the critical points of the coefficients of
  Figs. 12–15 with their class.

The paper prints no numbers, so the defaults (:data:`DEFAULTS`) are the documented choice of
:mod:`lelib.paper`: the arm's parameters, the line and the motion (Figs. 2–3), the
surfaces' box (Figs. 12–15).

``--params FILE`` (JSON or YAML) overrides any of these keys, e.g.
``{"parameters": {"m3": 5.0}, "duration": 1.0, "line": {"end": [0.3, 0.4, 0.7]}}``.

>>> sorted(DEFAULTS)[:4]
['accel_fraction', 'branch', 'dpi', 'duration']
"""
from __future__ import annotations

import copy
import json
import os
import sys
import time

import numpy as np

from . import paper

__all__ = ["DEFAULTS", "reproduce", "load_params", "register"]

#: the run's parameters: the paper's example (:mod:`lelib.paper`) and the output's form
DEFAULTS = {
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
    "extrema": {"grid": 61},
    "formats": ["png", "svg"],
    "dpi": 110,
}


# =======================================================================================
# parameters
# =======================================================================================
def _merge(base, over, path=""):
    out = copy.deepcopy(base)
    for k, v in over.items():
        where = f"{path}{k}"
        if k not in base:
            raise ValueError(f"params: unknown key {where!r}; allowed here: {', '.join(sorted(base))}")
        if isinstance(base[k], dict) and k != "parameters":
            if not isinstance(v, dict):
                raise ValueError(f"params: {where!r} must be a mapping like {json.dumps(base[k])}")
            out[k] = _merge(base[k], v, where + ".")
        else:
            out[k] = v
    return out


def load_params(path=None, overrides=None):
    """The run's parameters: :data:`DEFAULTS`, updated by a JSON/YAML file and ``overrides``."""
    p = copy.deepcopy(DEFAULTS)
    if path is not None:
        if not os.path.exists(path):
            raise ValueError(f"--params: file {str(path)!r} does not exist")
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        try:
            if str(path).endswith((".yaml", ".yml")):
                import yaml
                data = yaml.safe_load(text)
            else:
                data = json.loads(text)
        except Exception as e:  # the parser's own message, on one line
            raise ValueError(f"--params: cannot read {str(path)!r}: {str(e).splitlines()[0]}") from None
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ValueError(f"--params: {str(path)!r} must hold a mapping of parameter names to values")
        p = _merge(p, data)
    if overrides:
        p = _merge(p, overrides)
    if not isinstance(p["parameters"], dict):
        raise ValueError("params: 'parameters' must map model parameter names to numbers, e.g. {\"m3\": 5}")
    for key, lo in (("samples", 2), ("dpi", 1), ("surface.resolution", 2), ("extrema.grid", 3)):
        parent, _, leaf = key.rpartition(".")
        v = (p[parent] if parent else p)[leaf]
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ValueError(f"params: {key!r} must be an integer >= {lo}, got {v!r}")
    fm = p["formats"]
    if isinstance(fm, str) or not fm or any(f not in ("png", "svg", "pdf") for f in fm):
        raise ValueError(f"params: 'formats' must be a list from png, svg, pdf; got {fm!r}")
    return p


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
            print(f"[{self.k:2d}/{self.total}] {time.perf_counter() - self.t0:5.1f} s  {what}",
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


def reproduce(out="lelib-reproduce", params=None, *, progress=False):
    """Run section 4 and write the figures and reports to ``out``; returns the report dict.

    ``params``: a dict of overrides of :data:`DEFAULTS` or a path to a JSON/YAML file.
    ``progress``: print one line per step to stderr.
    """
    from . import __version__
    from .analysis.ablation import paper_ablations, influence, force_unit
    from .analysis.extrema import find_extrema
    from .models import load_model
    from .viz.plots import paper_figure, save_figure
    from .analysis.trajectory import line_trajectory

    t_start = time.perf_counter()
    P = load_params(params) if (params is None or isinstance(params, (str, os.PathLike))) \
        else load_params(None, params)
    os.makedirs(out, exist_ok=True)
    pr = _Progress(3 + len(paper.FIGURES) + 1, progress)

    sym = load_model(P["model"])
    model = sym.numeric(P["parameters"])
    values = {s.name: float(v) for s, v in sym.defaults.items()}
    values.update({k: float(v) for k, v in P["parameters"].items()})
    line = P["line"]
    tr = line_trajectory(model, line["start"], line["end"], P["duration"], profile=P["profile"],
                         accel_fraction=P["accel_fraction"], samples=P["samples"],
                         wrist=P["branch"]["wrist"], reach=P["branch"]["reach"])
    acc = tr.phase("acceleration")
    pr.step(f"trajectory: {len(tr)} samples, IK {tr.info['ik']}")

    infl_all = influence(model, tr)
    infl_acc = influence(model, acc)
    abl = paper_ablations(model, acc)
    pr.step("drive forces, influence, ablations")

    sf = P["surface"]
    box = [tuple(sf["q2"]), tuple(sf["q3"])]
    q_fixed = np.array([float(sf["q1"]), 0.0, 0.0])
    searches = {nm: find_extrema(model, nm, box, joints=(2, 3), q_fixed=q_fixed,
                                 grid=int(P["extrema"]["grid"])) for nm in paper.SURFACE_COEFFICIENTS}
    pr.step("critical points of " + ", ".join(paper.SURFACE_COEFFICIENTS))

    figures = {}
    for num, spec in paper.FIGURES.items():
        search = searches.get(spec.get("name")) if spec["kind"] == "surface" else None
        if spec["kind"] == "surface":
            from .viz.plots import surface_figure
            fig = surface_figure(model, spec["name"], box, q_fixed=q_fixed,
                                 resolution=int(sf["resolution"]), search=search, title=spec["title"])
        else:
            fig = paper_figure(num, model, tr)
        stem = os.path.join(out, f"fig{num:02d}")
        files = save_figure(fig, stem, tuple(P["formats"]), dpi=int(P["dpi"]))
        figures[f"fig{num:02d}"] = dict(title=spec["title"], files=[os.path.basename(f) for f in files])
        pr.step(f"fig{num:02d}: {spec['title']}")

    ks_peak = []
    from .analysis.ablation import drive_forces
    ks = drive_forces(model, tr)
    for i in range(model.n):
        k = int(np.argmax(np.abs(ks.QD[:, i])))
        ks_peak.append(dict(drive=i + 1, unit=force_unit(model, i + 1), peak=float(abs(ks.QD[k, i])),
                            value=float(ks.QD[k, i]), t=float(tr.t[k]),
                            peak_acceleration_phase=float(np.abs(ks.QD[tr.t <= acc.t[-1], i]).max())))
    report = dict(
        lelib_version=__version__, model=model.name, parameters=values,
        motion=dict(start=list(map(float, line["start"])), end=list(map(float, line["end"])),
                    duration=float(P["duration"]), profile=P["profile"],
                    accel_fraction=float(P["accel_fraction"]), samples=len(tr),
                    branch=P["branch"], point_on_link3=tr.info["point"], ik=tr.info["ik"],
                    acceleration_phase=list(tr.phases["acceleration"]),
                    peak_speed=float(np.linalg.norm(tr.pd, axis=1).max()),
                    peak_acceleration=float(np.linalg.norm(tr.pdd, axis=1).max())),
        joint_ranges={f"q{j + 1}": [float(tr.q[:, j].min()), float(tr.q[:, j].max())]
                      for j in range(model.n)},
        peak_drive_forces=ks_peak,
        influence=dict(whole_motion=infl_all, acceleration_phase=infl_acc),
        ablations={k: {kk: vv for kk, vv in v.items() if kk not in ("QD", "full")} for k, v in abl.items()},
        surface=dict(box={"q2": list(box[0]), "q3": list(box[1])}, q1=float(sf["q1"]),
                     resolution=int(sf["resolution"])),
        extrema={nm: s.to_dict() for nm, s in searches.items()},
        figures=figures,
    )
    report["seconds"] = round(time.perf_counter() - t_start, 2)
    report = _clean(report)
    with open(os.path.join(out, "report.json"), "w", encoding="utf-8") as fh:
        json.dump(report, fh, indent=2, ensure_ascii=False)
    with open(os.path.join(out, "report.md"), "w", encoding="utf-8") as fh:
        fh.write(_markdown(report))
    pr.step("report.json, report.md")
    return report


# =======================================================================================
# report.md
# =======================================================================================
def _z(x):
    """Rounding noise (|x| < 1e-12) shown as 0."""
    return round(float(x), 12) + 0.0


def _pct(x):
    return "—" if x is None else f"{100 * x:.1f} %"


def _markdown(r):
    L = []
    w = L.append
    w("# Section 4 of Krakhmalev (2012), reproduced by lelib\n")
    w(f"lelib {r['lelib_version']}, model `{r['model']}`; {r['seconds']} s. The paper prints no "
      "numbers: every value below follows from the parameters stated here (`lelib reproduce "
      "--params FILE` changes them).\n")
    w("## Parameters\n")
    w("| parameter | value |\n|---|---|")
    units = dict(m1="kg", m2="kg", m3="kg", R1="m", l1="m", l2="m", l3="m", a2="m", g="m/s²")
    for k, v in sorted(r["parameters"].items()):
        w(f"| {k} | {v:g} {units.get(k, '')} |")
    m = r["motion"]
    w("\n## Motion (Figs. 2–3)\n")
    w(f"The point mass m3 moves on a straight line from {m['start']} m to {m['end']} m in "
      f"{m['duration']:g} s: constant acceleration on [{m['acceleration_phase'][0]:g}, "
      f"{m['acceleration_phase'][1]:g}] s, then constant deceleration to rest (profile "
      f"`{m['profile']}`). Peak speed {m['peak_speed']:.3g} m/s, acceleration "
      f"{m['peak_acceleration']:.3g} m/s². Inverse kinematics: {m['ik']}, branch {m['branch']}; "
      f"{m['samples']} samples.\n")
    w("| joint | min | max |\n|---|---|---|")
    for k, (a, b) in r["joint_ranges"].items():
        w(f"| {k} | {a:.4g} | {b:.4g} |")
    w("\n## Peak drive forces\n")
    w("| drive | peak over the motion | at t | peak on the acceleration phase |\n|---|---|---|---|")
    for d in r["peak_drive_forces"]:
        w(f"| Q_D{d['drive']} | {d['value']:.4g} {d['unit']} | {d['t']:.3g} s | "
          f"{d['peak_acceleration_phase']:.4g} {d['unit']} |")
    for key, title in (("whole_motion", "whole motion"), ("acceleration_phase", "acceleration phase")):
        w(f"\n## Share of each effect per drive — {title}\n")
        w("Share of peaks: max|Q_c,i| / Σ_c max|Q_c,i| over the five terms of (7); "
          "neglect error: max|Q_c,i| / max|Q_D,i| (the error of dropping effect c).\n")
        w("| drive | tangential Q_M | centrifugal Q_S | Coriolis Q_K | gravity Q_G | "
          "neglect Q_M | neglect Q_S | neglect Q_K | neglect Q_G |\n|---|---|---|---|---|---|---|---|---|")
        for d in r["influence"][key]:
            s, e = d["share_peak"], d["neglect_error_peak"]
            w(f"| {d['drive']} | {_pct(s['QM'])} | {_pct(s['QS'])} | {_pct(s['QK'])} | {_pct(s['QG'])} | "
              f"{_pct(e['QM'])} | {_pct(e['QS'])} | {_pct(e['QK'])} | {_pct(e['QG'])} |")
    w("\n## The paper's ablations on the acceleration phase (Figs. 9–11)\n")
    w("| curve | drive | set to zero | peak error | RMS error |\n|---|---|---|---|---|")
    for k, a in r["ablations"].items():
        w(f"| {a['label']} | {a['drive']} | {', '.join(a['zero'])} | {_pct(a['error_peak'])} | "
          f"{_pct(a['error_rms'])} |")
    sb = r["surface"]["box"]
    w(f"\n## Critical points in the box q2 ∈ [{sb['q2'][0]:.4g}, {sb['q2'][1]:.4g}] m, "
      f"q3 ∈ [{sb['q3'][0]:.4g}, {sb['q3'][1]:.4g}] rad (Figs. 12–15)\n")
    for nm, s in r["extrema"].items():
        crit = s["critical"]
        w(f"### {nm}\n")
        if s["constant"]:
            w(f"{nm} is constant over the box.\n")
            continue
        if s.get("independent"):
            w(f"{nm} does not depend on " + ", ".join(f"q{j}" for j in s["independent"]) + ".\n")
        iso = [c for c in crit if c["kind"] != "degenerate"]
        deg = [c for c in crit if c["kind"] == "degenerate"]
        if iso:
            w("| class | q2 [m] | q3 [rad] | value | Hessian eigenvalues |\n|---|---|---|---|---|")
            for c in iso:
                w(f"| {c['kind']} | {_z(c['q'][1]):.6g} | {_z(c['q'][2]):.6g} | {_z(c['value']):.6g} | "
                  f"{', '.join(f'{_z(x):.4g}' for x in c['eigenvalues'])} |")
        if deg:
            vals = sorted({round(c['value'], 12) for c in deg})
            w(f"\n{len(deg)} degenerate critical points (a curve of critical points, not isolated "
              f"extrema; {nm} = {', '.join(f'{v:.4g}' for v in vals[:3])} there).")
        if not crit:
            w("No critical point inside the box: the extremes lie on its edge.")
        gmin, gmax = s["grid_min"], s["grid_max"]
        w(f"\nOn the box: smallest {gmin['value']:.6g} at (q2, q3) = ({gmin['q'][1]:.4g}, {gmin['q'][2]:.4g}), "
          f"largest {gmax['value']:.6g} at ({gmax['q'][1]:.4g}, {gmax['q'][2]:.4g}).\n")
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
        raise UsageError(f"--params: file {args.params!r} does not exist")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise UsageError(f"--out: {args.out!r} is a file, not a directory")
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out: cannot create the directory {args.out!r}: {e.strerror}") from None
    progress = (not args.quiet) and sys.stderr.isatty()
    r = reproduce(args.out, args.params, progress=progress)
    n = sum(len(f["files"]) for f in r["figures"].values()) + 2
    print(f"lelib reproduce: wrote {n} files to {args.out} ({r['seconds']} s)")
    return 0


def register(subparsers):
    """Add ``lelib reproduce`` to the command line (called by :mod:`lelib.cli`)."""
    p = subparsers.add_parser("reproduce", help="the paper's section 4: Figs. 4–15 and a report, headless",
                              description="Compute section 4 of the paper for paper-3dof with documented "
                                          "default parameters; write fig04…fig15 (PNG, SVG), report.md "
                                          "and report.json.")
    p.add_argument("--out", default="lelib-reproduce", metavar="DIR", help="output directory")
    p.add_argument("--params", default=None, metavar="FILE",
                   help="JSON/YAML overrides of the defaults (see lelib.reproduce.DEFAULTS)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=_cmd)
