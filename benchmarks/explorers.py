"""Response time of the course's explorers (lelib.teach.widgets).

    python benchmarks/explorers.py [--repeat 5] [--before REF [--rounds 3]] [--json]   # in the kernel
    python benchmarks/explorers.py --browser [--before REF] [--drags 12] [--json FILE]

Target: from slider release to the new picture in the browser ≤ 100 ms
median for every explorer.

``--browser`` measures what a student waits for: a real JupyterLab (tests/labserver.py) and
Debian's Chromium (Playwright).  For each explorer a notebook shows it; the mouse drags one of
its sliders and lets go, 4–60 px at a time back and forth around the start (the values a
student tries); the time runs from the ``mouseup`` event to the last frame the browser puts on
the screen for that change (a ``drawImage`` onto ipympl's canvas, or the ``load`` of the PNG
``<img>`` of an explorer that renders to an Image widget), both from the page's own clock.
``--before REF`` also measures the explorers of git revision REF (its ``lelib`` exported to a
temporary directory and put first on the kernel's ``sys.path``), case by case interleaved with
the current ones in the same run, so that load from other processes hits both alike.

Without ``--browser``: one callback in the kernel (a control's new value to the refreshed
figure), in CPU and wall time, with the kind of refresh (full draw, axes redrawn, blit).
``--before REF`` there runs REF's explorers and the current ones in child processes, in
turns (``--rounds``), and gives the median of each version's rounds.
Both modes print figures and ratios; they assert nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TARGET_MS = 100.0

#: (label, constructor call, the slider's label) — the same calls before and after
CASES = [
    ("PoseExplorer (paper-3dof, all readouts)",
     'PoseExplorer("paper-3dof", readout=("A", "M", "S", "K", "QG"), velocities=True)', "q3 [rad]"),
    ("PoseExplorer (puma560)", 'PoseExplorer("puma560", readout=("M",))', "q2 [rad]"),
    ("BodyExplorer (tube)", 'BodyExplorer("tube")', "l [m]"),
    ("CoefficientExplorer (m11 vs q3, m3)", 'CoefficientExplorer("paper-3dof", "m11", "q3", params=("m3",))',
     "m3 [kg]"),
    ("SurfaceExplorer (m11, critical points, m3)",
     'SurfaceExplorer("paper-3dof", "m11", "q2", "q3", params=("m3",))', "m3 [kg]"),
    ("TrajectoryExplorer (duration)", 'TrajectoryExplorer("paper-3dof")', "duration T [s]"),
    ("AblationExplorer (duration)", 'AblationExplorer("paper-3dof")', "duration T [s]"),
    ("AblationExplorer (m3)", 'AblationExplorer("paper-3dof")', "m3 [kg]"),
    ("DesignExplorer (duration)", 'DesignExplorer("paper-3dof")', "duration T [s]"),
]

#: drags (pixels) back and forth around the start
DRAGS = [24, -40, 30, -18, 44, -34, 12, -26, 38, -30, 20, -4, 50, -60, 16, -22]


# =======================================================================================
# in the kernel
# =======================================================================================
def run_kernel(repeat=5, cases=None):
    from lelib.teach import widgets as w
    rows = []
    for label, call, slider in _selected(cases):
        ex = eval(call, vars(w))
        ex.canvas.syncing_data_url = False        # as in the browser: only the changed pixels go
        s = next(c for c in _controls(ex) if getattr(c, "description", None) == slider)
        live = ex.live
        counts0 = (live.full_draws, live.partial_draws, live.blits)
        wall, cpu = [], []
        for k in range(repeat):
            v = s.value + (s.max - s.min) * 0.03 * (1 if k % 2 == 0 else -1) * (1 + k % 3)
            t, c = time.perf_counter(), time.process_time()
            s.value = min(max(v, s.min), s.max)     # the observer runs update(): the real callback
            wall.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
        kinds = [b - a for a, b in zip(counts0, (live.full_draws, live.partial_draws, live.blits))]
        rows.append(dict(case=label, wall_median_ms=1e3 * float(np.median(wall)),
                         cpu_median_ms=1e3 * float(np.median(cpu)), full=kinds[0], axes=kinds[1],
                         blits=kinds[2], status=ex.status.value, lelib=w.__file__))
    return rows


def _selected(cases):
    return [c for c in CASES if not cases or any(s in c[0] for s in cases)]


def _export(ref, tmp):
    """REF's ``lelib`` in a directory of its own (put first on a path, it is the one imported)."""
    old = Path(tmp) / "before"
    old.mkdir()
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "lelib"], check=True,
                          capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(old)], input=arch, check=True)
    return old


def run_kernel_before(before, repeat=5, cases=None, rounds=3):
    """The kernel callbacks of REF and of the current tree, each in a child process, in turns;
    per case the median over the rounds of each version's medians."""
    tmp = Path(tempfile.mkdtemp(prefix="lelib-bench-"))
    try:
        versions = [("before", _export(before, tmp)), ("after", ROOT)]
        got = {tag: [] for tag, _ in versions}
        for _ in range(rounds):
            for tag, root in versions:
                env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]))
                args = [sys.executable, str(Path(__file__).resolve()), "--repeat", str(repeat), "--json", "-"]
                for c in cases or ():
                    args += ["--case", c]
                out = subprocess.run(args, env=env, check=True, capture_output=True, text=True).stdout
                rows = json.loads(out)["rows"]
                assert all(r["lelib"].startswith(str(root)) for r in rows), (tag, rows[0]["lelib"])
                got[tag].append(rows)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    out = []
    for k, (label, *_) in enumerate(_selected(cases)):
        row = dict(case=label)
        for tag in got:
            runs = [rows[k] for rows in got[tag]]
            row[tag] = {m: float(np.median([r[m] for r in runs])) for m in ("wall_median_ms", "cpu_median_ms")}
            row[tag]["cpu_rounds_ms"] = [r["cpu_median_ms"] for r in runs]
        out.append(row)
    return out


def _controls(ex):
    out = list(getattr(ex, "sliders", []) if not isinstance(getattr(ex, "sliders", None), dict)
               else ex.sliders.values())
    for name in ("param_sliders",):
        out += list(getattr(ex, name, {}).values())
    out += [getattr(ex, k) for k in ("duration", "accel_fraction", "dx", "dz") if hasattr(ex, k)]
    return out


# =======================================================================================
# in the browser
# =======================================================================================
_INSTRUMENT = """
window.__frames = [];
window.__release = null;
const _draw = CanvasRenderingContext2D.prototype.drawImage;
CanvasRenderingContext2D.prototype.drawImage = function (...a) {
    const r = _draw.apply(this, a);
    const c = this.canvas;
    if (c && c.isConnected && c.closest && c.closest('.jupyter-matplotlib-canvas-div')) {
        window.__frames.push(performance.now());
    }
    return r;
};
document.addEventListener('load', e => {
    const t = e.target;
    if (t && t.tagName === 'IMG' && t.closest && t.closest('.jupyter-widgets')) {
        window.__frames.push(performance.now());
    }
}, true);
document.addEventListener('mouseup', () => { window.__release = performance.now(); }, true);
"""


def _notebook(lelib_dir, call):
    src = [f"import sys; sys.path.insert(0, {str(lelib_dir)!r})\n",
           "import lelib\n",
           f"assert lelib.__file__.startswith({str(lelib_dir)!r}), lelib.__file__\n",
           "from lelib.teach.widgets import *\n",
           f"ex = {call}\n",
           "ex"]
    return {"cells": [{"cell_type": "code", "execution_count": None, "id": "bench", "metadata": {},
                       "outputs": [], "source": src}],
            "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python",
                                        "name": "python3"}},
            "nbformat": 4, "nbformat_minor": 5}


def _handle(page, label):
    sl = page.locator(".jp-OutputArea-output .widget-slider", has=page.locator(
        f".widget-label:text-is('{label}')")).first
    sl.wait_for(state="visible", timeout=60_000)
    sl.scroll_into_view_if_needed()
    return sl.locator(".noUi-handle").first


def _drag_times(page, lab, label, drags):
    from labserver import _kernel_idle
    handle = _handle(page, label)
    page.wait_for_function("window.__frames.length > 0", timeout=60_000)
    time.sleep(1.0)
    out = []
    for dx in drags:
        box = handle.bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.evaluate("window.__frames = []; window.__release = null;")
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + dx, y, steps=4)
        page.mouse.up()
        # the last frame after the release, once the frames have stopped and the kernel idles
        end = time.monotonic() + 20
        last, seen = None, 0
        while time.monotonic() < end:
            time.sleep(0.15)
            n = page.evaluate("window.__frames.filter(t => t > window.__release).length")
            if n and n == seen and _kernel_idle(lab):
                last = page.evaluate("Math.max(...window.__frames) - window.__release")
                break
            seen = n
        out.append(last)                           # None: no new picture (the value did not change)
        time.sleep(0.3)
    return out


def run_browser(before=None, drags=12, cases=None):
    sys.path.insert(0, str(ROOT / "tests"))
    from labserver import CHROMIUM, CHROMIUM_ARGS, Lab, run_notebook
    from playwright.sync_api import sync_playwright

    tmp = Path(tempfile.mkdtemp(prefix="lelib-bench-"))
    versions = [("after", ROOT)]
    if before:
        versions.insert(0, ("before", _export(before, tmp)))
    root = tmp / "root"
    root.mkdir()
    selected = _selected(cases)
    rows = []
    lab = Lab(root, tmp)
    try:
        lab.wait_up()
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
            try:
                for k, (label, call, slider) in enumerate(selected):
                    row = dict(case=label)
                    for tag, lelib_dir in versions:
                        nb = f"case{k}-{tag}.ipynb"
                        (root / nb).write_text(json.dumps(_notebook(lelib_dir, call)))
                        page = browser.new_page(viewport={"width": 1500, "height": 1200})
                        page.add_init_script(_INSTRUMENT)
                        try:
                            run_notebook(page, lab, nb, workspace=f"bench{k}{tag}")
                            ms = [t for t in _drag_times(page, lab, slider, DRAGS[:drags]) if t is not None]
                        except Exception:
                            page.screenshot(path=str(Path(tempfile.gettempdir()) / f"bench-failed-{nb}.png"))
                            raise
                        finally:
                            page.close()
                            for kern in lab.api("/api/kernels"):
                                lab.api(f"/api/kernels/{kern['id']}", method="DELETE")
                        row[tag] = dict(n=len(ms), median_ms=float(np.median(ms)) if ms else None,
                                        p90_ms=float(np.percentile(ms, 90)) if ms else None, samples=ms)
                        print(f"  {label} [{tag}]: median {row[tag]['median_ms']} ms over {len(ms)}",
                              file=sys.stderr, flush=True)
                    rows.append(row)
            finally:
                browser.close()
    finally:
        lab.stop()
        shutil.rmtree(tmp, ignore_errors=True)
    return rows


def _load():
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--browser", action="store_true", help="slider release to picture in Chromium")
    ap.add_argument("--before", metavar="REF", help="also measure the explorers of git revision REF")
    ap.add_argument("--drags", type=int, default=12, help="slider drags per explorer (browser)")
    ap.add_argument("--case", action="append", help="only the cases whose label contains this")
    ap.add_argument("--repeat", type=int, default=5, help="callbacks per explorer (kernel)")
    ap.add_argument("--rounds", type=int, default=3, help="turns of before and after (kernel, --before)")
    ap.add_argument("--json", nargs="?", const="-", metavar="FILE", help="write JSON (stdout: -)")
    a = ap.parse_args(argv)
    load0 = _load()
    t0 = time.perf_counter()
    if a.browser:
        rows = run_browser(a.before, a.drags, a.case)
    elif a.before:
        rows = run_kernel_before(a.before, a.repeat, a.case, a.rounds)
    else:
        rows = run_kernel(a.repeat, a.case)
    meta = dict(mode="browser" if a.browser else "kernel", before=a.before, target_ms=TARGET_MS,
                cores=os.cpu_count(), load_start=load0, load_end=_load(),
                seconds=time.perf_counter() - t0)
    if a.json:
        text = json.dumps(dict(meta=meta, rows=rows), indent=1)
        if a.json == "-":
            print(text)
            return 0
        Path(a.json).write_text(text)
    print(f"explorers — {meta['mode']}, {meta['cores']} cores, load average {load0:.1f} → {meta['load_end']:.1f}")
    if a.browser:
        head = f"{'explorer (slider dragged)':46s}"
        tags = ["before", "after"] if a.before else ["after"]
        for t in tags:
            head += f" {t + ' median':>14} {t + ' p90':>11}"
        print(head + (f" {'÷':>6}" if a.before else "") + f"  ≤ {TARGET_MS:g} ms")
        for r in rows:
            line = f"{r['case']:46s}"
            for t in tags:
                m, p = r[t]["median_ms"], r[t]["p90_ms"]
                line += f" {m:14.0f} {p:11.0f}" if m is not None else f" {'—':>14} {'—':>11}"
            if a.before and r["before"]["median_ms"] and r["after"]["median_ms"]:
                line += f" {r['before']['median_ms'] / r['after']['median_ms']:6.1f}"
            m = r["after"]["median_ms"]
            print(line + f"  {'yes' if m is not None and m <= TARGET_MS else 'NO'}")
    elif a.before:
        print(f"{'explorer callback (cpu ms, median of rounds)':46s} {'before':>7} {'after':>7} {'÷':>5}"
              f"  (rounds: before | after)")
        for r in rows:
            b, f = r["before"]["cpu_median_ms"], r["after"]["cpu_median_ms"]
            rb = " ".join(f"{x:.0f}" for x in r["before"]["cpu_rounds_ms"])
            ra = " ".join(f"{x:.0f}" for x in r["after"]["cpu_rounds_ms"])
            print(f"{r['case']:46s} {b:7.1f} {f:7.1f} {b / f:5.1f}  ({rb} | {ra})")
    else:
        print(f"{'explorer callback':46s} {'wall':>7} {'cpu':>7}  full axes blits")
        for r in rows:
            print(f"{r['case']:46s} {r['wall_median_ms']:7.1f} {r['cpu_median_ms']:7.1f}  "
                  f"{r['full']:4d} {r['axes']:4d} {r['blits']:5d}  {r['status'][:60]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
