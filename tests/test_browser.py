"""A real browser runs a course notebook in a real JupyterLab.

The test starts ``python -m jupyterlab`` itself (no shell in between, so the PID it holds is the
server's), on 127.0.0.1, a free port and a token, with a temporary HOME, runtime and config
directory (the data path is left alone: the venv's kernelspec lives there). It serves a copy of
``course/`` so that autosave can never write outputs into the committed notebooks. Debian's
Chromium is driven through Playwright (``executable_path``; no ``playwright install``).

It opens the notebook, waits until the kernel is really ready (the REST API reports it idle *and*
the notebook shows it idle), runs all cells — retrying "Run All" if the first cell never got an
execution count, the known way a command sent too early is lost — and waits for every code cell
to finish. Then: a widget is rendered and visible, its figure is drawn on an interactive canvas (ipympl)
and is redrawn when a slider moves, no error or stderr output is on the page, and a screenshot
is saved.  A second test shows a 3-D arm view and turns it with a mouse drag. Teardown shuts the kernels down through the API and stops the server, its
process group and every process it spawned (kernels run in sessions of their own), each by PID.
"""
from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("LELIB_CHROMIUM", "/usr/bin/chromium")
COURSE = Path(__file__).resolve().parent.parent / "course"
NOTEBOOK = "07-ablation.ipynb" if (COURSE / "07-ablation.ipynb").exists() else "00-start-here.ipynb"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _descendants(pid):
    """PIDs of every live descendant of ``pid`` (from /proc)."""
    children = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _stop(pids, sig=signal.SIGTERM):
    for pid in pids:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass


def _wait_gone(pids, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(_alive(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if _alive(p)]


class Lab:
    def __init__(self, root: Path, tmp: Path):
        self.port = _free_port()
        self.token = secrets.token_hex(16)
        self.url = f"http://127.0.0.1:{self.port}"
        home, runtime, config = tmp / "home", tmp / "runtime", tmp / "config"
        for d in (home, runtime, config / "labconfig"):
            d.mkdir(parents=True)
        # no announcement/news pop-ups over the notebook (they would also try the network)
        (config / "labconfig" / "page_config.json").write_text(json.dumps(
            {"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": True}}))
        env = dict(os.environ, HOME=str(home), JUPYTER_RUNTIME_DIR=str(runtime),
                   JUPYTER_CONFIG_DIR=str(config))
        env.pop("JUPYTER_TOKEN", None)
        args = [sys.executable, "-m", "jupyterlab", "--no-browser", "--ip=127.0.0.1",
                f"--port={self.port}", "--port-retries=0", f"--IdentityProvider.token={self.token}",
                f"--ServerApp.root_dir={root}", "--LabApp.expose_app_in_browser=True",
                "--ServerApp.open_browser=False"]
        if os.geteuid() == 0:
            args.append("--allow-root")
        self.log = open(tmp / "jupyterlab.log", "wb")
        self.proc = subprocess.Popen(args, env=env, stdout=self.log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
        self.log_path = tmp / "jupyterlab.log"

    def api(self, path, method="GET"):
        req = urllib.request.Request(f"{self.url}{path}", method=method,
                                     headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(req, timeout=10) as r:
            body = r.read()
        return json.loads(body) if body else None

    def wait_up(self, timeout=60):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited ({self.proc.returncode}):\n{self.log_text()}")
            try:
                self.api("/api/status")
                return
            except OSError:
                time.sleep(0.3)
        raise RuntimeError(f"jupyter lab did not answer within {timeout} s:\n{self.log_text()}")

    def log_text(self):
        self.log.flush()
        return self.log_path.read_text(errors="replace")[-4000:]

    def stop(self):
        pid = self.proc.pid
        try:
            for k in self.api("/api/kernels"):
                self.api(f"/api/kernels/{k['id']}", method="DELETE")
        except OSError:
            pass
        spawned = _descendants(pid)               # kernels live in their own sessions
        _stop([pid])
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=10)
        try:
            os.killpg(pid, signal.SIGTERM)       # anything left in the server's process group
        except ProcessLookupError:
            pass
        _stop(spawned)
        left = _wait_gone(spawned, 10)
        _stop(left, signal.SIGKILL)
        self.log.close()
        return _wait_gone(spawned + [pid], 5)


@pytest.fixture
def lab(tmp_path):
    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM}: apt-get install chromium")
    root = tmp_path / "course"
    shutil.copytree(COURSE, root, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    server = Lab(root, tmp_path)
    server.root = root
    try:
        server.wait_up()
        yield server
    finally:
        left = server.stop()
        assert not left, f"processes still running after teardown: {left}"


def _kernel_idle(lab):
    try:
        ks = lab.api("/api/kernels")
    except OSError:
        return False
    return bool(ks) and all(k.get("execution_state") == "idle" for k in ks)


def _prompts(page):
    return page.eval_on_selector_all(
        ".jp-Notebook .jp-CodeCell .jp-InputPrompt", "els => els.map(e => e.textContent.trim())")


_COUNTS_JS = """() => {
    const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;
    if (!w || !w.content || !w.content.model) { return null; }
    const cells = w.content.model.cells, out = [];
    for (let i = 0; i < cells.length; i++) {
        const c = cells.get(i);
        if (c.type === 'code') { out.push(c.executionCount); }
    }
    return out;
}"""


def _execution_counts(page):
    """Execution counts of every code cell from the notebook's model — not the DOM, which
    JupyterLab 4 renders lazily (cells out of view may have no prompt element)."""
    return page.evaluate(_COUNTS_JS)


def run_notebook(page, lab, notebook):
    """Open ``notebook`` in the lab, wait for a really idle kernel, Run All and wait until
    every code cell has run; returns the execution counts."""
    page.goto(f"{lab.url}/lab/tree/{notebook}?token={lab.token}")
    page.wait_for_selector(".jp-NotebookPanel .jp-CodeCell", timeout=90_000)
    # a real ready state: the server's kernel idle and the notebook's indicator idle
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        ui_idle = page.locator(".jp-NotebookPanel .jp-Notebook-ExecutionIndicator[data-status='idle']")
        if _kernel_idle(lab) and ui_idle.count() > 0:
            break
        time.sleep(0.5)
    else:
        pytest.fail(f"the kernel never became idle:\n{lab.log_text()}")
    for attempt in range(4):
        page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
        t0 = time.monotonic()
        while time.monotonic() - t0 < 20:
            first = _prompts(page)[0]
            if any(ch.isdigit() or ch == "*" for ch in first):
                break
            time.sleep(0.3)
        else:
            continue                       # Run All was dropped: send it again
        break
    else:
        pytest.fail("Run All never started executing the notebook")
    # wait until every code cell (from the notebook model) has an execution count and
    # the kernel is idle again
    deadline = time.monotonic() + 420
    while time.monotonic() < deadline:
        counts = _execution_counts(page)
        if counts and all(c is not None for c in counts) and _kernel_idle(lab) \
                and not any("*" in p for p in _prompts(page)):
            return counts
        time.sleep(0.5)
    pytest.fail(f"not every cell finished: execution counts {_execution_counts(page)}, "
                f"prompts {_prompts(page)}")


#: a cheap fingerprint of what a canvas shows: (width, height, hash, share of non-white pixels)
CANVAS_PRINT = """e => {
    const d = e.getContext('2d').getImageData(0, 0, e.width, e.height).data;
    let h = 0, ink = 0;
    for (let i = 0; i < d.length; i += 4) {
        if (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250) { ink++; h = (h * 31 + d[i] + 7 * d[i + 1] + 13 * i) | 0; }
    }
    return [e.width, e.height, h, ink / (d.length / 4)];
}"""


def _canvas(page):
    """The first explorer figure: ipympl's drawing canvas (the lower of its two canvases)."""
    c = page.locator(".jp-OutputArea-output .jupyter-matplotlib-canvas-div canvas").first
    c.wait_for(state="attached", timeout=60_000)
    c.scroll_into_view_if_needed()
    return c


def _wait_drawn(page, canvas, before=None, timeout=30):
    """Wait until the canvas shows a figure (and a different one from ``before``)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        fp = canvas.evaluate(CANVAS_PRINT)
        if fp[0] > 100 and fp[3] > 0.02 and (before is None or fp[2] != before[2]):
            return fp
        time.sleep(0.2)
    pytest.fail(f"the canvas was not (re)drawn within {timeout} s: {canvas.evaluate(CANVAS_PRINT)}")


def _no_errors(page):
    stderr = page.locator(".jp-RenderedText[data-mime-type='application/vnd.jupyter.stderr']")
    texts = stderr.all_inner_texts()
    assert not texts, f"error/stderr output on the page: {[t[:500] for t in texts]}"
    assert page.get_by_text("Traceback").count() == 0


def _keep(tmp_path, *shots):
    out = os.environ.get("LELIB_SCREENSHOT_DIR")
    for shot in shots:
        assert shot.stat().st_size > 5_000, shot
        if out:
            shutil.copy(shot, out)


def test_run_all_in_jupyterlab(lab, tmp_path):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1500, "height": 1100})
            counts = run_notebook(page, lab, NOTEBOOK)
            nb = json.loads((COURSE / NOTEBOOK).read_text())
            assert len(counts) == sum(c["cell_type"] == "code" for c in nb["cells"])

            widget = page.locator(".jp-OutputArea-output .jupyter-widgets.widget-slider, "
                                  ".jp-OutputArea-output .jupyter-widgets .widget-slider").first
            widget.wait_for(state="attached", timeout=30_000)
            widget.scroll_into_view_if_needed()
            assert widget.is_visible(), "no slider widget is visible"
            canvas = _canvas(page)
            fp0 = _wait_drawn(page, canvas)

            # the explorer is live: nudge its first slider from the keyboard, the figure is redrawn
            handle = page.locator(".jp-OutputArea-output .jupyter-widgets .widget-slider .noUi-handle").first
            handle.focus()
            for _ in range(3):
                page.keyboard.press("ArrowRight")
            _wait_drawn(page, canvas, before=fp0)
            _no_errors(page)

            shot = tmp_path / f"{Path(NOTEBOOK).stem}.png"
            page.screenshot(path=str(shot))
            widget_shot = tmp_path / f"{Path(NOTEBOOK).stem}-explorer.png"
            page.locator(".jp-OutputArea-output .jupyter-widgets").first.screenshot(path=str(widget_shot))
            assert shot.stat().st_size > 10_000
            _keep(tmp_path, shot, widget_shot)
        finally:
            browser.close()


ARM_VIEW = {"cells": [{"cell_type": "code", "execution_count": None, "id": "arm", "metadata": {},
                       "outputs": [], "source": [
                           "from lelib.teach.widgets import PoseExplorer\n",
                           "pose = PoseExplorer('paper-3dof', q=[0.4, 0.2, 0.5], velocities=True)\n",
                           "pose"]}],
            "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"}},
            "nbformat": 4, "nbformat_minor": 5}


def test_3d_arm_view_turns_with_the_mouse(lab, tmp_path):
    """The arm view is an interactive 3-D canvas: a drag turns it (the kernel redraws the new
    view and the canvas shows it)."""
    from playwright.sync_api import sync_playwright

    (lab.root / "arm-view.ipynb").write_text(json.dumps(ARM_VIEW))
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1300, "height": 1000})
            run_notebook(page, lab, "arm-view.ipynb")
            canvas = _canvas(page)
            assert canvas.evaluate("e => e.tagName") == "CANVAS"
            fp0 = _wait_drawn(page, canvas)
            assert fp0[0] >= 400 and fp0[1] >= 300, f"the canvas is too small: {fp0}"
            before = tmp_path / "arm-view-before.png"
            canvas.screenshot(path=str(before))
            # drag across the 3-D axes with the left button: mplot3d turns the view
            box = page.locator(".jp-OutputArea-output .jupyter-matplotlib-canvas-div").first.bounding_box()
            x, y = box["x"] + 0.55 * box["width"], box["y"] + 0.6 * box["height"]
            page.mouse.move(x, y)
            page.mouse.down()
            page.mouse.move(x + 90, y + 40, steps=12)
            page.mouse.up()
            fp1 = _wait_drawn(page, canvas, before=fp0)
            assert fp1[:2] == fp0[:2]                   # the same canvas, another view
            after = tmp_path / "arm-view-after.png"
            canvas.screenshot(path=str(after))
            _no_errors(page)
            _keep(tmp_path, before, after)
        finally:
            browser.close()
