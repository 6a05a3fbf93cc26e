"""The kernel manager of grading runs: kernels in :mod:`lelib.grading.kernel` (limits, warnings
off), forked from a warm zygote when ``LELIB_KERNEL_ZYGOTE`` names one (``lelib grade``
workers do)."""
from __future__ import annotations

import os
import sys

from jupyter_client.kernelspec import KernelSpec
from jupyter_client.manager import AsyncKernelManager
from traitlets import Integer

from . import kernel

__all__ = ["GradingKernelManager"]


class GradingKernelManager(AsyncKernelManager):
    """Kernel manager whose kernels run :mod:`lelib.grading.kernel` (limits, no warnings)."""

    memory_limit_mb = Integer(4096, help="address-space limit of a grading kernel (MB)").tag(config=True)
    cpu_limit_s = Integer(900, help="CPU-time limit of a grading kernel (s)").tag(config=True)

    @property
    def kernel_spec(self):
        if self._kernel_spec is None:
            zygote = os.environ.get("LELIB_KERNEL_ZYGOTE", "")
            if zygote and os.path.exists(zygote):      # warm kernels, forked (lelib grade)
                argv = [sys.executable, "-S", kernel.PROXY, "-f", "{connection_file}"]
            else:
                argv = [sys.executable, "-m", kernel.__name__, "-f", "{connection_file}"]
            self._kernel_spec = KernelSpec(
                argv=argv,
                display_name="Python 3 (lelib grading)", language="python", interrupt_mode="signal",
                env={"PYTHONWARNINGS": "ignore", "LELIB_GRADING": "1",
                     "LELIB_KERNEL_MEMORY_MB": str(self.memory_limit_mb),
                     "LELIB_KERNEL_CPU_S": str(self.cpu_limit_s),
                     "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                     "MPLBACKEND": "Agg"})
        return self._kernel_spec
