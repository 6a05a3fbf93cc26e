"""Grading-kernel start-up with and without the sandbox (lelib.grading.sandbox), same run.

    python benchmarks/sandbox.py [--repeats 7]

Times, from ``KernelManager.start_kernel`` to the reply of a first cell that imports
what a submission of the course imports (``import sympy, numpy, lelib.checker``):

* ``cold``          — ``python -m lelib.grading.kernel``, no sandbox (what plain
  ``nbgrader autograde`` starts);
* ``warm``          — forked from the preloaded zygote through ``lelib/grading/proxy.py``, no
  sandbox (``lelib grade`` before the sandbox);
* ``cold sandbox``  — the sandbox launcher, then ``python -m lelib.grading.kernel`` inside;
* ``warm sandbox``  — the sandbox launcher, the kernel forked from a preloaded zygote
  that enters the sandbox (``setns``) before it becomes the kernel;

plus the sandbox alone (bwrap's init and holder started and killed) and the launcher's
own start (``python -S sandbox.py`` up to its first line).  Every repeat runs all
variants one after the other (round-robin), so load from other processes hits them
alike; medians with the interquartile range.  Needs root and bubblewrap.
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from jupyter_client.kernelspec import KernelSpec
from jupyter_client.manager import KernelManager

from lelib.grading import kernel as gk
from lelib.grading import sandbox as sb

PY = sys.executable
FIRST_CELL = "import sympy, numpy, lelib.checker"


def _manager(argv, env, transport, runtime):
    spec = KernelSpec(argv=argv, display_name="bench", language="python", env=env)

    class Manager(KernelManager):
        @property
        def kernel_spec(self):
            return spec

    return Manager(transport=transport, connection_file=os.path.join(runtime, "kernel.json"))


def _time_kernel(argv, env, transport, work):
    runtime = tempfile.mkdtemp(prefix="bench-rt-")
    try:
        km = _manager(argv, env, transport, runtime)
        t0 = time.perf_counter()
        km.start_kernel(cwd=work)
        kc = km.client()
        kc.start_channels()
        kc.wait_for_ready(timeout=120)
        reply = kc.execute_interactive(FIRST_CELL, timeout=120, output_hook=lambda m: None)
        dt = time.perf_counter() - t0
        assert reply["content"]["status"] == "ok", reply["content"]
        kc.stop_channels()
        km.shutdown_kernel(now=True)
        return dt
    finally:
        shutil.rmtree(runtime, ignore_errors=True)


def _sandbox_alone():
    t0 = time.perf_counter()
    box = sb.start()
    box.kill()
    return time.perf_counter() - t0


def _launcher_start():
    t0 = time.perf_counter()
    subprocess.run([PY, "-S", sb.LAUNCHER], capture_output=True)      # usage and exit: the imports
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args(argv)
    reason = sb.unavailable_reason()
    if reason:
        print(f"benchmarks/sandbox.py: {reason}", file=sys.stderr)
        return 2
    tmp = tempfile.mkdtemp(prefix="lelib-bench-sandbox-")
    work = os.path.join(tmp, "work")
    os.makedirs(work)
    kernel = [PY, "-m", "lelib.grading.kernel", "-f", "{connection_file}"]
    launcher = [PY, "-S", sb.LAUNCHER, "kernel", "-f", "{connection_file}"]
    env = {"LELIB_GRADING": "1", "PYTHONWARNINGS": "ignore"}
    zyg, zpath = gk.start_zygote(tempfile.mkdtemp(prefix="zw-", dir=tmp))
    szyg, spath = gk.start_zygote(tempfile.mkdtemp(prefix="zs-", dir=tmp), env=sb.kernel_env({}))
    variants = {
        "cold": lambda: _time_kernel(kernel, env, "tcp", work),
        "warm": lambda: _time_kernel([PY, "-S", gk.PROXY, "-f", "{connection_file}"],
                                     dict(env, LELIB_KERNEL_ZYGOTE=zpath), "tcp", work),
        "cold sandbox": lambda: _time_kernel(launcher + ["--"] + kernel, env, "ipc", work),
        "warm sandbox": lambda: _time_kernel(launcher + ["--zygote", spath, "--"] + kernel, env, "ipc", work),
        "sandbox alone": _sandbox_alone,
        "launcher start": _launcher_start,
    }
    times = {k: [] for k in variants}
    try:
        for f in variants.values():                       # warm-up: page cache, pyc files
            f()
        for _ in range(args.repeats):
            for name, f in variants.items():
                times[name].append(f())
    finally:
        for p in (zyg, szyg):
            p.kill()
            p.wait()
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"# kernel start to the reply of '{FIRST_CELL}', {args.repeats} repeats, "
          f"{os.cpu_count()} CPU(s), load {os.getloadavg()[0]:.1f}")
    med = {}
    for name, ts in times.items():
        q = statistics.quantiles(ts, n=4) if len(ts) > 1 else [ts[0]] * 3
        med[name] = statistics.median(ts)
        print(f"{name:<15} median {med[name] * 1000:7.0f} ms   (q1 {q[0] * 1000:.0f}, q3 {q[2] * 1000:.0f})")
    print(f"warm sandbox / warm        : {med['warm sandbox'] / med['warm']:.2f}x")
    print(f"cold sandbox / warm sandbox: {med['cold sandbox'] / med['warm sandbox']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
