"""Practice without end: lelib.practice() draws an arm, asks its coefficients one by one,
checks them against the arm's own reference and logs the progress."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
import sympy as sp

import lelib
from lelib.teach.practice import Practice, ProgressLog, practice

import figure_texts
from russian_text import english_in


@pytest.fixture
def log(tmp_path):
    return tmp_path / "progress" / "practice.jsonl"


def test_same_seed_same_arm_and_a_fresh_seed_is_shown(log):
    a = practice("paper", 1, seed=11, log=log)
    b = practice("paper", 1, seed=11, log=log)
    assert a.variant == b.variant and a.items == b.items
    c = practice("paper", 1, log=log)
    assert isinstance(c.seed, int) and f"seed={c.seed})" in c.text()
    assert practice("paper", 1, seed=c.seed, log=None).variant == c.variant


def test_lelib_practice_is_the_drill_and_is_loaded_lazily():
    assert lelib.practice is practice
    code = "import sys, lelib; print('lelib.teach.practice' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.stdout.strip() == "False", r.stderr


def test_difficulty_sets_what_is_asked():
    for d, kinds in ((1, {"m"}), (2, {"m", "Q"}), (3, {"m", "s", "k", "Q"})):
        p = practice("three-dof", d, seed=5, log=None)
        assert {n[0] for n in p.items} == kinds, (d, p.items)
        # exactly the non-zero per-link coefficients of those kinds, in the paper's order
        allc = [n for n in lelib.coefficients(p.variant.model, totals=False) if n[0] in kinds]
        assert list(p.items) == allc


def test_a_session_checks_records_and_moves_on(log):
    p = practice("paper", 1, seed=11, log=log)
    v = p.variant
    first, second = p.items[0], p.items[1]
    assert p.current == first and first in p.question and "Item 1 of" in p.question
    wrong = p.answer(2 * v.reference(first))
    assert not wrong.ok and "constant factor" in wrong.message and p.current == first
    right = p.answer(v.reference(first))
    assert right.ok and p.current == second
    p.skip()                                      # second goes to the end
    assert p.current == p.items[1] and p.items[-1] == second
    assert sp.simplify(p.reveal() - v.reference(p.current)) == 0
    # the log holds every event, one JSON object a line
    lines = [json.loads(l) for l in log.read_text().splitlines()]
    assert [e["event"] for e in lines] == ["start", "answer", "answer", "skip", "reveal"]
    assert lines[1]["ok"] is False and lines[1]["kind"] == "factor" and lines[2]["ok"] is True
    assert all(e["seed"] == "11" and e["arm"] == v.arm_id for e in lines)
    s = p.progress()
    assert (s.attempts, s.right, s.items_done, s.arms, s.arms_completed) == (2, 1, 1, 1, 0)
    assert s.by_kind == {"m": (1, 2)}


def test_finishing_an_arm_and_drawing_another(log):
    p = practice("rrr", 1, seed=4, log=log)
    for name in p.items:
        assert p.answer(p.variant.reference(name)).ok
    assert p.finished and "are done" in p.question
    with pytest.raises(ValueError, match="answer: every item of this arm is done"):
        p.answer(sp.Integer(1))
    q = p.new(seed=5)
    assert (q.family, q.difficulty, q.log) == (p.family, p.difficulty, p.log)
    assert q.variant != p.variant
    s = q.progress()
    assert s.arms == 2 and s.arms_completed == 1 and s.right == len(p.items)
    # the log is read back by a new session (another kernel, another day)
    again = ProgressLog(log).summary()
    assert (again.attempts, again.arms_completed) == (s.attempts, 1)


def test_answers_in_symbols_are_told_to_use_the_numbers():
    p = practice("paper", 1, seed=11, log=None)
    m1, R1 = sp.symbols("m1 R1", positive=True)
    res = p.answer(m1 * R1 ** 2)
    assert not res.ok and res.details["kind"] == "parameters" and p.current == "m111"
    assert "with them put in, it is right" in res.message


def test_reveal_in_self_study_shows_the_reference():
    p = practice("paper", 1, seed=11, log=None)
    res = p.answer(sp.Integer(0), reveal=True)
    assert not res.ok and "The right answer is" in res.message


def test_an_unwritable_log_keeps_progress_in_memory(tmp_path, capsys):
    """A log that cannot be written (here: its directory would be a regular file — unwritable
    even for root) does not stop the drill."""
    f = tmp_path / "file"
    f.write_text("")
    p = practice("paper", 1, seed=1, log=f / "log.jsonl")
    assert "kept in memory only" in capsys.readouterr().out
    assert p.answer(p.variant.reference(p.current)).ok and p.progress().right == 1


@pytest.mark.parametrize("call, match", [
    (lambda: practice("hexapod", 1, log=None), "family: 'hexapod' is not a family"),
    (lambda: practice("paper", 0, log=None), "difficulty: expected one of"),
    (lambda: practice("paper", 1, seed="x", log=None), "seed: expected a non-negative integer"),
    (lambda: practice("paper", 1, seed=1, log=None, items=["m911"]), "item 'm911'"),
])
def test_bad_input_is_named(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_docstring_examples():
    import doctest
    import lelib.teach.practice as mod
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert res.attempted > 0 and res.failed == 0


def test_the_default_log_is_next_to_the_course_progress_record(tmp_path, monkeypatch):
    monkeypatch.delenv("LELIB_PRACTICE_LOG", raising=False)
    monkeypatch.setenv("LELIB_DATA_DIR", str(tmp_path / "data"))
    assert ProgressLog.default().path == tmp_path / "data" / "practice.jsonl"
    monkeypatch.setenv("LELIB_PRACTICE_LOG", str(tmp_path / "mine.jsonl"))
    assert ProgressLog.default().path == tmp_path / "mine.jsonl"


#: the drill's editions (notebooks/build.py): its folder, what the checker says there of a right
#: answer, of the answer in the parameters' symbols, and what drill.show() says of the arm (its
#: problem text) and of the first item (Practice.question)
DRILL_EDITIONS = {
    "en": ("course", "m111 is right", "m333 is not right yet: it is written with l3, m3, which your arm "
           "gives as numbers", ("### Practice arm — R–P–R arm (the paper's structure, section 4)",
                                "* Joint 1 (revolute, the column) turns by $q_1$", "**Asked.**",
                                "Item 1 of 7: `m111` — link 1's part of $M_{11}$ (eq. 2) [kg·m²]")),
    "ru": ("course/ru", "m111 — верно", "m333 пока неверно: ответ записан через l3, m3, а у вашего "
           "манипулятора это числа", ("### Манипулятор для тренировки — манипулятор R–P–R (структура "
                                      "статьи, раздел 4)",
                                      "* Пара 1 (вращательная, звено — колонна) поворачивается на $q_1$",
                                      "**Требуется найти.**",
                                      "Задание 1 из 7: `m111` — вклад звена 1 в $M_{11}$ (формула 2) "
                                      "[кг·м²]"))}


@pytest.mark.slow
@pytest.mark.parametrize("edition", sorted(DRILL_EDITIONS))
def test_the_drill_notebook_runs_clean_and_checks_its_answers(tmp_path, edition):
    """course/drill.ipynb and course/ru/drill.ipynb (self-study, not a numbered chapter) run top
    to bottom in their folder, as in JupyterLab; the worked answer is right (said in the
    edition's language), the deliberate slip gets the diagnosis, the progress is logged."""
    import os
    from pathlib import Path

    import nbformat
    from nbclient import NotebookClient
    folder, right, wrong, shown = DRILL_EDITIONS[edition]
    course = Path(__file__).resolve().parents[1] / folder
    nb = nbformat.read(course / "drill.ipynb", as_version=4)
    assert nb.metadata.get("lelib", {}).get("language", "en") == edition
    env = {k: os.environ.get(k) for k in ("LELIB_PRACTICE_LOG", "LELIB_DATA_DIR")}
    os.environ["LELIB_PRACTICE_LOG"] = str(tmp_path / "practice.jsonl")
    os.environ["LELIB_DATA_DIR"] = str(tmp_path / "data")
    try:
        NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(course)}},
                       extra_arguments=figure_texts.kernel_arguments(tmp_path / "figures.jsonl")).execute()
    finally:
        for k, v in env.items():
            os.environ.pop(k, None) if v is None else os.environ.__setitem__(k, v)
    figures = figure_texts.read(tmp_path / "figures.jsonl")
    assert figures, "the drill's arm figure was not recorded"
    if edition == "ru":             # what the Russian drill prints, displays and draws is Russian
        bad = english_in({"cells": nb.cells, "figures": figures})
        assert not bad, f"English in the Russian drill: {bad}"
    outs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outs if o.output_type == "error" or o.get("name") == "stderr"]
    text = "".join(o.get("text", "") + "".join(v for v in o.get("data", {}).values()
                                               if isinstance(v, str)) for o in outs)
    assert right in text and wrong in text, text[:3000]
    assert all(s in text for s in shown), text[:3000]
    if edition != "en":             # nothing of the English problem text is left in another edition
        assert not [s for s in DRILL_EDITIONS["en"][3] + ("Bodies", "Your values", "Symbols.")
                    if s in text], text[:3000]
    logged = [json.loads(x) for x in (tmp_path / "practice.jsonl").read_text().splitlines()]
    assert logged and {"m111", "m211"} <= {e.get("item") for e in logged}
    answers = [(e["item"], e["ok"]) for e in logged if e.get("event") == "answer"]
    assert ("m111", True) in answers and ("m333", False) in answers      # the worked answer, the slip
    assert ("m333", True) not in answers
