"""RestoreMetadata (lelib.grading.preprocessors): tampered nbgrader metadata costs only the
tampered cells; real ``nbgrader autograde`` with the course's nbgrader_config.py on a
temporary course, every submission with the reference answers and one tampering."""
import os
import re
import shutil
import subprocess
import sys

import nbformat
import pytest

pytestmark = pytest.mark.slow

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
A = "ps3-coefficients"


def _tamper(nb, case):
    cells = {c.metadata["nbgrader"]["grade_id"]: c for c in nb.cells}
    if case == "graded_answer":               # an answer cell claims 10 points of its own
        cells["answer_m111"].metadata["nbgrader"].update(grade=True, points=10)
    elif case == "added":                     # a grade cell the instructor never made
        extra = nbformat.v4.new_code_cell("print('free points')")
        extra.metadata["nbgrader"] = {"grade": True, "grade_id": "test_bonus", "locked": False, "points": 50,
                                      "schema_version": 3, "solution": False, "task": False}
        nb.cells.append(extra)
    elif case == "points":
        cells["test_m111"].metadata["nbgrader"]["points"] = 10
    elif case == "unlocked":                  # the hidden test replaced by a pass
        cells["test_m222"].metadata["nbgrader"]["locked"] = False
        cells["test_m222"].source = "pass"
    elif case == "renamed":
        cells["test_m211"].metadata["nbgrader"]["grade_id"] = "test_zzz"
    elif case == "ungraded":
        cells["test_m311"].metadata["nbgrader"]["grade"] = False
    elif case == "solution":                  # a test cell made editable
        cells["test_m322"].metadata["nbgrader"]["solution"] = True
        cells["test_m322"].source = "m322 = m3"
    return nb


CASES = {"graded_answer": (1, 0), "added": (0, 1), "points": (1, 0), "unlocked": (1, 0),
         "renamed": (0, 1), "ungraded": (1, 0), "solution": (1, 0)}   # (restored, ignored)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cell-guard")
    course = str(tmp / "course")
    os.makedirs(os.path.join(course, "source"))
    shutil.copytree(os.path.join(ROOT, "assignments", "source", A), os.path.join(course, "source", A))
    shutil.copy(os.path.join(ROOT, "assignments", "nbgrader_config.py"), course)
    home = str(tmp / "home")
    env = dict(os.environ, HOME=home, JUPYTER_RUNTIME_DIR=f"{home}/.runtime", IPYTHONDIR=f"{home}/.ipython",
               LELIB_EXCHANGE=str(tmp / "exchange"), PYTHONWARNINGS="ignore",
               PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    env.pop("LELIB_GRADING", None)
    nbg = os.path.join(os.path.dirname(sys.executable), "nbgrader")
    subprocess.run([nbg, "generate_assignment", A], cwd=course, env=env, check=True, capture_output=True)
    src = nbformat.read(os.path.join(course, "source", A, f"{A}.ipynb"), 4)
    sols = {c.metadata["nbgrader"]["grade_id"]: re.sub(r"### (BEGIN|END) SOLUTION\n?", "", c.source)
            for c in src.cells if c.metadata["nbgrader"]["grade_id"].startswith("answer_")}
    rel = nbformat.read(os.path.join(course, "release", A, f"{A}.ipynb"), 4)
    for case in CASES:
        nb = nbformat.from_dict(rel)
        for c in nb.cells:
            gid = c.metadata["nbgrader"]["grade_id"]
            if gid in sols:
                c.source = sols[gid]
        d = os.path.join(course, "submitted", case, A)
        os.makedirs(d)
        nbformat.write(_tamper(nb, case), os.path.join(d, f"{A}.ipynb"))
    r = subprocess.run([nbg, "autograde", A], cwd=course, env=env, capture_output=True, text=True)
    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{course}/gradebook.db") as gb:
        scores = {s.student.id: (s.score, s.max_score) for s in gb.find_assignment(A).submissions}
    return {"run": r, "scores": scores}


@pytest.mark.parametrize("case", sorted(CASES))
def test_tampered_metadata_costs_only_the_tampered_cell(graded, case):
    assert graded["scores"][case] == (15.0, 17.0), graded["run"].stderr[-3000:]


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_restored_or_ignored_cell_is_logged(graded, case):
    """Exactly the tampered cells are reported (a released test cell without its hidden
    tests is not tampering)."""
    log = graded["run"].stderr
    blocks = log.split("[AutogradeApp | INFO] Sanitizing ")
    mine = next(b for b in blocks if b.split("\n", 1)[0].count(f"/submitted/{case}/"))
    restored, ignored = CASES[case]
    assert mine.count("lelib-restored-cell") == restored, mine
    assert mine.count("lelib-ignored-cell") == ignored, mine
