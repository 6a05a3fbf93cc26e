"""The course notebooks: committed without outputs, and every one runs top to bottom.

All notebooks execute once per session, two at a time in separate processes (each with its own
kernel), headless with nbclient; each notebook's test then inspects its own executed copy: no
error output, nothing on stderr, and every exercise cell ran its self-check.
"""
from __future__ import annotations

import copy
import json
import os
import re
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import nbformat
import pytest

COURSE = Path(__file__).resolve().parent.parent / "course"
NOTEBOOKS = sorted(COURSE.glob("[0-9][0-9]-*.ipynb"))
EXPECTED = ["00-start-here", "01-homogeneous-transforms", "02-d-matrix", "03-pseudo-inertia",
            "04-equation-of-motion-2r", "05-three-dof-example", "06-trajectory-inverse-dynamics",
            "07-ablation", "08-extremum-analysis", "09-design-and-trajectory", "10-beyond-the-paper",
            "12-real-arm-ur5"]


ANSWER_LINE = re.compile(r"^(\w+) = None\b.*$", re.M)


def _with_answers(nb):
    """A copy of ``nb`` whose exercise cells hold their worked answers (cell metadata
    ``lelib.answer``, written from the paper's printed results) instead of ``None``."""
    nb = copy.deepcopy(nb)
    for cell in nb.cells:
        if "exercise" in cell.metadata.get("tags", []):
            cell.source = ANSWER_LINE.sub(lambda m: cell.metadata["lelib"]["answer"], cell.source, count=1)
    return nb


def _execute(path: str, answers: bool = False) -> dict:
    """Run one notebook in a fresh kernel; return its executed cells (JSON-able)."""
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    nb = nbformat.read(path, as_version=4)
    if answers:
        nb = _with_answers(nb)
    client = NotebookClient(nb, timeout=240, kernel_name="python3", allow_errors=False,
                            resources={"metadata": {"path": str(COURSE)}})
    failure = None
    try:
        client.execute()
    except CellExecutionError as e:
        failure = str(e)[-3000:]
    return {"failure": failure, "cells": [dict(c) for c in nb.cells]}


def _exercise_cells(nb):
    return [c for c in nb.cells if "exercise" in c.metadata.get("tags", [])]


@pytest.fixture(scope="session")
def executed():
    """Every notebook as committed, and every notebook with exercises once more with the worked
    answers filled in — two kernels at a time."""
    workers = min(2, os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        jobs = {(p.name, False): pool.submit(_execute, str(p)) for p in NOTEBOOKS}
        for p in NOTEBOOKS:
            if _exercise_cells(nbformat.read(p, as_version=4)):
                jobs[(p.name, True)] = pool.submit(_execute, str(p), True)
        return {key: f.result() for key, f in jobs.items()}


def test_the_course_is_complete():
    names = [p.stem for p in NOTEBOOKS]
    for stem in EXPECTED:
        assert stem in names, f"course/{stem}.ipynb is missing"
    assert names == sorted(names)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{path.name} cell {i} has outputs: clear them before committing"
            assert cell.execution_count is None, f"{path.name} cell {i} has an execution count"
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_has_the_course_parts(path):
    nb = nbformat.read(path, as_version=4)
    md = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert "Learning objectives" in md, f"{path.name}: no learning objectives"
    assert re.search(r"\$.+\$", md), f"{path.name}: no LaTeX in the theory"
    assert "lelib" in code
    assert "Explorer(" in code, f"{path.name}: no interactive explorer"
    exercises = _exercise_cells(nb)
    assert exercises, f"{path.name}: no exercise"
    for cell in exercises:
        assert ANSWER_LINE.search(cell.source), f"{path.name}: exercise without a `name = None` placeholder"
        assert "check" in cell.source, f"{path.name}: exercise without a self-check"
        assert cell.metadata.get("lelib", {}).get("answer"), f"{path.name}: exercise without a worked answer"


def _outputs_text(cell):
    text = ""
    for o in cell["outputs"]:
        if o["output_type"] == "stream":
            text += o["text"]
        for v in o.get("data", {}).values():
            text += v if isinstance(v, str) else json.dumps(v)
    return text


def _assert_clean(name, res):
    assert res["failure"] is None, f"{name} failed:\n{res['failure']}"
    for i, cell in enumerate(res["cells"]):
        if cell["cell_type"] != "code":
            continue
        for out in cell["outputs"]:
            assert out["output_type"] != "error", f"{name} cell {i}: {out.get('ename')}: {out.get('evalue')}"
            if out["output_type"] == "stream" and out["name"] == "stderr":
                pytest.fail(f"{name} cell {i} wrote to stderr:\n{out['text'][:2000]}")


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_clean(executed, path):
    res = executed[(path.name, False)]
    _assert_clean(path.name, res)
    for i, cell in enumerate(res["cells"]):
        if "exercise" in cell["metadata"].get("tags", []):
            text = _outputs_text(cell)
            assert "None" in text or "not answered" in text.lower(), \
                f"{path.name} cell {i}: the self-check of the unanswered exercise did not report"
            assert "is right" not in text, f"{path.name} cell {i}: a placeholder None passed its check"


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_worked_answers_pass_their_checks(executed, path):
    """The worked answers (the paper's printed expressions, written by hand) pass every check:
    the exercise wiring, the checker and lelib agree."""
    res = executed[(path.name, True)]
    _assert_clean(path.name + " (answers filled in)", res)
    n = 0
    for i, cell in enumerate(res["cells"]):
        if "exercise" in cell["metadata"].get("tags", []):
            text = _outputs_text(cell)
            assert "is right" in text, f"{path.name} cell {i}: the worked answer failed: {text[:500]}"
            n += 1
    assert n >= 1
