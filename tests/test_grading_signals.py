"""``lelib grade`` stopped by SIGTERM, SIGHUP or Ctrl-C (SIGINT) in the middle of a batch:
it exits with 128 + the signal, its temporary directory (copies of the submissions and of
the hidden tests) is gone, and no worker, zygote, launcher or sandboxed kernel survives.
And a gradebook that holds a trigger is refused before any submission runs."""
import glob
import os
import shutil
import signal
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


def _env(tmp):
    home = os.path.join(tmp, "home")
    env = dict(os.environ, HOME=home, JUPYTER_RUNTIME_DIR=f"{home}/.runtime", IPYTHONDIR=f"{home}/.ipython",
               LELIB_EXCHANGE=os.path.join(tmp, "exchange"), LELIB_CELL_TIMEOUT="60", PYTHONWARNINGS="ignore",
               PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    env.pop("LELIB_GRADING", None)
    return env


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """A course with ps3-coefficients generated and three submissions that sleep in m111."""
    tmp = str(tmp_path_factory.mktemp("signals"))
    course = os.path.join(tmp, "course")
    os.makedirs(os.path.join(course, "source"))
    shutil.copy(os.path.join(ROOT, "assignments", "nbgrader_config.py"), course)
    shutil.copytree(os.path.join(ROOT, "assignments", "source", A), os.path.join(course, "source", A))
    subprocess.run([os.path.join(os.path.dirname(sys.executable), "nbgrader"), "generate_assignment", A],
                   cwd=course, env=_env(tmp), check=True, capture_output=True)
    rel = nbformat.read(os.path.join(course, "release", A, f"{A}.ipynb"), 4)
    for k in range(3):
        nb = nbformat.from_dict(rel)
        for c in nb.cells:
            if c.metadata["nbgrader"]["grade_id"] == "answer_m111":
                c.source = "import time\ntime.sleep(40)\nm111 = 0"
        d = os.path.join(course, "submitted", f"s{k}", A)
        os.makedirs(d)
        nbformat.write(nb, os.path.join(d, f"{A}.ipynb"))
    return course


def _pids_mentioning(text):
    out = []
    for p in os.listdir("/proc"):
        if p.isdigit() and int(p) != os.getpid():
            try:
                with open(f"/proc/{p}/cmdline", "rb") as fh:
                    cmd = fh.read()
                with open(f"/proc/{p}/environ", "rb") as fh:
                    env = fh.read()
            except OSError:
                continue
            if text.encode() in cmd or text.encode() in env:
                out.append(int(p))
    return out


def _cmdline(pid):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().replace(b"\0", b" ").decode(errors="replace")[:200]
    except OSError:
        return "(gone)"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT], ids=lambda s: s.name)
def test_a_signal_stops_the_run_and_leaves_nothing(generated, tmp_path, sig):
    course = str(tmp_path / "course")
    shutil.copytree(generated, course)
    tmp = str(tmp_path / "tmp")
    os.makedirs(tmp)
    env = dict(_env(str(tmp_path)), TMPDIR=tmp)
    ipc_before = set(glob.glob("/tmp/lelib-ipc-*"))
    proc = subprocess.Popen([sys.executable, "-m", "lelib", "grade", A, "--course-dir", course, "--workers", "2"],
                            cwd=course, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # a sandbox's uid is UID_BASE + the pid of the process of this run that made it (launcher
        # or zygote child, both with this test's TMPDIR): that tells this run's kernels from
        # those of any other run on the machine
        ours = set()

        def mine():
            ours.update(sb.UID_BASE + p for p in _pids_mentioning(tmp))
            return {p for p, uid in procs.sandbox_uids().items() if uid in ours}
        # wait until the submissions' kernels run: the run directory exists (made after the
        # sandbox's own start-up probe, itself a short-lived sandboxed process of this run, has
        # ended) and sandboxed processes of this run exist
        def running():
            return [d for d in os.listdir(tmp) if d.startswith("lelib-grade-")] and mine()
        # ... and still exist a second later: a sandbox's start has short-lived processes of
        # its own before the kernel enters it
        deadline, seen = time.monotonic() + 120, 0
        while seen < 5 and time.monotonic() < deadline and proc.poll() is None:
            seen = seen + 1 if running() else 0
            time.sleep(0.25)
        def state():
            if proc.poll() is None:
                return "lelib grade still running"
            return f"lelib grade ended ({proc.returncode}): {proc.stderr.read()[-800:]}"
        assert mine(), f"no kernel of this run started in a sandbox; {state()}"
        assert [d for d in os.listdir(tmp) if d.startswith("lelib-grade-")], (os.listdir(tmp), state())
        time.sleep(1.0)
        mine()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 128 + sig, (out, err)
        assert f"stopped ({sig.name})" in err and err.count("\n") == 1, err
        assert os.listdir(tmp) == []                                   # the run directory is gone
        assert set(glob.glob("/tmp/lelib-ipc-*")) <= ipc_before        # and the sockets' links
        # orphaned kernels notice their parent's end within about a second; a loaded machine
        # may take longer, so wait (bounded) for the last ones to go
        deadline = time.monotonic() + 30
        while (_pids_mentioning(tmp) or mine()) and time.monotonic() < deadline:
            time.sleep(0.5)
        left = {p: _cmdline(p) for p in _pids_mentioning(tmp) + sorted(mine())}
        assert _pids_mentioning(tmp) == [], left                       # workers, zygotes, launchers
        assert mine() == set(), left                                   # every kernel and its children
    finally:                 # a failed assertion must not leave this run grading (and its kernels
        if proc.poll() is None:  # to fail the next tests that count sandboxed processes)
            proc.terminate()
            proc.communicate(timeout=60)


def test_a_tampered_gradebook_is_refused_before_any_submission_runs(generated, tmp_path):
    import sqlite3
    course = str(tmp_path / "course")
    shutil.copytree(generated, course)
    con = sqlite3.connect(os.path.join(course, "gradebook.db"))
    con.execute("CREATE TRIGGER full_marks AFTER UPDATE ON grade BEGIN UPDATE grade SET auto_score = 1; END")
    con.commit()
    con.close()
    r = subprocess.run([sys.executable, "-m", "lelib", "grade", A, "--course-dir", course], cwd=course,
                       env=_env(str(tmp_path)), capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "trigger 'full_marks' is not part of nbgrader's gradebook" in r.stderr
    assert "Nothing was graded" in r.stderr and "gradebook-backups/" in r.stderr
    assert not os.path.exists(os.path.join(course, "autograded"))
