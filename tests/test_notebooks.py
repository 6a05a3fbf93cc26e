"""The course notebooks: committed without outputs, and every one runs top to bottom.

All notebooks execute once per session, two at a time in separate processes (each with its own
kernel), headless with nbclient; each notebook's test then inspects its own executed copy: no
error output, nothing on stderr, and every exercise cell ran its self-check.

Every exercise cell names its registered exercise (cell metadata ``lelib.exercise``,
:mod:`lelib.teach.course`), so the tests know each one's reference:

* nothing is given away — no printed form of an exercise's reference (``str``, LaTeX, ``srepr``,
  a number to 3 significant digits, a fraction as per cent) is in a source or an output of the
  executed course before that exercise's cell, nor in the README;
* no symbol traps — in the executed notebook, right after each exercise cell, the reference
  typed as a student types it (its ``str``, with the notebook's own names, ``cos`` …) and the
  cell's other natural answers (metadata ``lelib.natural``) evaluate without a NameError and are
  accepted.
"""
from __future__ import annotations

import copy
import json
import os
import re
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import nbformat
import pytest

import figure_texts
from russian_text import english_in, english_words

COURSE = Path(__file__).resolve().parent.parent / "course"
NOTEBOOKS = sorted(COURSE.glob("[0-9][0-9]-*.ipynb"))
#: the Russian edition (course/ru/, built from the same sources: tests/test_editions.py)
RU_NOTEBOOKS = sorted((COURSE / "ru").glob("[0-9][0-9]-*.ipynb"))
EDITIONS = NOTEBOOKS + RU_NOTEBOOKS
#: what the checker says of a right answer, and the words every notebook has, per edition
RIGHT = {"en": "is right", "ru": "— верно"}
WORDS = {"en": ("Learning objectives", "Run All Cells", "run it again"),
         "ru": ("Цели", "Run All Cells", "выполните его ещё раз")}


def _lang(path):
    return "ru" if path.parent.name == "ru" else "en"


def _key(path):
    """'05-three-dof-example' or 'ru/05-three-dof-example': a notebook of either edition."""
    return path.stem if _lang(path) == "en" else f"ru/{path.stem}"
EXPECTED = ["00-start-here", "01-homogeneous-transforms", "02-d-matrix", "03-pseudo-inertia",
            "04-equation-of-motion-2r", "05-three-dof-example", "06-trajectory-inverse-dynamics",
            "07-ablation", "08-extremum-analysis", "09-design-and-trajectory", "10-beyond-the-paper",
            "11-real-arm-ur5"]


ANSWER_LINE = re.compile(r"^(\w+) = None\b.*$", re.M)


def _with_answers(nb):
    """A copy of ``nb`` whose exercise cells hold their worked answers (cell metadata
    ``lelib.answer``, written from the paper's printed results) instead of ``None``."""
    nb = copy.deepcopy(nb)
    for cell in nb.cells:
        if "exercise" in cell.metadata.get("tags", []):
            cell.source = ANSWER_LINE.sub(lambda m: cell.metadata["lelib"]["answer"], cell.source, count=1)
    return nb


NATURAL_TAG = "LELIB-NATURAL"


def _natural_answers(cell):
    """The answers a student would naturally type for an exercise cell: the reference as
    sympy prints it (``str``), and the cell's ``lelib.natural`` list."""
    import sympy as sp
    from lelib.teach import exercises
    meta = cell.metadata.get("lelib", {})
    ex = exercises.get(meta["exercise"])
    out = list(meta.get("natural", []))
    if ex.kind == "expression":
        out.insert(0, sp.sstr(ex.reference))
    return ex.name, out


def _with_natural(nb):
    """A copy of ``nb`` with a cell after each exercise cell that evaluates its natural answers in
    the notebook's namespace and prints whether each was accepted (or which name is missing)."""
    nb = copy.deepcopy(nb)
    cells = []
    for cell in nb.cells:
        cells.append(cell)
        if "exercise" not in cell.metadata.get("tags", []):
            continue
        name, answers = _natural_answers(cell)
        for text in answers:
            code = (f"try:\n"
                    f"    __r = __import__('lelib.teach.checker', fromlist=['check']).check({name!r}, eval({text!r}))\n"
                    f"    print({NATURAL_TAG!r}, {name!r}, 'ok' if __r.ok else 'rejected: ' + __r.message, {text!r})\n"
                    f"except NameError as __e:\n"
                    f"    print({NATURAL_TAG!r}, {name!r}, 'NameError:', __e, {text!r})\n")
            cells.append(nbformat.v4.new_code_cell(code, metadata={"lelib_natural": True}))
    nb.cells = cells
    return nb


def _execute(path: str, answers: bool = False) -> dict:
    """Run one notebook in a fresh kernel; return its executed cells (JSON-able) and the texts of
    every figure it showed (:mod:`figure_texts`). With
    ``answers`` the exercise cells hold their worked answers and each is followed by the check
    of its natural answers (:func:`_with_natural`)."""
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    nb = nbformat.read(path, as_version=4)
    if answers:
        nb = _with_natural(_with_answers(nb))
    failure = None
    with tempfile.TemporaryDirectory() as tmp:
        figures = Path(tmp) / "figures.jsonl"        # the texts of every figure shown (figure_texts)
        # the kernel starts in the notebook's folder, as in JupyterLab (course/ru/: lelib speaks Russian)
        client = NotebookClient(nb, timeout=240, kernel_name="python3", allow_errors=False,
                                resources={"metadata": {"path": str(Path(path).parent)}},
                                extra_arguments=figure_texts.kernel_arguments(figures))
        try:
            client.execute()
        except CellExecutionError as e:
            failure = str(e)[-3000:]
        return {"failure": failure, "cells": [dict(c) for c in nb.cells], "figures": figure_texts.read(figures)}


def _exercise_cells(nb):
    return [c for c in nb.cells if "exercise" in c.metadata.get("tags", [])]


@pytest.fixture(scope="session")
def executed():
    """Every notebook as committed, and every notebook with exercises once more with the worked
    answers filled in — two kernels at a time."""
    workers = min(2, os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        jobs = {(_key(p), False): pool.submit(_execute, str(p)) for p in EDITIONS}
        for p in EDITIONS:
            if _exercise_cells(nbformat.read(p, as_version=4)):
                jobs[(_key(p), True)] = pool.submit(_execute, str(p), True)
        return {key: f.result() for key, f in jobs.items()}


def test_the_course_is_complete():
    names = [p.stem for p in NOTEBOOKS]
    for stem in EXPECTED:
        assert stem in names, f"course/{stem}.ipynb is missing"
    assert names == sorted(names)


@pytest.mark.parametrize("path", EDITIONS, ids=_key)
def test_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{path.name} cell {i} has outputs: clear them before committing"
            assert cell.execution_count is None, f"{path.name} cell {i} has an execution count"
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"


@pytest.mark.parametrize("path", EDITIONS, ids=_key)
def test_notebook_has_the_course_parts(path):
    nb = nbformat.read(path, as_version=4)
    md = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    objectives, run_all, again = WORDS[_lang(path)]
    assert objectives in md, f"{path.name}: no learning objectives"
    assert re.search(r"\$.+\$", md), f"{path.name}: no LaTeX in the theory"
    assert "lelib" in code
    assert "Explorer(" in code, f"{path.name}: no interactive explorer"
    # widgets are not saved with a notebook: a reopened one says to run it again
    assert run_all in md and again in md, f"{path.name}: no note to re-run for widgets"
    assert "import sympy as sp" in code and f'lelib.progress("{path.stem[:2]}")' in code or \
        path.stem.startswith("00"), f"{path.name}: no sympy import or no progress table at the top"
    exercises = _exercise_cells(nb)
    assert exercises, f"{path.name}: no exercise"
    for cell in exercises:
        assert ANSWER_LINE.search(cell.source), f"{path.name}: exercise without a `name = None` placeholder"
        assert "check" in cell.source, f"{path.name}: exercise without a self-check"
        assert cell.metadata.get("lelib", {}).get("answer"), f"{path.name}: exercise without a worked answer"


def _outputs_text(cell, textual=False):
    """The text of a cell's outputs; ``textual``: only what a reader sees as text (streams and
    text/plain, LaTeX, HTML, Markdown — no images, no widget references)."""
    text = ""
    for o in cell["outputs"]:
        if o["output_type"] == "stream":
            text += o["text"]
        for mime, v in o.get("data", {}).items():
            if textual and not mime.startswith("text/"):
                continue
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
@pytest.mark.parametrize("path", EDITIONS, ids=_key)
def test_notebook_runs_clean(executed, path):
    res = executed[(_key(path), False)]
    _assert_clean(_key(path), res)
    for i, cell in enumerate(res["cells"]):
        if "exercise" in cell["metadata"].get("tags", []):
            text = _outputs_text(cell)
            assert "None" in text or "not answered" in text.lower(), \
                f"{path.name} cell {i}: the self-check of the unanswered exercise did not report"
            assert RIGHT[_lang(path)] not in text, f"{path.name} cell {i}: a placeholder None passed its check"
    for i, cell in enumerate(res["cells"]):
        if cell["cell_type"] == "code":    # a 1-based name like [m_1ij] renders whole, not as [m_{1ij]}
            assert not re.search(r"_\{\d*i[jh]\]\}", _outputs_text(cell, textual=True)), \
                f"{path.name} cell {i}: a broken LaTeX subscript"


@pytest.mark.slow
@pytest.mark.parametrize("path", RU_NOTEBOOKS, ids=_key)
def test_a_russian_notebook_shows_no_english(executed, path):
    """Issue #14: what a Russian notebook prints, displays and draws is Russian — its code cells
    are the English edition's, so every word they show comes from lelib in the edition's
    language (lelib.i18n).  Both runs: as committed and with the worked answers filled in."""
    runs = [(_key(path), executed[(_key(path), False)])]
    if (_key(path), True) in executed:
        runs.append((_key(path) + " (answers filled in)", executed[(_key(path), True)]))
    shown = 0
    problems = []
    for name, res in runs:
        shown += len(res["figures"])
        problems += [f"{name} {where}: {words} in {text!r}" for where, words, text in english_in(res)]
    assert not problems, "English in the Russian edition:\n" + "\n".join(problems)
    code = "\n".join(c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code")
    if "plt.subplots" in code:                       # the hook saw the notebook's own figures
        assert shown >= code.count("plt.subplots"), f"{_key(path)}: {shown} figures recorded"


def test_the_figure_hook_records_every_text_a_figure_draws(tmp_path):
    """The hook the test above reads: a figure rendered by the inline backend, by display() and
    by savefig gives its title, axis labels, legend and tick labels; the scanner then finds the
    English among them."""
    from nbclient import NotebookClient
    code = ["import matplotlib.pyplot as plt\n%matplotlib inline\n"
            "fig, ax = plt.subplots(); ax.plot([0, 1], label='путь'); ax.legend()\n"
            "ax.set_title('Fig. 3. Движение'); ax.set_xlabel('время t [с]'); ax.set_xticks([0, 1], ['start', 'конец'])",
            "from IPython.display import display\nfig2, ax2 = plt.subplots(); ax2.set_ylabel('speed')\n"
            "display(fig2); plt.close(fig2)",
            f"fig.savefig({str(tmp_path / 'f.png')!r})"]
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in code])
    out = tmp_path / "figures.jsonl"
    NotebookClient(nb, timeout=120, kernel_name="python3", extra_arguments=figure_texts.kernel_arguments(out)).execute()
    figures = figure_texts.read(out)
    assert len(figures) == 3, figures
    first = figures[0]
    assert {"путь", "Fig. 3. Движение", "время t [с]", "start", "конец"} <= set(first), first
    assert "speed" in figures[1] and figures[2] == first
    assert sorted(english_words(t) for t in first if english_words(t)) == [["Fig"], ["start"]]
    assert sorted(english_in({"cells": [], "figures": figures})) == [
        ("figure 1", ["Fig"], "Fig. 3. Движение"), ("figure 1", ["start"], "start"),
        ("figure 2", ["speed"], "speed"), ("figure 3", ["Fig"], "Fig. 3. Движение"), ("figure 3", ["start"], "start")]


@pytest.mark.slow
@pytest.mark.parametrize("path", EDITIONS, ids=_key)
def test_worked_answers_pass_their_checks(executed, path):
    """The worked answers (the paper's printed expressions, written by hand) pass every check:
    the exercise wiring, the checker and lelib agree — in either edition, said in its language."""
    res = executed[(_key(path), True)]
    _assert_clean(_key(path) + " (answers filled in)", res)
    n = 0
    for i, cell in enumerate(res["cells"]):
        if "exercise" in cell["metadata"].get("tags", []):
            text = _outputs_text(cell)
            assert RIGHT[_lang(path)] in text, f"{_key(path)} cell {i}: the worked answer failed: {text[:500]}"
            n += 1
    assert n >= 1


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_natural_answers_meet_no_symbol_trap(executed, path):
    """Right after each exercise cell, the reference typed with the notebook's own names (its
    sympy ``str``: ``m3*(l2 + l3*cos(q3) + q2)**2``) and the cell's other natural answers
    (``sp.diff(lelib.A(arm, 3), q3, 2)`` …) evaluate — no NameError — and are accepted: the cell's
    symbols are the model's own, with its assumptions."""
    res = executed[(_key(path), True)]
    nb = nbformat.read(path, as_version=4)
    expected = sum(len(_natural_answers(c)[1]) for c in _exercise_cells(nb))
    lines = [line for cell in res["cells"] if cell["metadata"].get("lelib_natural")
             for line in _outputs_text(cell).splitlines() if line.startswith(NATURAL_TAG)]
    assert len(lines) == expected, f"{path.name}: {len(lines)} of {expected} natural answers reported"
    bad = [line for line in lines if line.split()[2] != "ok"]
    assert not bad, f"{path.name}: natural answers that fail:\n" + "\n".join(bad)


# ---------------------------------------------------------------------------------------
# every exercise is registered, in order, with hints; nothing is given away
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("path", EDITIONS, ids=_key)
def test_every_exercise_cell_names_its_registered_exercise_in_order(path):
    from lelib.teach import course
    nb = nbformat.read(path, as_version=4)
    cells = _exercise_cells(nb)
    names = [c.metadata.get("lelib", {}).get("exercise") for c in cells]
    assert all(names), f"{path.name}: an exercise cell without metadata lelib.exercise"
    registered = [e.name for e in course.exercises_of(path.stem)]
    assert names == registered, (f"{path.name}: exercise cells {names} — the course registers "
                                 f"{registered} (lelib/teach/course.py), in this order")
    for cell, name in zip(cells, names):
        assert re.search(rf"\bcheck\(\s*{re.escape(repr(name))}|\bcheck\(\s*\"{re.escape(name)}\"",
                         cell.source), f"{path.name}: the cell of {name} does not call check({name!r}, …)"


def test_every_exercise_of_01_to_09_has_its_own_hints():
    from lelib.teach import course
    seen = {}
    for stem in course.NOTEBOOKS:
        for ex in course.exercises_of(stem):
            if stem[:2] in {f"{i:02d}" for i in range(1, 10)}:
                assert ex.hints, f"{ex.name} ({stem}) has no hint"
            for h in ex.hints:
                assert len(h) >= 30, f"{ex.name}: hint too short to help: {h!r}"
                assert h not in seen, f"{ex.name} repeats the hint of {seen.get(h)}: {h!r}"
                seen[h] = ex.name


def _forms(ex):
    """Regular expressions that find a printed form of ``ex``'s reference in a text, or [] when
    the reference cannot be recognised as text (one symbol, a one-digit integer, a zero matrix,
    a choice)."""
    import sympy as sp
    ref = ex.reference
    if ex.kind == "expression":
        ref = sp.sympify(ref)
        if isinstance(ref, sp.MatrixBase):
            if all(e == 0 for e in ref):
                return []
        elif ref.is_Atom:
            return []
        out = []
        s = sp.sstr(ref)
        out.append(r"(?<![\w.*/^])" + re.escape(s) + r"(?![\w(.*/^])")
        tex = sp.latex(ref)
        out.append(r"(?<![\w{}^_\\])" + re.escape(tex) + r"(?![\w{}^_])")
        out.append(re.escape(sp.srepr(ref)))
        return out
    return []


_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w.])")


def _significant(literal):
    digits = re.sub(r"[eE].*$", "", literal).lstrip("+-").replace(".", "").lstrip("0")
    return len(digits)


def _number_found(ex, text):
    """A literal in ``text`` that shows ``ex``'s numeric reference (to 3 significant digits, or a
    fraction as per cent; an integer of two digits or more exactly), or None."""
    if ex.kind != "number":
        return None
    v = float(ex.reference)
    if v == int(v) and abs(v) < 10:
        return None                                    # '4' is in every text
    targets = [v] + ([100 * v] if 0 < abs(v) < 1 else [])
    for m in _NUMBER.finditer(text):
        lit = m.group(0)
        x = float(lit)
        if v == int(v) and abs(v) >= 10:
            if x == v:
                return lit
            continue
        if _significant(lit) < 3:
            continue
        if any(t != 0 and float(f"{x:.3g}") == float(f"{t:.3g}") for t in targets):
            return lit
    return None


def _found(ex, forms, text):
    for f in forms:
        m = re.search(f, text)
        if m:
            return m.group(0)
    return _number_found(ex, text)


def _course_texts(executed, notebooks=NOTEBOOKS):
    """(notebook stem, cell index, text) of every cell of the executed unanswered course, in
    order: its source and what a reader sees of its outputs."""
    out = []
    for p in notebooks:
        for i, cell in enumerate(executed[(_key(p), False)]["cells"]):
            text = cell["source"]
            if cell["cell_type"] == "code":
                text += "\n" + _outputs_text(cell, textual=True)
            out.append((p.stem, i, text, "exercise" in cell["metadata"].get("tags", []),
                        cell["metadata"].get("lelib", {}).get("exercise")))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("edition", ["en", "ru"])
def test_nothing_is_given_away_before_it_is_asked(executed, edition):
    """No exercise's reference, in any printed form, is in a source or an output anywhere in the
    course before that exercise's cell (earlier notebooks included) — in either edition (the
    Russian one quotes the paper's descriptions, never its printed values)."""
    from lelib.teach import exercises
    texts = _course_texts(executed, NOTEBOOKS if edition == "en" else RU_NOTEBOOKS)
    problems = []
    for pos, (stem, i, _, is_ex, name) in enumerate(texts):
        if not is_ex:
            continue
        ex = exercises.get(name)
        forms = _forms(ex)
        for stem2, j, text, _, _ in texts[:pos]:
            hit = _found(ex, forms, text)
            if hit:
                problems.append(f"{ex.name} ({stem} cell {i}) is shown in {stem2} cell {j}: {hit[:80]!r}")
    assert not problems, "answers given away before their exercise:\n" + "\n".join(problems)


@pytest.mark.parametrize("doc", ["README.md", "docs/method.md"])
def test_the_readme_and_the_method_give_no_exercise_away(doc):
    """Neither the README nor the method description (linked from the top of every notebook)
    shows an exercise's answer."""
    from lelib.teach import course
    text = (COURSE.parent / doc).read_text(encoding="utf-8")
    problems = []
    for ex in course.exercises_of():
        hit = _found(ex, _forms(ex), text)
        if hit:
            problems.append(f"{ex.name}: {hit[:80]!r}")
    assert not problems, f"{doc} shows the answers of: " + "; ".join(problems)


def test_the_give_away_detector_sees_every_printed_form():
    """The detector the two tests above rely on: it finds each exercise's reference when it is
    printed as ``str``, LaTeX or ``srepr`` inside a sentence, and a numeric reference printed in
    full, to 3 significant digits or (a fraction) as per cent — and it finds none of them in a
    text that only talks about the exercise."""
    import sympy as sp
    from lelib.teach import course
    neutral = "Exercise: derive it by hand, then check(name, answer); 2 q̇1 q̇2, cos q3, 0.5 T."
    seen = 0
    for ex in course.exercises_of():
        forms = _forms(ex)
        assert _found(ex, forms, neutral) is None, ex.name
        if ex.kind == "expression" and forms:
            ref = sp.sympify(ex.reference)
            for shown in (sp.sstr(ref), sp.latex(ref), sp.srepr(ref)):
                assert _found(ex, forms, f"so the answer is {shown}, as printed.") is not None, \
                    (ex.name, shown)
            seen += 1
        elif ex.kind == "number" and not (ex.reference == int(ex.reference) and abs(ex.reference) < 10):
            v = float(ex.reference)
            shown = [repr(v), f"{v:#.3g}", f"{v:.6f}"] + ([f"{100 * v:#.3g} %"] if 0 < abs(v) < 1 else [])
            for s in shown:
                assert _found(ex, forms, f"we get {s} here") is not None, (ex.name, s)
            seen += 1
    # the exercises of the examples are among those the detector can see
    names = {ex.name for ex in course.exercises_of() if _forms(ex) or ex.kind == "number"}
    assert {"m311", "k312", "s331", "ex3.4", "D2_s0_error", "ex8.2"} <= names
    assert seen >= 30, seen
