"""The instructor's cells of an assignment, read from the gradebook before any student code
runs and kept in the grading process's memory.

:func:`instructor_cells` reads them; :func:`remember` stores them for a process (``lelib
grade``'s workers get them from the grader, which read them once); :func:`cells_of` is
what the preprocessors ask — RestoreMetadata at the start of autograde's sanitize stage
(before the notebook executes), VerifyAnswers after execution — so both see the same
sources and metadata, never anything a kernel could have written.
"""
from __future__ import annotations

__all__ = ["instructor_cells", "remember", "cells_of"]

_KNOWN = {}                          # (assignment, notebook) -> {grade_id: cell}


def instructor_cells(db_url, assignment):
    """``{notebook: {grade_id: cell}}`` of an assignment as nbgrader's gradebook holds it.

    Each cell is a dict with ``cell_type``, ``source``, ``checksum``, ``locked``,
    ``grade``, ``solution``, ``task`` and ``points`` (None unless graded or a task):
    JSON-able, so that it can travel to a grading worker.
    """
    from nbgrader.api import Gradebook
    out = {}
    with Gradebook(db_url) as gb:
        for nb in gb.find_assignment(assignment).notebooks:
            grade = {c.name: c.max_score for c in nb.grade_cells}
            task = {c.name: c.max_score for c in nb.task_cells}
            solution = {c.name for c in nb.solution_cells}
            out[nb.name] = {
                c.name: {"cell_type": c.cell_type, "source": c.source, "checksum": c.checksum,
                         "locked": bool(c.locked), "grade": c.name in grade, "solution": c.name in solution,
                         "task": c.name in task,
                         "points": float(grade.get(c.name, task.get(c.name))) if c.name in grade or c.name in task
                         else None}
                for c in nb.source_cells}
    return out


def remember(assignment, cells):
    """Keep ``cells`` (:func:`instructor_cells`' result) for this process."""
    for notebook, c in cells.items():
        _KNOWN[(assignment, notebook)] = c


def cells_of(resources):
    """The instructor's cells of the notebook nbgrader is processing (``resources``),
    read from its gradebook the first time and then kept."""
    key = (resources["nbgrader"]["assignment"], resources["nbgrader"]["notebook"])
    if key not in _KNOWN:
        remember(key[0], instructor_cells(resources["nbgrader"]["db_url"], key[0]))
    return _KNOWN.get(key, {})
