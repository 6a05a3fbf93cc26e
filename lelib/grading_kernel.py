"""The kernel that runs a submission during autograding: an IPython kernel with limits.

``python -m lelib.grading_kernel -f CONNECTION_FILE`` starts an ordinary ipykernel
after

* capping its address space (``LELIB_KERNEL_MEMORY_MB``, default 4096): a memory hog
  gets ``MemoryError`` in its own cell instead of exhausting the machine;
* capping its CPU time (``LELIB_KERNEL_CPU_S``, default 900 s): a kernel that survives
  its grader still stops;
* disabling core dumps (a crash leaves no multi-GB file);
* tying its life to the grader: ``PR_SET_PDEATHSIG`` (Linux) and a watchdog thread
  end it when the process that launched it dies, so a killed grading worker never
  leaves a runaway kernel behind;
* silencing warnings (``PYTHONWARNINGS=ignore``): anything on stderr in a test cell
  would cost points in nbgrader's own scoring.

It is launched by :class:`lelib.nbgrader_plugins.GradingKernelManager`; it is not a
sandbox (the kernel still runs as the grading user — see assignments/README.md).
"""
from __future__ import annotations

import os
import sys
import threading
import time


def _env_int(name, default):
    try:
        return int(os.environ.get(name, default))
    except ValueError:
        return int(default)


def apply_limits(memory_mb=None, cpu_s=None):
    """Address-space and CPU-time limits for this process (POSIX; no-op elsewhere)."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX
        return
    memory_mb = _env_int("LELIB_KERNEL_MEMORY_MB", 4096) if memory_mb is None else memory_mb
    cpu_s = _env_int("LELIB_KERNEL_CPU_S", 900) if cpu_s is None else cpu_s
    if memory_mb > 0:
        limit = memory_mb * 2 ** 20
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        if hard != resource.RLIM_INFINITY:
            limit = min(limit, hard)
        resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    if cpu_s > 0:
        soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
        lim = cpu_s if hard == resource.RLIM_INFINITY else min(cpu_s, hard)
        resource.setrlimit(resource.RLIMIT_CPU, (lim, hard))
    try:
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    except (ValueError, OSError):  # pragma: no cover
        pass


def _die_with_parent():
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)      # PR_SET_PDEATHSIG
        except Exception:  # pragma: no cover - no libc / prctl
            pass
    if os.getppid() != parent:  # parent already gone between fork and prctl
        os._exit(1)

    getppid, sleep, exit_ = os.getppid, time.sleep, os._exit   # bound now: immune to patching

    def watch():
        while True:
            sleep(1.0)
            if getppid() != parent:
                exit_(1)

    threading.Thread(target=watch, name="lelib-parent-watchdog", daemon=True).start()


def main(argv=None):
    """Apply the limits, then run ipykernel with ``argv``."""
    argv = sys.argv[1:] if argv is None else argv
    os.environ.setdefault("PYTHONWARNINGS", "ignore")
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")                 # parallel graders share the cores
    os.environ.setdefault("MPLBACKEND", "Agg")
    import logging
    import warnings
    warnings.simplefilter("ignore")
    # ipykernel's "running over TCP without encryption" notice: the kernel talks only to
    # the local grader, and stderr noise is what this launcher exists to avoid
    logging.getLogger("IPKernelApp").addFilter(lambda r: "without encryption" not in r.getMessage())
    apply_limits()
    _die_with_parent()
    from ipykernel import kernelapp
    kernelapp.launch_new_instance(argv=argv)


if __name__ == "__main__":
    main()
