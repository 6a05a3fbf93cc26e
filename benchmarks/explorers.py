"""Response time of the course's explorers (lelib.teach.widgets): one callback, from a control's new
value to the new PNG in the Image widget.

    python benchmarks/explorers.py [--repeat 5] [--json]

Target (issue 4): every explorer responds in well under a second.  Each callback is split
into its parts, measured in the same run: ``compute`` (lelib's batched numeric path — the
reference), ``draw`` (matplotlib artists) and ``render`` (Agg + PNG encoding).  The script
prints figures and the ratio of the whole callback to its compute part; it asserts nothing.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

TARGET = 1.0


def _cases():
    from lelib.teach import widgets as w

    def nudge(slider):
        lo, hi = slider.min, slider.max
        return lambda k: setattr(slider, "value", lo + (0.3 + 0.4 * (k % 2)) * (hi - lo))

    pose = w.PoseExplorer("paper-3dof", readout=("A", "M", "S", "K", "QG"), velocities=True)
    yield "PoseExplorer (paper-3dof, all readouts)", pose, nudge(pose.sliders[2])
    puma = w.PoseExplorer("puma560", readout=("M",))
    yield "PoseExplorer (puma560)", puma, nudge(puma.sliders[1])
    body = w.BodyExplorer("tube")
    yield "BodyExplorer (tube)", body, nudge(body.sliders["l"])
    coef = w.CoefficientExplorer("paper-3dof", "m11", "q3", params=("m3",))
    yield "CoefficientExplorer (m11 vs q3)", coef, nudge(coef.param_sliders["m3"])
    surf = w.SurfaceExplorer("paper-3dof", "m11", "q2", "q3", params=("m3",))
    yield "SurfaceExplorer (m11, 61x61, critical points)", surf, nudge(surf.param_sliders["m3"])
    traj = w.TrajectoryExplorer("paper-3dof")
    yield "TrajectoryExplorer", traj, nudge(traj.duration)
    abl = w.AblationExplorer("paper-3dof")
    yield "AblationExplorer (duration)", abl, nudge(abl.duration)
    yield "AblationExplorer (m3)", abl, nudge(abl.param_sliders["m3"])
    des = w.DesignExplorer("paper-3dof")
    yield "DesignExplorer", des, nudge(des.duration)


def run(repeat=5):
    rows = []
    for label, ex, change in _cases():
        total, parts = [], {"compute": [], "draw": [], "render": []}
        for k in range(repeat):
            t = time.perf_counter()
            change(k)                              # the observer runs update(): the real callback
            total.append(time.perf_counter() - t)
            t0 = time.perf_counter(); ex._compute()
            t1 = time.perf_counter(); ex.fig.clear(); ex._draw()
            t2 = time.perf_counter(); ex._render()
            t3 = time.perf_counter()
            parts["compute"].append(t1 - t0); parts["draw"].append(t2 - t1); parts["render"].append(t3 - t2)
        best = {k: min(v) for k, v in parts.items()}
        rows.append(dict(case=label, callback_median_s=float(np.median(total)), callback_best_s=min(total),
                         **{f"{k}_s": v for k, v in best.items()},
                         ratio_to_compute=min(total) / max(best["compute"], 1e-9),
                         target_s=TARGET, ok=float(np.median(total)) < TARGET))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    a = ap.parse_args(argv)
    rows = run(a.repeat)
    if a.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'explorer callback':48s} {'median':>8} {'best':>8} {'compute':>8} {'draw':>8} {'render':>8}"
          f" {'÷compute':>9}  < {TARGET:g} s")
    for r in rows:
        print(f"{r['case']:48s} {r['callback_median_s']:8.3f} {r['callback_best_s']:8.3f} {r['compute_s']:8.3f}"
              f" {r['draw_s']:8.3f} {r['render_s']:8.3f} {r['ratio_to_compute']:9.1f}  {'yes' if r['ok'] else 'NO'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
