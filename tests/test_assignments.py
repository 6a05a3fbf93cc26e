"""The nbgrader course: source notebooks well formed, solutions fresh and right."""
import glob
import os
import re
import subprocess
import sys

import nbformat
import pytest

from lelib import exercises, solutions
from lelib.grading.preprocessors import submitted_names

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COURSE = os.path.join(ROOT, "assignments")
SOLUTIONS = os.path.join(ROOT, "solutions")
ASSIGNMENTS = ["ps1-transforms", "ps2-pseudo-inertia", "ps3-coefficients", "ps4-drive-forces",
               "ps5-extrema"]
#: both editions of every assignment: the English one and the Russian one (<a>-ru), one source
EDITIONS = sorted(ASSIGNMENTS + [f"{a}-ru" for a in ASSIGNMENTS])
PS3 = "m111 m211 m311 m222 m322 m323 m333 s221 s321 s323 s331 k211 k311 k312 QG3".split()


def _source(a):
    return nbformat.read(os.path.join(COURSE, "source", a, f"{a}.ipynb"), as_version=4)


def test_every_assignment_is_there():
    found = sorted(os.path.basename(d) for d in glob.glob(os.path.join(COURSE, "source", "*")))
    assert found == EDITIONS


@pytest.mark.parametrize("a", EDITIONS)
def test_source_notebook_metadata(a):
    from nbgrader.nbgraderformat import MetadataValidator
    nb = _source(a)
    nbformat.validate(nb)
    MetadataValidator().validate_nb(nb)                    # nbgrader's own schema check
    assert nb.metadata["kernelspec"]["name"] == "python3"
    ids = []
    for cell in nb.cells:
        m = cell.metadata["nbgrader"]
        assert set(m) >= {"grade", "grade_id", "locked", "solution", "task", "schema_version"}, cell.source[:60]
        assert m["schema_version"] == 3
        if m["grade"]:
            assert m["points"] > 0
        if m["locked"]:
            assert cell.metadata.get("editable") is False and cell.metadata.get("deletable") is False
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None
        ids.append(m["grade_id"])
    assert len(ids) == len(set(ids))


@pytest.mark.parametrize("a", EDITIONS)
def test_answers_and_tests_pair_up_and_are_graded_outside_the_kernel(a):
    nb = _source(a)
    gids = [c.metadata["nbgrader"]["grade_id"] for c in nb.cells]
    answers = [g[7:] for g in gids if g.startswith("answer_")]
    assert answers
    for cell in nb.cells:
        m = cell.metadata["nbgrader"]
        if m["grade_id"].startswith("answer_"):
            assert m["solution"] and not m["grade"] and not m["locked"]
            assert "### BEGIN SOLUTION" in cell.source and "### END SOLUTION" in cell.source
        if cell.cell_type == "code" and m["grade"] and not m["solution"]:
            # every autograded test hands its answers to the grader in a hidden region
            hidden = re.search(r"### BEGIN HIDDEN TESTS\n(.*)### END HIDDEN TESTS", cell.source, re.S)
            assert hidden, m["grade_id"]
            names = submitted_names(hidden.group(1))
            assert names == [m["grade_id"][5:]]
            assert f'assert_answer("{names[0]}", {names[0]})' in cell.source
            assert m["locked"] and m["points"] == 1
    for name in answers:
        assert f"test_{name}" in gids
        assert gids.index(f"test_{name}") == gids.index(f"answer_{name}") + 1
        ex = exercises.get(name)                           # lelib knows the reference
        assert ex.assignment == a.removesuffix("-ru")


def test_ps3_has_every_coefficient_as_its_own_item():
    nb = _source("ps3-coefficients")
    gids = [c.metadata["nbgrader"]["grade_id"] for c in nb.cells]
    assert [g[7:] for g in gids if g.startswith("answer_")] == PS3
    setup = nb.cells[gids.index("setup")]
    assert setup.metadata["nbgrader"]["locked"]
    for s in "q1 q2 q3 m1 m2 m3 R1 l1 l2 l3 a2 g".split():
        assert re.search(rf"\b{s}\b", setup.source)
    written = nb.cells[gids.index("explain_m211")]
    assert written.cell_type == "markdown" and written.metadata["nbgrader"]["points"] == 2


def test_solutions_are_fresh():
    assert solutions.stale(COURSE, SOLUTIONS) == [], "run 'lelib solutions'"


def test_solutions_check_fails_when_stale(tmp_path):
    import shutil
    course = tmp_path / "course"
    shutil.copytree(os.path.join(COURSE, "source"), course / "source")
    out = tmp_path / "sol"
    assert solutions.generate(str(course), str(out))
    assert solutions.stale(str(course), str(out)) == []
    p = course / "source" / "ps1-transforms" / "ps1-transforms.ipynb"
    nb = nbformat.read(str(p), 4)
    nb.cells[0].source += "\n\nEdited."
    nbformat.write(nb, str(p))
    assert solutions.stale(str(course), str(out)) == ["ps1-transforms"]
    r = subprocess.run([sys.executable, "-m", "lelib", "solutions", "--course-dir", str(course),
                        "--out", str(out), "--check"], capture_output=True, text=True)
    assert r.returncode == 1 and "stale: ps1-transforms" in r.stderr


@pytest.mark.parametrize("a", EDITIONS)
def test_solutions_are_clean(a):
    text = open(os.path.join(SOLUTIONS, f"{a}.ipynb")).read()
    for banned in ("nbgrader", "HIDDEN TESTS", "BEGIN SOLUTION", "submit_answer", '"outputs": [\n    {'):
        assert banned not in text
    nb = nbformat.reads(text, 4)
    assert all(c.outputs == [] for c in nb.cells if c.cell_type == "code")


@pytest.mark.slow
@pytest.mark.parametrize("a", EDITIONS)
def test_solutions_run_top_to_bottom_and_every_answer_is_right(a, monkeypatch):
    from nbclient import NotebookClient
    monkeypatch.delenv("LELIB_GRADING", raising=False)
    russian = a.endswith("-ru")
    monkeypatch.setenv("LELIB_LANG", "ru" if russian else "en")      # the kernel inherits it
    nb = nbformat.read(os.path.join(SOLUTIONS, f"{a}.ipynb"), 4)
    NotebookClient(nb, timeout=300, kernel_name="python3").execute()   # raises on any error
    printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    names = [c.metadata["nbgrader"]["grade_id"][7:] for c in _source(a).cells
             if c.metadata["nbgrader"]["grade_id"].startswith("answer_")]
    for name in names:
        right = " — верно" if russian else " is right"
        assert re.search(rf"^{re.escape(name)}{right}\b", printed, re.M), name
