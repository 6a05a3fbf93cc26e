"""Speed of the analysis layer: coefficient surfaces (Figs. 12–15) and ``lelib reproduce``.

    python benchmarks/analysis.py [--repeat 5] [--resolution 200] [--skip-reproduce] [--json]

Targets: a 200 × 200 surface of any paper-3dof coefficient in under 0.5 s;
``lelib reproduce`` (the paper's arm and the UR5) in under 30 s each on a 2-core machine.  The surface is timed two ways on
the same grid: :func:`lelib.analysis.extrema.surface` (the trace of D-insertion products,
batched over all 40 000 configurations) and, as the reference measured in the same run,
:func:`lelib.coefficient` (lelib's batched dynamics path, all terms per link).  The
script prints figures and ratios; it asserts nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

SURFACE_TARGET = 0.5
REPRODUCE_TARGET = 30.0
NAMES = ("m311", "m11", "s31", "k12", "s331", "k312")


def _best(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), float(np.median(times))


def bench_surfaces(repeat=5, resolution=200):
    import lelib
    from lelib.analysis.extrema import surface

    arm = lelib.load_model("paper-3dof").numeric()
    box = [(-0.2, 0.2), (-np.pi / 2, 3 * np.pi / 2)]
    surface(arm, "m11", box, resolution=4)              # warm the model's numeric arrays
    X, Y, _ = surface(arm, "m11", box, resolution=resolution)
    Q = np.column_stack([np.zeros(X.size), X.ravel(), Y.ravel()])
    rows = []
    for nm in NAMES:
        best, med = _best(lambda: surface(arm, nm, box, resolution=resolution), repeat)
        ref_best, _ = _best(lambda: lelib.coefficient(arm, nm, Q), max(1, repeat // 2))
        rows.append(dict(case=f"surface {nm} {resolution}x{resolution}", best_s=best, median_s=med,
                         reference_s=ref_best, ratio=ref_best / best, target_s=SURFACE_TARGET,
                         ok=best < SURFACE_TARGET))
    return rows


def bench_reproduce(models=("paper-3dof", "ur5")):
    """``lelib reproduce --model M`` as a user runs it; the reference is the run's own in-process
    time (report.json's ``seconds``), so the ratio is the share that is not imports."""
    rows = []
    for model in models:
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            p = subprocess.run([sys.executable, "-m", "lelib", "reproduce", "--model", model, "--out", d,
                                "--quiet"], capture_output=True, text=True)
            wall = time.perf_counter() - t
            if p.returncode != 0:
                raise SystemExit(f"lelib reproduce --model {model} failed: {p.stderr.strip()}")
            inner = json.load(open(os.path.join(d, "report.json")))["seconds"]
        rows.append(dict(case=f"lelib reproduce --model {model} (subprocess)", best_s=wall, median_s=wall,
                         reference_s=inner, ratio=inner / wall, target_s=REPRODUCE_TARGET,
                         ok=wall < REPRODUCE_TARGET))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--resolution", type=int, default=200)
    ap.add_argument("--skip-reproduce", action="store_true")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON instead of a table")
    a = ap.parse_args(argv)
    rows = bench_surfaces(a.repeat, a.resolution)
    if not a.skip_reproduce:
        rows += bench_reproduce()
    if a.json:
        print(json.dumps(dict(cpus=os.cpu_count(), rows=rows), indent=2))
        return 0
    print(f"# analysis benchmarks ({os.cpu_count()} CPUs); reference: surfaces — lelib.coefficient "
          "on the same grid; reproduce — its own in-process time")
    print(f"{'case':<46} {'best [s]':>9} {'median':>8} {'ref [s]':>8} {'ref/best':>8} {'target':>7}  ok")
    for r in rows:
        print(f"{r['case']:<46} {r['best_s']:9.3f} {r['median_s']:8.3f} {r['reference_s']:8.3f} "
              f"{r['ratio']:8.2f} {r['target_s']:7.1f}  {'yes' if r['ok'] else 'NO'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
