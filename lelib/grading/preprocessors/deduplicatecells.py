"""DeduplicateCells — nbgrader's ``DeduplicateIds`` (the last copy of a duplicated cell keeps
its id) that removes the other copies' nbgrader metadata instead of leaving an empty one,
which nbgrader 0.9.6 then rejects as an "old metadata schema" and fails the whole submission."""
from __future__ import annotations

from nbgrader.preprocessors import DeduplicateIds

__all__ = ["DeduplicateCells"]


class DeduplicateCells(DeduplicateIds):
    """Duplicated grade ids: the last copy keeps the id, the others become plain cells."""

    def preprocess_cell(self, cell, resources, cell_index):
        cell, resources = super().preprocess_cell(cell, resources, cell_index)
        if "nbgrader" in cell.metadata and not cell.metadata["nbgrader"]:
            del cell.metadata["nbgrader"]
        return cell, resources
