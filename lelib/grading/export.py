"""Grade exports beside nbgrader's own."""
from __future__ import annotations

import csv

from nbgrader.api import MissingEntry
from nbgrader.plugins import ExportPlugin

__all__ = ["CellCsvExportPlugin"]


class CellCsvExportPlugin(ExportPlugin):
    """CSV with one row per student and graded cell: auto, manual and final score.

    ``nbgrader export --exporter=lelib.grading.export.CellCsvExportPlugin --to cells.csv``.
    Students without a submission get score 0 on every cell (``submitted`` = 0).
    """

    def export(self, gradebook):
        dest = self.to or "grades-cells.csv"
        keys = ["assignment", "student_id", "notebook", "cell", "submitted", "auto_score", "manual_score",
                "extra_credit", "score", "max_score", "needs_manual_grade"]
        with open(dest, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(keys)
            for assignment in gradebook.assignments:
                if self.assignment and assignment.name not in self.assignment:
                    continue
                for student in gradebook.students:
                    if self.student and student.id not in self.student:
                        continue
                    try:
                        sub = gradebook.find_submission(assignment.name, student.id)
                    except MissingEntry:
                        sub = None
                    for nb in assignment.notebooks:
                        if sub is None:
                            for gc in nb.grade_cells:
                                w.writerow([assignment.name, student.id, nb.name, gc.name, 0, "", "", "",
                                            0.0, gc.max_score, 0])
                            continue
                        snb = gradebook.find_submission_notebook(nb.name, assignment.name, student.id)
                        for g in sorted(snb.grades, key=lambda g: g.name):
                            w.writerow([assignment.name, student.id, nb.name, g.name, 1,
                                        "" if g.auto_score is None else g.auto_score,
                                        "" if g.manual_score is None else g.manual_score,
                                        "" if g.extra_credit is None else g.extra_credit,
                                        g.score, g.max_score, int(bool(g.needs_manual_grade))])
        self.log.info("Exported per-cell grades to %s", dest)
