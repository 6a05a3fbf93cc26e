"""The kernel manager of grading runs: every kernel in a sandbox of its own
(:mod:`lelib.grading.sandbox`), running :mod:`lelib.grading.kernel` (limits, warnings off),
forked from a warm zygote when ``LELIB_KERNEL_ZYGOTE`` names one (``lelib grade`` workers do).

Sandboxing follows ``LELIB_SANDBOX``: ``1`` — required (``lelib grade`` sets it; a kernel
that cannot be sandboxed is not started), ``0`` — off (``lelib grade --no-sandbox``), unset —
used when bubblewrap works here, otherwise the kernel runs unsandboxed with a warning in the
log (plain ``nbgrader autograde`` is never made worse than without lelib).  A sandboxed
kernel talks ZMQ over the ``ipc`` transport; its sockets' links live in a private directory
of this manager.
"""
from __future__ import annotations

import dataclasses
import json
import os
import shutil
import sys
import tempfile

from jupyter_client.kernelspec import KernelSpec
from jupyter_client.manager import AsyncKernelManager
from traitlets import Integer

from . import kernel, sandbox

__all__ = ["GradingKernelManager", "sandbox_mode"]

_WARNED = []


def sandbox_mode():
    """``"on"``, ``"off"`` or ``"required"`` from ``LELIB_SANDBOX`` (see the module)."""
    v = os.environ.get("LELIB_SANDBOX", "")
    return {"1": "required", "0": "off"}.get(v, "on" if not sandbox.unavailable_reason() else "off")


class GradingKernelManager(AsyncKernelManager):
    """Kernel manager whose kernels run :mod:`lelib.grading.kernel`, each in its own sandbox."""

    memory_limit_mb = Integer(4096, help="address-space limit of a grading kernel (MB)").tag(config=True)
    cpu_limit_s = Integer(900, help="CPU-time limit of a grading kernel (s)").tag(config=True)
    process_limit = Integer(128, help="processes and threads of a sandboxed kernel").tag(config=True)
    disk_limit_mb = Integer(512, help="writable space of a sandboxed kernel (MB)").tag(config=True)
    file_limit_mb = Integer(256, help="largest file a sandboxed kernel may write (MB)").tag(config=True)
    open_files_limit = Integer(1024, help="open files of each process of a sandboxed kernel").tag(config=True)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        mode = sandbox_mode()
        if mode == "required":
            sandbox.require()                          # raises saying what to fix (install bwrap, run as root)
        elif mode == "off" and "LELIB_SANDBOX" not in os.environ and not _WARNED:
            _WARNED.append(True)
            self.log.warning("grading kernels run WITHOUT a sandbox: %s", sandbox.unavailable_reason())
        self.sandboxed = mode != "off"
        self._ipc_dir = None
        if self.sandboxed:
            self.transport = "ipc"

    async def _async_pre_start_kernel(self, **kw):
        if self.sandboxed and self._ipc_dir is None:  # where the links to its sockets go
            # lelib grade gives a short directory it removes (AF_UNIX paths are short)
            base = os.environ.get("LELIB_IPC_DIR") or tempfile.gettempdir()
            if len(base) > 60:
                base = "/tmp"
            self._ipc_dir = tempfile.mkdtemp(prefix="lelib-k-", dir=base)
            self.ip = os.path.join(self._ipc_dir, "k")
        return await super()._async_pre_start_kernel(**kw)

    pre_start_kernel = _async_pre_start_kernel

    def limits(self):
        """The :class:`~lelib.grading.sandbox.Limits` of this manager's kernels."""
        return sandbox.Limits(memory_mb=self.memory_limit_mb, cpu_s=self.cpu_limit_s,
                              processes=self.process_limit, disk_mb=self.disk_limit_mb,
                              file_mb=self.file_limit_mb, open_files=self.open_files_limit)

    def _hidden(self):
        """Paths no kernel may see even where they lie inside a mounted directory."""
        cfg = self.config
        paths = [cfg.CourseDirectory.get("root"), cfg.Exchange.get("root"), os.path.expanduser("~"),
                 os.environ.get("LELIB_RUN_DIR")]
        return [p for p in paths if isinstance(p, str) and p and os.path.exists(p)]

    @property
    def kernel_spec(self):
        if self._kernel_spec is None:
            zygote = os.environ.get("LELIB_KERNEL_ZYGOTE", "")
            warm = bool(zygote) and os.path.exists(zygote)
            cold = [sys.executable, "-m", kernel.__name__, "-f", "{connection_file}"]
            if self.sandboxed:
                argv = [sys.executable, "-S", sandbox.LAUNCHER, "kernel", "-f", "{connection_file}",
                        "--limits", json.dumps(dataclasses.asdict(self.limits()))]
                for p in self._hidden():
                    argv += ["--hide", p]
                argv += (["--zygote", zygote] if warm else []) + ["--"] + cold
            elif warm:                                 # warm kernels, forked (lelib grade)
                argv = [sys.executable, "-S", kernel.PROXY, "-f", "{connection_file}"]
            else:
                argv = cold
            self._kernel_spec = KernelSpec(
                argv=argv,
                display_name="Python 3 (lelib grading)", language="python", interrupt_mode="signal",
                env={"PYTHONWARNINGS": "ignore", "LELIB_GRADING": "1",
                     "LELIB_KERNEL_MEMORY_MB": str(self.memory_limit_mb),
                     "LELIB_KERNEL_CPU_S": str(self.cpu_limit_s),
                     "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                     "MPLBACKEND": "Agg"})
        return self._kernel_spec

    async def _async_cleanup_resources(self, restart=False):
        await super()._async_cleanup_resources(restart=restart)
        if not restart and self._ipc_dir:             # a restart keeps the socket directory
            shutil.rmtree(self._ipc_dir, ignore_errors=True)
            self._ipc_dir = None

    cleanup_resources = _async_cleanup_resources
