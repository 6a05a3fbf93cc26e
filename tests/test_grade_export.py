"""The grade exports (lelib.grading.export) from a gradebook of two assignments: one file per
assignment and a cumulative one, each row with its status and the roster's lms_user_id; a run
on one assignment never drops another's rows; a failed submission is marked, not a silent 0;
grades*.csv is kept out of git."""
import csv
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from nbgrader.api import Gradebook

from lelib.grading import failures
from lelib.grading.export import GRADE_COLUMNS, export_grades

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True)
def _alembic_on_path(monkeypatch):            # nbgrader runs `alembic` to create a gradebook
    monkeypatch.setenv("PATH", os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])


def _gradebook(course):
    gb = Gradebook(f"sqlite:///{course}/gradebook.db")
    for a in ("ps1", "ps2"):
        gb.add_assignment(a)
        gb.update_or_create_notebook(a, a)
        gb.update_or_create_grade_cell("test_x", a, a, max_score=3.0, cell_type="code")
        gb.update_or_create_grade_cell("explain", a, a, max_score=2.0, cell_type="markdown")
    for s, lms in (("ada", "L-1"), ("bob", "L-2"), ("cy", "L-3")):
        gb.add_student(s, lms_user_id=lms, first_name=s.title())
    return gb


def _grade(gb, course, a, s, auto, manual=None):
    gb.add_submission(a, s)
    g = gb.find_grade("test_x", a, a, s)
    g.auto_score, g.needs_manual_grade = auto, False
    m = gb.find_grade("explain", a, a, s)
    m.manual_score, m.needs_manual_grade = manual, manual is None
    gb.db.commit()
    for d in ("submitted", "autograded"):
        os.makedirs(course / d / s / a, exist_ok=True)


def _rows(path):
    with open(path, newline="") as fh:
        r = csv.DictReader(fh)
        assert r.fieldnames == GRADE_COLUMNS
        return {(x["assignment"], x["student_id"]): x for x in r}


def test_one_file_per_assignment_a_cumulative_one_and_the_status(tmp_path):
    course = tmp_path
    with _gradebook(course) as gb:
        _grade(gb, course, "ps1", "ada", 3.0, 2.0)
        _grade(gb, course, "ps1", "bob", 1.0)
        export_grades(gb, str(course), "ps1")
        first = _rows(course / "grades.csv")

        _grade(gb, course, "ps2", "ada", 2.0, 1.0)
        os.makedirs(course / "submitted" / "cy" / "ps2")            # collected, grading failed
        time.sleep(0.01)
        failures.keep_log(str(course), "ps2", "cy", {"log": "boom\nValueError: bad"}, "it failed")
        paths = export_grades(gb, str(course), "ps2")

    assert [os.path.basename(p) for p in paths] == ["grades-ps2.csv", "grades.csv", "grades-cells.csv"]
    ps1 = _rows(course / "grades-ps1.csv")
    ps2 = _rows(course / "grades-ps2.csv")
    total = _rows(course / "grades.csv")
    view = lambda rows: {k: (r["status"], r["lms_user_id"], float(r["score"]), r["needs_manual_grade"])  # noqa: E731
                         for k, r in rows.items()}
    assert view(ps1) == {("ps1", "ada"): ("graded", "L-1", 5.0, "0"), ("ps1", "bob"): ("graded", "L-2", 1.0, "1"),
                         ("ps1", "cy"): ("missing", "L-3", 0.0, "0")}
    assert view(ps2) == {("ps2", "ada"): ("graded", "L-1", 3.0, "0"), ("ps2", "bob"): ("missing", "L-2", 0.0, "0"),
                         ("ps2", "cy"): ("failed", "L-3", 0.0, "0")}
    # the run on ps2 kept ps1's file and rows: the cumulative file holds both, ps1's unchanged
    assert total == {**ps1, **ps2}
    assert {k: v for k, v in total.items() if k[0] == "ps1"} == {k: v for k, v in first.items() if k[0] == "ps1"}
    assert float(ps1[("ps1", "ada")]["max_score"]) == 5.0
    with open(course / "grades-cells.csv", newline="") as fh:
        cells = list(csv.DictReader(fh))
    assert {(c["assignment"], c["student_id"], c["cell"], c["lms_user_id"]) for c in cells} >= {
        ("ps1", "ada", "explain", "L-1"), ("ps2", "cy", "test_x", "L-3")}


def test_a_failure_is_superseded_by_a_later_successful_grading(tmp_path):
    course = tmp_path
    with _gradebook(course) as gb:
        os.makedirs(course / "submitted" / "bob" / "ps1")
        failures.keep_log(str(course), "ps1", "bob", None, "exceeded the time limit")
        export_grades(gb, str(course), "ps1")
        assert _rows(course / "grades-ps1.csv")[("ps1", "bob")]["status"] == "failed"
        past = time.time() - 60
        os.utime(failures.failure_log(str(course), "ps1", "bob"), (past, past))
        _grade(gb, course, "ps1", "bob", 2.0, 2.0)                 # resubmitted, graded
        export_grades(gb, str(course), "ps1")
    assert _rows(course / "grades-ps1.csv")[("ps1", "bob")]["status"] == "graded"


def test_grade_exports_are_ignored_by_git():
    names = ["grades.csv", "grades-ps3-coefficients.csv", "grades-cells.csv", "assignments/grades.csv"]
    r = subprocess.run(["git", "check-ignore", "--no-index", *names], cwd=ROOT, capture_output=True, text=True)
    assert r.stdout.split() == names
