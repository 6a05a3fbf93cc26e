"""A real browser runs a course notebook in a real JupyterLab (tests/labserver.py starts the
server on a copy of ``course/``, so that autosave can never write outputs into the committed
notebooks, and drives Debian's Chromium through Playwright: ``executable_path``, no
``playwright install``).

The first test runs notebook 07: a widget is rendered and visible, its figure is drawn on an
interactive canvas (ipympl) and is redrawn when a slider moves, no error or stderr output is on
the page, and a screenshot is saved.  The second shows a 3-D arm view (PoseExplorer) and turns
it with a mouse drag: the kernel draws the new view and the canvas shows it (screenshots before
and after).  The third drags an explorer's slider and finds on the page's canvas exactly the
picture the kernel made (frames are cut diffs, texts drawn from kept glyphs).  The next ones
start ``make lab``'s self-study configuration beside the instructor's lab and check that the
student sees no nbgrader UI and no news pop-up.  Teardown stops the server and every process
it spawned, each by PID.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from labserver import CHROMIUM, CHROMIUM_ARGS, Lab, run_notebook  # noqa: E402

COURSE = Path(__file__).resolve().parent.parent / "course"
NOTEBOOK = "07-ablation.ipynb" if (COURSE / "07-ablation.ipynb").exists() else "00-start-here.ipynb"

pytestmark = [pytest.mark.browser, pytest.mark.slow]


@pytest.fixture
def lab(tmp_path):
    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM}: apt-get install chromium")
    root = tmp_path / "course"
    shutil.copytree(COURSE, root, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    server = Lab(root, tmp_path)
    try:
        server.wait_up()
        yield server
    finally:
        left = server.stop()
        assert not left, f"processes still running after teardown: {left}"


#: a cheap fingerprint of what a canvas shows: (width, height, hash, share of non-white pixels)
CANVAS_PRINT = """e => {
    if (!e.width || !e.height) { return [0, 0, 0, 0]; }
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


def test_an_explorer_canvas_shows_the_kernels_picture_after_each_drag(lab, tmp_path):
    """Frames are diffs cut to the top-left part that changed, and texts come from kept glyphs:
    after each drag of a slider the page's canvas holds exactly the kernel's picture."""
    import base64
    import io

    import numpy as np
    from PIL import Image
    from playwright.sync_api import sync_playwright
    from labserver import _kernel_idle

    kept = tmp_path / "kernel.png"
    code = ["from lelib.teach.widgets import AblationExplorer\n",
            "ex = AblationExplorer('paper-3dof')\n",
            # after the explorer's own observer: the picture it has just made
            f"ex.duration.observe(lambda ch: open({str(kept)!r}, 'wb').write(ex.png()), 'value')\n",
            "ex"]
    nb = {"cells": [{"cell_type": "code", "execution_count": None, "id": "explorer", "metadata": {},
                     "outputs": [], "source": code}],
          "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"}},
          "nbformat": 4, "nbformat_minor": 5}
    (lab.root / "explorer.ipynb").write_text(json.dumps(nb))
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1500, "height": 1200})
            run_notebook(page, lab, "explorer.ipynb")
            fp = _wait_drawn(page, _canvas(page))
            slider = page.locator(".jp-OutputArea-output .widget-slider", has=page.locator(
                ".widget-label:text-is('duration T [s]')")).first
            handle = slider.locator(".noUi-handle").first
            for dx in (30, -50, 45):
                kept.unlink(missing_ok=True)
                box = handle.bounding_box()
                x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                page.mouse.move(x, y)
                page.mouse.down()
                page.mouse.move(x + dx, y, steps=4)
                page.mouse.up()
                fp = _wait_drawn(page, _canvas(page), before=fp)
                end = time.monotonic() + 30
                while not (kept.exists() and _kernel_idle(lab)) and time.monotonic() < end:
                    time.sleep(0.1)
                time.sleep(0.5)                          # the frame's way to the page
                url = _canvas(page).evaluate("e => e.toDataURL()")
                shown = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGBA"))
                want = np.asarray(Image.open(kept).convert("RGBA"))
                assert shown.shape == want.shape, (shown.shape, want.shape)
                assert (shown != want).any(-1).sum() == 0, f"drag {dx}: the page shows another picture"
            _no_errors(page)
        finally:
            browser.close()


# ---------------------------------------------------------------------------------------
# self-study (make lab) against the instructor's lab
# ---------------------------------------------------------------------------------------
ROOT = COURSE.parent


def make_lab_launch(*make_args):
    """``make lab``'s own launch, read from ``make -n lab``: (its environment assignments, the
    JupyterLab options after ``jupyter lab``). The test runs the same options, but with its own
    port, token and a copy of the repository as the root (a traitlet takes one value only).
    ``make_args``: ``"LANG=ru"`` for the Russian lab."""
    import shlex
    out = subprocess.run(["make", "-n", "-s", "lab", "PORT=1", *make_args], cwd=ROOT, capture_output=True,
                         text=True, check=True, env={k: v for k, v in os.environ.items()
                                                     if not k.startswith("MAKE")}).stdout
    line = [l for l in out.splitlines() if " lab " in f"{l} " and "jupyter" in l][-1]
    words = shlex.split(line)
    env = {}
    while "=" in words[0] and not words[0].startswith(("-", "/", ".")):
        k, v = words.pop(0).split("=", 1)
        env[k] = v
    assert Path(words[0]).name == "jupyter" and words[1] == "lab", line
    return env, words[2:]


def _serve_copy(tmp_path):
    """What a student's lab root holds — the course, the solutions, the method — copied, so
    that autosave never writes into the repository."""
    root = tmp_path / "root"
    for d in ("course", "solutions", "docs"):
        shutil.copytree(ROOT / d, root / d, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    return root


_PLUGINS_JS = "() => window.jupyterapp.listPlugins()"


def _lab_ui(lab, tmp_path, tag, news_expected):
    """Open notebook 00 in a real browser and report what of nbgrader and the news the student
    sees: the menu bar's labels, the notebook toolbar's text, the registered plugins, the
    notifications, the page config."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            page.goto(f"{lab.url}/lab/tree/course/00-start-here.ipynb?token={lab.token}")
            page.wait_for_selector(".jp-NotebookPanel .jp-CodeCell", timeout=90_000)
            page.wait_for_selector(".jp-NotebookPanel-toolbar", timeout=30_000)
            # JupyterLab asks about its news a few seconds after start-up: the instructor's lab
            # (the control) waits for the question, the student's gives it more than that time
            if news_expected:
                page.wait_for_function("() => document.body.innerText.includes('Jupyter news')",
                                       timeout=60_000)
            else:
                time.sleep(12)
            seen = {
                "menus": page.eval_on_selector_all("#jp-MainMenu .lm-MenuBar-itemLabel",
                                                   "els => els.map(e => e.textContent.trim())"),
                "toolbar": page.inner_text(".jp-NotebookPanel-toolbar"),
                "plugins": page.evaluate(_PLUGINS_JS),
                "text": page.inner_text("body"),
                "tabs": page.eval_on_selector_all(".lm-TabBar-tab",
                                                  "els => els.map(e => e.getAttribute('title') || e.textContent)"),
                "news": page.evaluate("() => JSON.parse(document.getElementById('jupyter-config-data')"
                                      ".textContent).news"),
            }
            page.screenshot(path=str(tmp_path / f"{tag}.png"))
            return seen
        finally:
            browser.close()


def _started(root, tmp, args=None, env=None):
    server = Lab(root, tmp, args=args, env=env)
    try:
        server.wait_up()
    except BaseException:
        server.stop()
        raise
    return server


def test_make_lab_is_self_study_without_grading_ui_or_news(tmp_path):
    """``make lab``'s configuration: its root is the repository (course, solutions and the method
    in reach), and in the browser there is no Nbgrader menu, no Validate button, no Create
    Assignment panel, no nbgrader plugin at all and no news pop-up — while the same lab without
    the self-study configuration (the instructor's) has nbgrader's menu and Validate button."""
    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM}: apt-get install chromium")
    env, args = make_lab_launch()
    assert f"--ServerApp.root_dir={ROOT}" in args, args
    args = [a for a in args if not a.startswith(("--ServerApp.root_dir=", "--port="))]
    assert (ROOT / "solutions").is_dir() and (ROOT / "docs" / "method.md").is_file()
    assert "JUPYTER_CONFIG_PATH" in env, "make lab does not put etc/self-study on the config path"
    root = _serve_copy(tmp_path)
    results = {}
    for tag, a, e in (("instructor", [], {}), ("self-study", args, env)):
        tmp = tmp_path / tag
        tmp.mkdir()
        server = _started(root, tmp, args=a, env=e)
        try:
            results[tag] = _lab_ui(server, tmp_path, tag, news_expected=tag == "instructor")
        finally:
            left = server.stop()
            assert not left, f"processes still running after teardown: {left}"

    student, instructor = results["self-study"], results["instructor"]
    # the control: nbgrader's UI is installed and shows without the self-study configuration
    assert any(p.startswith("@jupyter/nbgrader") for p in instructor["plugins"])
    assert "Nbgrader" in instructor["menus"], instructor["menus"]
    assert "Validate" in instructor["toolbar"], instructor["toolbar"]
    assert any("Create Assignment" in (t or "") for t in instructor["tabs"]), instructor["tabs"]
    assert "Jupyter news" in instructor["text"]
    # make lab: none of it
    assert not [p for p in student["plugins"] if "nbgrader" in p], student["plugins"]
    assert "Nbgrader" not in student["menus"], student["menus"]
    assert "Validate" not in student["toolbar"], student["toolbar"]
    assert not any("Create Assignment" in (t or "") for t in student["tabs"]), student["tabs"]
    assert "Create Assignment" not in student["text"]
    # and no news: the announcements plugin is off, the feed is not fetched, nothing pops up
    assert "@jupyterlab/apputils-extension:announcements" not in student["plugins"]
    assert student["news"] == {"disabled": True}, student["news"]
    assert "Jupyter news" not in student["text"], student["text"][-500:]


# ---------------------------------------------------------------------------------------
# the Russian edition in a Russian JupyterLab (make lab LANG=ru)
# ---------------------------------------------------------------------------------------
_SET_SOURCE_AND_RUN = """([index, source]) => {
    const panel = window.jupyterapp.shell.currentWidget;
    const nb = panel.content;
    nb.model.cells.get(index).sharedModel.setSource(source);
    nb.activeCellIndex = index;
    return window.jupyterapp.commands.execute('notebook:run-cell');
}"""


def test_make_lab_in_russian_answers_an_exercise_in_russian(tmp_path):
    """``make lab LANG=ru``: JupyterLab's menus in Russian (the official language pack, chosen by
    the lab's settings overrides), the Russian edition of notebook 00 opened and run, and a wrong
    answer to exercise 0.1 told in Russian by lelib's checker; a screenshot is kept."""
    from playwright.sync_api import sync_playwright
    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM}: apt-get install chromium")
    env, args = make_lab_launch("LANG=ru")
    assert env.get("LELIB_LANG") == "ru", env
    assert f"--LabApp.app_settings_dir={ROOT}/etc/lab-ru" in args, args
    assert "--LabApp.default_url=/lab/tree/course/ru/00-start-here.ipynb" in args, args
    args = [a for a in args if not a.startswith(("--ServerApp.root_dir=", "--port=", "--LabApp.default_url="))]
    root = _serve_copy(tmp_path)
    (tmp_path / "lab").mkdir()
    server = _started(root, tmp_path / "lab", args=args, env=env)
    try:
        setting = server.api("/lab/api/settings/@jupyterlab/translation-extension:plugin")
        assert setting["schema"]["properties"]["locale"]["default"] == "ru_RU", setting["schema"]["properties"]
        assert "ru_RU" in server.api("/lab/api/translations/")["data"]
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
            try:
                page = browser.new_page(viewport={"width": 1500, "height": 1000})
                counts = run_notebook(page, server, "course/ru/00-start-here.ipynb", workspace="ru")
                assert counts and all(c is not None for c in counts)
                menus = page.eval_on_selector_all("#jp-MainMenu .lm-MenuBar-itemLabel",
                                                  "els => els.map(e => e.textContent.trim())")
                assert {"Файл", "Редактировать", "Просмотр", "Выполнить", "Ядро"} <= set(menus), menus
                assert "File" not in menus, menus
                assert "Словарь: английский ↔ русский" in page.inner_text(".jp-NotebookPanel")
                nb = nbformat.read(root / "course" / "ru" / "00-start-here.ipynb", as_version=4)
                index = next(i for i, c in enumerate(nb.cells) if c.metadata.get("lelib", {}).get("exercise") == "ex0.1")
                source = nb.cells[index].source.replace("rho = None", "rho = l2 + q2 + l3*sp.sin(q3)")
                page.evaluate(_SET_SOURCE_AND_RUN, [index, source])
                verdict = page.locator(".lelib-check").filter(has_text="ex0.1 — неверно")
                verdict.first.wait_for(state="visible", timeout=60_000)
                text = verdict.first.inner_text()
                assert "НЕВЕРНО" in text and "sin и cos перепутаны" in text, text
                verdict.first.scroll_into_view_if_needed()
                shot = tmp_path / "russian-lab.png"
                page.screenshot(path=str(shot))
                _no_errors(page)
                _keep(tmp_path, shot)
            finally:
                browser.close()
    finally:
        left = server.stop()
        assert not left, f"processes still running after teardown: {left}"
