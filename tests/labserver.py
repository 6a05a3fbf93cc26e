"""A real JupyterLab for tests and benchmarks that drive a real browser.

:class:`Lab` starts ``python -m jupyterlab`` itself (no shell in between, so the PID it holds
is the server's), on 127.0.0.1, a free port and a token, with a temporary HOME, runtime and
config directory (the data path is left alone: the venv's kernelspec lives there).
:meth:`Lab.stop` shuts the kernels down through the API and stops the server, its process
group and every process it spawned (kernels run in sessions of their own), each by PID.
:func:`run_notebook` opens a notebook in Chromium (Playwright), waits until the kernel is
really ready, runs all cells — retrying "Run All" if the first cell never got an execution
count, the known way a command sent too early is lost — and waits for every code cell.
"""
from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

CHROMIUM = os.environ.get("LELIB_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


class LabError(RuntimeError):
    """The lab or the notebook did not get where it should."""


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
    """A JupyterLab server of its own: temporary HOME, runtime and config directories.

    ``args`` and ``env`` are a launch's own options (``make lab``'s, see
    ``test_browser.make_lab_launch``); without them the server gets the page config the course
    tests want (no news pop-up)."""

    def __init__(self, root: Path, tmp: Path, args=None, env=None):
        self.root = root
        self.port = _free_port()
        self.token = secrets.token_hex(16)
        self.url = f"http://127.0.0.1:{self.port}"
        home, runtime, config = tmp / "home", tmp / "runtime", tmp / "config"
        for d in (home, runtime, config / "labconfig"):
            d.mkdir(parents=True)
        if args is None:
            # no announcement/news pop-ups over the notebook (they would also try the network)
            (config / "labconfig" / "page_config.json").write_text(json.dumps(
                {"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": True}}))
        env = dict(os.environ, **(env or {}), HOME=str(home), JUPYTER_RUNTIME_DIR=str(runtime),
                   JUPYTER_CONFIG_DIR=str(config))
        env.pop("JUPYTER_TOKEN", None)
        args = [sys.executable, "-m", "jupyterlab", *(args or []), "--no-browser", "--ip=127.0.0.1",
                f"--port={self.port}", "--port-retries=0", f"--IdentityProvider.token={self.token}",
                f"--ServerApp.root_dir={root}", "--LabApp.expose_app_in_browser=True",
                "--ServerApp.open_browser=False"]
        if os.geteuid() == 0 and "--allow-root" not in args:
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


def run_notebook(page, lab, notebook, workspace=None):
    """Open ``notebook`` in the lab, wait for a really idle kernel, Run All and wait until
    every code cell has run; returns the execution counts.  ``workspace``: a fresh named
    workspace (no tab of an earlier notebook restored beside it)."""
    ws = f"workspaces/{workspace}/" if workspace else ""
    page.goto(f"{lab.url}/lab/{ws}tree/{notebook}?{'reset&' if workspace else ''}token={lab.token}")
    page.wait_for_selector(".jp-NotebookPanel .jp-CodeCell", timeout=90_000)
    # a real ready state: the server's kernel idle and the notebook's indicator idle
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        ui_idle = page.locator(".jp-NotebookPanel .jp-Notebook-ExecutionIndicator[data-status='idle']")
        if _kernel_idle(lab) and ui_idle.count() > 0:
            break
        time.sleep(0.5)
    else:
        raise LabError(f"the kernel never became idle:\n{lab.log_text()}")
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
        raise LabError("Run All never started executing the notebook")
    # wait until every code cell (from the notebook model) has an execution count and
    # the kernel is idle again
    deadline = time.monotonic() + 420
    while time.monotonic() < deadline:
        counts = _execution_counts(page)
        if counts and all(c is not None for c in counts) and _kernel_idle(lab) \
                and not any("*" in p for p in _prompts(page)):
            return counts
        time.sleep(0.5)
    raise LabError(f"not every cell finished: execution counts {_execution_counts(page)}, "
                f"prompts {_prompts(page)}")


