"""Grading speed: ``lelib grade`` against plain serial ``nbgrader autograde``, same run.

    python benchmarks/grading.py [--students 40] [--workers N] [--keep]

Builds a temporary copy of the course with ps3-coefficients, generates it with
nbgrader, places a class of N submissions (reference answers and some with mistakes),
then autogrades the class twice from identical copies:

* plain ``nbgrader autograde ps3-coefficients`` — nbgrader's serial loop, one process
  (its kernels sandboxed too when bubblewrap works: the course's configuration);
* ``lelib grade ps3-coefficients --no-feedback --no-export`` — parallel workers, each
  forking warm kernels from a preloaded zygote into the submission's sandbox (the
  speed-up is both);
* the same with ``--no-sandbox`` — what the sandbox costs.

Both use the course's ``nbgrader_config.py``, so they execute the same preprocessors.
Prints the median autograde time of one submission (from lelib grade's per-submission
timing and from the serial total), both class times and their ratio
(targets: ratio ≥ 1.8 on 2 cores, < 10 s per submission).  Also checks that both runs
gave every student the same score.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
A = "ps3-coefficients"
MISTAKES = [
    {},
    {"s221": "s221 = m2*q2"},
    {"m211": "m211 = m2*(l2**2/3 + q2**2)", "k312": "k312 = 0"},
    {"m311": "m311 = m3*(l2 + q2)**2 + m3*l3**2*cos(q3)**2"},
    {"QG3": "raise NotImplementedError()"},
]


def _env(home):
    env = dict(os.environ, HOME=home, JUPYTER_CONFIG_DIR=f"{home}/.jupyter",
               JUPYTER_DATA_DIR=f"{home}/.local/share/jupyter", JUPYTER_RUNTIME_DIR=f"{home}/.runtime",
               IPYTHONDIR=f"{home}/.ipython", PYTHONWARNINGS="ignore",
               LELIB_EXCHANGE=f"{home}/exchange",
               LELIB_VARIANTS="off",                 # the class answers for the paper's arm
               PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    env.pop("LELIB_GRADING", None)
    return env


def _course(tmp, env):
    course = os.path.join(tmp, "course")
    os.makedirs(os.path.join(course, "source"))
    shutil.copy(os.path.join(ROOT, "assignments", "nbgrader_config.py"), course)
    shutil.copytree(os.path.join(ROOT, "assignments", "source", A), os.path.join(course, "source", A))
    subprocess.run([os.path.join(os.path.dirname(sys.executable), "nbgrader"), "generate_assignment", A],
                   cwd=course, env=env, check=True, capture_output=True)
    return course


def _class(course, n):
    import nbformat
    src = nbformat.read(os.path.join(course, "source", A, f"{A}.ipynb"), 4)
    rel = nbformat.read(os.path.join(course, "release", A, f"{A}.ipynb"), 4)
    sols = {c.metadata["nbgrader"]["grade_id"][7:]: re.sub(r"### (BEGIN|END) SOLUTION\n?", "", c.source)
            for c in src.cells if c.metadata["nbgrader"]["grade_id"].startswith("answer_")}
    for k in range(n):
        nb = nbformat.from_dict(rel)
        wrong = MISTAKES[k % len(MISTAKES)]
        for c in nb.cells:
            gid = c.metadata["nbgrader"]["grade_id"]
            if gid.startswith("answer_"):
                c.source = wrong.get(gid[7:], sols[gid[7:]])
        d = os.path.join(course, "submitted", f"student{k:02d}", A)
        os.makedirs(d)
        nbformat.write(nb, os.path.join(d, f"{A}.ipynb"))
        with open(os.path.join(d, "timestamp.txt"), "w") as fh:
            fh.write("2026-05-01 10:00:00.000000 UTC")


def _scores(course):
    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{course}/gradebook.db") as gb:
        return {s.student.id: s.score for s in gb.find_assignment(A).submissions}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--students", type=int, default=40)
    ap.add_argument("--workers", type=int, default=None, help="lelib grade workers (default: CPUs)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary courses")
    args = ap.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="lelib-bench-grading-")
    try:
        env = _env(os.path.join(tmp, "home"))
        base = _course(tmp, env)
        _class(base, args.students)
        serial, par, bare = base + "-serial", base + "-lelib", base + "-nosandbox"
        for d in (serial, par, bare):
            shutil.copytree(base, d)

        t0 = time.perf_counter()
        subprocess.run([os.path.join(os.path.dirname(sys.executable), "nbgrader"), "autograde", A],
                       cwd=serial, env=env, check=True, capture_output=True)
        t_serial = time.perf_counter() - t0

        def lelib_grade(course, *extra):
            cmd = [sys.executable, "-m", "lelib", "grade", A, "--course-dir", course, "--no-feedback",
                   "--no-export", *extra]
            if args.workers:
                cmd += ["--workers", str(args.workers)]
            t0 = time.perf_counter()
            r = subprocess.run(cmd, cwd=course, env=env, check=True, capture_output=True, text=True)
            return time.perf_counter() - t0, r.stdout

        t_lelib, stdout = lelib_grade(par)
        t_bare, _ = lelib_grade(bare, "--no-sandbox")
        per = [float(x) for x in re.findall(r"\((\d+\.\d+) s\)", stdout)]
        workers = re.search(r"with (\d+) worker", stdout).group(1)

        same = _scores(serial) == _scores(par) == _scores(bare)
        n = args.students
        print(f"# grading {n} submissions of {A} on {os.cpu_count()} CPU(s)")
        print(f"nbgrader autograde (serial)      : {t_serial:7.1f} s   ({t_serial / n:.2f} s per submission)")
        print(f"lelib grade ({workers} workers)          : {t_lelib:7.1f} s   ({t_lelib / n:.2f} s per submission)")
        print(f"lelib grade --no-sandbox         : {t_bare:7.1f} s   (the sandbox costs "
              f"{(t_lelib - t_bare) / n:+.2f} s per submission, {t_lelib / t_bare:.2f}x)")
        print(f"median autograde of one submission (lelib grade worker): {statistics.median(per):.2f} s "
              f"(min {min(per):.2f}, max {max(per):.2f}; target < 10 s)")
        print(f"speed-up lelib grade / serial nbgrader: {t_serial / t_lelib:.2f}x (target >= 1.8x on 2 cores)")
        print(f"same scores in all runs: {same}")
        return 0 if same else 1
    finally:
        if args.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
