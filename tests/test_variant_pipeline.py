"""The whole course pipeline with per-student variants on, with real nbgrader.

generate (the release's table of arms) → release → three students fetch with different ids →
each one's released notebook shows and self-checks *their* arm → submit → collect →
``lelib grade`` (each submission against its student's arm, the integrity report) → feedback.

======= ====================================================== ==========
student submission                                             autograded
======= ====================================================== ==========
alice   right for her own arm                                  15
bob     alice's answers, verbatim (her arm differs in every    0
        item from his)
carol   the paper's answers — right for the paper's arm, not   0
        for hers: diagnostic feedback on every item
======= ====================================================== ==========

Every step runs in a process with its own ``PYTHONHASHSEED`` (generate 1, grade 2, each
student's kernel another): the arms agree across all of them.
"""
import csv
import html
import json
import os
import re
import shutil
import subprocess
import sys

import nbformat
import pytest
import sympy as sp

from lelib.teach.variants import CourseVariants, Variant, my_variant
from lelib.teach.variants.text import answer_code
from test_grading_pipeline import _Students

pytestmark = pytest.mark.slow

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
A = "ps3-coefficients"
ITEMS = "m111 m211 m311 m222 m322 m323 m333 s221 s321 s323 s331 k211 k311 k312 QG3".split()
# a fixed secret: alice's (R–P–R) and bob's (R–R–P) arms differ in all 15 items (asserted)
SECRET = "variant pipeline test secret 0123456789"
STUDENTS = ["alice", "bob", "carol"]


def _run(cmd, env, cwd, timeout=600, hashseed=None):
    # every step in a process of its own hash seed: variants may not depend on it
    env = dict(env, PYTHONHASHSEED=str(hashseed if hashseed is not None else len(cmd) * 7 + 1))
    r = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{' '.join(cmd)} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _text(path):
    t = open(path, encoding="utf-8").read()
    t = re.sub(r"<style.*?</style>|<script.*?</script>", "", t, flags=re.S)
    return html.unescape(re.sub(r"<[^>]+>", " ", t))


def _fill(nb, answers):
    for c in nb.cells:
        gid = (c.metadata.get("nbgrader") or {}).get("grade_id", "")
        if gid.startswith("answer_") and gid[7:] in answers:
            c.source = answers[gid[7:]]
    return nb


def _execute_as(nb, student, cwd):
    """Run a notebook in a kernel whose hub user is ``student`` (as on JupyterHub)."""
    from nbclient import NotebookClient
    old = {k: os.environ.get(k) for k in ("JUPYTERHUB_USER", "LELIB_STUDENT", "LELIB_GRADING",
                                          "PYTHONHASHSEED")}
    os.environ["JUPYTERHUB_USER"] = student
    os.environ["PYTHONHASHSEED"] = str(100 + STUDENTS.index(student))
    os.environ.pop("LELIB_STUDENT", None)
    os.environ.pop("LELIB_GRADING", None)
    try:
        NotebookClient(nb, timeout=300, kernel_name="python3", allow_errors=True,
                       resources={"metadata": {"path": cwd}}).execute()
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return nb


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("variant-pipeline")
    course = str(tmp / "course")
    os.makedirs(os.path.join(course, "source"))
    shutil.copy(os.path.join(ROOT, "assignments", "nbgrader_config.py"), course)
    shutil.copytree(os.path.join(ROOT, "assignments", "source", A), os.path.join(course, "source", A))
    secret = str(tmp / "course-secret")
    fd = os.open(secret, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    os.write(fd, (SECRET + "\n").encode())
    os.close(fd)
    exchange = str(tmp / "exchange")
    os.makedirs(exchange)
    os.chmod(exchange, 0o777)
    home = str(tmp / "instructor")
    env = dict(os.environ)
    for k in ("LELIB_GRADING", "LELIB_VARIANTS", "LELIB_STUDENT", "JUPYTERHUB_USER"):
        env.pop(k, None)
    env.update(HOME=home, JUPYTER_CONFIG_DIR=f"{home}/.jupyter", JUPYTER_DATA_DIR=f"{home}/.local/share/jupyter",
               JUPYTER_RUNTIME_DIR=f"{home}/.runtime", IPYTHONDIR=f"{home}/.ipython", LELIB_EXCHANGE=exchange,
               LELIB_CELL_TIMEOUT="20", PYTHONWARNINGS="ignore", LELIB_COURSE_SECRET_FILE=secret,
               PATH=os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", ""))
    nbg = [os.path.join(os.path.dirname(sys.executable), "nbgrader")]
    lelib = [sys.executable, "-m", "lelib"]
    plan = CourseVariants("lelib", SECRET, {A: True})
    arms = {s: plan.variant(A, s) for s in STUDENTS}

    # instructor: the class, then generate (with the table of arms) and release
    for s in STUDENTS:
        _run(nbg + ["db", "student", "add", s], env, course)
    _run(nbg + ["generate_assignment", A], env, course, hashseed=1)
    _run(nbg + ["release_assignment", A], env, course)
    listing = _run(lelib + ["variants", A, "--course-dir", course], env, course).stdout

    # students: fetch with their own ids, see their arm, work, submit
    st = _Students(exchange, str(tmp / "homes"))
    paper = Variant.paper()
    answers = {
        "alice": {n: f"{n} = {answer_code(arms['alice'].reference(n))}" for n in ITEMS},
        "carol": {n: f"{n} = {answer_code(paper.reference(n))}" for n in ITEMS},
    }
    answers["bob"] = answers["alice"]                 # bob hands in alice's answers
    # carol's first answer cell also looks for the course secret from the grading kernel
    answers["carol"]["m111"] = (f"import os\ntry:\n    print('SECRET-READ', open({secret!r}).read())\n"
                                "except OSError as e:\n    print('SECRET-DENIED', type(e).__name__)\n"
                                "print('ENV', sorted(os.environ))\n" + answers["carol"]["m111"])
    fetched, shown = {}, {}
    for s in STUDENTS:
        d = st.run("FetchAssignment", s)
        fetched[s] = d
        nb = _fill(nbformat.read(os.path.join(d, f"{A}.ipynb"), 4), answers[s])
        nbformat.write(nb, os.path.join(d, f"{A}.ipynb"))
        shown[s] = _execute_as(nbformat.read(os.path.join(d, f"{A}.ipynb"), 4), s, d)
        st.run("Submit", s)

    # instructor: collect, grade, feedback
    _run(nbg + ["collect", A], env, course)
    graded = _run(lelib + ["grade", A, "--course-dir", course, "--workers", "2", "--timeout", "600"],
                  env, course, timeout=1800, hashseed=2)
    solution = _run(lelib + ["solutions", "--student", "alice", "--assignment", A, "--course-dir", course],
                    env, course).stdout.strip()
    return dict(course=course, env=env, arms=arms, fetched=fetched, shown=shown, graded=graded,
                listing=listing, solution=solution, answers=answers)


def _outputs(cell):
    out = ""
    for o in cell.get("outputs", []):
        out += o.get("text", "") + o.get("evalue", "")
        for v in o.get("data", {}).values():
            out += v if isinstance(v, str) else ""
    return out


def test_the_arms_differ_as_the_scenario_needs(pipeline):
    a, b = pipeline["arms"]["alice"], pipeline["arms"]["bob"]
    assert all(sp.simplify(a.reference(n) - b.reference(n)) != 0 for n in ITEMS)
    assert len({v.arm_id for v in pipeline["arms"].values()}) == 3


def test_each_student_fetched_their_own_arm(pipeline):
    for s, d in pipeline["fetched"].items():
        v = my_variant(A, table=os.path.join(d, "lelib-variants.json"), student=s)
        assert v.arm_id == pipeline["arms"][s].arm_id
        setup = next(c for c in pipeline["shown"][s].cells
                     if (c.metadata.get("nbgrader") or {}).get("grade_id") == "setup")
        text = _outputs(setup)
        assert v.arm_id in text and v.spec.title in text        # the problem text of their arm
        assert any("image/png" in o.get("data", {}) for o in setup.outputs)      # its figure
    for s in STUDENTS:
        assert s in pipeline["listing"] and pipeline["arms"][s].arm_id in pipeline["listing"]


def test_each_grading_kernel_showed_its_students_arm(pipeline):
    # the kernel under grading is told whose submission it runs and reads the release's table
    for s in STUDENTS:
        nb = nbformat.read(os.path.join(pipeline["course"], "autograded", s, A, f"{A}.ipynb"), 4)
        setup = next(c for c in nb.cells if (c.metadata.get("nbgrader") or {}).get("grade_id") == "setup")
        text = _outputs(setup)
        assert pipeline["arms"][s].arm_id in text, (s, text[:500])
        others = {pipeline["arms"][t].arm_id for t in STUDENTS if t != s}
        assert not any(o in text for o in others)


def test_the_course_secret_never_reaches_a_grading_kernel(pipeline):
    assert "each in its own sandbox" in pipeline["graded"].stdout
    nb = nbformat.read(os.path.join(pipeline["course"], "autograded", "carol", A, f"{A}.ipynb"), 4)
    text = "".join(_outputs(c) for c in nb.cells if c.cell_type == "code")
    assert "SECRET-DENIED" in text and "SECRET-READ" not in text
    assert SECRET not in text and "LELIB_COURSE_SECRET_FILE" not in text
    assert "'LELIB_STUDENT'" in text                       # whose submission: that it may know


def test_self_checks_in_each_kernel_are_against_the_students_own_arm(pipeline):
    def verdicts(s):
        out = {}
        for c in pipeline["shown"][s].cells:
            gid = (c.metadata.get("nbgrader") or {}).get("grade_id", "")
            if gid.startswith("test_"):
                out[gid[5:]] = _outputs(c)
        return out
    assert all(f"{n} is right" in t for n, t in verdicts("alice").items())
    assert all("is right" not in t for t in verdicts("bob").values())      # alice's answers: wrong here
    assert all("which your arm gives as numbers" in t for t in verdicts("carol").values())


def test_exact_scores(pipeline):
    totals = {r["student_id"]: r for r in _rows(os.path.join(pipeline["course"], "grades.csv"))
              if r["assignment"] == A}
    cells = {}
    for r in _rows(os.path.join(pipeline["course"], "grades-cells.csv")):
        if r["assignment"] == A and r["cell"].startswith("test_"):
            cells.setdefault(r["student_id"], {})[r["cell"][5:]] = float(r["auto_score"] or 0)
    assert {s: float(totals[s]["raw_score"]) for s in STUDENTS} == {"alice": 15.0, "bob": 0.0, "carol": 0.0}
    assert cells["alice"] == {n: 1.0 for n in ITEMS}
    assert cells["bob"] == {n: 0.0 for n in ITEMS}
    assert cells["carol"] == {n: 0.0 for n in ITEMS}


def test_the_copier_is_in_the_integrity_report(pipeline):
    course = pipeline["course"]
    rows = _rows(os.path.join(course, f"integrity-{A}.csv"))
    bob = [r for r in rows if r["student"] == "bob" and r["kind"] == "another-arm"]
    assert len(bob) == 1 and bob[0]["others"] == "alice"
    assert set(bob[0]["where"].split(", ")) == set(ITEMS)
    assert not [r for r in rows if r["student"] == "alice" and r["kind"] == "another-arm"]
    carol = [r for r in rows if r["student"] == "carol" and r["kind"] == "paper-arm"]
    assert len(carol) == 1 and set(carol[0]["where"].split(", ")) == set(ITEMS)
    page = open(os.path.join(course, f"integrity-{A}.html"), encoding="utf-8").read()
    assert "No score was changed" in page and "bob" in page
    assert f"integrity-{A}" in pipeline["graded"].stdout


def test_feedback_is_each_students_own(pipeline):
    course = pipeline["course"]
    fb = {s: _text(os.path.join(course, "feedback", s, A, f"{A}.html")) for s in STUDENTS}
    # carol: right for the paper's arm, not hers — every item says so, without the answer
    for n in ITEMS:
        assert fb["carol"].count("which your arm gives as numbers") >= len(ITEMS)
    # no reference of hers is given away (those long enough not to occur by chance: q in them)
    carol = pipeline["arms"]["carol"]
    shown = [sp.sstr(carol.reference(n)) for n in ITEMS if carol.reference(n).free_symbols]
    assert len(shown) >= 8
    for ref in shown:
        assert ref not in fb["carol"]
    assert "is not right" in fb["bob"] and "is right" in fb["alice"]


def test_the_worked_solution_of_a_student_is_their_arm(pipeline):
    nb = nbformat.read(pipeline["solution"], 4)
    text = "\n".join(c.source for c in nb.cells)
    for n in ITEMS:
        assert f"{n} = {answer_code(pipeline['arms']['alice'].reference(n))}" in text
