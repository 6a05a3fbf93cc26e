"""RestoreMetadata — a submission's nbgrader metadata made the instructor's, cell by cell.

A cell whose nbgrader metadata differs from the instructor's (an answer cell marked as
graded, changed points, a lock removed, a test cell made a solution or ungraded) gets the
instructor's metadata back — and its source, when the instructor's cell is locked; a cell
whose id the instructor never made (an added grade cell, a renamed test) loses its nbgrader
metadata and counts as a plain cell.  Only the tampered cells cost anything (nbgrader 0.9.6
fails the whole submission on several of these).  Each restored or ignored cell is logged
with the marker :data:`RESTORED` / :data:`IGNORED`, which ``lelib grade`` counts for its
summary.  Runs first in autograde's sanitize stage, so the instructor's cells are read
(:func:`lelib.grading.instructor.cells_of`) before the notebook executes.
"""
from __future__ import annotations

import nbformat
from nbformat.v4.nbbase import validate
from nbgrader import utils as nbutils
from nbgrader.preprocessors import ClearHiddenTests, NbGraderPreprocessor

from ..instructor import cells_of

__all__ = ["RestoreMetadata", "RESTORED", "IGNORED"]

RESTORED = "lelib-restored-cell"
IGNORED = "lelib-ignored-cell"


def _metadata(gid, ref):
    md = {"grade": ref["grade"], "grade_id": gid, "locked": ref["locked"], "schema_version": 3,
          "solution": ref["solution"], "task": ref["task"]}
    if ref["points"] is not None:
        md["points"] = ref["points"]
    return md


_KEYS = ("grade", "grade_id", "locked", "solution", "task", "points")


class RestoreMetadata(NbGraderPreprocessor):
    """The instructor's nbgrader metadata on every cell of a submission (see the module)."""

    def preprocess(self, nb, resources):
        cells = cells_of(resources)
        restored, ignored = [], []
        for cell in nb.cells:
            md = cell.metadata.get("nbgrader")
            if md is None:
                continue
            gid = md.get("grade_id") if isinstance(md, dict) else None
            ref = cells.get(gid) if isinstance(gid, str) else None
            if ref is None:
                del cell.metadata["nbgrader"]
                if isinstance(md, dict) and not md:
                    continue                    # an empty one: nothing was claimed
                ignored.append(gid if isinstance(gid, str) else "(no id)")
                self.log.warning("%s %s: not a cell of the instructor's notebook; graded as a plain cell",
                                 IGNORED, ignored[-1])
                continue
            want = _metadata(gid, ref)
            changed = [k for k in _KEYS if md.get(k) != want.get(k)]
            if set(md) - set(want) - {"checksum", "cell_type"}:
                changed.append("extra keys")
            if cell.cell_type != ref["cell_type"]:
                changed.append("cell type")
                _set_type(cell, ref["cell_type"])
            if ref["checksum"]:
                want["checksum"] = ref["checksum"]
            cell.metadata["nbgrader"] = want
            if nbutils.is_locked(cell) and cell.source != ref["source"]:
                if cell.source.strip() != _released(ref["source"], self.config).strip():
                    changed.append("source")     # not just the hidden tests taken out
                cell.source = ref["source"]
            if changed:
                restored.append(gid)
                self.log.warning("%s %s: the instructor's %s restored", RESTORED, gid, ", ".join(changed))
        resources["nbgrader"]["lelib_restored"] = restored
        resources["nbgrader"]["lelib_ignored"] = ignored
        return nb, resources


def _released(source, config):
    """The source as ``nbgrader generate_assignment`` released it (hidden tests removed)."""
    cell = nbformat.v4.new_code_cell(source)
    ClearHiddenTests(config=config)._remove_hidden_test_region(cell)
    return cell.source


def _set_type(cell, cell_type):
    cell.cell_type = cell_type
    if cell_type == "code":
        cell.outputs, cell.execution_count = [], None
    else:
        cell.pop("outputs", None)
        cell.pop("execution_count", None)
    if cell_type in ("code", "markdown"):
        validate(cell, f"{cell_type}_cell")
