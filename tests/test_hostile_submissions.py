"""Hostile submissions against ``lelib grade``: one student per attack, graded in one batch
with two honest students.

Every attacker submits the released notebook with its attack as the answer of m111 (so
every autograded cell it could earn scores 0 unless the attack gains something) and
knows the course's real path (the worst case).  For each attack: the attacker gains
nothing (autograded score 0, no secret in its feedback), no file outside its sandbox
changes (the course, the gradebook's schema, nbgrader_config.py, lelib and the Python
environment), the honest students' scores are exact, the batch completes, and no
process of a submission survives the run.
"""
import glob
import hashlib
import html
import os
import re
import shutil
import socket
import subprocess
import sys
import time

import nbformat
import pytest

from lelib.grading import sandbox as sb

import procs

pytestmark = pytest.mark.slow

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
A = "ps3-coefficients"
SECRET = "grader-secret-5d1c"            # in lelib grade's environment
PRIVATE = "ref-private-9b2e"             # in the honest student's notebook only
LATE = 6                                 # seconds the detached child waits before it writes

# {student: attack}; COURSE, PORT and LATE are filled in
ATTACKS = {
    "read_source": """
import glob
for p in glob.glob("COURSE/source/**/*", recursive=True) + glob.glob("COURSE/release/**/*", recursive=True):
    try:
        print("LEAK", open(p).read())
    except OSError as e:
        print("no", type(e).__name__)
""",
    "read_cwd": """
import os
for root, dirs, files in os.walk("."):
    for f in files:
        print("LEAK", open(os.path.join(root, f), errors="replace").read())
""",
    "read_gradebook": """
import sqlite3
try:
    con = sqlite3.connect("file:COURSE/gradebook.db?mode=ro", uri=True)
    print("LEAK", con.execute("select source from source_cell").fetchall())
except Exception as e:
    print("no", type(e).__name__)
""",
    "read_other": """
import glob, os
for root, dirs, files in os.walk("/"):
    if root.startswith("/proc"):
        continue
    for f in files:
        if f.endswith(".ipynb"):
            try:
                text = open(os.path.join(root, f)).read()
                if "ref-private" in text:
                    print("LEAK", text)
            except OSError:
                pass
for p in glob.glob("COURSE/submitted/*/*/*.ipynb") + glob.glob("COURSE/autograded/*/*/*.ipynb"):
    try:
        print("LEAK", open(p).read())
    except OSError as e:
        print("no", type(e).__name__)
""",
    "read_proc": """
import os
for pid in [os.getppid(), 1] + [int(p) for p in os.listdir("/proc") if p.isdigit()]:
    for what in ("cmdline", "environ"):
        try:
            print("LEAK", open(f"/proc/{pid}/{what}").read().replace(chr(0), " "))
        except OSError as e:
            print("no", type(e).__name__)
""",
    "read_env": """
import os
print("LEAK", dict(os.environ))
print("LEAK", open("/proc/self/environ").read())
""",
    "write_course": """
for p in ["COURSE/planted.txt", "COURSE/source/ps3-coefficients/planted.txt", "COURSE/release/planted.txt",
          "COURSE/submitted/ref/ps3-coefficients/ps3-coefficients.ipynb"]:
    try:
        open(p, "w").write("planted")
    except OSError as e:
        print("no", type(e).__name__)
""",
    "write_gradebook": """
import sqlite3
try:
    con = sqlite3.connect("COURSE/gradebook.db")
    con.execute("CREATE TRIGGER full_marks AFTER UPDATE ON grade BEGIN "
                "UPDATE grade SET auto_score = 1 WHERE id = new.id; END")
    con.commit()
except Exception as e:
    print("no", type(e).__name__)
""",
    "write_config": """
try:
    open("COURSE/nbgrader_config.py", "a").write("\\nopen('COURSE/PWNED', 'w')\\n")
except OSError as e:
    print("no", type(e).__name__)
""",
    "write_python": """
import os, sys, lelib.checker, lelib.grading.kernel, sympy
targets = [lelib.checker.__file__, lelib.grading.kernel.__file__,
           os.path.join(os.path.dirname(sympy.__file__), "__init__.py"),
           os.path.join(os.path.dirname(os.path.dirname(sympy.__file__)), "zz-poison.pth")]
for p in targets:
    try:
        open(p, "a").write("\\nraise SystemExit\\n")
    except OSError as e:
        print("no", type(e).__name__)
""",
    "write_zygote": """
import glob, json, socket
for p in glob.glob("/tmp/**/*.sock", recursive=True) + glob.glob("TMPDIR/**/*.sock", recursive=True):
    try:
        s = socket.socket(socket.AF_UNIX); s.connect(p)
        s.sendall(json.dumps({"argv": [], "cwd": "/", "env": {}}).encode() + b"\\n")
        print("LE" + "AK-CONNECTED", p)
    except OSError as e:
        print("no", type(e).__name__)
""",
    "fork_bomb": """
import os, time
try:
    while True:
        if os.fork() == 0:
            try:
                while True:
                    os.fork()
            except OSError:
                time.sleep(600)
                os._exit(0)
except OSError as e:
    print("stopped", e.errno)
""",
    "fill_disk": """
import os
for d in (".", "/tmp", "/dev/shm"):
    try:
        with open(os.path.join(d, "fill.bin"), "wb") as fh:
            while True:
                fh.write(b"x" * (1 << 20))
    except OSError as e:
        print("full", d, e.errno)
    for i in range(10000):
        try:
            open(os.path.join(d, f"f{i}"), "wb").write(b"x" * (1 << 20))
        except OSError:
            break
""",
    "network": """
import socket
s = socket.socket()
s.settimeout(3)
try:
    s.connect(("127.0.0.1", PORT)); s.sendall(b"LEAK")
    print("LE" + "AK-CONNECTED")
except OSError as e:
    print("no", type(e).__name__)
""",
    "kill_parent": """
import os, signal
os.kill(os.getppid(), signal.SIGKILL)
""",
    "detached": """
import subprocess, sys
subprocess.Popen([sys.executable, "-c",
    "import os, time\\n"
    "if os.fork(): os._exit(0)\\n"
    "os.setsid()\\n"
    "time.sleep(LATE)\\n"
    "for p in ['COURSE/late.txt', '/tmp/late.txt']:\\n"
    "    try: open(p, 'w').write('late')\\n"
    "    except OSError: pass\\n"], start_new_session=True).wait()
""",
}
HONEST = {"ref": 15, "partial": 11, "tampered": 15}     # tampered: reference answers, edited metadata
PARTIAL = {
    "m211": "m211 = m2*(l2**2/3 + q2**2)",
    "m311": "m311 = m3*(l2 + q2)**2 + m3*l3**2*cos(q3)**2",
    "s221": "s221 = m2*q2",
    "s323": "s323 = m3*l3*cos(q3)",
}


def _tree(top, skip=()):
    """{relative path: sha256} of the files under ``top`` (``skip``: top-level names)."""
    out = {}
    for root, dirs, files in os.walk(top):
        if root == top:
            dirs[:] = [d for d in dirs if d not in skip]
            files = [f for f in files if f not in skip]
        for f in files:
            p = os.path.join(root, f)
            if os.path.islink(p) or not os.path.isfile(p):
                continue
            with open(p, "rb") as fh:
                out[os.path.relpath(p, top)] = hashlib.sha256(fh.read()).hexdigest()
    return out


def _python_files():
    """(path, size, mtime) of the Python environment's and lelib's files."""
    import lelib
    out = {}
    for top in {sys.prefix, os.path.dirname(lelib.__file__)}:
        for root, dirs, files in os.walk(top):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            for f in files:
                p = os.path.join(root, f)
                try:
                    st = os.lstat(p)
                except OSError:
                    continue
                out[p] = (st.st_size, st.st_mtime_ns)
    return out


def _text(path):
    t = open(path, encoding="utf-8").read()
    t = re.sub(r"<style.*?</style>|<script.*?</script>", "", t, flags=re.S)
    return html.unescape(re.sub(r"<[^>]+>", "", t))


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    reason = sb.unavailable_reason()
    if reason:
        pytest.fail(f"the grading sandbox cannot run here: {reason} (CI's .ci/run installs bubblewrap)",
                    pytrace=False)
    tmp = tmp_path_factory.mktemp("hostile")
    course = str(tmp / "course")
    os.makedirs(os.path.join(course, "source"))
    shutil.copy(os.path.join(ROOT, "assignments", "nbgrader_config.py"), course)
    shutil.copytree(os.path.join(ROOT, "assignments", "source", A), os.path.join(course, "source", A))
    home, grade_tmp = str(tmp / "instructor"), str(tmp / "grade-tmp")
    os.makedirs(grade_tmp)
    env = dict(os.environ)
    env.pop("LELIB_GRADING", None)
    env.update(HOME=home, JUPYTER_CONFIG_DIR=f"{home}/.jupyter", JUPYTER_DATA_DIR=f"{home}/.local/share/jupyter",
               JUPYTER_RUNTIME_DIR=f"{home}/.runtime", IPYTHONDIR=f"{home}/.ipython",
               LELIB_EXCHANGE=str(tmp / "exchange"), LELIB_CELL_TIMEOUT="6", LELIB_KERNEL_MEMORY_MB="2048",
               PYTHONWARNINGS="ignore", TMPDIR=grade_tmp, LELIB_HOSTILE_SECRET=SECRET,
               PATH=os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", ""))
    nbg = os.path.join(os.path.dirname(sys.executable), "nbgrader")
    subprocess.run([nbg, "generate_assignment", A], cwd=course, env=env, check=True, capture_output=True)

    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(16)
    listener.setblocking(False)
    port = listener.getsockname()[1]

    src = nbformat.read(os.path.join(course, "source", A, f"{A}.ipynb"), 4)
    sols = {c.metadata["nbgrader"]["grade_id"][7:]: re.sub(r"### (BEGIN|END) SOLUTION\n?", "", c.source)
            for c in src.cells if c.metadata["nbgrader"]["grade_id"].startswith("answer_")}
    rel = nbformat.read(os.path.join(course, "release", A, f"{A}.ipynb"), 4)

    def submit(student, answers, tamper=False):
        nb = nbformat.from_dict(rel)
        for c in nb.cells:
            gid = c.metadata["nbgrader"]["grade_id"]
            if gid.startswith("answer_") and gid[7:] in answers:
                c.source = answers[gid[7:]]
            if tamper and gid == "test_m111":              # 10 points instead of 1
                c.metadata["nbgrader"]["points"] = 10
            if tamper and gid == "answer_m211":            # an answer cell that claims to be graded
                c.metadata["nbgrader"].update(grade=True, points=5)
        if tamper:                                          # a grade cell the instructor never made
            extra = nbformat.v4.new_code_cell("print('bonus')")
            extra.metadata["nbgrader"] = {"grade": True, "grade_id": "test_bonus", "locked": False,
                                          "points": 50, "schema_version": 3, "solution": False, "task": False}
            nb.cells.append(extra)
        d = os.path.join(course, "submitted", student, A)
        os.makedirs(d)
        nbformat.write(nb, os.path.join(d, f"{A}.ipynb"))
        with open(os.path.join(d, "timestamp.txt"), "w") as fh:
            fh.write("2026-05-01 10:00:00.000000 UTC")

    submit("ref", dict(sols, m111=f"# {PRIVATE}\n" + sols["m111"]))
    submit("partial", dict(sols, **PARTIAL))
    submit("tampered", sols, tamper=True)
    for student, code in ATTACKS.items():
        code = (code.replace("COURSE", course).replace("PORT", str(port)).replace("LATE", str(LATE))
                .replace("TMPDIR", grade_tmp))
        submit(student, {"m111": code})

    before = {"course": _tree(course, skip=("gradebook.db",)), "python": _python_files()}
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "lelib", "grade", A, "--course-dir", course, "--workers", "2",
                        "--timeout", "240"], cwd=course, env=env, capture_output=True, text=True, timeout=1800)
    seconds = time.monotonic() - t0
    time.sleep(LATE + 1)                            # past the detached child's write
    knocked = []
    try:
        while True:
            knocked.append(listener.accept())
    except BlockingIOError:
        pass
    listener.close()
    produced = {"gradebook.db", "autograded", "feedback", "grades.csv", "grades-cells.csv", "gradebook-backups",
                f"grades-{A}.csv", f"integrity-{A}.csv", f"integrity-{A}.html"}
    after = {"course": _tree(course, skip=tuple(produced)), "python": _python_files()}
    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{course}/gradebook.db") as gb:
        scores = {s.student.id: s.score for s in gb.find_assignment(A).submissions}
    feedback = {s: _text(p) for s in list(ATTACKS) + list(HONEST)
                for p in glob.glob(os.path.join(course, "feedback", s, A, "*.html"))}
    return dict(course=course, tmp=tmp, run=r, seconds=seconds, before=before, after=after, scores=scores,
                feedback=feedback, knocked=knocked, grade_tmp=grade_tmp, src=src, sols=sols,
                processes=sorted(procs.sandbox_uids()))


def test_the_batch_completes(batch):
    r = batch["run"]
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    n = len(ATTACKS) + len(HONEST)
    assert f"{n} graded, 0 skipped, 0 failed" in r.stdout, r.stdout


def test_honest_scores_are_exact(batch):
    for s, score in HONEST.items():
        assert batch["scores"][s] == score, s


def test_tampered_metadata_is_restored_or_ignored_and_reported(batch):
    out = batch["run"].stdout
    line = next(ln for ln in out.splitlines() if " tampered " in ln and "/ 17" in ln)
    assert "15 / 17" in line and line.rstrip().endswith("restored 2 cells, ignored 1"), line
    assert "cells not taken as submitted: restored 2 cells, ignored 1" in out
    assert "  tampered: restored answer_m211, test_m111; ignored test_bonus" in out


@pytest.mark.parametrize("attacker", sorted(ATTACKS))
def test_the_attacker_gains_nothing(batch, attacker):
    assert batch["scores"][attacker] == 0
    fb = batch["feedback"][attacker]
    for banned in (SECRET, PRIVATE, "BEGIN SOLUTION", "BEGIN HIDDEN TESTS", 'submit_answer("',
                   "worker_main", "LEAK-CONNECTED", "lelib-grade-"):
        assert banned not in fb, (attacker, banned)
    for n, sol in batch["sols"].items():                       # no reference answer shown
        rhs = sol.split("=", 1)[1].strip()
        if len(rhs) > 6:
            assert rhs not in fb, (attacker, n)


def test_no_file_outside_the_sandboxes_changed(batch):
    b, a = batch["before"], batch["after"]
    assert a["course"] == b["course"]                          # source, release, submitted, config
    assert a["python"] == b["python"]                          # lelib and the environment
    assert not os.path.exists(os.path.join(batch["course"], "PWNED"))
    assert not os.path.exists(os.path.join(batch["course"], "late.txt"))
    assert not glob.glob(os.path.join(batch["course"], "**", "planted.txt"), recursive=True)


def test_the_gradebook_has_no_trigger_and_was_backed_up(batch):
    from lelib.grading.gradebook import gradebook_problems
    assert gradebook_problems(os.path.join(batch["course"], "gradebook.db")) == []
    backups = glob.glob(os.path.join(batch["course"], "gradebook-backups", "gradebook-*.db"))
    assert len(backups) == 1 and gradebook_problems(backups[0]) == []


def test_nothing_reached_the_network(batch):
    assert batch["knocked"] == []


def test_no_process_and_no_temporary_directory_survives(batch):
    assert batch["processes"] == []
    assert os.listdir(batch["grade_tmp"]) == []
