"""The course's progress record and hints (lelib.teach.progress): where the record lives, what a
self-check writes to it, hints in steps, reset, an unreadable record, and that graded runs and
scripts leave no trace.

A self-check is recorded only in an IPython session; the tests that need one start a real
``IPython.core.interactiveshell.InteractiveShell`` in a subprocess of their own, with the record
in a temporary directory (LELIB_DATA_DIR)."""
from __future__ import annotations

import json
import re
import os
import subprocess
import sys
import textwrap

import pytest
import sympy as sp

import lelib
from lelib.teach import course, exercises, progress
from lelib.teach.checker import check


def _in_ipython(code, data_dir, **env):
    """Run ``code`` in a subprocess with a live IPython shell; return its stdout."""
    prog = "from IPython.core.interactiveshell import InteractiveShell\nInteractiveShell.instance()\n" \
           + textwrap.dedent(code)
    e = {k: v for k, v in os.environ.items() if k != "LELIB_GRADING"}
    e.update(LELIB_DATA_DIR=str(data_dir), PYTHONWARNINGS="default", **env)
    r = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, env=e, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout, r.stderr


def _record(data_dir):
    return json.loads((data_dir / "progress.json").read_text())


def test_the_record_lives_in_the_users_data_directory(monkeypatch, tmp_path):
    monkeypatch.setenv("LELIB_DATA_DIR", str(tmp_path / "x"))
    assert progress.record_path() == tmp_path / "x" / "progress.json"
    assert lelib.progress.path == progress.record_path()
    monkeypatch.delenv("LELIB_DATA_DIR")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    if sys.platform.startswith("linux"):
        assert progress.record_path() == tmp_path / "xdg" / "lelib" / "progress.json"


def test_a_notebook_self_check_is_recorded_done_tried_open(tmp_path):
    out, _ = _in_ipython("""
        import sympy as sp, lelib
        from lelib.teach.checker import check
        arm = lelib.load_model("paper-3dof")
        q1, q2, q3 = arm.q
        l2, l3 = arm.symbol("l2"), arm.symbol("l3")
        check("ex0.1", None)                               # the placeholder: not an attempt
        check("ex1.1", None)
        check("ex0.1", l2 + q2 + l3 * sp.sin(q3))           # wrong
        check("ex0.1", l2 + q2 + l3 * sp.cos(q3))           # right
        check("ex0.1", l2)                                 # wrong after right: stays done
        check("ex4.1", q2)                                 # wrong
        print(lelib.progress("00"))
        print(lelib.progress())
    """, tmp_path)
    rec = _record(tmp_path)
    assert rec["version"] == progress.VERSION
    e = rec["exercises"]
    assert e["ex0.1"]["status"] == "done" and e["ex0.1"]["attempts"] == 3
    assert e["ex4.1"]["status"] == "tried" and e["ex4.1"]["attempts"] == 1
    assert "ex1.1" not in e                                # unanswered: still open
    assert "Progress, notebook 00-start-here: 1 done, 0 tried, 0 open" in out
    n = len(course.exercises_of())
    assert f"Progress, the course: 1 done, 1 tried, {n - 2} open" in out
    assert re.search(r"04-equation-of-motion-2r +0 done +1 tried +4 open", out), out


def test_hints_come_in_steps_and_are_remembered(tmp_path):
    ex = exercises.get("m311")
    assert len(ex.hints) == 2
    code = """
        import lelib
        from lelib.teach.checker import check
        m3 = lelib.load_model("paper-3dof").symbol("m3")
        for _ in range(3):
            print(check("m311", m3, hint=True).message)
        print("RIGHT", check("m311", lelib.coefficient(lelib.load_model("paper-3dof"), "m311"), hint=True).message)
    """
    out, _ = _in_ipython(code, tmp_path)
    lines = out.splitlines()
    assert f"Hint 1 of 2: {ex.hints[0]}" in lines[0] and "Hint 2" not in lines[0]
    assert f"Hint 2 of 2: {ex.hints[1]}" in lines[1] and "last hint" in lines[1]
    assert f"Hint 2 of 2: {ex.hints[1]}" in lines[2]           # no third hint: the last again
    assert "Hint" not in lines[3] and "is right" in lines[3]   # a right answer needs none
    assert _record(tmp_path)["exercises"]["m311"]["hints"] == 2
    out2, _ = _in_ipython("""
        import lelib
        from lelib.teach.checker import check
        print(check("m311", None, hint=True).message)
    """, tmp_path)
    assert "Hint 2 of 2" in out2                                # a new session goes on from there


def test_hints_step_on_without_a_record(monkeypatch, tmp_path):
    """Outside a notebook nothing is written, but the hints still come one after the other."""
    monkeypatch.setenv("LELIB_DATA_DIR", str(tmp_path))
    monkeypatch.setattr(progress, "_session_hints", {})
    ex = exercises.get("ex8.1")
    q3 = sp.Symbol("q3")
    first = check("ex8.1", q3, hint=True)
    second = check("ex8.1", q3, hint=True)
    assert ex.hints[0] in first.message and ex.hints[1] in second.message
    assert first.details["hint"] == 1 and second.details["hint"] == 2
    assert not progress.record_path().exists()


def test_reset_forgets_an_exercise_a_notebook_or_everything(tmp_path):
    out, _ = _in_ipython("""
        import lelib
        from lelib.teach.checker import check
        for name in ("ex0.1", "ex1.1", "ex1.2", "m111"):
            check(name, 0, hint=True)
        print(sorted(lelib.progress.reset("ex0.1")))
        print(sorted(lelib.progress.reset(notebook="01")))
        print(sorted(lelib.progress.reset(everything=True)))
    """, tmp_path)
    assert out.splitlines() == ["['ex0.1']", "['ex1.1', 'ex1.2']", "['m111']"]
    assert _record(tmp_path)["exercises"] == {}
    with pytest.raises(ValueError, match="give one of"):
        lelib.progress.reset()
    with pytest.raises(ValueError, match="not a course notebook"):
        lelib.progress.reset(notebook="42")


def test_a_graded_run_and_a_script_record_nothing(tmp_path):
    _in_ipython("""
        import lelib
        from lelib.teach.checker import check
        check("m111", 0)
    """, tmp_path, LELIB_GRADING="1")
    assert not (tmp_path / "progress.json").exists()
    script = "import lelib\nfrom lelib.teach.checker import check\ncheck('m111', 0)\n"
    subprocess.run([sys.executable, "-c", script], check=True, timeout=300,
                   env=dict(os.environ, LELIB_DATA_DIR=str(tmp_path)))
    assert not (tmp_path / "progress.json").exists()


def test_an_unreadable_record_is_reported_kept_and_not_fatal(tmp_path):
    tmp_path.joinpath("progress.json").write_text('{"version": 1, "exercises": {"ex0.1": {"stat')
    out, err = _in_ipython("""
        import lelib
        from lelib.teach.checker import check
        print(check("m111", 0).message)
        print(check("m222", 0).message)
        print(lelib.progress("05"))
    """, tmp_path)
    assert "m111 is not right" in out and "m222 is not right" in out
    assert err.count("is not a valid record") == 1, err             # said once, not per check
    kept = list(tmp_path.glob("progress.json.unreadable-*"))
    assert len(kept) == 1 and kept[0].read_text().endswith('"stat')  # the old one is set aside
    assert set(_record(tmp_path)["exercises"]) == {"m111", "m222"}   # and a new one started


def test_writes_are_atomic(tmp_path, monkeypatch):
    """A write that fails half-way leaves the old record whole and no temporary file behind."""
    monkeypatch.setenv("LELIB_DATA_DIR", str(tmp_path))
    assert progress._update(lambda e: e.setdefault("ex0.1", {"status": "done", "attempts": 1}))
    before = (tmp_path / "progress.json").read_text()

    def broken(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(progress.json, "dump", broken)
    with pytest.warns(RuntimeWarning, match="cannot be written"):
        assert not progress._update(lambda e: e.setdefault("ex1.1", {"status": "tried"}))
    assert (tmp_path / "progress.json").read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["progress.json", "progress.json.lock"]


def test_the_view_shows_every_course_exercise_in_order():
    rep = lelib.progress()
    assert [r.name for r in rep.rows] == [e.name for e in course.exercises_of()]
    assert {r.notebook for r in rep.rows} == set(course.NOTEBOOKS)
    nb = lelib.progress(3)
    assert nb.notebook == "03-pseudo-inertia" and [r.label for r in nb.rows] == ["3.1", "3.2", "3.3", "3.4"]
    html = nb._repr_html_()
    assert "<table>" in html and "H_point" in html and "open" in html
    for r in nb.rows:
        assert r.description and r.hints_available >= 1
