"""RestoreCells — nbgrader's ``OverwriteCells`` whose re-insertion of deleted test cells also
works when the cell before them was deleted too (nbgrader 0.9.6 fails the whole submission
with a ``KeyError`` there)."""
from __future__ import annotations

from nbgrader.preprocessors import OverwriteCells

__all__ = ["RestoreCells"]


class RestoreCells(OverwriteCells):
    """``OverwriteCells`` that puts a deleted grade cell back after the nearest earlier cell
    of the source that is still in the submission (or first, when none is), and copes
    with the cells ``DeduplicateIds`` stripped (nbgrader 0.9.6 raises ``KeyError`` on both)."""

    def add_missing_grade_cells(self, nb, resources):
        source_nb = self.gradebook.find_notebook(self.notebook_id, self.assignment_id)
        order = [c.name for c in source_nb.source_cells]
        source = {c.name: c for c in source_nb.source_cells}
        solutions = {c.name for c in source_nb.solution_cells}

        def present():
            ids = ((c.metadata.get("nbgrader") or {}).get("grade_id") for c in nb.cells)
            return {gid: i for i, gid in enumerate(ids) if gid}

        for gc in sorted(source_nb.grade_cells, key=lambda c: order.index(c.name) if c.name in order else 0):
            where = present()
            if gc.name in where or gc.name not in source:
                continue
            self.log.warning("Missing grade cell %s encountered, adding it back", gc.name)
            cell = self.missing_cell_transform(source[gc.name], gc.max_score,
                                               is_solution=gc.name in solutions)
            before = [where[n] for n in order[:order.index(gc.name)] if n in where]
            nb.cells.insert(max(before) + 1 if before else 0, cell)
        return nb, resources

    def add_missing_task_cells(self, nb, resources):
        # nbgrader's version fails on cells whose metadata DeduplicateIds emptied
        source_nb = self.gradebook.find_notebook(self.notebook_id, self.assignment_id)
        source = {c.name: c for c in source_nb.source_cells}
        have = {(c.metadata.get("nbgrader") or {}).get("grade_id") for c in nb.cells}
        for tc in source_nb.task_cells:
            if tc.name not in have and tc.name in source:
                nb.cells.append(self.missing_cell_transform(source[tc.name], tc.max_score, is_task=True))
        return nb, resources
