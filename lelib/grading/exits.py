"""``exit()`` in a graded notebook has one outcome: a ``SystemExit`` error in that cell.

In an IPython kernel ``raise SystemExit`` / ``sys.exit()`` already end only the cell (an error
in it), but ``exit()`` and ``quit()`` ask the *kernel* to stop once the cell is done — so the
kernel dies a moment later, while some later cell runs: which cell gets the "kernel died"
error, and which answers are lost, depends on timing. In a grading kernel
(:mod:`lelib.grading.kernel` runs :func:`install` at start-up, cold or warm)
``exit`` and ``quit`` raise ``SystemExit`` instead, like ``sys.exit()``: the cell that calls
them errs, the kernel lives, the next cells grade as usual.
"""
from __future__ import annotations

__all__ = ["install", "EXEC_LINE"]

#: the kernel start-up line (``--IPKernelApp.exec_lines``) that installs this module's exit
EXEC_LINE = f"import {__name__} as _lelib_exits; _lelib_exits.install(); del _lelib_exits"

_MESSAGE = "exit() ends nothing in a graded notebook; this cell stopped here, the next cells run"


def _exit(*args, **kwargs):
    raise SystemExit(_MESSAGE)


def install(shell=None):
    """Make ``exit`` and ``quit`` of the running IPython shell raise ``SystemExit``."""
    if shell is None:
        from IPython import get_ipython
        shell = get_ipython()
    if shell is None:
        return
    for name in ("exit", "quit"):
        shell.user_ns[name] = _exit
        shell.user_ns_hidden[name] = _exit          # not listed by %who, like IPython's own
