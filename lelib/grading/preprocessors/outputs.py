"""Outputs the grader writes into a cell in place of the kernel's."""
from __future__ import annotations

import nbformat

__all__ = ["error_output", "RUNAWAY"]

#: errors of cells that ran away; they are not re-run after a restart
RUNAWAY = {"CellTimeoutError", "KeyboardInterrupt", "KernelDied", "NotRun"}


def error_output(ename, text):
    """An error output ``ename: text`` with no kernel traceback."""
    return nbformat.v4.new_output("error", ename=ename, evalue=text, traceback=[f"{ename}: {text}"])
