"""The instructor's side of variants: the course secret, the plan in nbgrader_config.py,
``lelib variants`` (the class's arms, the release's table) and ``lelib solutions --student``."""
from __future__ import annotations

import json
import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from lelib.grading import solutions, variantplan
from lelib.teach.variants import CourseVariants, Variant, my_variant

ROOT = Path(__file__).resolve().parents[1]
CLASS = ["alice", "bob", "carol"]


@pytest.fixture
def course(tmp_path, monkeypatch):
    """A copy of the course directory with its own secret and a gradebook of three students."""
    from nbgrader.api import Gradebook
    c = tmp_path / "course"
    shutil.copytree(ROOT / "assignments", c, ignore=shutil.ignore_patterns("gradebook.db", "release",
                                                                         "submitted", "autograded"))
    secret = tmp_path / "secret"
    monkeypatch.setenv("LELIB_COURSE_SECRET_FILE", str(secret))
    monkeypatch.delenv("LELIB_VARIANTS", raising=False)
    # nbgrader creates a gradebook with alembic, from the environment's bin/
    monkeypatch.setenv("PATH", os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    variantplan.new_secret(secret)
    with Gradebook(f"sqlite:///{c / 'gradebook.db'}") as gb:
        for s in CLASS:
            gb.add_student(s)
    return c


def _lelib(*args, env=None, cwd=None):
    return subprocess.run([sys.executable, "-m", "lelib", *args], capture_output=True, text=True,
                          env=env or os.environ, cwd=cwd, timeout=600)


def test_the_secret_is_private_and_never_replaced(tmp_path):
    p = tmp_path / "dir" / "secret"
    variantplan.new_secret(p)
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o600 and len(variantplan.read_secret(p)) == 64
    with pytest.raises(FileExistsError, match="the class's arms depend on it"):
        variantplan.new_secret(p)
    os.chmod(p, 0o644)
    with pytest.raises(ValueError, match="can be read by others .* chmod 600"):
        variantplan.read_secret(p)
    with pytest.raises(FileNotFoundError, match="lelib variants --new-secret"):
        variantplan.read_secret(tmp_path / "none")


def test_the_plan_comes_from_the_course_config(course, monkeypatch):
    plan = variantplan.load_plan(course)
    assert plan.course == "lelib"
    assert [plan.enabled(a) for a in ("ps1-transforms", "ps2-pseudo-inertia", "ps3-coefficients",
                                      "ps4-drive-forces", "ps5-extrema")] == [True, True, True, False, False]
    assert all(plan.assessed(a) for a in ("ps1-transforms", "ps4-drive-forces"))
    assert plan.variant("ps3-coefficients", "alice") == CourseVariants(
        "lelib", variantplan.read_secret(os.environ["LELIB_COURSE_SECRET_FILE"]),
        {"ps3-coefficients": True}).variant("ps3-coefficients", "alice")
    # variants off: no secret is needed
    monkeypatch.setenv("LELIB_VARIANTS", "off")
    monkeypatch.setenv("LELIB_COURSE_SECRET_FILE", str(course / "no-such-secret"))
    off = variantplan.load_plan(course)
    assert off.variant("ps3-coefficients", "alice") == Variant.paper()


def test_lelib_variants_lists_the_class_and_writes_the_release_table(course):
    r = _lelib("variants", "ps3-coefficients", "--course-dir", str(course))
    assert r.returncode == 0, r.stderr
    plan = variantplan.load_plan(course)
    lines = r.stdout.splitlines()
    assert lines[0].startswith("# ps3-coefficients (lelib): variants on, family ps3-coefficients, assessed")
    for s, line in zip(CLASS, lines[1:]):
        v = plan.variant("ps3-coefficients", s)
        assert line.split()[:2] == [s, v.arm_id] and v.label() in line
    js = json.loads(_lelib("variants", "ps3-coefficients", "--course-dir", str(course), "--json").stdout)
    assert sorted(js) == CLASS and js["bob"]["arm_id"] == plan.variant("ps3-coefficients", "bob").arm_id
    # no release yet: one line, exit 2
    r = _lelib("variants", "ps3-coefficients", "--course-dir", str(course), "--write")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "generate_assignment" in r.stderr
    (course / "release" / "ps3-coefficients").mkdir(parents=True)
    r = _lelib("variants", "ps3-coefficients", "--course-dir", str(course), "--write")
    assert r.returncode == 0, r.stderr
    table = Path(r.stdout.strip())
    assert table == course / "release" / "ps3-coefficients" / "lelib-variants.json"
    for s in CLASS:
        assert my_variant("ps3-coefficients", table=table, student=s).arm_id == \
            plan.variant("ps3-coefficients", s).arm_id


def test_lelib_variants_without_a_secret_says_how_to_make_one(course, monkeypatch):
    env = dict(os.environ, LELIB_COURSE_SECRET_FILE=str(course / "missing"))
    r = _lelib("variants", "ps3-coefficients", "--course-dir", str(course), env=env)
    assert r.returncode == 2 and "lelib variants --new-secret" in r.stderr and r.stderr.count("\n") == 1
    r = _lelib("variants", "--new-secret", "--course-dir", str(course), env=env)
    assert r.returncode == 0 and os.path.isfile(course / "missing")


@pytest.mark.slow
def test_a_students_worked_solution_is_their_own_arm(course):
    from nbclient import NotebookClient
    r = _lelib("solutions", "--student", "carol", "--course-dir", str(course),
               "--assignment", "ps3-coefficients", "--assignment", "ps4-drive-forces")
    assert r.returncode == 0, r.stderr
    out = course / "student-solutions" / "carol"
    assert sorted(p.name for p in out.iterdir()) == ["ps3-coefficients.ipynb", "ps4-drive-forces.ipynb"]
    plan = variantplan.load_plan(course)
    v = plan.variant("ps3-coefficients", "carol")
    nb = nbformat.read(out / "ps3-coefficients.ipynb", as_version=4)
    text = nbformat.writes(nb)
    assert "carol" in nb.cells[0].source and v.arm_id in nb.cells[0].source
    assert "m1*R1**2" not in text and "submit_answer" not in text and "nbgrader" not in text
    env = dict(os.environ)
    env.pop("LELIB_GRADING", None)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(out)}}).execute()
    printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    for name in "m111 m211 m311 m222 m322 m323 m333 s221 s321 s323 s331 k211 k311 k312 QG3".split():
        assert re.search(rf"^{name} is right\b", printed, re.M), name
    # variants off (ps4): the paper's solution, the same for every student
    ps4 = nbformat.read(out / "ps4-drive-forces.ipynb", as_version=4)
    paper = nbformat.read(ROOT / "solutions" / "ps4-drive-forces.ipynb", as_version=4)
    assert [c.source for c in ps4.cells[1:] if "my_arm" not in c.source] == \
        [c.source for c in paper.cells[1:] if "my_arm" not in c.source]


@pytest.mark.slow
def test_generate_assignment_writes_the_release_table(course):
    nbgrader = os.path.join(os.path.dirname(sys.executable), "nbgrader")
    r = subprocess.run([nbgrader, "generate_assignment", "ps3-coefficients"], cwd=course,
                       capture_output=True, text=True, timeout=600, env=os.environ)
    assert r.returncode == 0, r.stderr[-2000:]
    release = course / "release" / "ps3-coefficients"
    assert (release / "ps3-coefficients.ipynb").is_file()
    table = release / "lelib-variants.json"
    plan = variantplan.load_plan(course)
    for s in CLASS:
        assert my_variant("ps3-coefficients", table=table, student=s).arm_id == \
            plan.variant("ps3-coefficients", s).arm_id
    # the released notebook shows each student their arm: its setup calls my_arm
    nb = nbformat.read(release / "ps3-coefficients.ipynb", as_version=4)
    assert 'arm = my_arm("ps3-coefficients")' in nb.cells[1].source
    # an assignment with variants off gets its table too (everyone the paper's arm, assessed)
    r = subprocess.run([nbgrader, "generate_assignment", "ps4-drive-forces"], cwd=course,
                       capture_output=True, text=True, timeout=600, env=os.environ)
    assert r.returncode == 0, r.stderr[-2000:]
    t = json.loads((course / "release" / "ps4-drive-forces" / "lelib-variants.json").read_text())
    assert t["variants"] is False and t["assessed"] is True and t["arms"] == {}


def test_lelib_grade_refuses_a_release_without_the_table_or_with_another(course, tmp_path):
    from nbgrader.api import Gradebook
    a = "ps3-coefficients"
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        gb.add_assignment(a)
    (course / "submitted" / "alice" / a).mkdir(parents=True)
    # the release handed out no table: its students saw no arm of their own
    (course / "release" / a).mkdir(parents=True)
    r = _lelib("grade", a, "--course-dir", str(course), "--workers", "1")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "lelib-variants.json is missing" in r.stderr and "generate_assignment" in r.stderr
    # a table made under another secret gives alice another arm than the grader will check
    other = CourseVariants("lelib", "another secret of the course 0123", {a: True})
    assert other.variant(a, "alice").arm_id != variantplan.load_plan(course).variant(a, "alice").arm_id
    from lelib.teach.variants import build_table
    build_table(other, a, CLASS).write(course / "release" / a)
    r = _lelib("grade", a, "--course-dir", str(course), "--workers", "1")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "gives alice another arm than the course secret" in r.stderr
    assert not (course / "autograded").exists()          # nothing was graded
