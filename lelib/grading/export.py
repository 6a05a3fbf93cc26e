"""Grade exports for an LMS: one file per assignment, a cumulative one, and one row per cell.

``lelib grade`` writes, in the course directory, from the whole gradebook each time (so a run
on one assignment never drops another's rows):

* ``grades-<assignment>.csv`` — one row per student of the roster for that assignment;
* ``grades.csv`` — the same rows for every assignment of the gradebook (cumulative);
* ``grades-cells.csv`` — one row per student and graded cell (:class:`CellCsvExportPlugin`).

Each row says its ``status``: ``graded``; ``failed`` (the latest submission could not be
graded — the score is the earlier one, or 0 if there was none; the log is in
``grading-logs/``); ``ungraded`` (collected, not autograded yet); ``missing`` (nothing
submitted: score 0). ``lms_user_id`` is the roster's (``nbgrader db student import``), for the
LMS's import dialog; ``needs_manual_grade`` = 1 while a manually graded part is open.
"""
from __future__ import annotations

import csv
import os

from nbgrader.api import MissingEntry
from nbgrader.plugins import ExportPlugin

from .failures import failure_log

__all__ = ["CellCsvExportPlugin", "GradesCsvExportPlugin", "export_grades", "GRADE_COLUMNS", "status_of"]

#: the columns of grades.csv and grades-<assignment>.csv (nbgrader's CSV export's, plus
#: lms_user_id, status and needs_manual_grade)
GRADE_COLUMNS = ["assignment", "duedate", "timestamp", "student_id", "lms_user_id", "last_name", "first_name",
                 "email", "status", "raw_score", "late_submission_penalty", "score", "max_score",
                 "needs_manual_grade"]


def status_of(course_dir, assignment, student, graded_in_gradebook):
    """'graded', 'failed', 'ungraded' or 'missing' for one student's assignment, from the
    gradebook (``graded_in_gradebook``) and the course directory's folders and kept logs."""
    submitted = os.path.isdir(os.path.join(course_dir, "submitted", student, assignment))
    autograded = os.path.join(course_dir, "autograded", student, assignment)
    log = failure_log(course_dir, assignment, student)
    if os.path.exists(log):                  # a failure newer than the last successful grading
        graded_at = os.path.getmtime(autograded) if os.path.isdir(autograded) else 0.0
        if os.path.getmtime(log) > graded_at:
            return "failed"
    if graded_in_gradebook and os.path.isdir(autograded):
        return "graded"
    return "ungraded" if submitted else "missing"


def _rows(gradebook, course_dir, assignments=None):
    for a in gradebook.assignments:
        if assignments and a.name not in assignments:
            continue
        for st in gradebook.students:
            try:
                sub = gradebook.find_submission(a.name, st.id)
            except MissingEntry:
                sub = None
            row = {"assignment": a.name, "duedate": a.duedate or "", "student_id": st.id,
                   "lms_user_id": st.lms_user_id or "", "last_name": st.last_name or "",
                   "first_name": st.first_name or "", "email": st.email or "", "max_score": a.max_score,
                   "status": status_of(course_dir, a.name, st.id, sub is not None)}
            if sub is None:
                row.update(timestamp="", raw_score=0.0, late_submission_penalty=0.0, score=0.0,
                           needs_manual_grade=0)
            else:
                penalty = sub.late_submission_penalty or 0.0
                row.update(timestamp=sub.timestamp or "", raw_score=sub.score, late_submission_penalty=penalty,
                           score=max(0.0, sub.score - penalty), needs_manual_grade=int(bool(sub.needs_manual_grade)))
            yield row


def _write(path, rows):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, GRADE_COLUMNS)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)                    # a reader (or a full disk) never sees half a file


def export_grades(gradebook, course_dir, assignment):
    """Write ``grades-<assignment>.csv``, ``grades.csv`` and ``grades-cells.csv`` in
    ``course_dir``; return their paths."""
    per = os.path.join(course_dir, f"grades-{assignment}.csv")
    total = os.path.join(course_dir, "grades.csv")
    cells = os.path.join(course_dir, "grades-cells.csv")
    rows = list(_rows(gradebook, course_dir))          # one gradebook query per submission
    _write(per, [r for r in rows if r["assignment"] == assignment])
    _write(total, rows)
    CellCsvExportPlugin(to=cells).export(gradebook)
    return [per, total, cells]


class GradesCsvExportPlugin(ExportPlugin):
    """nbgrader export plugin writing :func:`export_grades`'s cumulative ``grades.csv`` layout.

    ``nbgrader export --exporter=lelib.grading.export.GradesCsvExportPlugin [--to FILE]
    [--assignment A]`` (run in the course directory).
    """

    def export(self, gradebook):
        coursedir = getattr(self.parent, "coursedir", None)
        course_dir = coursedir.root if coursedir is not None else os.getcwd()
        _write(self.to or "grades.csv", _rows(gradebook, course_dir, list(self.assignment) or None))


class CellCsvExportPlugin(ExportPlugin):
    """CSV with one row per student and graded cell: auto, manual and final score.

    ``nbgrader export --exporter=lelib.grading.export.CellCsvExportPlugin --to cells.csv``.
    Students without a submission get score 0 on every cell (``submitted`` = 0).
    """

    def export(self, gradebook):
        dest = self.to or "grades-cells.csv"
        keys = ["assignment", "student_id", "lms_user_id", "notebook", "cell", "submitted", "auto_score", "manual_score",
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
                    lms = student.lms_user_id or ""
                    for nb in assignment.notebooks:
                        if sub is None:
                            for gc in nb.grade_cells:
                                w.writerow([assignment.name, student.id, lms, nb.name, gc.name, 0, "", "", "",
                                            0.0, gc.max_score, 0])
                            continue
                        snb = gradebook.find_submission_notebook(nb.name, assignment.name, student.id)
                        for g in sorted(snb.grades, key=lambda g: g.name):
                            w.writerow([assignment.name, student.id, lms, nb.name, g.name, 1,
                                        "" if g.auto_score is None else g.auto_score,
                                        "" if g.manual_score is None else g.manual_score,
                                        "" if g.extra_credit is None else g.extra_credit,
                                        g.score, g.max_score, int(bool(g.needs_manual_grade))])
        self.log.info("Exported per-cell grades to %s", dest)
