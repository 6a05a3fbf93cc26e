"""lelib.grading.gradebook: a gradebook is nbgrader's own or it is refused; backups rotate."""
import os
import shutil
import sqlite3
import sys

import pytest

from lelib.grading.gradebook import GradebookTampered, backup_gradebook, check_gradebook, gradebook_problems


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """A gradebook made by nbgrader itself, with an assignment, a student and a grade cell."""
    from nbgrader.api import Gradebook
    path = tmp_path_factory.mktemp("gb") / "gradebook.db"
    old = os.environ["PATH"]
    os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + old   # nbgrader runs alembic
    try:
        with Gradebook(f"sqlite:///{path}") as gb:
            gb.add_assignment("ps1")
            gb.add_student("ada")
            gb.add_notebook("ps1", "ps1")
            gb.add_grade_cell("test_m111", "ps1", "ps1", max_score=1, cell_type="code")
    finally:
        os.environ["PATH"] = old
    return path


@pytest.fixture
def gradebook(pristine, tmp_path):
    path = tmp_path / "gradebook.db"
    shutil.copy(pristine, path)
    return str(path)


def _sql(path, *statements):
    con = sqlite3.connect(path)
    for s in statements:
        con.execute(s)
    con.commit()
    con.close()


def test_nbgraders_own_gradebook_passes(gradebook):
    assert gradebook_problems(gradebook) == []
    check_gradebook(gradebook)                   # does not raise


@pytest.mark.parametrize("ddl, problem", [
    ("CREATE TRIGGER full_marks AFTER UPDATE ON grade BEGIN UPDATE grade SET auto_score = 1; END",
     "trigger 'full_marks' is not part of nbgrader's gradebook"),
    ("CREATE VIEW v AS SELECT 1", "view 'v' is not part of nbgrader's gradebook"),
    ("CREATE TABLE loot (x)", "table 'loot' is not part of nbgrader's gradebook"),
    ("ALTER TABLE grade ADD COLUMN bonus REAL DEFAULT 100", "the columns of table 'grade' differ"),
    ("CREATE INDEX i ON grade (auto_score)", "index 'i' is not part of nbgrader's gradebook"),
])
def test_anything_nbgrader_does_not_create_is_refused(gradebook, ddl, problem):
    _sql(gradebook, ddl)
    assert any(problem in p for p in gradebook_problems(gradebook)), gradebook_problems(gradebook)
    with pytest.raises(GradebookTampered, match="Restore a backup from gradebook-backups/"):
        check_gradebook(gradebook)


def test_a_dropped_table_is_refused(gradebook):
    _sql(gradebook, "DROP TABLE comment")
    assert "table 'comment' of nbgrader's gradebook is missing" in gradebook_problems(gradebook)


def test_backup_is_a_consistent_copy_and_rotates(gradebook):
    copies = [backup_gradebook(gradebook, keep=3) for _ in range(5)]
    d = os.path.join(os.path.dirname(gradebook), "gradebook-backups")
    assert sorted(os.listdir(d)) == sorted(os.path.basename(c) for c in copies[-3:])
    con = sqlite3.connect(copies[-1])
    assert con.execute("SELECT id FROM student").fetchall() == [("ada",)]
    assert con.execute("SELECT b.name, g.max_score FROM grade_cells g JOIN base_cell b ON b.id = g.id"
                       ).fetchall() == [("test_m111", 1.0)]
    con.close()
    assert gradebook_problems(copies[-1]) == []
