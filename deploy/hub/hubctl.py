"""Start, stop and enrol the lelib course hub (``make hub``, ``make hub-stop``; README.md here).

    hubctl.py start  [--ip 127.0.0.1] [--port 8000] [--state /srv/lelib-hub]
                     [--exchange /srv/nbgrader/exchange] [--course ID[=DIR]] ...
    hubctl.py stop   [--state ...]
    hubctl.py status [--state ...]
    hubctl.py add-student NAME [--course ID] [--password PW]
    hubctl.py add-instructor NAME [--course ID] [--password PW]
    hubctl.py grade ASSIGNMENT [--course ID] [-- LELIB_GRADE_OPTIONS ...]

Run as root (PAM login and servers running as each user need it), with the hub's environment
(``make hub-env``: ``/opt/lelib-hub/venv/bin/python``): that environment is what every server
runs, and it must be reachable by every account. ``start``
creates what is missing — the state directory, the exchange (mode 0777), each course's grader
account ``grader-<course>`` with a copy of the course directory in its home — keeps what exists
(users, groups, tokens, the gradebook), starts JupyterHub in the background and waits until it
answers. Errors are one line and exit code 2.
"""
from __future__ import annotations

import argparse
import json
import os
import pwd
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
CHP = HERE / "node_modules" / ".bin" / "configurable-http-proxy"
DEFAULT_STATE = "/srv/lelib-hub"
DEFAULT_EXCHANGE = "/srv/nbgrader/exchange"
MIN_FREE_MB = 200          # below this the exchange's disk cannot take a class's submissions


class HubError(Exception):
    """Something the person starting the hub must fix: printed as one line, exit code 2."""


# =======================================================================================
# small helpers
# =======================================================================================
def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _write_secret(path: Path):
    if not path.exists():
        path.write_text(secrets.token_hex(32) + "\n")
    path.chmod(0o600)
    return path.read_text().strip()


def _settings(state: Path):
    f = state / "hub.json"
    if not f.exists():
        raise HubError(f"no hub in {state} (no hub.json): start it with 'make hub' or 'hubctl.py start'")
    return json.loads(f.read_text())


def _pid(state: Path):
    try:
        pid = int((state / "jupyterhub.pid").read_text().strip())
        os.kill(pid, 0)
        return pid
    except (OSError, ValueError):
        return None


def _world_reachable(path: Path):
    """The first directory on the way to ``path`` that other accounts cannot enter, or None."""
    p = path.resolve()
    for d in [*reversed(p.parents), p]:
        if d.is_dir() and not os.stat(d).st_mode & 0o001:
            return d
    return None


def _run(cmd, **kw):
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    except OSError as e:
        raise HubError(f"{cmd[0]}: {e.strerror}") from None
    if r.returncode != 0:
        raise HubError(f"{' '.join(map(str, cmd))} failed: {(r.stderr or r.stdout).strip().splitlines()[-1:]}")
    return r


def _ensure_account(name, password=None):
    try:
        pwd.getpwnam(name)
    except KeyError:
        _run(["useradd", "--create-home", "--shell", "/bin/bash", name])
    if password is not None:
        _run(["chpasswd"], input=f"{name}:{password}\n")
    return pwd.getpwnam(name)


class Api:
    """The hub's REST API with the ``lelib-hubctl`` service token."""

    def __init__(self, state: Path):
        self.s = _settings(state)
        self.token = (state / "hubctl_token").read_text().strip()
        self.url = f"http://127.0.0.1:{self.s['hub_port']}/hub/api"

    def __call__(self, method, path, body=None, ok=(200, 201, 204)):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, method=method,
                                     headers={"Authorization": f"token {self.token}",
                                              "Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                text = r.read()
                return json.loads(text) if text else None
        except urllib.error.HTTPError as e:
            if e.code in ok:
                return None
            raise HubError(f"the hub refused {method} {path}: {e.code} {e.read()[:200].decode(errors='replace')}")
        except OSError as e:
            raise HubError(f"the hub does not answer at {self.url} ({e}); is it running? (make hub)") from None


# =======================================================================================
# start / stop / status
# =======================================================================================
def _check_exchange(exchange: Path):
    """Create the exchange with the permissions nbgrader needs, or say why it cannot be used."""
    try:
        exchange.mkdir(parents=True, exist_ok=True)
        exchange.chmod(0o777)          # nbgrader's release insists on exactly 0777 (no sticky bit)
    except OSError as e:
        raise HubError(f"--exchange {exchange}: cannot create it ({e.strerror})") from None
    free = shutil.disk_usage(exchange).free / 2**20
    if free < MIN_FREE_MB:
        raise HubError(f"--exchange {exchange}: only {free:.0f} MB free on its disk; "
                       f"free at least {MIN_FREE_MB} MB before starting the hub")
    blocked = _world_reachable(exchange)
    if blocked is not None:
        raise HubError(f"--exchange {exchange}: students cannot reach it ({blocked} is not "
                       "world-executable); choose a path under /srv or chmod o+x it")


def _setup_course(cid, source: Path, grader: str, env_prefix: str):
    """The grader account of a course and its course directory (copied once, never overwritten)."""
    acct = _ensure_account(grader)
    home = Path(acct.pw_dir)
    course = home / cid
    if not course.exists():
        if not (source / "nbgrader_config.py").exists():
            raise HubError(f"--course {cid}={source}: no nbgrader_config.py there (not a course directory)")
        course.mkdir(parents=True)
        shutil.copy(source / "nbgrader_config.py", course)
        shutil.copytree(source / "source", course / "source",
                        ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
        with open(course / "nbgrader_config.py", "a") as fh:   # the hub's id wins over the copied one
            fh.write(f"\n# set by deploy/hub/hubctl.py: this course's id on the hub\n"
                     f"c.CourseDirectory.course_id = {cid!r}\n")
    jdir = home / ".jupyter"
    jdir.mkdir(exist_ok=True)
    (jdir / "nbgrader_config.py").write_text(
        "# written by deploy/hub/hubctl.py (nbgrader's 'one class, multiple graders' layout)\n"
        "c = get_config()  # noqa: F821\n"
        f"c.CourseDirectory.root = {str(course)!r}\n"
        f"c.CourseDirectory.course_id = {cid!r}\n")
    # the course secret the per-student variants are drawn with (the course's nbgrader_config.py
    # reads ~/.config/lelib/course-secret of the grader account): made once, never replaced
    from lelib.grading.variantplan import new_secret
    secret_dir = home / ".config" / "lelib"
    if not (secret_dir / "course-secret").exists():
        new_secret(secret_dir / "course-secret")
    _run(["chown", "-R", f"{acct.pw_uid}:{acct.pw_gid}", str(course), str(jdir), str(home / ".config")])
    return {"id": cid, "grader": grader, "home": str(home), "root": str(course), "port": _free_port()}


def start(args):
    if os.geteuid() != 0:
        raise HubError("the hub must be started as root (PAM login, a server per account): sudo make hub")
    if not CHP.exists():
        raise HubError(f"{CHP} is missing: run 'npm ci --prefix {HERE}' (make hub does)")
    state = Path(args.state)
    pid = _pid(state)
    if pid is not None:
        s = _settings(state)
        print(f"the hub is already running (pid {pid}) at http://{s['ip']}:{s['port']}/")
        return 0
    env_prefix = sys.prefix
    for what, path in (("the Python environment", Path(sys.executable)),
                       ("the lelib package", Path(__import__("lelib").__file__).parent)):
        blocked = _world_reachable(path)
        if blocked is not None:
            raise HubError(f"{what} at {path} is not reachable by the students' accounts ({blocked} is "
                           "not world-executable); chmod o+rx it or install the project elsewhere")
    state.mkdir(parents=True, exist_ok=True)
    state.chmod(0o700)                                  # the hub's secrets: root only
    for name in ("proxy_token", "hubctl_token"):
        _write_secret(state / name)
    exchange = Path(args.exchange)
    _check_exchange(exchange)
    if args.lti13 and not (state / "lti13.json").exists():
        raise HubError(f"--lti13: {state / 'lti13.json'} is missing: write the LMS's registration there "
                       "(deploy/hub/README.md, 'LTI 1.3')")

    courses = []
    for spec in args.course or [f"lelib={ROOT / 'assignments'}"]:
        cid, _, src = spec.partition("=")
        if not cid or not cid.replace("-", "").replace("_", "").isalnum():
            raise HubError(f"--course {spec!r}: expected ID or ID=DIR, e.g. --course lelib=assignments")
        src = Path(src or ROOT / "assignments").resolve()
        _write_secret(state / f"service-{cid}.token")
        courses.append(_setup_course(cid, src, f"{args.grader_prefix}{cid}", env_prefix))

    # the servers read their Jupyter configuration from the environment (which every account can
    # reach), not from this repository (which they may not): a fresh copy at every start
    etc = Path(env_prefix) / "etc" / "lelib-hub"
    shutil.rmtree(etc, ignore_errors=True)
    shutil.copytree(HERE / "etc", etc, ignore=shutil.ignore_patterns("__pycache__"))
    _run(["chmod", "-R", "a+rX", str(etc)])
    settings = {"ip": args.ip, "port": args.port, "hub_port": _free_port(), "proxy_api_port": _free_port(),
                "exchange": str(exchange), "env": env_prefix, "etc": str(etc), "courses": courses,
                "expose_app": bool(args.expose_app), "lti13": bool(args.lti13),
                "mem_limit_mb": args.mem_limit_mb}
    (state / "hub.json").write_text(json.dumps(settings, indent=2) + "\n")

    log = open(state / "jupyterhub.log", "ab")
    proc = subprocess.Popen(
        [str(Path(env_prefix) / "bin" / "jupyterhub"), "-f", str(HERE / "jupyterhub_config.py")],
        cwd=state, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
        env=dict(os.environ, LELIB_HUB_STATE=str(state)), start_new_session=True)
    url = f"http://{args.ip}:{args.port}"
    end = time.monotonic() + args.timeout
    while True:
        if proc.poll() is not None:
            raise HubError(f"JupyterHub exited ({proc.returncode}); its log: {state / 'jupyterhub.log'}: "
                           + _last_line(state / "jupyterhub.log"))
        if _hub_ready(url) and all(_answers(f"http://127.0.0.1:{c['port']}/services/{c['id']}/api/status")
                                                for c in courses):
            break
        if time.monotonic() > end:
            raise HubError(f"the hub did not answer within {args.timeout:g} s; its log: "
                           f"{state / 'jupyterhub.log'}: " + _last_line(state / "jupyterhub.log"))
        time.sleep(0.5)
    if args.lti13:          # groups come from the LMS; the grader accounts still need theirs
        api = Api(state)
        for c in courses:
            api("POST", f"/users/{c['grader']}", ok=(409,))
            for g in (f"formgrade-{c['id']}", f"nbgrader-{c['id']}"):
                api("POST", f"/groups/{g}", ok=(409,))
            api("POST", f"/groups/formgrade-{c['id']}/users", {"users": [c["grader"]]})
    me = f"{sys.executable} {Path(__file__).resolve()}"
    print(f"""lelib course hub running (pid {proc.pid}) at {url}/
  state {state} · exchange {exchange} · log {state / 'jupyterhub.log'}
  courses: {', '.join(f"{c['id']} (formgrader {url}/services/{c['id']}/formgrader, grader account {c['grader']})" for c in courses)}

Add people (each gets a system account if missing; --password sets its password):
  {me} add-instructor NAME --password PW
  {me} add-student NAME --password PW        (repeat per student; --course ID for another course)
Then log in at {url}/hub/login. Grade a collected assignment (as root, each submission sandboxed):
  {me} grade ASSIGNMENT{"" if str(state) == DEFAULT_STATE else f" --state {state}"}
Stop the hub with: {"make hub-stop" if str(state) == DEFAULT_STATE else f"{me} stop --state {state}"}""")
    return 0


def _hub_ready(url):
    """The hub's API answers through the proxy (a 404 page from the proxy's error target is not it)."""
    try:
        with urllib.request.urlopen(f"{url}/hub/api/", timeout=3) as r:
            return "version" in json.loads(r.read())
    except (OSError, ValueError):
        return False


def _answers(url):
    try:
        with urllib.request.urlopen(url, timeout=3):
            return True
    except urllib.error.HTTPError:
        return True                         # any HTTP answer: the server is up
    except OSError:
        return False


def _last_line(path: Path):
    """The log's last error (a Python exception, a critical line), else its last line."""
    try:
        lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return "(no log)"
    for ln in reversed(lines):
        if ln.startswith(("[E ", "[C ")) or (": " in ln and ln.split(":")[0].endswith(("Error", "Exception"))):
            return ln[:300]
    return lines[-1][:300] if lines else "(empty log)"


def stop(args):
    state = Path(args.state)
    pid = _pid(state)
    if pid is None:
        print(f"no hub running from {state}")
        return 0
    os.kill(pid, signal.SIGTERM)          # the hub stops every server, service and its proxy
    end = time.monotonic() + 60
    while time.monotonic() < end and _pid(state) == pid:
        time.sleep(0.2)
        try:
            os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            pass
        try:
            if open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0] == "Z":
                break
        except OSError:
            break
    else:
        if _pid(state) == pid:
            os.killpg(pid, signal.SIGKILL)
    print(f"hub stopped (pid {pid}); users, groups, the gradebook and the exchange are kept")
    return 0


def status(args):
    state = Path(args.state)
    pid = _pid(state)
    if pid is None:
        print(f"no hub running from {state}")
        return 1
    s = _settings(state)
    users = Api(state)("GET", "/users")
    running = sum(bool(u.get("server")) for u in users)
    print(f"hub running (pid {pid}) at http://{s['ip']}:{s['port']}/: {len(users)} users, {running} servers running")
    return 0


# =======================================================================================
# enrolment
# =======================================================================================
def _course(s, cid):
    for c in s["courses"]:
        if c["id"] == cid:
            return c
    raise HubError(f"--course {cid}: not a course of this hub ({', '.join(c['id'] for c in s['courses'])})")


def _enrol(args, groups_of):
    state = Path(args.state)
    api = Api(state)
    course = _course(api.s, args.course or api.s["courses"][0]["id"])
    _ensure_account(args.name, args.password)
    api("POST", f"/users/{args.name}", ok=(409,))          # exists already: fine
    for g in groups_of(course["id"]):
        api("POST", f"/groups/{g}/users", {"users": [args.name]})
    return api, course


def add_student(args):
    api, course = _enrol(args, lambda cid: [f"nbgrader-{cid}"])
    # the roster lives in the gradebook, written by the grader account (nbgrader's own command)
    token = (Path(args.state) / f"service-{course['id']}.token").read_text().strip()
    cmd = [str(Path(api.s["env"]) / "bin" / "nbgrader"), "db", "student", "add", args.name]
    for opt in ("first_name", "last_name", "email", "lms_user_id"):
        if getattr(args, opt):
            cmd += [f"--{opt.replace('_', '-')}", getattr(args, opt)]
    acct = pwd.getpwnam(course["grader"])
    _run(cmd, cwd=course["root"], user=acct.pw_uid, group=acct.pw_gid, extra_groups=[], env={"HOME": course["home"], "PATH": f"{api.s['env']}/bin:/usr/bin:/bin",
                                       "LELIB_EXCHANGE": api.s["exchange"], "JUPYTERHUB_API_TOKEN": token,
                                       "JUPYTERHUB_API_URL": api.url, "PYTHONWARNINGS": "ignore"})
    print(f"{args.name}: student of {course['id']} (hub group nbgrader-{course['id']}, gradebook roster)")
    return 0


def add_instructor(args):
    _enrol(args, lambda cid: [f"formgrade-{cid}", f"nbgrader-{cid}"])
    print(f"{args.name}: instructor of {args.course or 'the first course'} (formgrader, Assignments tab)")
    return 0


# =======================================================================================
# grading with the sandbox
# =======================================================================================
def grade(args):
    """``lelib grade`` of one course's assignment as root, in the grader account's course
    directory, then everything in the grader's home given back to the grader account.

    The grading sandbox runs every kernel under an unprivileged uid of its own, which needs
    root: in a terminal of the course's JupyterLab (the grader account) ``lelib grade`` refuses
    to run without ``--no-sandbox``. This is the sandboxed route on the hub, for whoever is
    root on the machine. Root runs the course's ``nbgrader_config.py`` here: the grader
    account is trusted as its instructors are.
    """
    if os.geteuid() != 0:
        raise HubError("run it as root (sudo): the grading sandbox needs root")
    s = _settings(Path(args.state))
    course = _course(s, args.course or s["courses"][0]["id"])
    acct = pwd.getpwnam(course["grader"])
    rest = list(args.options)
    if any(a == "--course-dir" or a.startswith("--course-dir=") for a in rest):
        raise HubError("--course-dir: the course's directory is the grader account's; pass --course ID")
    env = {"HOME": course["home"], "PATH": f"{s['env']}/bin:/usr/bin:/bin", "LELIB_EXCHANGE": s["exchange"],
           "PYTHONWARNINGS": "ignore", "LANG": "C.UTF-8", "JUPYTER_CONFIG_DIR": f"{course['home']}/.jupyter"}
    cmd = [str(Path(s["env"]) / "bin" / "lelib"), "grade", args.assignment, "--course-dir", course["root"], *rest]
    try:
        code = subprocess.run(cmd, cwd=course["root"], env=env).returncode
    finally:     # gradebook, autograded/, feedback/, exports, logs: the grader's (the formgrader writes them)
        subprocess.run(["chown", "-R", "--no-dereference", f"{acct.pw_uid}:{acct.pw_gid}", course["home"]],
                       check=False)
    return code


def main(argv=None):
    p = argparse.ArgumentParser(prog="hubctl.py", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    st = sub.add_parser("start", help="start the hub (creating what is missing)")
    st.add_argument("--ip", default="127.0.0.1")
    st.add_argument("--port", type=int, default=8000)
    st.add_argument("--exchange", default=os.environ.get("LELIB_EXCHANGE", DEFAULT_EXCHANGE))
    st.add_argument("--course", action="append", help="ID or ID=COURSE_DIR (repeatable; default lelib=assignments)")
    st.add_argument("--grader-prefix", default="grader-", help="grader account = PREFIX + course id")
    st.add_argument("--timeout", type=float, default=180.0)
    st.add_argument("--lti13", action="store_true", help="log in through an LMS (lti13_config.py)")
    st.add_argument("--mem-limit-mb", type=int, default=None, help="memory limit of a user's server")
    st.add_argument("--expose-app", action="store_true", help=argparse.SUPPRESS)   # tests only
    st.set_defaults(func=start)
    for name, func in (("stop", stop), ("status", status)):
        sub.add_parser(name).set_defaults(func=func)
    for name, func in (("add-student", add_student), ("add-instructor", add_instructor)):
        a = sub.add_parser(name)
        a.add_argument("name")
        a.add_argument("--course", default=None)
        a.add_argument("--password", default=None)
        if name == "add-student":
            for opt in ("--first-name", "--last-name", "--email", "--lms-user-id"):
                a.add_argument(opt, default=None)
        a.set_defaults(func=func)
    g = sub.add_parser("grade", help="lelib grade, sandboxed (as root), in a course's directory")
    g.add_argument("assignment")
    g.add_argument("--course", default=None)
    g.epilog = "lelib grade's own options go after --, e.g. hubctl.py grade ps3 -- --student ada --force"
    g.set_defaults(func=grade)
    for sp in sub.choices.values():
        sp.add_argument("--state", default=os.environ.get("LELIB_HUB_STATE", DEFAULT_STATE))
    argv = sys.argv[1:] if argv is None else list(argv)
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    args = p.parse_args(argv[:len(argv) - len(extra) - (1 if "--" in argv else 0)])
    if extra and args.cmd != "grade":
        p.error("options after -- are lelib grade's (hubctl.py grade)")
    args.options = extra
    try:
        return args.func(args)
    except HubError as e:
        print(f"hubctl {args.cmd}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
