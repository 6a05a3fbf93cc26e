"""The instructor's round after grading, as run on one machine (assignments/README.md).

A temporary copy of the course with ps3, a filesystem exchange, three students: ``ex``
submits through the exchange, ``hand`` is copied into ``submitted/`` by hand (as from an LMS
download), ``absent`` is on the roster and submits nothing. Commands run in the course
directory with no ``--course-dir`` (the guide's ``cd assignments`` block).

* ``lelib release-feedback`` withholds everything while the written answer is ungraded;
* after manual grading it releases ``ex``'s feedback through the exchange, names where
  ``hand``'s is (no traceback), and ``ex`` fetches feedback carrying the manual grade;
* the feedback renders its LaTeX in a browser with no network (MathJax inlined);
* the exports: one file per assignment and a cumulative one, with status and lms_user_id;
* a missing exchange is one line and exit code 2;
* a student with the guide's ``~/.jupyter/nbgrader_config.py`` only fetches and submits, and a
  resubmission after a collect arrives with ``nbgrader collect --update`` (not without).
"""
import csv
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from test_grading_pipeline import A, _run, _solutions, _Students, _student_version

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = os.environ.get("LELIB_CHROMIUM", "/usr/bin/chromium")


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("release-feedback")
    course = tmp / "course"
    (course / "source").mkdir(parents=True)
    shutil.copy(ROOT / "assignments" / "nbgrader_config.py", course)
    shutil.copytree(ROOT / "assignments" / "source" / A, course / "source" / A)
    exchange = tmp / "exchange"
    exchange.mkdir()
    exchange.chmod(0o777)
    home = tmp / "instructor"
    env = dict(os.environ, HOME=str(home), JUPYTER_CONFIG_DIR=f"{home}/.jupyter",
               JUPYTER_DATA_DIR=f"{home}/.local/share/jupyter", JUPYTER_RUNTIME_DIR=f"{home}/.runtime",
               IPYTHONDIR=f"{home}/.ipython", LELIB_EXCHANGE=str(exchange), LELIB_CELL_TIMEOUT="20",
               PYTHONWARNINGS="ignore", PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    env.pop("LELIB_GRADING", None)
    nbg = [os.path.join(os.path.dirname(sys.executable), "nbgrader")]
    lelib = [sys.executable, "-m", "lelib"]
    _run(nbg + ["generate_assignment", A], env, course)
    _run(nbg + ["release_assignment", A], env, course)
    for s, lms in (("ex", "L-1"), ("hand", "L-2"), ("absent", "L-3")):
        _run(nbg + ["db", "student", "add", s, "--lms-user-id", lms], env, course)
    sols = _solutions(str(course))
    students = _Students(str(exchange), str(tmp / "homes"))

    def answered(path):
        nb = _student_version(nbformat.read(path, 4), {}, sols)
        for c in nb.cells:
            if c.metadata.get("nbgrader", {}).get("grade_id") == "explain_m211":
                c.source = "The bar is centred on q2: its first moment about its centre vanishes."
        nbformat.write(nb, path)

    answered(os.path.join(students.run("FetchAssignment", "ex"), f"{A}.ipynb"))
    students.run("Submit", "ex")
    _run(nbg + ["collect", A], env, course)
    hand = course / "submitted" / "hand" / A
    shutil.copytree(course / "release" / A, hand)                # no submission_secret.txt
    answered(str(hand / f"{A}.ipynb"))
    graded = _run(lelib + ["grade", A, "--workers", "2"], env, course, timeout=900)
    return dict(tmp=tmp, course=course, exchange=exchange, env=env, lelib=lelib, students=students,
                graded=graded)


def _rows(path):
    with open(path, newline="") as fh:
        return {r["student_id"]: r for r in csv.DictReader(fh)}


def test_grade_runs_in_the_course_directory_and_exports_status(course):
    assert "2 graded, 0 skipped, 0 failed" in course["graded"].stdout
    per = _rows(course["course"] / f"grades-{A}.csv")
    assert {s: (r["status"], r["lms_user_id"], float(r["score"])) for s, r in per.items()} == {
        "ex": ("graded", "L-1", 15.0), "hand": ("graded", "L-2", 15.0), "absent": ("missing", "L-3", 0.0)}
    assert per["ex"]["needs_manual_grade"] == "1"
    with open(course["course"] / "grades.csv", newline="") as fh:
        total = list(csv.DictReader(fh))
    assert sorted((r["assignment"], r["student_id"]) for r in total) == \
        sorted((a, s) for a in [A] for s in ("ex", "hand", "absent"))
    assert "lms_user_id" in _rows(course["course"] / "grades-cells.csv")["ex"]


def test_feedback_waits_for_manual_grading_then_reaches_everyone(course):
    c, env, lelib = course["course"], course["env"], course["lelib"]
    first = _run(lelib + ["release-feedback", A], env, c)
    assert re.search(r"^ex\s+withheld\s+manual grading open \(explain_m211\)", first.stdout, re.M)
    assert re.search(r"^hand\s+withheld", first.stdout, re.M)
    assert "0 released" in first.stdout
    assert not list((course["exchange"] / "lelib").glob("feedback/*.html"))

    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{c}/gradebook.db") as gb:           # what the formgrader does
        for s in ("ex", "hand"):
            g = gb.find_grade("explain_m211", A, A, s)
            g.manual_score, g.needs_manual_grade = 2.0, False
        gb.db.commit()
    second = _run(lelib + ["release-feedback", A], env, c)
    assert re.search(r"^ex\s+released\s*$", second.stdout, re.M), second.stdout
    assert re.search(rf"^hand\s+hand-out\s+submitted outside the exchange: hand out {re.escape(str(c))}/feedback/hand/{A}/",
                     second.stdout, re.M), second.stdout
    assert "Traceback" not in second.stdout + second.stderr
    assert "1 released, 1 to hand out, 0 withheld, 0 not graded, 0 failed" in second.stdout
    assert len(list((course["exchange"] / "lelib" / "feedback").glob("*.html"))) == 1

    course["students"].run("FetchFeedback", "ex")
    got = sorted((course["tmp"] / "homes" / "ex" / A / "feedback").glob(f"*/{A}.html"))
    assert len(got) == 1
    text = got[0].read_text(encoding="utf-8")
    assert f"{A} (Score: 17.0 / 17.0)" in text                        # the manual grade is in it
    assert 'id="lelib-mathjax"' in text and "cdnjs" not in text
    assert not re.search(r"<(script|link)[^>]+(src|href)=\"https?://", text)     # nothing from outside
    course["feedback"] = got[0]


@pytest.mark.browser
def test_feedback_renders_latex_with_no_network(course):
    from playwright.sync_api import sync_playwright
    path = course.get("feedback") or next((course["course"] / "feedback" / "ex" / A).glob("*.html"))
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox", "--disable-gpu"])
        try:
            ctx = b.new_context(offline=True)
            page = ctx.new_page()
            asked = []
            page.on("request", lambda r: asked.append(r.url))
            page.goto(path.as_uri())
            page.wait_for_selector("mjx-container", timeout=60_000)
            assert page.locator("mjx-container").count() > 20          # ps3's prose is full of LaTeX
            assert page.locator("mjx-merror").count() == 0
            assert [u for u in asked if not u.startswith(("file:", "data:"))] == []
            page.screenshot(path=str(course["tmp"] / "feedback.png"))
        finally:
            b.close()


def test_a_missing_exchange_is_one_clear_line(course, tmp_path):
    env = dict(course["env"], LELIB_EXCHANGE=str(tmp_path / "no-exchange"))
    r = subprocess.run(course["lelib"] + ["release-feedback", A], env=env, cwd=course["course"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert f"the nbgrader exchange {tmp_path / 'no-exchange'} does not exist: create it" in r.stderr


def _guide_student_config(exchange):
    """The instructor guide's ~/.jupyter/nbgrader_config.py for students, its path replaced."""
    text = (ROOT / "assignments" / "README.md").read_text(encoding="utf-8")
    block = re.search(r"Each\s+student's\s+`~/.jupyter/nbgrader_config.py`:\s*```python\n(.*?)```", text, re.S)
    assert block, "the guide lost its students' nbgrader_config.py snippet"
    code = "\n".join(ln.strip() for ln in block.group(1).splitlines())
    assert '"/data/exchange"' in code
    return code.replace('"/data/exchange"', repr(str(exchange)))


def test_the_guides_student_config_and_collect_update(course):
    """A student configured with the guide's snippet only (no LELIB_EXCHANGE, no --course)
    fetches and submits; a resubmission after a collect arrives with ``collect --update`` only."""
    import pwd
    import time
    me = pwd.getpwuid(os.getuid()).pw_name                # nbgrader submits as the OS account
    home = course["tmp"] / "homes" / "late"
    (home / ".jupyter").mkdir(parents=True)
    (home / ".jupyter" / "nbgrader_config.py").write_text(_guide_student_config(course["exchange"]))
    env = {k: v for k, v in course["env"].items()
           if not k.startswith(("JUPYTER_", "LELIB_", "IPYTHON"))}
    env.update(HOME=str(home))
    nbg = [os.path.join(os.path.dirname(sys.executable), "nbgrader")]
    _run(nbg + ["fetch_assignment", A], env, home)
    assert (home / A / f"{A}.ipynb").is_file()
    _run(nbg + ["submit", A], env, home)

    c, ienv = course["course"], course["env"]
    stamp = c / "submitted" / me / A / "timestamp.txt"
    _run(nbg + ["collect", A], ienv, c)
    first = stamp.read_text()
    time.sleep(1.1)                                       # a later timestamp
    _run(nbg + ["submit", A], env, home)                   # the student submits again
    _run(nbg + ["collect", A], ienv, c)
    assert stamp.read_text() == first                      # a plain collect keeps the first one
    _run(nbg + ["collect", "--update", A], ienv, c)
    assert stamp.read_text() != first                      # --update brings the resubmission
