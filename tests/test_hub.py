"""A course on a real JupyterHub, end to end, in a real browser (deploy/hub).

The test creates throw-away system accounts — one instructor, two students, the course's
grader account — (as root: ``useradd``, passwords by ``chpasswd``), starts the hub with
``deploy/hub/hubctl.py`` on a free loopback port with its state and exchange in a temporary
directory, enrols the accounts with ``hubctl.py add-instructor/add-student``, and then, through
the web pages a person uses (Debian's Chromium driven by Playwright):

1. the instructor logs in, opens the formgrader (the course's hub service), generates and
   releases ps3-coefficients;
2. each student logs in, fetches ps3 in the Assignments tab, types the answers into the
   notebook (alice all right, bob with three planted errors), saves, validates (the dialog says
   success / names what is wrong, never "CheckResult"), and submits;
3. the instructor collects in the formgrader; ``lelib grade`` typed into a terminal of the
   course's JupyterLab refuses (the grading sandbox needs root; one line naming
   ``--no-sandbox`` and its cost), so root grades with ``hubctl.py grade`` (sandboxed, files
   handed back to the grader account); the instructor grades the written answer in the
   formgrader and releases the feedback with ``lelib release-feedback`` typed into the terminal;
4. each student fetches the feedback in the Assignments tab and reads the score in it (its
   LaTeX rendered with no request leaving the hub);
5. the gradebook holds exactly 17 (alice) and 13 (bob) of 17, the export carries the roster's
   lms_user_id and the status.

Then the failure behaviour: a student's server killed mid-work loses nothing saved, and the
hub stopped and started again keeps its users, groups, the gradebook and the exchange.
Screenshots of every step are kept in the test's output directory (and copied to
``$LELIB_SCREENSHOT_DIR`` when set). Teardown stops the hub, ends every process of the
throw-away accounts by PID and deletes the accounts — also when a step fails.
"""
from __future__ import annotations

import csv
import json
import os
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

import nbformat
import pytest

import procs

ROOT = Path(__file__).resolve().parent.parent
HUB_ENV = Path(os.environ.get("LELIB_HUB_ENV", "/opt/lelib-hub/venv"))      # make hub-env
HUBCTL = ROOT / "deploy" / "hub" / "hubctl.py"
CHROMIUM = os.environ.get("LELIB_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
A = "ps3-coefficients"
NB_PATH = f"lelib/{A}/{A}.ipynb"             # path_includes_course: <course>/<assignment>
BOB_ERRORS = {                               # planted: a missing term, a sign, sin for cos
    "m211": "m211 = m2*(l2**2/3 + q2**2)",
    "s221": "s221 = m2*q2",
    "QG3": "QG3 = g*l3*m3*sin(q3)",
}
WRITTEN = {"alice": "The bar is centred on q2, so its first moment about its own centre vanishes: "
                    "only the parallel-axis term m2*q2**2 and the second moments remain.",
           "bob": "Because of the integral."}
MANUAL = {"alice": 2, "bob": 1}              # the instructor's grades of the written answer
EXPECTED = {"alice": 15 + 2, "bob": 12 + 1}

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.hub, pytest.mark.timeout(1500)]


# =======================================================================================
# accounts and processes
# =======================================================================================
def _sh(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert r.returncode == 0, f"{' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _end_processes_of(uids):
    """End every process of the throw-away accounts (each by PID; they were started by our hub)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        pids = procs.pids_of(uids)
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        end = time.monotonic() + 10
        while time.monotonic() < end and procs.pids_of(uids):
            time.sleep(0.2)
    return procs.pids_of(uids)


class Hub:
    """The hub under test: its URL, accounts, state, and its REST API (hubctl's token)."""

    def __init__(self, base: Path, shots: Path):
        tag = secrets.token_hex(3)
        self.base, self.shots = base, shots
        self.state, self.exchange = base / "state", base / "exchange"
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.names = {"instructor": f"lhi{tag}", "alice": f"lha{tag}", "bob": f"lhb{tag}"}
        self.passwords = {k: secrets.token_urlsafe(12) for k in self.names}
        self.grader = f"lhg{tag}-lelib"
        self.created = []
        self.step = 0

    # ----------------------------------------------------------------- life cycle
    def hubctl(self, *args, timeout=300):
        return _sh([str(HUB_ENV / "bin" / "python"), str(HUBCTL), *args, "--state", str(self.state)],
                   timeout=timeout)

    def course_source(self):
        """The repository's course with per-student variants off: this class answers for the
        paper's arm (variants on the hub's pipeline: tests/test_variant_pipeline.py)."""
        course = self.base / "course"
        if not course.exists():
            shutil.copytree(ROOT / "assignments" / "source", course / "source")
            shutil.copy(ROOT / "assignments" / "nbgrader_config.py", course)
            with open(course / "nbgrader_config.py", "a") as fh:
                fh.write("\n# tests/test_hub.py: every student the paper's arm\n"
                         "c.LelibVariants.assignments = {}\n")
        return course

    def start(self):
        return self.hubctl("start", "--port", str(self.port), "--exchange", str(self.exchange),
                           "--grader-prefix", self.grader[:-len("lelib")], "--expose-app",
                           "--course", f"lelib={self.course_source()}")

    def create_accounts(self):
        for who, name in self.names.items():            # the test's own throw-away accounts
            _sh(["useradd", "--create-home", "--shell", "/bin/bash", name])
            self.created.append(name)
            _sh(["chpasswd"], input=f"{name}:{self.passwords[who]}\n")

    def uids(self):
        out = set()
        for name in self.created + [self.grader]:
            try:
                out.add(pwd.getpwnam(name).pw_uid)
            except KeyError:
                pass
        return out

    def teardown(self):
        errors = []
        for log in (self.state / "jupyterhub.log",):       # kept with the screenshots
            if log.exists():
                shutil.copy(log, self.shots / log.name)
        try:
            self.hubctl("stop", timeout=120)
        except AssertionError as e:
            errors.append(str(e))
        left = _end_processes_of(self.uids())
        if left:
            errors.append(f"processes of the test accounts still running: {left}")
        for name in self.created + [self.grader]:
            try:
                pwd.getpwnam(name)
            except KeyError:
                continue
            r = subprocess.run(["userdel", "--remove", name], capture_output=True, text=True)
            if r.returncode not in (0, 12):               # 12: mail spool missing, home removed
                errors.append(f"userdel {name}: {r.stderr.strip()}")
        shutil.rmtree(self.base, ignore_errors=True)
        return errors

    # ----------------------------------------------------------------- API and files
    def api(self, method, path, body=None):
        token = (self.state / "hubctl_token").read_text().strip()
        s = json.loads((self.state / "hub.json").read_text())
        req = urllib.request.Request(f"http://127.0.0.1:{s['hub_port']}/hub/api{path}", method=method,
                                     data=None if body is None else json.dumps(body).encode(),
                                     headers={"Authorization": f"token {token}"})
        with urllib.request.urlopen(req, timeout=30) as r:
            text = r.read()
        return json.loads(text) if text else None

    @property
    def course(self):
        return Path(pwd.getpwnam(self.grader).pw_dir) / "lelib"

    def home(self, who):
        return Path(pwd.getpwnam(self.names[who]).pw_dir)

    def log_tail(self):
        try:
            return (self.state / "jupyterhub.log").read_text(errors="replace")[-5000:]
        except OSError:
            return "(no hub log)"

    def shot(self, page, name):
        self.step += 1
        path = self.shots / f"{self.step:02d}-{name}.png"
        page.screenshot(path=str(path), full_page=False)
        out = os.environ.get("LELIB_SCREENSHOT_DIR")
        if out:
            shutil.copy(path, out)
        return path


@pytest.fixture(scope="module")
def hub(tmp_path_factory):
    if os.geteuid() != 0:
        pytest.fail("the hub test creates system accounts and runs JupyterHub as root: run it as root")
    for what, path in (("the hub's environment (make hub-env)", HUB_ENV / "bin" / "jupyterhub"),
                       ("configurable-http-proxy (make hub-env)",
                        ROOT / "deploy" / "hub" / "node_modules" / ".bin" / "configurable-http-proxy"),
                       ("Chromium (apt-get install chromium)", Path(CHROMIUM))):
        if not path.exists():
            pytest.fail(f"{what} is missing: {path}")
    base = Path(tempfile.mkdtemp(prefix="lelib-hubtest-", dir="/tmp"))
    base.chmod(0o755)                      # the students' servers must reach the exchange in it
    h = Hub(base, tmp_path_factory.mktemp("hub-screenshots"))
    try:
        h.create_accounts()
        h.start()
        h.hubctl("add-instructor", h.names["instructor"])
        for who, lms in (("alice", "lms-1001"), ("bob", "lms-1002")):
            h.hubctl("add-student", h.names[who], "--lms-user-id", lms)
        yield h
    finally:
        errors = h.teardown()
        assert not errors, errors


# =======================================================================================
# browser helpers
# =======================================================================================
@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


class Person:
    """One person's browser session on the hub (own cookies), with a record of every request
    that tried to leave the hub."""

    def __init__(self, hub, browser, who):
        self.hub, self.who, self.name = hub, who, hub.names[who]
        self.ctx = browser.new_context(viewport={"width": 1500, "height": 1000})
        self.external = []
        self.ctx.route("**/*", self._route)
        self.page = self.ctx.new_page()
        self.page.set_default_timeout(60_000)

    def _route(self, route):
        url = route.request.url
        if url.startswith(self.hub.url) or url.startswith(("data:", "blob:")):
            route.continue_()
        else:                                  # nothing may be fetched from outside the machine
            self.external.append(url)
            route.abort()

    def shot(self, name):
        return self.hub.shot(self.page, f"{self.who}-{name}")

    def login(self):
        p = self.page
        p.goto(f"{self.hub.url}/hub/login")
        p.fill("input[name=username]", self.name)
        p.fill("input[name=password]", self.hub.passwords[self.who])
        p.click("#login_submit, input[type=submit], button[type=submit]")

    def wait_lab(self, timeout=240):
        try:
            self.page.wait_for_url(re.compile(r".*/user/[^/]+/lab.*"), timeout=timeout * 1000)
            self.page.wait_for_selector("#jp-main-dock-panel", timeout=120_000)
        except Exception:
            self.shot("lab-not-ready")
            raise AssertionError(f"{self.who}'s JupyterLab did not start:\n{self.hub.log_tail()}")
        self.page.wait_for_function("() => window.jupyterapp && window.jupyterapp.shell", timeout=60_000)

    def menu(self, top, item):
        p = self.page
        p.locator(".lm-MenuBar-itemLabel", has_text=re.compile(f"^{top}$")).click()
        p.locator(".lm-Menu-itemLabel", has_text=re.compile(f"^{item}$")).click()

    def assignments_tab(self):
        self.menu("Nbgrader", "Assignment List")
        self.page.wait_for_selector("#nbgrader-assignment-list")
        return self.page.locator("#nbgrader-assignment-list")

    def click_in_list(self, listing, button, then_list, timeout=120):
        """Press ``button`` on ps3's row of ``listing`` and wait for ps3 in ``then_list``."""
        p = self.page
        row = p.locator(f"#{listing} .list_item", has_text=A).first
        row.wait_for(timeout=90_000)
        row.locator("button", has_text=re.compile(f"^{button}$")).click()
        p.locator(f"#{then_list} .list_item", has_text=A).first.wait_for(timeout=timeout * 1000)


_NOTEBOOK_JS = """
    window.lelibNotebook = () => {
        const app = window.jupyterapp;
        const panel = Array.from(app.shell.widgets('main')).find(
            w => w.context && w.context.path.endsWith('%s') && w.content && w.content.model);
        if (panel && app.shell.currentWidget !== panel) { app.shell.activateById(panel.id); }
        return panel;
    };
""" % NB_PATH

_INDEX_JS = """(gid) => {
    const nb = window.lelibNotebook().content;
    const cells = nb.model.cells;
    for (let i = 0; i < cells.length; i++) {
        const c = cells.get(i);
        const meta = c.getMetadata ? c.getMetadata('nbgrader') : (c.metadata || {}).nbgrader;
        if (meta && meta.grade_id === gid) { return i; }
    }
    return -1;
}"""

_EDIT_JS = """(i) => {
    const nb = window.lelibNotebook().content;
    nb.activeCellIndex = i;
    nb.scrollToItem ? nb.scrollToItem(i) : nb.activeCell.node.scrollIntoView();
    nb.mode = 'edit';
    nb.activeCell.editor.focus();
    return nb.activeCell.model.type;
}"""


def _type_into_cell(page, grade_id, text):
    """Put ``text`` in the cell ``grade_id`` as a person would: select its editor's content
    and type over it (inserted like a paste, so the editor adds no closing brackets)."""
    i = page.evaluate(_INDEX_JS, grade_id)
    assert i >= 0, f"no cell {grade_id} in the notebook"
    kind = page.evaluate(_EDIT_JS, i)
    page.wait_for_timeout(150)
    page.keyboard.press("Control+a")
    page.keyboard.insert_text(text)
    page.keyboard.press("Control+Enter" if kind == "markdown" else "Escape")


def _solutions():
    nb = nbformat.read(ROOT / "assignments" / "source" / A / f"{A}.ipynb", 4)
    out = {}
    for c in nb.cells:
        gid = c.metadata.get("nbgrader", {}).get("grade_id", "")
        if gid.startswith("answer_"):
            out[gid[7:]] = re.sub(r"### (BEGIN|END) SOLUTION\n?", "", c.source).strip()
    return out


def _open_terminal(person, home):
    """A terminal in the page's JupyterLab (the launcher's Terminal card), ready for input:
    what is typed before its shell is up is lost, so type a harmless probe until it lands."""
    p = person.page
    p.locator(".jp-LauncherCard", has_text="Terminal").first.click()
    p.wait_for_selector(".jp-Terminal .xterm-helper-textarea", state="attached", timeout=60_000)
    probe = home / ".lelib-terminal-ready"
    end = time.monotonic() + 120
    while not probe.exists():
        assert time.monotonic() < end, "the terminal never took input"
        p.locator(".jp-Terminal .xterm-helper-textarea").last.focus()
        p.keyboard.type("touch ~/.lelib-terminal-ready\n")
        for _ in range(10):
            if probe.exists():
                break
            time.sleep(0.5)
    probe.unlink()
    p.keyboard.type("clear\n")


def _terminal(person, home, command, timeout=900, expect=0):
    """Type ``command`` into the open terminal of the page's JupyterLab and wait for it to end.

    The terminal draws on a canvas (no text in the page to read back), so the command line
    also leaves its exit status and output in the account's home for the test to check.
    """
    p = person.page
    status, out = home / ".lelib-status", home / ".lelib-output"
    for f in (status, out):
        f.unlink(missing_ok=True)
    p.locator(".jp-Terminal .xterm-helper-textarea").last.focus()
    p.keyboard.type(f"{command} 2>&1 | tee ~/.lelib-output; echo ${{PIPESTATUS[0]}} > ~/.lelib-status\n")
    end = time.monotonic() + timeout
    while time.monotonic() < end and not status.exists():
        time.sleep(1)
    assert status.exists(), f"{command!r} did not finish within {timeout} s"
    p.wait_for_timeout(1500)                                # the last lines drawn
    text = out.read_text(errors="replace")
    assert status.read_text().strip() == str(expect), f"{command!r} exited {status.read_text().strip()}, " \
        f"not {expect}:\n{text[-3000:]}"
    return text



# =======================================================================================
# the course, end to end
# =======================================================================================
def test_a_course_on_the_hub_in_the_browser(hub, browser):
    instructor = Person(hub, browser, "instructor")
    alice, bob = Person(hub, browser, "alice"), Person(hub, browser, "bob")
    sols = _solutions()

    # ---------------------------------------------------------------- 1. release
    instructor.login()
    instructor.wait_lab()
    instructor.shot("lab")
    fg = instructor.page
    fg.goto(f"{hub.url}/services/lelib/formgrader")
    row = fg.locator("tr", has_text=A).first
    row.wait_for()
    instructor.shot("formgrader")

    def formgrader_action(icon, what):
        fg.locator("tr", has_text=A).first.locator(f"span.{icon}").click()
        modal = fg.locator("#success-modal, #error-modal").first
        modal.wait_for(state="visible", timeout=300_000)
        instructor.shot(what)
        text = modal.inner_text()
        assert fg.locator("#success-modal").count() == 1, f"{what} failed in the formgrader:\n{text}"
        modal.locator(".modal-footer button").last.click()
        modal.wait_for(state="detached", timeout=30_000)

    formgrader_action("glyphicon-education", "generate")
    formgrader_action("glyphicon-cloud-upload", "release")
    assert (hub.exchange / "lelib" / "outbound" / A / f"{A}.ipynb").exists()

    # ---------------------------------------------------------------- 2. students work
    for s in (alice, bob):                    # both servers spawn at once
        s.login()
    for s in (alice, bob):
        s.wait_lab()
        s.assignments_tab()
        s.click_in_list("released_assignments_list", "Fetch", "fetched_assignments_list")
        s.shot("fetched")
        assert (s.hub.home(s.who) / NB_PATH).exists()

        # open the notebook from the Assignments tab: unfold ps3, click its notebook
        fetched = s.page.locator("#fetched_assignments_list")
        fetched.locator(".list_item", has_text=A).first.locator("a").first.click()
        fetched.locator(".nested_list_item a", has_text=A).first.click()
        s.page.wait_for_selector(".jp-NotebookPanel .jp-Notebook-ExecutionIndicator[data-status='idle']",
                                 timeout=180_000)
        s.page.evaluate(_NOTEBOOK_JS)
        s.page.wait_for_function("() => !!window.lelibNotebook()", timeout=60_000)
        answers = dict(sols, **(BOB_ERRORS if s.who == "bob" else {}))
        for name, text in answers.items():
            _type_into_cell(s.page, f"answer_{name}", text)
        _type_into_cell(s.page, "explain_m211", WRITTEN[s.who])
        s.page.keyboard.press("Control+s")
        s.page.wait_for_function("() => !window.lelibNotebook().context.model.dirty", timeout=60_000)
        saved = nbformat.read(s.hub.home(s.who) / NB_PATH, 4)
        got = {c.metadata["nbgrader"]["grade_id"][7:]: c.source for c in saved.cells
               if c.metadata.get("nbgrader", {}).get("grade_id", "").startswith("answer_")}
        assert got == answers, f"{s.who}'s saved answers differ from what was typed"
        s.shot("answered")

        # Validate (the notebook's toolbar button): nbgrader runs the notebook
        s.page.locator(".jp-NotebookPanel-toolbar button, .jp-NotebookPanel-toolbar .jp-ToolbarButtonComponent",
                       has_text="Validate").first.click()
        dialog = s.page.locator(".nbgrader-SuccessDialog, .nbgrader-ErrorDialog").first
        dialog.wait_for(timeout=300_000)
        s.shot("validated")
        text = dialog.inner_text()
        assert "CheckResult" not in text and "cannot be converted to a float" not in text, text
        if s.who == "alice":
            assert "Success! Your notebook passes all the tests." in text, text
        else:
            assert "s221 is not right: the sign is wrong." in text, text
            assert "Success!" not in text
        dialog.locator(".jp-Dialog-button").last.click()

        s.assignments_tab()
        s.click_in_list("fetched_assignments_list", "Submit", "submitted_assignments_list")
        s.shot("submitted")

    # ---------------------------------------------------------------- 3. collect, grade
    fg.goto(f"{hub.url}/services/lelib/formgrader/manage_assignments")
    fg.locator("tr", has_text=A).first.wait_for()
    formgrader_action("glyphicon-cloud-download", "collect")
    for s in ("alice", "bob"):
        assert (hub.course / "submitted" / hub.names[s] / A / f"{A}.ipynb").exists()

    fg.goto(f"{hub.url}/services/lelib/lab")
    fg.wait_for_selector(".jp-Launcher", timeout=120_000)
    _open_terminal(instructor, Path(pwd.getpwnam(hub.grader).pw_dir))
    grader_home = Path(pwd.getpwnam(hub.grader).pw_dir)
    # the grading sandbox gives every kernel a uid of its own, which needs root: in the grader
    # account's terminal lelib grade refuses (one line saying why and what --no-sandbox costs)
    shown = _terminal(instructor, grader_home, f"lelib grade {A}", expect=2)
    instructor.shot("lelib-grade-needs-root")
    assert "needs root" in shown and "--no-sandbox" in shown and "nothing was graded" in shown, shown
    assert "Traceback" not in shown and not (hub.course / "autograded").exists()
    # the machine's root grades, sandboxed, in the grader's course directory (hubctl.py grade)
    graded = hub.hubctl("grade", A, timeout=1200).stdout
    (hub.shots / "lelib-grade.txt").write_text(graded)
    assert "2 graded, 0 skipped, 0 failed" in graded, graded
    assert re.search(rf"{hub.names['alice']}\s+15 / 17", graded) and re.search(rf"{hub.names['bob']}\s+12 / 17", graded)
    grader_uid = pwd.getpwnam(hub.grader).pw_uid             # handed back: the formgrader writes them
    assert {p.stat().st_uid for p in [hub.course / "gradebook.db", *hub.course.rglob("*")]} == {grader_uid}

    # the written answer, graded by hand in the formgrader (names revealed per row)
    for who in ("alice", "bob"):
        fg.goto(f"{hub.url}/services/lelib/formgrader/gradebook/{A}/{A}")
        row = fg.locator("tr", has_text=hub.names[who]).first
        row.wait_for()
        row.locator("a", has_text="Submission #").first.click()
        box = fg.locator("input#explain_m211")
        box.wait_for()
        fg.wait_for_load_state("networkidle")               # the grades loaded (else they overwrite)
        assert WRITTEN[who][:40] in fg.inner_text("body")
        for attempt in range(4):                            # typed while the page still loaded: again
            box.fill(str(MANUAL[who]))
            box.press("Tab")
            end = time.monotonic() + 15
            while time.monotonic() < end and _manual_score(hub, who) != MANUAL[who]:
                time.sleep(0.5)
            if _manual_score(hub, who) == MANUAL[who]:
                break
        assert _manual_score(hub, who) == MANUAL[who], f"the formgrader did not save {who}'s manual grade"
        instructor.shot(f"manual-grade-{who}")

    fg.goto(f"{hub.url}/services/lelib/lab")               # back to the terminal (still running)
    fg.wait_for_selector(".jp-Terminal .xterm-helper-textarea", state="attached", timeout=120_000)
    fg.wait_for_timeout(3000)
    shown = _terminal(instructor, grader_home, f"lelib release-feedback {A}")
    instructor.shot("release-feedback")
    assert "2 released, 0 to hand out, 0 withheld" in shown, shown
    assert len(list((hub.exchange / "lelib" / "feedback").glob("*.html"))) == 2

    # ---------------------------------------------------------------- 4. feedback
    for s in (alice, bob):
        s.page.goto(f"{hub.url}/user/{s.name}/lab")
        s.wait_lab()
        s.assignments_tab()
        row = s.page.locator("#submitted_assignments_list .list_item", has_text=A).first
        row.locator("button", has_text="Fetch Feedback").click()
        s.page.locator("#submitted_assignments_list a", has_text="view feedback").first.wait_for(timeout=120_000)
        s.shot("feedback-fetched")
        fb = sorted((s.hub.home(s.who) / "lelib" / A / "feedback").glob(f"*/{A}.html"))
        assert len(fb) == 1, fb
        rel = fb[0].relative_to(s.hub.home(s.who))
        s.page.goto(f"{hub.url}/user/{s.name}/files/{rel}")
        s.page.wait_for_selector("mjx-container", timeout=60_000)     # LaTeX rendered, offline
        s.shot("feedback")
        body = s.page.inner_text("body")
        assert f"{A} (Score: {EXPECTED[s.who]:.1f} / 17.0)" in body, body[:500]
        assert s.page.locator("mjx-merror").count() == 0
        assert not s.external, f"requests left the hub: {s.external}"

    # ---------------------------------------------------------------- 5. the gradebook
    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{hub.course / 'gradebook.db'}") as gb:
        for who, score in EXPECTED.items():
            sub = gb.find_submission(A, hub.names[who])
            assert sub.score == score and sub.max_score == 17, (who, sub.score)
            assert not sub.needs_manual_grade
    with open(hub.course / f"grades-{A}.csv", newline="") as fh:
        rows = {r["student_id"]: r for r in csv.DictReader(fh)}
    assert {rows[hub.names[w]]["lms_user_id"] for w in ("alice", "bob")} == {"lms-1001", "lms-1002"}
    assert {rows[hub.names[w]]["status"] for w in ("alice", "bob")} == {"graded"}
    # nbgrader's own formgrader pages ask a CDN for MathJax 2 (blocked here, so nothing left the
    # machine; their LaTeX then shows as source): that is the only outside request allowed
    assert all("mathjax" in u.lower() for u in instructor.external), instructor.external
    for p in (instructor, alice, bob):
        p.ctx.close()



def _manual_score(hub, who):
    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{hub.course / 'gradebook.db'}") as gb:
        return gb.find_grade("explain_m211", A, A, hub.names[who]).manual_score


# =======================================================================================
# failure behaviour
# =======================================================================================
def _server_pid(hub, who):
    uid = pwd.getpwnam(hub.names[who]).pw_uid
    for pid in procs.pids_of({uid}):
        try:
            if b"jupyterhub-singleuser" in Path(f"/proc/{pid}/cmdline").read_bytes():
                return pid
        except OSError:
            pass
    return None


def _start_server(hub, who, timeout=240):
    name = hub.names[who]
    try:
        hub.api("POST", f"/users/{name}/server")
    except urllib.error.HTTPError as e:
        assert e.code in (201, 202, 400), e           # 400: already running
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        u = hub.api("GET", f"/users/{name}")
        if u.get("server") and not u.get("pending"):
            return
        time.sleep(1)
    raise AssertionError(f"{name}'s server did not start:\n{hub.log_tail()}")


def test_a_killed_server_loses_nothing_saved(hub):
    path = hub.home("alice") / NB_PATH
    before = path.read_bytes()
    _start_server(hub, "alice")
    pid = _server_pid(hub, "alice")
    assert pid is not None
    os.kill(pid, signal.SIGKILL)                       # the server dies mid-work
    end = time.monotonic() + 90
    while time.monotonic() < end and hub.api("GET", f"/users/{hub.names['alice']}").get("server"):
        time.sleep(1)                                  # the hub notices (its poll)
    assert path.read_bytes() == before                 # what was saved is there
    _start_server(hub, "alice")                        # and the student carries on
    token = hub.api("POST", f"/users/{hub.names['alice']}/tokens", {"expires_in": 600})["token"]
    req = urllib.request.Request(f"{hub.url}/user/{hub.names['alice']}/api/contents/{NB_PATH}",
                                 headers={"Authorization": f"token {token}"})
    with urllib.request.urlopen(req, timeout=30) as r:
        served = json.loads(r.read())["content"]
    assert [c["source"] for c in served["cells"]] == [c.source for c in nbformat.reads(before.decode(), 4).cells]


def test_a_restarted_hub_keeps_users_groups_and_the_exchange(hub):
    inbound = sorted(p.name for p in (hub.exchange / "lelib" / "inbound").iterdir())
    users_before = {u["name"]: sorted(u["groups"]) for u in hub.api("GET", "/users")}
    hub.hubctl("stop", timeout=120)
    people = {pwd.getpwnam(n).pw_uid for n in hub.names.values()}
    end = time.monotonic() + 30
    while time.monotonic() < end and procs.pids_of(people):
        time.sleep(0.5)
    assert procs.pids_of(people) == [], "the stopped hub left servers running"
    hub.hubctl("start", "--port", str(hub.port), "--exchange", str(hub.exchange),
               "--grader-prefix", hub.grader[:-len("lelib")], "--expose-app")
    users_after = {u["name"]: sorted(u["groups"]) for u in hub.api("GET", "/users")}
    assert users_after == users_before
    assert sorted(p.name for p in (hub.exchange / "lelib" / "inbound").iterdir()) == inbound
    assert (hub.exchange / "lelib" / "outbound" / A / f"{A}.ipynb").exists()
    from nbgrader.api import Gradebook
    with Gradebook(f"sqlite:///{hub.course / 'gradebook.db'}") as gb:
        assert gb.find_submission(A, hub.names["alice"]).score == EXPECTED["alice"]
