"""The log of a submission that failed to grade, kept where the instructor can read it.

nbgrader's own message for a broken submission is often "Please see the above traceback" —
with the traceback in a worker's log that is gone when the run ends. ``lelib grade`` keeps
each failure's whole log in ``<course>/grading-logs/<assignment>/<student>.log`` and prints
its path and its telling last line.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass

from ..i18n import gettext as _

__all__ = ["KeptLog", "keep_log", "failure_log", "LOG_DIR"]

LOG_DIR = "grading-logs"
_EXC = re.compile(r"^\s*[A-Za-z_][\w.]*(Error|Exception|Exit|Interrupt)\b")
_NOISE = ("Please see the above traceback", "see the above traceback")


@dataclass(frozen=True)
class KeptLog:
    """Where a failure's log was written and its most telling line."""

    path: str
    last_line: str

    def __str__(self):
        return _("log: {path}: {line}").format(path=self.path, line=self.last_line)


def telling_line(text):
    """The last exception line of ``text`` (a traceback's verdict), else its last line that is
    not nbgrader's pointer to a traceback."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    for ln in reversed(lines):
        if _EXC.match(ln) and "NbGraderException" not in ln:
            return ln[:300]
    for ln in reversed(lines):
        if not any(n in ln for n in _NOISE):
            return ln[:300]
    return _("(the grader left no message)")


def failure_log(course_dir, assignment, student):
    """Path of the kept log of ``student``'s last failed attempt at ``assignment`` (may not exist)."""
    return os.path.join(course_dir, LOG_DIR, assignment, f"{student}.log")


def keep_log(course_dir, assignment, student, result=None, reason=""):
    """Write what the grader said about a failed submission; return a :class:`KeptLog`.

    ``result`` is a worker's result (``log`` and ``error`` texts) or None when the worker
    died or was killed; ``reason`` is the one-line reason already given.
    """
    parts = [f"lelib grade {assignment}: {student}: {reason}".rstrip(": ")]
    if result:
        for key in ("log", "error"):
            if result.get(key):
                parts += [f"----- nbgrader {key} -----", result[key].rstrip()]
    text = "\n".join(parts) + "\n"
    path = failure_log(course_dir, assignment, student)
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as e:                       # a full disk must not hide the failure itself
        return KeptLog(_("(not written: {error})").format(error=e.strerror), telling_line(text))
    return KeptLog(path, telling_line("\n".join(parts[1:]) or reason))
