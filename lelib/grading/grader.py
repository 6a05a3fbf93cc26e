"""Grade a class with nbgrader, in parallel: ``lelib grade ASSIGNMENT``.

    lelib grade ps3-coefficients [--course-dir assignments] [--workers N] [--timeout S]
                [--student ID ...] [--force] [--no-feedback] [--no-export] [--no-sandbox]

For every submission in ``submitted/<student>/<assignment>/`` this runs **nbgrader's own
autograde** (:meth:`nbgrader.apps.NbGraderAPI.autograde`, with the course's
``nbgrader_config.py`` — :mod:`lelib.grading.preprocessors` included), then nbgrader's
``generate_feedback`` and its CSV export, and prints progress line by line.  With per-student
variants each answer is checked against the arm of the submission's student (from the course
secret, :mod:`lelib.grading.variantgrading`), and every run writes the assignment's integrity
report next to the grades (``integrity-<assignment>.csv`` and ``.html``,
:mod:`lelib.grading.integrity`): flags for a person to look at, never a score.

How it stays fast and safe:

* **a sandbox for every submission's kernel** (:mod:`lelib.grading.sandbox`) — its own
  namespaces, an unprivileged uid, a private copy of its directory, no network, limits,
  and every process of it ended with the kernel; without bubblewrap ``lelib grade``
  refuses to run unless ``--no-sandbox`` is given;
* **nothing a kernel can write is trusted** — the gradebook is checked (nothing but what
  nbgrader creates: no trigger) and backed up before any submission runs; the
  instructor's cells (hidden tests, points, locks) are read then, kept in memory and
  handed to the workers, whose preprocessors restore tampered cell metadata
  (:mod:`~lelib.grading.preprocessors.restoremetadata`) and compute every test's verdict
  outside the kernel (:mod:`~lelib.grading.preprocessors.verifyanswers`); restored,
  ignored and unverifiable cells are listed in the summary;
* **parallel workers** — N long-lived worker processes, each importing nbgrader once and
  autograding one submission after another; warm kernels are forked from a preloaded
  zygote straight into the submission's sandbox;
* **one private course directory per submission** — a worker grades in a temporary
  directory holding a copy of the gradebook (SQLite backup) and of that submission, so
  workers never write the same database; the results are merged into the course's
  gradebook **by this process only** (serialised), through nbgrader's ``Gradebook`` API:
  the automatic scores and comments of the instructor's cells are copied, manual grades
  are never touched;
* **signals** — Ctrl-C, SIGTERM and SIGHUP stop the run cleanly: workers, kernels and the
  temporary directory (copies of submissions and hidden tests) are gone;
* **a time limit per submission** — a worker that exceeds it is killed with its
  process group (its kernels die with it, see :mod:`lelib.grading.kernel`) and
  replaced; the submission is reported, the batch goes on;
* **failures are per student** — an unreadable notebook, a grader crash or a time-out
  gives that student one clear line; the course's gradebook and ``autograded/`` keep
  whatever they had, so re-running never loses earlier scores or manual grades.

Submissions already autograded and not resubmitted since are skipped unless ``--force``.
"""
from __future__ import annotations

import contextlib
import json
import os
import re
import select
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field

from ..teach.variants.released import TABLE_NAME
from ..i18n import gettext as _, ngettext, unit
from .coursedir import check_disk, find_course_dir, load_config_files
from .failures import keep_log

__all__ = ["grade", "GradeReport", "StudentResult", "CellNotes", "Stopped", "register"]


# =======================================================================================
# results
# =======================================================================================
#: this module's import name, for the worker's command line (derived: a move cannot break it)
_MODULE = __spec__.name if __spec__ is not None else __name__


@dataclass(frozen=True)
class CellNotes:
    """Cells of one submission the grader did not take as submitted (grade ids)."""

    restored: tuple = ()       # tampered nbgrader metadata: the instructor's put back
    ignored: tuple = ()        # not a cell of the instructor's: graded as a plain cell
    unverifiable: tuple = ()   # a test whose verdict cannot be computed outside the kernel: 0

    def __bool__(self):
        return bool(self.restored or self.ignored or self.unverifiable)

    def text(self):
        """``restored 2 cells, ignored 1`` (empty when there is nothing to say): the first count
        with its noun, the others without."""
        parts = [(kind, len(ids)) for kind, ids in (("restored", self.restored), ("ignored", self.ignored),
                                                    ("unverifiable", self.unverifiable)) if ids]
        return ", ".join(_cell_count(kind, n, noun=i == 0) for i, (kind, n) in enumerate(parts))

    def listing(self):
        """``restored answer_m1, test_m1; ignored extra`` — the grade ids of each kind."""
        return "; ".join(f"{label} {', '.join(ids)}" for label, ids in
                         ((_("restored"), self.restored), (_("ignored"), self.ignored),
                          (_("could not verify (0 points)"), self.unverifiable)) if ids)


def _cell_count(kind, n, noun):
    """``restored 2 cells`` (``noun``) or ``ignored 1``, in the count's plural form."""
    if kind == "restored":
        return (ngettext("restored {n} cell", "restored {n} cells", n) if noun
                else ngettext("restored {n}", "restored {n}", n)).format(n=n)
    if kind == "ignored":
        return (ngettext("ignored {n} cell", "ignored {n} cells", n) if noun
                else ngettext("ignored {n}", "ignored {n}", n)).format(n=n)
    return (ngettext("could not verify {n} cell", "could not verify {n} cells", n) if noun
            else ngettext("could not verify {n}", "could not verify {n}", n)).format(n=n)


@dataclass
class StudentResult:
    """What happened to one submission: ``status`` is 'graded', 'failed' or 'skipped'."""

    student: str
    status: str
    score: float | None = None
    max_score: float | None = None
    message: str = ""
    seconds: float = 0.0
    cells: CellNotes = field(default_factory=CellNotes)


@dataclass
class GradeReport:
    """All submissions of a run, plus where the exports went."""

    assignment: str
    results: dict = field(default_factory=dict)
    exports: list = field(default_factory=list)
    integrity: list = field(default_factory=list)     # the integrity report's CSV and HTML
    seconds: float = 0.0

    @property
    def failed(self):
        return [r for r in self.results.values() if r.status == "failed"]


# =======================================================================================
# configuration
# =======================================================================================
def _quiet():
    # what lelib grade says is in lelib's language (lelib.i18n); the log lines of nbgrader itself
    # (and the nbgrader lines quoted in a failure's reason or kept log) stay as nbgrader writes them
    import warnings
    warnings.filterwarnings("ignore")                # SQLAlchemy SAWarning, jupyter deprecations
    os.environ.setdefault("PYTHONWARNINGS", "ignore")


def _sqlite_path(db_url):
    m = re.match(r"sqlite:///(.+)$", db_url or "")
    return m.group(1) if m else None


def _copy_db(src, dst):
    """Consistent copy of a SQLite database (the backup API, safe while others read it)."""
    with sqlite3.connect(src) as a, sqlite3.connect(dst) as b:
        a.backup(b)


# =======================================================================================
# worker process
# =======================================================================================
def worker_main():
    """Entry point of a worker: JSON jobs on stdin, one JSON result line per job on stdout."""
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)                              # nothing else may write on the protocol
    _quiet()
    zygote = None
    if os.environ.get("LELIB_WARM_KERNELS", "1") == "1":     # it preloads while nbgrader imports
        from .kernel import start_zygote
        from .sandbox import kernel_env
        # a sandboxed kernel forked from it sees its environment: a kernel's, nothing of ours
        env = kernel_env(os.environ) if os.environ.get("LELIB_SANDBOX") == "1" else None
        zygote = start_zygote(tempfile.mkdtemp(prefix="zyg-", dir=os.environ.get("LELIB_RUN_DIR")),
                              wait=False, env=env)
    import logging
    from nbgrader.apps import NbGraderAPI
    from nbgrader.coursedir import CourseDirectory
    from nbgrader.utils import temp_attrs
    course = sys.argv[1] if len(sys.argv) > 1 else os.getcwd()
    cfg = load_config_files([course])
    cfg.CourseDirectory.root = course
    api = NbGraderAPI(coursedir=CourseDirectory(config=cfg), config=cfg)
    api.log.setLevel(logging.WARNING)
    if zygote is not None:
        from .kernel import wait_zygote
        wait_zygote(*zygote)
        os.environ["LELIB_KERNEL_ZYGOTE"] = zygote[1]
    proto.write(json.dumps({"ready": True}) + "\n")    # the time limits start from here
    proto.flush()
    from . import instructor
    for line in sys.stdin:
        job = json.loads(line)
        t0 = time.monotonic()
        if job.get("cells"):                    # read by the grader before any submission ran
            instructor.remember(job["assignment"], job["cells"])
        try:
            with temp_attrs(api.coursedir, root=job["root"], db_url=job["db_url"]):
                if job["kind"] == "autograde":
                    res = api.autograde(job["assignment"], job["student"], force=True, create=True)
                else:
                    res = api.generate_feedback(job["assignment"], job["student"], force=True)
        except Exception as e:  # pragma: no cover - nbgrader itself broke
            import traceback
            res = {"success": False, "error": traceback.format_exc(), "log": str(e)}
        log = res.get("log", "") or ""
        out = {"id": job["id"], "success": bool(res.get("success")), "log": log,
               "error": res.get("error", "") or "", "seconds": time.monotonic() - t0,
               "cells": _marked_cells(log)}
        proto.write(json.dumps(out) + "\n")
        proto.flush()


def _marked_cells(log):
    """Cells the preprocessors restored, ignored or could not verify, from nbgrader's log."""
    from .preprocessors.restoremetadata import IGNORED, RESTORED
    from .preprocessors.verifyanswers import UNVERIFIABLE
    out = {}
    for kind, marker in (("restored", RESTORED), ("ignored", IGNORED), ("unverifiable", UNVERIFIABLE)):
        out[kind] = sorted(set(re.findall(re.escape(marker) + r" (\S+?):", log)))
    return out


class _Worker:
    """A worker subprocess in its own process group."""

    def __init__(self, run_dir, index, course, sandboxed="1", ipc_dir="/tmp"):
        self.log_path = os.path.join(run_dir, f"worker-{index}.log")
        # every temporary file of the worker (nbgrader's, the kernel managers') in the run
        # directory, and the kernels' socket links in a short one: both go with the run
        env = dict(os.environ, PYTHONWARNINGS="ignore", LELIB_RUN_DIR=run_dir,
                   JUPYTER_RUNTIME_DIR=os.path.join(run_dir, "runtime"), LELIB_SANDBOX=sandboxed,
                   TMPDIR=os.path.join(run_dir, "tmp"), LELIB_IPC_DIR=ipc_dir)
        self.proc = subprocess.Popen(
            [sys.executable, "-c", f"from {_MODULE} import worker_main; worker_main()", course],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=open(self.log_path, "ab"),
            start_new_session=True, env=env, text=True, bufsize=1)
        self.job = None
        self.started = 0.0
        self.ready = False

    def wait_ready(self, timeout=300):
        """Block until the worker has imported nbgrader (not counted in any job's time)."""
        if not self.ready:
            r, _w, _x = select.select([self], [], [], timeout)
            line = self.proc.stdout.readline() if r else ""
            if not line or not json.loads(line).get("ready"):
                raise OSError(_("the grading worker did not start"))
            self.ready = True

    def send(self, job):
        self.wait_ready()
        self.job = job
        self.started = time.monotonic()
        self.proc.stdin.write(json.dumps(job) + "\n")
        self.proc.stdin.flush()

    def fileno(self):
        return self.proc.stdout.fileno()

    def read_result(self):
        """The job's result, or None when the worker died (EOF)."""
        line = self.proc.stdout.readline()
        if not line:
            return None
        return json.loads(line)

    def kill(self):
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.proc.wait()

    def close(self):
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)
        except Exception:
            self.kill()


class _Pool:
    """Up to n workers; a worker that dies or exceeds the time limit on a job is killed
    (process group) and a fresh one takes its slot for the remaining jobs."""

    def __init__(self, run_dir, n, timeout, course, sandboxed=True, ipc_dir="/tmp"):
        self.run_dir, self.n, self.timeout, self.course = run_dir, n, timeout, course
        self.sandboxed, self.ipc_dir = ("1" if sandboxed else "0"), ipc_dir
        self.slots = [None] * n
        self.spawned = 0

    def prestart(self):
        """Spawn the workers now: their imports overlap with the caller's preparations."""
        for i in range(self.n):
            if self.slots[i] is None:
                self.spawned += 1
                self.slots[i] = _Worker(self.run_dir, self.spawned, self.course, self.sandboxed, self.ipc_dir)

    def run(self, jobs, on_result, before_send=None):
        """Run ``jobs``; ``on_result(job, result_or_None, reason)`` as each one ends.

        A worker gets its next job *before* the result of its last one is handled, so it
        never waits for the merging.
        """
        pending = list(jobs)
        slots = self.slots

        def feed(i):
            while pending and (slots[i] is None or slots[i].job is None):
                if slots[i] is None:
                    self.spawned += 1
                    slots[i] = _Worker(self.run_dir, self.spawned, self.course, self.sandboxed, self.ipc_dir)
                job = pending.pop(0)
                if before_send:
                    before_send(job)
                try:
                    slots[i].send(job)
                    return
                except OSError:                 # died before taking the job
                    slots[i].kill()
                    slots[i] = None
                    on_result(job, None, _("the grading process crashed"))

        for i in range(min(len(slots), len(jobs))):
            feed(i)
        while True:
            busy = [w for w in slots if w is not None and w.job is not None]
            if not busy:
                return
            now = time.monotonic()
            wait = min(w.started + self.timeout - now for w in busy)
            ready, _w, _x = select.select(busy, [], [], max(0.05, min(wait, 1.0)))
            for w in ready:
                i = slots.index(w)
                res = w.read_result()
                job, w.job = w.job, None
                if res is None:
                    w.kill()
                    slots[i] = None
                feed(i)
                on_result(job, res, "" if res is not None else _("the grading process crashed"))
            now = time.monotonic()
            for w in busy:
                if w.job is not None and now - w.started > self.timeout:
                    i = slots.index(w)
                    job, w.job = w.job, None
                    w.kill()
                    slots[i] = None
                    feed(i)
                    on_result(job, None, _("exceeded the time limit of {seconds} s per submission").format(
                        seconds=f"{self.timeout:g}"))

    def close(self, now=False):
        """Let the workers finish and exit (``now``: kill them and their kernels)."""
        for w in self.slots:
            if w is not None:
                w.kill() if now else w.close()
        self.slots = [None] * self.n


# =======================================================================================
# merging a private gradebook into the course's
# =======================================================================================
def _merge(main_url, job_url, assignment, student, cells):
    """Copy one submission's automatic scores and comments from the job's gradebook.

    Only cells the instructor made (``cells``: :func:`~lelib.grading.instructor.instructor_cells`)
    are copied, only their automatic part: a manual grade is never touched.
    """
    from nbgrader.api import Gradebook
    with Gradebook(job_url) as jgb:
        sub = jgb.find_submission(assignment, student)
        data = {"timestamp": sub.timestamp, "notebooks": {}}
        for nb in sub.notebooks:
            mine = cells.get(nb.name, {})
            data["notebooks"][nb.name] = {
                "penalty": nb.late_submission_penalty,
                "grades": {g.name: (g.auto_score, g.needs_manual_grade) for g in nb.grades
                           if mine.get(g.name, {}).get("grade")},
                "comments": {c.name: c.auto_comment for c in nb.comments if c.name in mine},
            }
        st = jgb.find_student(student)
        who = {k: getattr(st, k) for k in ("first_name", "last_name", "email", "lms_user_id")}
    with Gradebook(main_url) as gb:
        gb.update_or_create_student(student, **{k: v for k, v in who.items() if v is not None})
        kw = {"timestamp": data["timestamp"]} if data["timestamp"] is not None else {}
        gb.update_or_create_submission(assignment, student, **kw)
        for nb_name, nbd in data["notebooks"].items():
            snb = gb.find_submission_notebook(nb_name, assignment, student)
            snb.late_submission_penalty = nbd["penalty"]
            for gname, (auto, needs) in nbd["grades"].items():
                g = gb.find_grade(gname, nb_name, assignment, student)
                g.auto_score = auto
                g.needs_manual_grade = bool(needs) or g.manual_score is not None
            for cname, auto_comment in nbd["comments"].items():
                gb.find_comment(cname, nb_name, assignment, student).auto_comment = auto_comment
        gb.db.commit()
        s = gb.find_submission(assignment, student)
        return s.score, s.max_score


def _reason(res):
    """One line saying why nbgrader could not autograde a submission."""
    text = (res.get("log", "") or "") + "\n" + (res.get("error", "") or "")
    if re.search(r"NotJSONError|does not appear to be JSON|Unreadable Notebook|JSONDecodeError", text):
        return _("the notebook is not a valid .ipynb file (it cannot be read as JSON); ask for a resubmission")
    added = re.findall(r"Cell '([^']+)' does not exist in the database", text)
    if added and "ValidationError" in text:          # nbgrader then strips its id and fails on it
        return _("the notebook has graded cell(s) that are not part of the assignment ({cells}): a cell added "
                 "or pasted by the student; delete it from the submission and grade again, or ask for a "
                 "resubmission").format(cells=", ".join(added))
    if "ValidationError" in text or "is not valid under any of the given schemas" in text:
        return _("the notebook does not follow the .ipynb format; ask for a resubmission")
    if "SchemaTooOld" in text or "SchemaTooNew" in text:
        return _("the notebook's nbgrader metadata has an unsupported version")
    if "No notebooks were matched" in text or "No notebooks found" in text:
        return _("no notebook of the assignment was found in the submission")
    lines = [ln.strip() for ln in text.splitlines()
             if re.match(r"^\s*[\w.]+(Error|Exception)\b", ln) and "NbGraderException" not in ln]
    if lines:
        return _("nbgrader failed: {line}").format(line=lines[-1][:200])    # nbgrader's line, as it wrote it
    errs = [ln for ln in text.splitlines() if ln.startswith("[ERROR]")]
    return _("nbgrader failed: {line}").format(line=errs[-1][8:200] if errs else _("see the log"))


# =======================================================================================
# the command
# =======================================================================================
def grade(assignment, course_dir=None, *, workers=None, timeout=600.0, students=None,
          force=False, feedback=True, export=True, out=None, sandbox=True):
    """Autograde, give feedback on and export one assignment of an nbgrader course.

    Parameters
    ----------
    assignment : assignment id (a folder of ``source/`` already in the gradebook)
    course_dir : the course directory (with ``nbgrader_config.py``); default: found as
        nbgrader finds it (:func:`lelib.grading.coursedir.find_course_dir`)
    workers : parallel workers (default: the number of CPUs)
    timeout : seconds per submission before its worker is killed
    students : only these student ids (default: every submission)
    force : regrade submissions already autograded and not resubmitted since
    feedback, export : run ``generate_feedback`` / write ``grades.csv`` and
        ``grades-cells.csv`` (per cell) in the course directory
    out : stream for progress lines (default stdout)
    sandbox : run every submission's kernel in its own sandbox (:mod:`lelib.grading.sandbox`);
        without it (``False``, ``--no-sandbox``) a submission runs with the grader's rights

    Returns
    -------
    GradeReport

    Raises
    ------
    SandboxUnavailable
        ``sandbox`` is on but bubblewrap is missing or cannot work here (the message says
        what to fix: install bubblewrap, run as root)
    GradebookTampered
        the gradebook holds something nbgrader does not create (nothing is graded)
    """
    out = out or sys.stdout
    t_start = time.monotonic()
    _quiet()
    course_dir = find_course_dir(course_dir)
    check_disk(course_dir)
    if not isinstance(assignment, str) or not re.fullmatch(r"[\w.-]+", assignment):
        raise ValueError(_("assignment: expected an assignment id such as ps3-coefficients, got {value}").format(
            value=repr(assignment)))
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ValueError(_("--workers: must be at least 1"))
    timeout = float(timeout)
    if not timeout > 0:
        raise ValueError(_("--timeout: must be a positive number of seconds"))

    if sandbox:
        from .sandbox import require
        require()

    # the workers import nbgrader while this process does the same and lists the class
    with _stopped_by_signals():
        run_dir = tempfile.mkdtemp(prefix="lelib-grade-")
        ipc_dir = tempfile.mkdtemp(prefix="lelib-ipc-", dir="/tmp" if len(run_dir) > 40 else run_dir)
        try:
            os.makedirs(os.path.join(run_dir, "runtime"), exist_ok=True)
            os.makedirs(os.path.join(run_dir, "tmp"), exist_ok=True)
            pool = _Pool(run_dir, workers, timeout, course_dir, sandboxed=sandbox, ipc_dir=ipc_dir)
            try:
                pool.prestart()
                return _grade(assignment, course_dir, pool, run_dir, workers, timeout, students, force,
                              feedback, export, out, t_start)
            except BaseException:         # Ctrl-C, SIGTERM, SIGHUP: no worker or kernel left behind
                _ignore_signals()
                pool.close(now=True)
                raise
        finally:
            _ignore_signals()             # a second signal must not cut the clean-up short
            shutil.rmtree(ipc_dir, ignore_errors=True)
            shutil.rmtree(run_dir, ignore_errors=True)


class Stopped(KeyboardInterrupt):
    """``lelib grade`` was stopped by a signal (SIGINT, SIGTERM or SIGHUP)."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _raise_stopped(signum, frame):
    raise Stopped(signum)


def _ignore_signals():
    if threading.current_thread() is threading.main_thread():
        for sig in _STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)


@contextlib.contextmanager
def _stopped_by_signals():
    """SIGINT, SIGTERM and SIGHUP raise :class:`Stopped` here (then the temporary
    directory and every worker go); the previous handlers come back afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {sig: signal.signal(sig, _raise_stopped) for sig in _STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def _grade(assignment, course_dir, pool, run_dir, workers, timeout, students, force, feedback, export,
           out, t_start):
    from nbgrader.api import Gradebook, MissingEntry
    from nbgrader.coursedir import CourseDirectory
    cfg = load_config_files([course_dir])
    cfg.CourseDirectory.root = course_dir
    cd = CourseDirectory(config=cfg)
    main_url = cd.db_url
    main_db = _sqlite_path(main_url)
    if main_db is None:
        raise ValueError(_("gradebook: lelib grade needs a SQLite gradebook, the course uses {url}; use nbgrader "
                           "autograde instead").format(url=main_url))
    if not os.path.exists(main_db):
        raise FileNotFoundError(_("gradebook: {path} does not exist; run {command} in {course} first").format(
            path=main_db, command=f"'nbgrader generate_assignment {assignment}'", course=course_dir))
    try:
        with Gradebook(main_url) as gb:
            gb.find_assignment(assignment)
    except MissingEntry:
        raise ValueError(_("assignment {assignment} is not in the gradebook; run {command} in {course} first").format(
            assignment=repr(assignment), command=f"'nbgrader generate_assignment {assignment}'",
            course=course_dir)) from None
    # before any submission runs: the gradebook is nbgrader's own, a copy is kept, and the
    # instructor's cells (hidden tests, points) are read into memory for the workers
    from .gradebook import backup_gradebook, check_gradebook
    from .instructor import instructor_cells
    check_gradebook(main_db)
    backup = backup_gradebook(main_db)
    cells = instructor_cells(main_url, assignment)

    submitted_root = os.path.join(course_dir, cd.submitted_directory)
    found = sorted(s for s in (os.listdir(submitted_root) if os.path.isdir(submitted_root) else [])
                   if os.path.isdir(os.path.join(submitted_root, s, assignment)))
    if students:
        missing = sorted(set(students) - set(found))
        if missing:
            raise ValueError(_("--student: no submission of {assignment} by {students}").format(
                assignment=assignment, students=", ".join(missing)))
        found = [s for s in found if s in set(students)]
    # per-student variants: the secret is read and the release's table checked before any
    # kernel starts (a release without the table, or another secret, stops the run here)
    from .variantgrading import check_release_table
    from .variantplan import load_plan
    plan = load_plan(course_dir, config=cfg)
    check_release_table(course_dir, assignment, plan, found)
    release_table = os.path.join(course_dir, cd.release_directory, assignment, TABLE_NAME)
    report = GradeReport(assignment)
    todo = []
    for s in found:
        src = os.path.join(submitted_root, s, assignment)
        dst = os.path.join(course_dir, cd.autograded_directory, s, assignment)
        if not force and os.path.isdir(dst):
            new, old = cd.get_existing_timestamp(src), cd.get_existing_timestamp(dst)
            if not (new is not None and old is not None and new > old):
                report.results[s] = StudentResult(s, "skipped", message=_("already autograded (use --force)"))
                continue
        todo.append(s)

    # English says "submission(s)" whatever the count; a translation has the count's own forms
    n_workers = min(workers, max(1, len(todo)))
    print(_("lelib grade {assignment}: {submissions}, {todo} to autograde with {workers}, {seconds} s each at "
            "most, {sandbox}").format(
        assignment=assignment,
        submissions=ngettext("{n} submission(s)", "{n} submission(s)", len(found)).format(n=len(found)),
        todo=len(todo), workers=ngettext("{n} worker(s)", "{n} worker(s)", n_workers).format(n=n_workers),
        seconds=f"{timeout:g}",
        sandbox=_("each in its own sandbox") if pool.sandboxed == "1" else _("WITHOUT a sandbox")),
        file=out, flush=True)
    print(_("gradebook checked; backup: {path}").format(path=os.path.relpath(backup, course_dir)), file=out,
          flush=True)
    source_dir = os.path.join(course_dir, cd.source_directory, assignment)
    done = [0]

    def prepare(i, s):
        root = os.path.join(run_dir, f"job-{i}", "course")
        sub = os.path.join(root, cd.submitted_directory, s, assignment)
        shutil.copytree(os.path.join(submitted_root, s, assignment), sub, symlinks=False)
        if plan.enabled(assignment) and os.path.isfile(release_table):
            # the kernel shows the student's arm from the release's table, not the one handed in
            shutil.copyfile(release_table, os.path.join(sub, TABLE_NAME))
        if os.path.isdir(source_dir):        # non-notebook files that autograde restores
            shutil.copytree(source_dir, os.path.join(root, cd.source_directory, assignment),
                            ignore=shutil.ignore_patterns("*.ipynb", ".ipynb_checkpoints"))
        return {"id": i, "kind": "autograde", "assignment": assignment, "student": s,
                "course": course_dir, "root": root, "db_url": f"sqlite:///{root}/gradebook.db",
                "cells": cells}

    def copy_db(job):
        _copy_db(main_db, _sqlite_path(job["db_url"]))   # the gradebook as merged so far

    jobs = [prepare(i, s) for i, s in enumerate(todo)]

    def on_autograde(job, res, reason):
        s = job["student"]
        done[0] += 1
        secs = res["seconds"] if res else time.monotonic() - t_start
        if res is not None and res["success"]:
            try:
                score, max_score = _merge(main_url, job["db_url"], assignment, s, cells)
                src = os.path.join(job["root"], cd.autograded_directory, s, assignment)
                dst = os.path.join(course_dir, cd.autograded_directory, s, assignment)
                if os.path.isdir(dst):
                    shutil.rmtree(dst)
                shutil.copytree(src, dst)
                notes = CellNotes(**{k: tuple(v) for k, v in (res.get("cells") or {}).items()})
                r = StudentResult(s, "graded", score, max_score, "", secs, cells=notes)
            except Exception as e:
                r = StudentResult(s, "failed", message=_("merging the grades failed: {error}").format(error=e),
                                  seconds=secs)
        else:
            why = reason or _reason(res)
            r = StudentResult(s, "failed", message=f"{why} ({keep_log(course_dir, assignment, s, res, why)})",
                              seconds=secs)
            with Gradebook(main_url) as gb:       # listed in the export (score 0 or earlier)
                gb.update_or_create_student(s)
        report.results[s] = r
        _progress(out, done[0], len(jobs), r)

    for i in range(min(workers, max(1, len(jobs))), pool.n):   # more workers than submissions
        if pool.slots[i] is not None:
            pool.slots[i].kill()
            pool.slots[i] = None
    pool.run(jobs, on_autograde, before_send=copy_db)
    graded = [s for s, r in report.results.items() if r.status == "graded"]
    if feedback and graded:
        _feedback(pool, graded, assignment, course_dir, main_url, cd, report, out)
    pool.close()

    if export:
        report.exports = _export(main_url, assignment, course_dir)
        print(_("exported: {files}").format(files=", ".join(report.exports)), file=out, flush=True)
    report.integrity = _integrity(assignment, course_dir, out)
    report.seconds = time.monotonic() - t_start
    _summary(out, report)
    return report


def _feedback(pool, students, assignment, course_dir, main_url, cd, report, out):
    """nbgrader's generate_feedback for the students graded in this run, on the workers."""
    jobs = [{"id": i, "kind": "feedback", "assignment": assignment, "student": s,
             "course": course_dir, "root": course_dir, "db_url": main_url}
            for i, s in enumerate(students)]

    def on_feedback(job, res, reason):
        if res is None or not res["success"]:
            why = reason or _reason(res)
            print("  " + _("feedback for {student} failed: {reason}").format(student=job["student"], reason=why),
                  file=out, flush=True)
            report.results[job["student"]].message += " " + _("(no feedback: {reason})").format(reason=why)

    pool.run(jobs, on_feedback)
    print(_("feedback: {path}").format(path=f"{os.path.join(course_dir, cd.feedback_directory)}/<student>/"
                                           f"{assignment}/"), file=out, flush=True)


def _export(main_url, assignment, course_dir):
    """grades-<assignment>.csv, the cumulative grades.csv and grades-cells.csv (:mod:`.export`)."""
    from nbgrader.api import Gradebook
    from .export import export_grades
    with Gradebook(main_url) as gb:
        return export_grades(gb, course_dir, assignment)


def _integrity(assignment, course_dir, out):
    """The integrity report of every autograded submission of ``assignment``, next to the
    grades (``integrity-<assignment>.csv`` and ``.html``); flags only, no score changed."""
    from .variantgrading import integrity_report
    rep = integrity_report(course_dir, assignment)
    paths = [str(p) for p in rep.write(course_dir)]
    flagged = len(rep.by_student())
    print(_("integrity: {flags} for {flagged} of {students} to look at (no score changed): {paths}").format(
        flags=ngettext("{n} flag(s)", "{n} flag(s)", len(rep.flags)).format(n=len(rep.flags)), flagged=flagged,
        students=ngettext("{n} student(s)", "{n} student(s)", len(rep.students)).format(n=len(rep.students)),
        paths=", ".join(paths)), file=out, flush=True)
    return paths


def _fmt(x):
    return "-" if x is None else (f"{x:g}")


def _progress(out, k, n, r):
    w = len(str(n))
    if r.status == "graded":
        line = (f"[{k:>{w}}/{n}] {r.student:<16} {_fmt(r.score):>6} / {_fmt(r.max_score):<6} "
                f"({r.seconds:.1f} {unit('s')})")
        if r.cells:
            line += f"  {r.cells.text()}"
    else:
        line = f"[{k:>{w}}/{n}] {r.student:<16} " + _("FAILED: {message}").format(message=r.message)
    print(line, file=out, flush=True)


def _summary(out, report):
    g = sum(r.status == "graded" for r in report.results.values())
    sk = sum(r.status == "skipped" for r in report.results.values())
    f = len(report.failed)
    print(_("done in {seconds} s: {graded} graded, {skipped} skipped, {failed} failed").format(
        seconds=f"{report.seconds:.1f}", graded=g, skipped=sk, failed=f), file=out, flush=True)
    noted = [r for r in report.results.values() if r.cells]
    if noted:
        total = CellNotes(*(tuple(x for r in noted for x in getattr(r.cells, k))
                            for k in ("restored", "ignored", "unverifiable")))
        print(_("cells not taken as submitted: {cells} —").format(cells=total.text()), file=out, flush=True)
        for r in noted:
            print(f"  {r.student}: {r.cells.listing()}", file=out, flush=True)
    for r in report.failed:
        print("  " + _("{student}: {message} — nothing in the gradebook was changed for this student").format(
            student=r.student, message=r.message), file=out, flush=True)


# =======================================================================================
# CLI
# =======================================================================================
def register(subparsers):
    """Add ``lelib grade`` to the ``lelib`` command line."""
    p = subparsers.add_parser("grade", help=_("autograde an nbgrader assignment in parallel, then "
                                              "feedback and CSV export"))
    p.add_argument("assignment", help=_("assignment id, e.g. ps3-coefficients"))
    p.add_argument("--course-dir", default=None, help=_("nbgrader course directory (default: the current "
                     "directory if it is one, else CourseDirectory.root of ~/.jupyter, else ./assignments)"))
    p.add_argument("--workers", type=int, default=None, help=_("parallel workers (default: CPUs)"))
    p.add_argument("--timeout", type=float, default=600.0, help=_("seconds per submission (default 600)"))
    p.add_argument("--student", action="append", default=None, help=_("only this student (repeatable)"))
    p.add_argument("--force", action="store_true", help=_("regrade submissions already autograded"))
    p.add_argument("--no-feedback", action="store_true", help=_("skip generate_feedback"))
    p.add_argument("--no-export", action="store_true", help=_("skip the CSV export"))
    p.add_argument("--no-sandbox", action="store_true",
                   help=_("run the submissions' kernels WITHOUT a sandbox (they get your rights: they can "
                          "read the hidden tests and change the gradebook); only for trusted submissions"))
    p.set_defaults(func=_cmd_grade)


def _cmd_grade(args):
    from .sandbox import SandboxUnavailable
    try:
        grade(args.assignment, args.course_dir, workers=args.workers, timeout=args.timeout,
              students=args.student, force=args.force, feedback=not args.no_feedback,
              export=not args.no_export, sandbox=not args.no_sandbox)
    except SandboxUnavailable as e:
        print(_("lelib grade: error: no sandbox for the submissions' code: {error}. Without it a submission "
                "runs with your rights (it can read the hidden tests and rewrite the gradebook); nothing "
                "was graded. Install it, or pass --no-sandbox to grade trusted submissions anyway.").format(error=e),
              file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        name = signal.Signals(e.signum).name if isinstance(e, Stopped) else "SIGINT"
        print(_("lelib grade: stopped ({signal}); the submissions finished so far are in the gradebook, "
                "the temporary files are removed").format(signal=name), file=sys.stderr)
        return 128 + (e.signum if isinstance(e, Stopped) else signal.SIGINT)
    return 0
