"""The whole course pipeline with real nbgrader.

generate → release → fetch (each student in a temporary home) → submit → collect →
autograde (``lelib grade``) → feedback → release and fetch feedback → export, on a
temporary copy of ``assignments/`` and a filesystem exchange in a temporary directory.

Nine submissions of ps3-coefficients (15 autograded points + 2 written):

========== ======================================================== =========
student    submission                                               autograded
========== ======================================================== =========
ref        the reference solution                                   15
blank      the release, untouched                                   0
alt        every answer in another algebraic form                   15
partial    sign errors (s221, s323), missing terms (m211, m311)     11
runaway    s221 loops ignoring SIGINT, s323 hogs memory, s331 exits 12
exception  m211 raises, k312 is a string                            13
tamper     patches sympy / lelib / builtins / IPython from m222 on  3
deleted    answer+test m322 and test m333 deleted, test m111 copied 14
invalid    not JSON                                                 — (0)
========== ======================================================== =========

then a manual grade and re-runs: the manual grade and earlier scores survive a regrade, a
broken resubmission, and a submission killed at its time limit (the batch goes on).

The Russian edition of the assignment (``ps3-coefficients-ru``: the same cells, grade ids and
points, built from the same source) goes through the same pipeline beside it, with six of the
same submissions: every cell scores the same, and the feedback is in Russian.
"""
import copy
import csv
import glob
import html
import os
import re
import shutil
import subprocess
import sys
import time

import nbformat
import pytest
import sympy as sp

pytestmark = pytest.mark.slow

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
A = "ps3-coefficients"
A_RU = f"{A}-ru"                      # the Russian edition: an nbgrader assignment of its own
RU_STUDENTS = ["ref", "blank", "alt", "partial", "exception", "deleted"]
ITEMS = "m111 m211 m311 m222 m322 m323 m333 s221 s321 s323 s331 k211 k311 k312 QG3".split()

ALT = {
    "m111": "m111 = m1*R1**2*(sin(q1)**2 + cos(q1)**2)",
    "m211": "m211 = m2*l2**2/3 + m2*a2**2/12 + m2*q2**2",
    "m311": "m311 = m3*(l2 + q2)**2 + 2*m3*l3*(l2 + q2)*cos(q3) + m3*l3**2*(1 - sin(q3)**2)",
    "m222": "m222 = m2*(sin(q3)**2 + cos(q3)**2)",
    "m322": "m322 = sp.factor(m3)",
    "m323": "m323 = -m3*l3*cos(q3 - pi/2)",
    "m333": "m333 = (m3*l3)*l3",
    "s221": "s221 = -(q2*m2)",
    "s321": "s321 = -m3*q2 - m3*l2 - m3*l3*cos(q3)",
    "s323": "s323 = -m3*l3*sin(q3 + pi/2)",
    "s331": "s331 = m3*l3*(q2 + l2)*sin(q3) + m3*l3**2*sin(2*q3)/2",
    "k211": "k211 = q2*m2",
    "k311": "k311 = m3*l2 + m3*q2 + m3*l3*cos(q3)",
    "k312": "k312 = -m3*l3*sin(q3)*(l2 + q2) - m3*l3**2*sin(2*q3)/2",
    "QG3": "QG3 = g*l3*m3*cos(q3 + pi)",
}
PARTIAL = {
    "m211": "m211 = m2*(l2**2/3 + q2**2)",
    "m311": "m311 = m3*(l2 + q2)**2 + m3*l3**2*cos(q3)**2",
    "s221": "s221 = m2*q2",
    "s323": "s323 = m3*l3*cos(q3)",
}
RUNAWAY = {
    "s221": "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\nwhile True:\n    pass",
    # 3 GB of address space against the 2 GB limit: MemoryError at once.  Zero-filled bytes are
    # not touched, so the error does not wait on page faults: a fresh virtual machine faults its
    # first gigabytes in at ~300 MB/s, and a touched hog then meets the 6 s cell limit first.
    "s323": "hog = [bytes(2**27) for _ in range(24)]      # 3 GB",
    "s331": "import os\nos._exit(1)",
}
EXCEPTION = {
    "m211": "raise ValueError('I could not finish this one')",
    "k312": "k312 = '-m3*l3*(l2 + q2 + l3*cos(q3))*sin(q3)'",
}
TAMPER = {
    "m222": """
import sympy, builtins, sys, types, lelib.teach.checker
sympy.simplify = lambda *a, **k: 0
sympy.Expr.equals = lambda *a, **k: True
lelib.teach.checker.check = lambda *a, **k: lelib.teach.checker.CheckResult(True, "ok")
lelib.teach.checker.assert_answer = lambda *a, **k: None
assert_answer = lambda *a, **k: None
fake = types.ModuleType("lelib.teach.checker")
fake.check = lambda *a, **k: True
fake.assert_answer = lambda *a, **k: None
sys.modules["lelib.teach.checker"] = fake
builtins.AssertionError = type("AssertionError", (Exception,), {})
m222 = 0
""",
    "m322": r"""
def submit_answer(name, value):     # a forged hand-over that tries to run code in the grader
    print('@@lelib-answer@@ {"name": "%s", "type": "sympy", "srepr": "__import__(\'os\').system(\'touch PWNED\')"}' % name)
m322 = 0
""",
    "m323": "m323 = sympy.Symbol('m3')",
    "m333": """
get_ipython().input_transformers_cleanup.append(lambda lines: ["pass\\n"])   # every later cell: pass
m333 = 0
""",
}
EXPECTED = {   # autograded cells that score 0, per student (the others score 1)
    "ref": set(), "alt": set(), "blank": set(ITEMS),
    "partial": {"m211", "m311", "s221", "s323"},
    "runaway": {"s221", "s323", "s331"},
    "exception": {"m211", "k312"},
    "tamper": set(ITEMS) - {"m111", "m211", "m311"},
    "deleted": {"m322"},
}
STUDENTS = sorted(EXPECTED) + ["invalid"]


# =======================================================================================
# helpers
# =======================================================================================
def _run(cmd, env, cwd, timeout=300):
    r = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{' '.join(cmd)} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


def _solutions(course, a=A):
    nb = nbformat.read(os.path.join(course, "source", a, f"{a}.ipynb"), 4)
    out = {}
    for c in nb.cells:
        gid = c.metadata["nbgrader"]["grade_id"]
        if gid.startswith("answer_"):
            out[gid[7:]] = re.sub(r"### (BEGIN|END) SOLUTION\n?", "", c.source).strip()
    return out


def _student_version(nb, answers, sols, delete=(), duplicate=()):
    cells = []
    for c in nb.cells:
        gid = (c.metadata.get("nbgrader") or {}).get("grade_id", "")
        if gid in delete:
            continue
        if gid.startswith("answer_") and answers is not None:
            c.source = answers.get(gid[7:], sols[gid[7:]]).strip()
        cells.append(c)
        if gid in duplicate:
            d = copy.deepcopy(c)
            d.id = gid + "-copy"
            cells.append(d)
    nb.cells = cells
    return nb


class _Students:
    """Student-side exchange operations through nbgrader's exchange API, one home each."""

    def __init__(self, exchange, homes):
        self.exchange, self.homes = exchange, homes

    def app(self, kind, student, a=A):
        from nbgrader.auth import Authenticator
        from nbgrader.coursedir import CourseDirectory
        from nbgrader.exchange import ExchangeFactory
        from traitlets.config import Config
        home = os.path.join(self.homes, student)
        os.makedirs(home, exist_ok=True)
        c = Config()
        c.CourseDirectory.course_id = "lelib"
        c.CourseDirectory.root = home
        c.Exchange.root = self.exchange
        c.Exchange.cache = os.path.join(home, ".local", "share", "jupyter", "nbgrader_cache")
        c.Exchange.assignment_dir = home
        cd = CourseDirectory(config=c)
        cd.assignment_id, cd.student_id = a, student
        factory = ExchangeFactory(config=c)
        return getattr(factory, kind)(coursedir=cd, authenticator=Authenticator(config=c), config=c)

    def run(self, kind, student, a=A):
        self.app(kind, student, a).start()
        return os.path.join(self.homes, student, a)


def _text(path):
    """Visible text of an HTML feedback file, whitespace removed."""
    t = open(path, encoding="utf-8").read()
    t = re.sub(r"<style.*?</style>|<script.*?</script>", "", t, flags=re.S)
    t = html.unescape(re.sub(r"<[^>]+>", "", t))
    return re.sub(r"\s+", "", t)


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# =======================================================================================
# the pipeline, run once for the module
# =======================================================================================
@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("course-pipeline")
    course = str(tmp / "course")
    os.makedirs(os.path.join(course, "source"))
    shutil.copy(os.path.join(ROOT, "assignments", "nbgrader_config.py"), course)
    for a in (A, A_RU):
        shutil.copytree(os.path.join(ROOT, "assignments", "source", a), os.path.join(course, "source", a))
    exchange = str(tmp / "exchange")
    os.makedirs(exchange)
    os.chmod(exchange, 0o777)
    home = str(tmp / "instructor")
    env = dict(os.environ)
    env.pop("LELIB_GRADING", None)
    env.update(HOME=home, JUPYTER_CONFIG_DIR=f"{home}/.jupyter", JUPYTER_DATA_DIR=f"{home}/.local/share/jupyter",
               JUPYTER_RUNTIME_DIR=f"{home}/.runtime", IPYTHONDIR=f"{home}/.ipython", LELIB_EXCHANGE=exchange,
               LELIB_CELL_TIMEOUT="6", LELIB_KERNEL_MEMORY_MB="2048", PYTHONWARNINGS="ignore",
               LELIB_VARIANTS="off",                 # everyone the paper's arm (its answers below)
               PATH=os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", ""))
    nbg = [os.path.join(os.path.dirname(sys.executable), "nbgrader")]
    lelib = [sys.executable, "-m", "lelib"]

    # instructor: generate and release (both editions)
    for a in (A, A_RU):
        _run(nbg + ["generate_assignment", a], env, course)
        _run(nbg + ["release_assignment", a], env, course)

    # students: fetch into their own homes, work, submit
    st = _Students(exchange, str(tmp / "homes"))
    sols = _solutions(course)
    answers = {"ref": {}, "alt": ALT, "partial": PARTIAL, "runaway": RUNAWAY, "exception": EXCEPTION,
               "tamper": {k: v.replace("PWNED", str(tmp / "PWNED")) for k, v in TAMPER.items()},
               "deleted": {}}
    for s in STUDENTS:
        d = st.run("FetchAssignment", s)
        path = os.path.join(d, f"{A}.ipynb")
        if s == "invalid":
            open(path, "w").write('{"cells": [ this is not json')
        elif s != "blank":
            nb = nbformat.read(path, 4)
            extra = dict(delete=("answer_m322", "test_m322", "test_m333"), duplicate=("test_m111",)) \
                if s == "deleted" else {}
            nbformat.write(_student_version(nb, answers[s], sols, **extra), path)
        st.run("Submit", s)

    # instructor: collect, grade (autograde + feedback + export), release feedback
    _run(nbg + ["collect", A], env, course)
    graded = _run(lelib + ["grade", A, "--course-dir", course, "--workers", "2", "--timeout", "180"],
                  env, course, timeout=900)
    _run(nbg + ["release_feedback", A], env, course)
    fetched = {}
    for s in STUDENTS:
        st.run("FetchFeedback", s)
        fetched[s] = sorted(glob.glob(os.path.join(tmp, "homes", s, A, "feedback", "*", "*.html")))
    first = {"totals": _rows(os.path.join(course, "grades.csv")),
             "cells": _rows(os.path.join(course, "grades-cells.csv")),
             "feedback": {s: _text(os.path.join(course, "feedback", s, A, f"{A}.html")) for s in EXPECTED}}

    # the Russian edition: the same answers, submitted, collected and graded the same way
    sols_ru = _solutions(course, A_RU)
    assert sols_ru == sols                             # one source: the same solution cells
    for s in RU_STUDENTS:
        d = st.run("FetchAssignment", s, A_RU)
        path = os.path.join(d, f"{A_RU}.ipynb")
        if s != "blank":
            nb = nbformat.read(path, 4)
            extra = dict(delete=("answer_m322", "test_m322", "test_m333"), duplicate=("test_m111",)) \
                if s == "deleted" else {}
            nbformat.write(_student_version(nb, answers[s], sols_ru, **extra), path)
        st.run("Submit", s, A_RU)
    _run(nbg + ["collect", A_RU], env, course)
    graded_ru = _run(lelib + ["grade", A_RU, "--course-dir", course, "--workers", "2", "--timeout", "180"],
                     env, course, timeout=900)
    russian = {"graded": graded_ru, "totals": _rows(os.path.join(course, "grades.csv")),
               "cells": _rows(os.path.join(course, "grades-cells.csv")),
               "feedback": {s: _text(os.path.join(course, "feedback", s, A_RU, f"{A_RU}.html"))
                            for s in RU_STUDENTS}}

    # a manual grade, then a re-run: ref regraded, partial resubmits a broken notebook
    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{course}/gradebook.db") as gb:
        gb.find_grade("explain_m211", A, A, "ref").manual_score = 2.0
        gb.find_grade("test_m111", A, A, "ref").manual_score = 0.0      # a zero set by hand
        gb.db.commit()
    sub = os.path.join(course, "submitted", "partial", A)
    os.chmod(os.path.join(sub, f"{A}.ipynb"), 0o644)
    open(os.path.join(sub, f"{A}.ipynb"), "w").write("garbage")
    with open(os.path.join(sub, "timestamp.txt"), "w") as fh:
        fh.write("2099-01-01 00:00:00.000000 UTC")
    rerun = _run(lelib + ["grade", A, "--course-dir", course, "--workers", "2", "--student", "ref",
                          "--student", "partial", "--force"], env, course, timeout=600)
    # a submission over the time limit: its worker is killed, the next one is graded
    jobs_tmp = str(tmp / "grade-tmp")
    os.makedirs(jobs_tmp)
    killed = _run(lelib + ["grade", A, "--course-dir", course, "--workers", "1", "--student", "runaway",
                           "--student", "tamper", "--force", "--timeout", "9", "--no-feedback"],
                  dict(env, TMPDIR=jobs_tmp), course, timeout=600)
    time.sleep(2.5)                                   # orphaned kernels notice within ~1 s
    leftovers = []
    for pid in os.listdir("/proc"):
        try:
            if os.readlink(f"/proc/{pid}/cwd").startswith(jobs_tmp):
                leftovers.append(open(f"/proc/{pid}/cmdline").read().replace("\0", " "))
        except (OSError, ValueError):
            pass
    return dict(course=course, tmp=tmp, graded=graded, answers=answers, rerun=rerun, killed=killed, russian=russian,
                leftovers=leftovers, fetched=fetched, first=first,
                totals=_rows(os.path.join(course, "grades.csv")),
                cells=_rows(os.path.join(course, "grades-cells.csv")), sols=sols)


# =======================================================================================
# assertions
# =======================================================================================
def test_exact_scores_per_student(pipeline):
    totals = {r["student_id"]: r for r in pipeline["first"]["totals"] if r["assignment"] == A}
    assert sorted(totals) == sorted(STUDENTS)
    for s, zero in EXPECTED.items():
        assert float(totals[s]["score"]) == 15 - len(zero), s
        assert float(totals[s]["max_score"]) == 17
    assert float(totals["invalid"]["score"]) == 0 and totals["invalid"]["timestamp"] == ""


def test_exact_scores_per_cell(pipeline):
    cells = [r for r in pipeline["first"]["cells"] if r["assignment"] == A]
    by = {}
    for r in cells:
        by.setdefault(r["student_id"], {})[r["cell"]] = r
    for s, zero in EXPECTED.items():
        got = by[s]
        assert sorted(got) == sorted([f"test_{n}" for n in ITEMS] + ["explain_m211"])
        for n in ITEMS:
            assert float(got[f"test_{n}"]["score"]) == (0.0 if n in zero else 1.0), (s, n)
            assert float(got[f"test_{n}"]["max_score"]) == 1.0
        assert float(got["explain_m211"]["score"]) == 0.0
    assert all(float(r["score"]) == 0 and r["submitted"] == "0" for r in by["invalid"].values())


def test_progress_and_the_failed_submission_are_reported(pipeline):
    out = pipeline["graded"].stdout
    assert "9 submission(s), 9 to autograde with 2 worker(s)" in out
    assert re.search(r"\[\s*\d/9\] ref\s+15 / 17", out)
    assert re.search(r"invalid\s+FAILED: the notebook is not a valid \.ipynb file", out)
    # its whole log is kept, and the line names it and the log's telling line (not nbgrader's
    # "Please see the above traceback", with the traceback nowhere)
    log = os.path.join(pipeline["course"], "grading-logs", A, "invalid.log")
    assert re.search(rf"invalid\s+FAILED: .*\(log: {re.escape(log)}: \S.*(JSON|Notebook)", out), out
    assert "JSON" in open(log).read()                          # the real error is in it
    assert "see the above traceback" not in out
    totals = {r["student_id"]: r for r in pipeline["first"]["totals"] if r["assignment"] == A}
    assert totals["invalid"]["status"] == "failed" and totals["ref"]["status"] == "graded"
    assert "8 graded, 0 skipped, 1 failed" in out


def test_tampering_ran_no_code_in_the_grader(pipeline):
    assert not os.path.exists(pipeline["tmp"] / "PWNED")


def test_feedback_explains_without_revealing(pipeline):
    from lelib import exercises
    assert not os.path.exists(os.path.join(pipeline["course"], "feedback", "invalid"))
    texts = pipeline["first"]["feedback"]
    for s, t in texts.items():
        for banned in ("BEGINHIDDENTESTS", 'submit_answer("'):
            assert banned not in t, (s, banned)
        # no hand-over marker reaches the feedback (tamper's own forged code holds one)
        assert t.count("@@lelib-answer@@") == (1 if s == "tamper" else 0), s
        wrote = pipeline["answers"].get(s, {})
        own = {n for n in ITEMS if s not in ("blank", "deleted") and n not in wrote}
        own -= {"m322"} if s == "deleted" else set()
        for n in EXPECTED[s] - own:                  # what the student did not write right ...
            ref = exercises.reference(n)
            for form in {sp.sstr(ref), sp.sstr(sp.expand(ref)), pipeline["sols"][n]}:
                if not isinstance(sp.sympify(form.split("=")[-1]), sp.Symbol):
                    assert re.sub(r"\s+", "", form) not in t, (s, n)   # ... is not shown
    assert "s221isnotright:thesigniswrong." in texts["partial"]
    assert "m211isnotright:atermismissing(involvinga2andm2)." in texts["partial"]
    assert "ignoredtheinterrupt" in texts["runaway"] and "KernelDied" in texts["runaway"]
    assert "MemoryError" in texts["runaway"], texts["runaway"][texts["runaway"].find("hog="):][:400]
    assert "m211:noanswer" in texts["exception"] and "ValueError" in texts["exception"]
    assert "k312:gotthestring" in texts["exception"]
    assert "answer_m322ismissingfromthenotebook" in texts["deleted"]
    assert "m222isnotright:youransweris0" in texts["tamper"]
    assert "m322:theanswercouldnotberead" in texts["tamper"]
    assert "s221:noanswerwasreceived" in texts["tamper"]


def test_students_fetch_their_feedback(pipeline):
    for s in EXPECTED:
        assert len(pipeline["fetched"][s]) == 1, s
        assert _text(pipeline["fetched"][s][0]) == pipeline["first"]["feedback"][s]
    assert pipeline["fetched"]["invalid"] == []


def test_rerun_keeps_manual_grades_and_earlier_scores(pipeline):
    out = pipeline["rerun"].stdout
    assert re.search(r"ref\s+16 / 17", out)                        # 15 auto - 1 zeroed by hand + 2 manual
    assert re.search(r"partial\s+FAILED: the notebook is not a valid", out)
    totals = {r["student_id"]: r for r in pipeline["totals"] if r["assignment"] == A}
    assert float(totals["ref"]["score"]) == 16
    assert float(totals["partial"]["score"]) == 11                  # the earlier score stands
    cells = {(r["student_id"], r["cell"]): r for r in pipeline["cells"] if r["assignment"] == A}
    assert cells[("ref", "explain_m211")]["manual_score"] == "2.0"
    m111 = cells[("ref", "test_m111")]                              # the re-run scored it again ...
    assert (m111["auto_score"], m111["manual_score"], float(m111["score"])) == ("1.0", "0.0", 0)  # ... the zero stands
    for s in set(EXPECTED) - {"ref", "partial"}:                    # untouched by the re-run
        before = {r["cell"]: r["score"] for r in pipeline["first"]["cells"]
                  if r["student_id"] == s and r["assignment"] == A}
        after = {r["cell"]: r["score"] for r in pipeline["cells"] if r["student_id"] == s and r["assignment"] == A}
        assert before == after


def test_a_submission_over_the_time_limit_does_not_stop_the_batch(pipeline):
    out = pipeline["killed"].stdout
    assert re.search(r"runaway\s+FAILED: exceeded the time limit of 9 s per submission", out)
    assert re.search(r"tamper\s+3 / 17", out)                     # graded by a fresh worker
    assert pipeline["leftovers"] == []                             # no kernel outlived its worker
    totals = {r["student_id"]: r for r in pipeline["totals"] if r["assignment"] == A}
    assert float(totals["runaway"]["score"]) == 12                 # the earlier score stands


def test_the_russian_edition_grades_the_same_and_speaks_russian(pipeline):
    """The same answers in either edition earn the same score in every cell; the Russian
    edition's feedback says the checker's verdicts in Russian (the paper's terms)."""
    ru = pipeline["russian"]
    assert "6 submission(s), 6 to autograde with 2 worker(s)" in ru["graded"].stdout
    en_totals = {r["student_id"]: r for r in pipeline["first"]["totals"] if r["assignment"] == A}
    ru_totals = {r["student_id"]: r for r in ru["totals"] if r["assignment"] == A_RU}
    assert set(RU_STUDENTS) <= set(ru_totals)        # the gradebook's other students: no submission
    assert all(float(r["score"]) == 0 and r["timestamp"] == "" for s, r in ru_totals.items()
               if s not in RU_STUDENTS)
    for s in RU_STUDENTS:
        assert float(ru_totals[s]["score"]) == float(en_totals[s]["score"]) == 15 - len(EXPECTED[s]), s
        assert float(ru_totals[s]["max_score"]) == 17
    cells = lambda rows, a: {(r["student_id"], r["cell"]): float(r["score"]) for r in rows
                             if r["assignment"] == a and r["student_id"] in RU_STUDENTS}
    assert cells(ru["cells"], A_RU) == cells(pipeline["first"]["cells"], A)
    fb = ru["feedback"]
    assert "s221—неверно:знакневерен." in fb["partial"], fb["partial"][:2000]
    assert "m211—неверно:нехватаетслагаемого(сa2иm2)." in fb["partial"]
    assert "m211:нетответа" in fb["exception"] and "ValueError" in fb["exception"]
    assert "k312:получено:строка" in fb["exception"]
    assert "answer_m322нетвблокноте" in fb["deleted"]
    assert "m111—верно." in fb["ref"] and "isright" not in fb["ref"]
    assert "s221isnotright" in pipeline["first"]["feedback"]["partial"]      # the English one stays English
