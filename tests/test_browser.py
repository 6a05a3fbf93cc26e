"""A real browser runs a course notebook in a real JupyterLab (tests/labserver.py starts the
server on a copy of ``course/``, so that autosave can never write outputs into the committed
notebooks, and drives Debian's Chromium through Playwright: ``executable_path``, no
``playwright install``).

The first test runs notebook 07: a widget is rendered and visible, its figure is drawn on an
interactive canvas (ipympl) and is redrawn when a slider moves, no error or stderr output is on
the page, and a screenshot is saved.  The second shows a 3-D arm view (PoseExplorer) and turns
it with a mouse drag: the kernel draws the new view and the canvas shows it (screenshots before
and after).  Teardown stops the server and every process it spawned, each by PID.
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path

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
