"""How many students one machine's course hub holds: N simulated students through the REST API.

    sudo .venv/bin/python benchmarks/hub_load.py [--students 10 30 60] [--json FILE] [--keep-going]

Not a test. Starts the course hub (deploy/hub, ``hubctl.py start``) with its state and exchange
in a temporary directory, generates and releases ps3-coefficients as the grader account, then
for each class size N (and N = 1 first, the reference measured in the same run):

1. creates N throw-away system accounts and enrols them through the hub's REST API (users,
   group ``nbgrader-lelib``), and gives each a token (``POST /users/{name}/tokens``);
2. starts all N servers at once (``POST /users/{name}/server``) and times until every one is
   ready — **time to all servers ready**;
3. measures the memory of every student's processes (server + kernels), RSS and PSS from
   ``/proc`` — **memory per student server**, idle and after work;
4. every student, all at once, through their own server's API: fetch ps3 (nbgrader's
   Assignments API), save a notebook with the answers (contents API), **execute** it (the
   Validate API: nbgrader runs it in a kernel of the student's server), and submit — the
   **submissions per minute** of the class;
5. collects as the grader and grades the class as the hub's instructors do (``hubctl.py grade``:
   ``lelib grade`` as root, every kernel sandboxed) — **grading throughput**;

then stops every server and deletes the accounts. Prints one row per N with the ratios to
N = 1, and writes JSON (``--json``). Bounded: every request has a time-out, every loop a
deadline; traffic goes to 127.0.0.1 only.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import os
import platform
import pwd
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HUB_ENV = Path(os.environ.get("LELIB_HUB_ENV", "/opt/lelib-hub/venv"))      # make hub-env
HUBCTL = ROOT / "deploy" / "hub" / "hubctl.py"
A = "ps3-coefficients"
NB = f"lelib/{A}/{A}.ipynb"

sys.path.insert(0, str(ROOT / "tests"))
import procs  # noqa: E402 - the tests' /proc helpers (pids of the throw-away accounts)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _sh(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    return r


def _request(url, method="GET", body=None, token=None, timeout=600):
    req = urllib.request.Request(url, method=method, data=None if body is None else json.dumps(body).encode(),
                                 headers={"Authorization": f"token {token}", "Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=timeout) as r:
        text = r.read()
    return json.loads(text) if text else None


def _memory(uid):
    """(RSS, PSS) in MB of every process of ``uid``."""
    rss = pss = 0
    for pid in procs.pids_of({uid}):
        try:
            for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
                if line.startswith("Rss:"):
                    rss += int(line.split()[1])
                elif line.startswith("Pss:"):
                    pss += int(line.split()[1])
        except OSError:
            pass
    return rss / 1024, pss / 1024


def _end_processes(uids):
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for uid in uids:
            for pid in procs.pids_of({uid}):
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
        end = time.monotonic() + 10
        while time.monotonic() < end and procs.pids_of(set(uids)):
            time.sleep(0.2)


class Bench:
    def __init__(self, base: Path):
        self.base, self.tag = base, secrets.token_hex(2)
        self.state, self.exchange = base / "state", base / "exchange"
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.grader = f"lbg{self.tag}-lelib"
        self.accounts = []

    def hubctl(self, *args):
        return _sh([str(HUB_ENV / "bin" / "python"), str(HUBCTL), *args, "--state", str(self.state)], timeout=600)

    def api(self, method, path, body=None):
        s = json.loads((self.state / "hub.json").read_text())
        token = (self.state / "hubctl_token").read_text().strip()
        return _request(f"http://127.0.0.1:{s['hub_port']}/hub/api{path}", method, body, token, timeout=120)

    def as_grader(self, *cmd):
        acct = pwd.getpwnam(self.grader)
        course = Path(acct.pw_dir) / "lelib"
        env = {"HOME": acct.pw_dir, "PATH": f"{HUB_ENV}/bin:/usr/bin:/bin", "LELIB_EXCHANGE": str(self.exchange),
               "PYTHONWARNINGS": "ignore"}
        return _sh([str(HUB_ENV / "bin" / c) if i == 0 else c for i, c in enumerate(cmd)], cwd=course,
                   user=acct.pw_uid, group=acct.pw_gid, extra_groups=[], env=env, timeout=3600)

    def start(self):
        self.hubctl("start", "--port", str(self.port), "--exchange", str(self.exchange),
                    "--grader-prefix", self.grader[:-len("lelib")])
        self.as_grader("nbgrader", "generate_assignment", A)
        self.as_grader("nbgrader", "release_assignment", A)
        course = Path(pwd.getpwnam(self.grader).pw_dir) / "lelib"
        self.released = json.loads((course / "release" / A / f"{A}.ipynb").read_text())
        source = json.loads((course / "source" / A / f"{A}.ipynb").read_text())
        answers = {}
        for cell in source["cells"]:
            gid = cell["metadata"].get("nbgrader", {}).get("grade_id", "")
            if gid.startswith("answer_"):
                src = "".join(cell["source"])
                answers[gid] = re.sub(r"### (BEGIN|END) SOLUTION\n?", "", src).strip()
        self.answered = json.loads(json.dumps(self.released))
        for cell in self.answered["cells"]:
            gid = cell["metadata"].get("nbgrader", {}).get("grade_id", "")
            if gid in answers:
                cell["source"] = answers[gid]

    def stop(self):
        try:
            self.hubctl("stop")
        except RuntimeError as e:
            print(f"hubctl stop: {e}", file=sys.stderr)
        names = self.accounts + [self.grader]
        uids = [pwd.getpwnam(n).pw_uid for n in names if _exists(n)]
        _end_processes(uids)
        for n in names:
            if _exists(n):
                subprocess.run(["userdel", "--remove", n], capture_output=True)
        shutil.rmtree(self.base, ignore_errors=True)

    # ------------------------------------------------------------------ one class size
    def run(self, n, pool):
        names = [f"lbs{self.tag}x{len(self.accounts) + i}" for i in range(n)]
        for name in names:
            _sh(["useradd", "--create-home", "--shell", "/bin/bash", name])
            self.accounts.append(name)
        self.api("POST", "/users", {"usernames": names})
        self.api("POST", "/groups/nbgrader-lelib/users", {"users": names})
        tokens = {u: self.api("POST", f"/users/{u}/tokens", {"expires_in": 7200})["token"] for u in names}

        t0 = time.monotonic()
        for u in names:
            try:
                self.api("POST", f"/users/{u}/server")
            except urllib.error.HTTPError as e:
                if e.code not in (201, 202):
                    raise
        pending, ready_at = set(names), {}
        deadline = t0 + 1800
        while pending and time.monotonic() < deadline:
            for u in list(pending):
                s = self.api("GET", f"/users/{u}").get("servers", {}).get("", {})
                if s.get("ready"):
                    ready_at[u] = time.monotonic() - t0
                    pending.discard(u)
            time.sleep(1)
        if pending:
            raise RuntimeError(f"{len(pending)} of {n} servers not ready after 30 min")
        t_ready = max(ready_at.values())
        uids = [pwd.getpwnam(u).pw_uid for u in names]
        idle = [_memory(uid) for uid in uids]

        def work(u):
            """One student's round; a failed Validate is counted (with nbgrader's reason), not
            fatal: the student submits anyway, as a person would."""
            base, tok = f"{self.url}/user/{u}", tokens[u]
            t = time.monotonic()
            _request(f"{base}/assignments/fetch", "POST", {"course_id": "lelib", "assignment_id": A}, tok)
            _request(f"{base}/api/contents/{NB}", "PUT", {"type": "notebook", "format": "json",
                                                          "content": self.answered}, tok)
            res = _request(f"{base}/assignments/validate", "POST", {"path": NB}, tok, timeout=1200)
            why = "" if res and res.get("success") else _validate_reason(res)
            peak = _memory(pwd.getpwnam(u).pw_uid)
            sub = _request(f"{base}/assignments/submit", "POST", {"course_id": "lelib", "assignment_id": A}, tok)
            if not (sub and sub.get("success")):
                raise RuntimeError(f"{u}: submit failed: {str(sub)[:500]}")
            return why, time.monotonic() - t, peak

        t1 = time.monotonic()
        results = list(pool.map(work, names))
        t_submit = time.monotonic() - t1
        failed_validate = [why for why, _, _ in results if why]
        for why in sorted(set(failed_validate)):
            print(f"  N = {n}: Validate failed for {failed_validate.count(why)} student(s): {why}", flush=True)
        busy = [peak for _, _, peak in results]

        self.as_grader("nbgrader", "collect", "--update", A)
        t2 = time.monotonic()
        only = [x for u in names for x in ("--student", u)]
        # as the hub's instructors grade (deploy/hub/README.md): root, each kernel sandboxed
        try:          # the other figures are kept when grading fails (its error is printed)
            out = _sh([str(HUB_ENV / "bin" / "python"), str(HUBCTL), "grade", A, "--state", str(self.state), "--",
                       *only, "--force", "--no-feedback"], timeout=3600).stdout
            t_grade = time.monotonic() - t2
            graded = int(re.search(r"(\d+) graded", out).group(1))
            if graded != n:
                raise RuntimeError(f"lelib grade graded {graded} of {n}:\n{out[-2000:]}")
        except (RuntimeError, AttributeError, subprocess.TimeoutExpired) as e:
            print(f"  N = {n}: grading failed: {str(e)[-1500:]}", flush=True)
            t_grade = None

        for u in names:                                   # free the machine for the next size
            try:
                self.api("DELETE", f"/users/{u}/server")
            except urllib.error.HTTPError:
                pass
        end = time.monotonic() + 300
        while time.monotonic() < end and procs.pids_of(set(uids)):
            time.sleep(1)
        mean = lambda xs: sum(xs) / len(xs)  # noqa: E731
        return {"students": n, "all_ready_s": t_ready, "median_ready_s": sorted(ready_at.values())[n // 2],
                "idle_rss_mb": mean([m[0] for m in idle]), "idle_pss_mb": mean([m[1] for m in idle]),
                "busy_rss_mb": mean([m[0] for m in busy]), "busy_pss_mb": mean([m[1] for m in busy]),
                "submit_s": t_submit, "submissions_per_min": 60 * n / t_submit,
                "validate_failed": len(failed_validate),
                "median_student_s": sorted(r[1] for r in results)[n // 2],
                "grade_s": t_grade, "graded_per_min": None if t_grade is None else 60 * n / t_grade}


def _validate_reason(res):
    """The telling part of nbgrader's failed Validate answer (a time-out, a kernel death ...)."""
    text = json.dumps(res)[:20000] if res else "no answer"
    for pat in (r"Timeout[^\\\"]*", r"(Dead)?Kernel\w*Error[^\\\"]*", r"\w+Error: [^\\\"]{0,160}"):
        m = re.search(pat, text)
        if m:
            return m.group(0)[:200]
    return text[:200]


def _exists(name):
    try:
        pwd.getpwnam(name)
        return True
    except KeyError:
        return False


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--students", type=int, nargs="+", default=[10, 30, 60])
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    if os.geteuid() != 0:
        sys.exit("hub_load.py: run as root (it creates system accounts and starts the hub)")
    base = Path(tempfile.mkdtemp(prefix="lelib-hubload-", dir="/tmp"))
    base.chmod(0o755)
    bench = Bench(base)
    rows = []
    load0 = os.getloadavg()
    try:
        bench.start()
        with cf.ThreadPoolExecutor(max_workers=max(args.students)) as pool:
            for n in [1] + [n for n in args.students if n != 1]:
                t = time.monotonic()
                rows.append(bench.run(n, pool))
                print(f"N = {n}: done in {time.monotonic() - t:.0f} s: " + json.dumps(
                    {k: v if v is None else round(v, 1) for k, v in rows[-1].items()}), flush=True)     # kept if stopped later
    finally:
        bench.stop()
    ref = rows[0]
    print(f"\nlelib course hub, {os.cpu_count()} cores, "
          f"{os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES') / 2**30:.0f} GB, "
          f"load average {load0[0]:.1f} at start, {os.getloadavg()[0]:.1f} at end")
    head = (f"{'N':>4} {'all ready s':>11} {'idle MB/st':>10} {'busy MB/st':>10} {'subm/min':>9} "
            f"{'student s':>9} {'graded/min':>10} {'val. fail':>9}  ratios to N=1: ready, per-student time")
    print(head)
    for r in rows:
        print(f"{r['students']:>4} {r['all_ready_s']:>11.1f} {r['idle_pss_mb']:>10.0f} {r['busy_pss_mb']:>10.0f} "
              f"{r['submissions_per_min']:>9.1f} {r['median_student_s']:>9.1f} "
              f"{'failed' if r['graded_per_min'] is None else format(r['graded_per_min'], '.1f'):>10} "
              f"{r['validate_failed']:>9}  "
              f"{r['all_ready_s'] / ref['all_ready_s']:.1f}x, {r['median_student_s'] / ref['median_student_s']:.1f}x")
    print("MB/st = PSS of a student's processes (server + kernels), mean; busy = right after Validate ran.")
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": {"cores": os.cpu_count(), "python": platform.python_version(),
                                                           "load_start": load0, "load_end": os.getloadavg()},
                                               "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
