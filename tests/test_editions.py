"""One source, two editions: every course notebook and assignment is written once
(notebooks/**/*.md) with its prose in English and Russian, and built into an English and a
Russian edition with the very same code cells (notebooks/build.py).

These tests fail when the committed editions' code cells differ, when a prose cell of a
translated source lacks its translation, when a source is untranslated without being listed as a
known gap below (or listed while translated), and when the Russian edition leaves the paper's
terminology or, in notebook 05, the paper's own description of a coefficient.
"""
from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load_builder():
    spec = importlib.util.spec_from_file_location("notebooks_build_editions", ROOT / "notebooks" / "build.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


build = _load_builder()
SOURCES = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "notebooks").glob("*/*.md"))

#: sources without a Russian edition yet — said here, by name, so that the gap is visible and a
#: translated source cannot stay on the list (the test below fails either way)
KNOWN_GAPS: set[str] = set()
PAIRS = build.pairs()
RU = [p for p in PAIRS if p.lang == "ru"]


def _words(text):
    """The English words of a markdown text outside its formulas, code and links."""
    text = re.sub(r"\$\$.*?\$\$|\$[^$]*\$|`[^`]*`|\]\([^)]*\)", " ", text, flags=re.S)
    return re.findall(r"\b[A-Za-z]{3,}\b", text)


def _english_of(pair):
    return next(p for p in PAIRS if p.source == pair.source and p.lang == "en" and
                Path(p.notebook).name.replace(".ipynb", "") in (Path(pair.notebook).stem,
                                                                Path(pair.notebook).stem.removesuffix("-ru")))


def test_every_source_is_translated_but_the_known_gaps():
    untranslated = {s for s in SOURCES if "ru" not in build.languages_of(str(ROOT / s))}
    assert untranslated == KNOWN_GAPS, (
        f"untranslated, not listed as a gap: {sorted(untranslated - KNOWN_GAPS)}; "
        f"listed as a gap but translated (remove it from KNOWN_GAPS): {sorted(KNOWN_GAPS - untranslated)}")
    # the course 00-08 and every assignment are translated
    for s in SOURCES:
        if s.startswith("notebooks/assignments/") or re.match(r"notebooks/course/0[0-8]-", s):
            assert s not in KNOWN_GAPS, s


def test_both_editions_are_built_where_they_are_documented():
    got = {p.notebook for p in RU}
    course = {f"course/ru/{Path(s).stem}.ipynb" for s in SOURCES
              if s.startswith("notebooks/course/") and s not in KNOWN_GAPS}
    assignments = {f"assignments/source/{Path(s).stem}-ru/{Path(s).stem}-ru.ipynb" for s in SOURCES
                   if s.startswith("notebooks/assignments/")}
    assert got == course | assignments
    for p in RU:
        assert (ROOT / p.notebook).is_file(), f"{p.notebook} missing: run 'make notebooks'"


@pytest.mark.parametrize("pair", RU, ids=lambda p: p.notebook)
def test_the_editions_have_the_same_code_cells(pair):
    """The committed notebooks, cell by cell: code cells equal (source and metadata), markdown
    cells in the same places with the same metadata; only the prose and the notebook's language
    differ."""
    ru = nbformat.read(ROOT / pair.notebook, as_version=4)
    en = nbformat.read(ROOT / _english_of(pair).notebook, as_version=4)
    assert [c.cell_type for c in ru.cells] == [c.cell_type for c in en.cells]
    assert [c.id for c in ru.cells] == [c.id for c in en.cells]
    for i, (a, b) in enumerate(zip(en.cells, ru.cells)):
        assert a.metadata == b.metadata, f"{pair.notebook} cell {i + 1}: metadata differ"
        if a.cell_type == "code":
            assert a.source == b.source, f"{pair.notebook} cell {i + 1}: the code differs from the English edition"
        elif _words(a.source):            # a cell of formulas alone reads the same in both
            assert re.search("[а-яё]", b.source, re.I), f"{pair.notebook} cell {i + 1}: prose not translated"
    assert ru.metadata["lelib"] == {"language": "ru"} and "lelib" not in en.metadata
    assert ru.metadata["kernelspec"] == en.metadata["kernelspec"]


def test_a_changed_code_cell_cannot_reach_one_edition_only(tmp_path):
    """The comparison above fails on an edited code cell; the build check names the notebook."""
    import shutil
    import subprocess
    root = tmp_path / "repo"
    shutil.copytree(ROOT / "notebooks", root / "notebooks", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "course", root / "course", ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    shutil.copytree(ROOT / "assignments" / "source", root / "assignments" / "source")
    path = root / "course" / "ru" / "05-three-dof-example.ipynb"
    nb = nbformat.read(path, as_version=4)
    i = next(i for i, c in enumerate(nb.cells) if c.cell_type == "code")
    nb.cells[i].source += "\nx = 1"
    nbformat.write(nb, path)
    r = subprocess.run([sys.executable, str(root / "notebooks" / "build.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "course/ru/05-three-dof-example.ipynb disagrees" in r.stderr, r.stderr
    en = nbformat.read(ROOT / "course" / "05-three-dof-example.ipynb", as_version=4)
    assert en.cells[i].source != nb.cells[i].source


def _tiny(tmp_path, body):
    root = tmp_path / "repo"
    (root / "notebooks" / "course").mkdir(parents=True)
    (root / "course").mkdir()
    src = root / "notebooks" / "course" / "tiny.md"
    src.write_text("---\nkernelspec:\n  display_name: Python 3\n  language: python\n  name: python3\n---\n\n"
                   + body, encoding="utf-8")
    return src, str(root)


def test_a_prose_cell_without_its_translation_fails_the_build(tmp_path):
    body = ("# Title\n\n+++ {\"lang\": \"ru\"}\n\n# Заголовок\n\n```{code-cell} ipython3\nx = 1\n```\n\n"
            "More prose.\n")
    src, root = _tiny(tmp_path, body)
    en = build.Pair("notebooks/course/tiny.md", "course/tiny.ipynb", False, "en")
    ru = build.Pair("notebooks/course/tiny.md", "course/ru/tiny.ipynb", False, "ru")
    assert [c.source for c in build.build(en, root).cells] == ["# Title", "x = 1", "More prose."]
    with pytest.raises(ValueError, match=r"tiny.md: cell 4 \('More prose.'\): no ru translation"):
        build.build(ru, root)
    src.write_text(src.read_text(encoding="utf-8") + "\n+++ {\"lang\": \"ru\"}\n\nЕщё текст.\n", encoding="utf-8")
    nb = build.build(ru, root)
    assert [c.source for c in nb.cells] == ["# Заголовок", "x = 1", "Ещё текст."]
    assert [c.id for c in nb.cells] == ["cell-00", "cell-01", "cell-02"]
    assert build.unpaired(root) == [
        "notebooks/course/tiny.md has no built notebook course/ru/tiny.ipynb: run 'make notebooks'",
        "notebooks/course/tiny.md has no built notebook course/tiny.ipynb: run 'make notebooks'"] or \
        sorted(build.unpaired(root)) == sorted([
            "notebooks/course/tiny.md has no built notebook course/tiny.ipynb: run 'make notebooks'",
            "notebooks/course/tiny.md has no built notebook course/ru/tiny.ipynb: run 'make notebooks'"])


@pytest.mark.parametrize("body, message", [
    ("```{code-cell} ipython3\n:lang: ru\nx = 1\n```\n", "a code cell is shared by every edition"),
    ("+++ {\"lang\": \"ru\"}\n\nТекст\n", "translates the English markdown cell right before it"),
    ("Text\n\n+++ {\"lang\": \"de\"}\n\nText\n", "the translated languages are ru"),
    ("Text\n\n+++ {\"lang\": \"ru\", \"tags\": [\"x\"]}\n\nТекст\n", "takes its English cell's metadata"),
])
def test_a_misplaced_translation_is_named(tmp_path, body, message):
    _src, root = _tiny(tmp_path, body)
    with pytest.raises(ValueError, match=re.escape(message)):
        build.build(build.Pair("notebooks/course/tiny.md", "course/ru/tiny.ipynb", False, "ru"), root)


def test_an_edited_edition_goes_back_into_the_source_keeping_the_other(tmp_path):
    """--from-ipynb of either edition rewrites the one source and keeps the other language."""
    import shutil
    root = tmp_path / "repo"
    shutil.copytree(ROOT / "notebooks", root / "notebooks", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "course", root / "course")
    shutil.copytree(ROOT / "assignments" / "source", root / "assignments" / "source")
    before = (root / "notebooks" / "course" / "02-d-matrix.md").read_text(encoding="utf-8")
    for nb_path in ("course/02-d-matrix.ipynb", "course/ru/02-d-matrix.ipynb"):
        build.write_source(str(root / nb_path), root=str(root))
        assert (root / "notebooks" / "course" / "02-d-matrix.md").read_text(encoding="utf-8") == before
    path = root / "course" / "ru" / "02-d-matrix.ipynb"
    nb = nbformat.read(path, as_version=4)
    nb.cells[0].source = nb.cells[0].source.replace("Матрица D", "Специальная матрица D")
    nbformat.write(nb, path)
    build.write_source(str(path), root=str(root))
    after = (root / "notebooks" / "course" / "02-d-matrix.md").read_text(encoding="utf-8")
    assert "# 02 · Специальная матрица D" in after and "# 02 · The D matrix" in after
    assert build.stale(str(root)) == []          # both editions agree with the edited source
    en = nbformat.read(root / "course" / "02-d-matrix.ipynb", as_version=4)
    assert build.differences(build.build(build.Pair("notebooks/course/02-d-matrix.md", "course/02-d-matrix.ipynb",
                                                    False), str(root)), en) == []


# ---------------------------------------------------------------------------------------
# the paper's words
# ---------------------------------------------------------------------------------------
def _prose(notebook):
    nb = nbformat.read(ROOT / notebook, as_version=4)
    return "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")


def test_the_russian_edition_uses_the_papers_terminology():
    text = "\n".join(_prose(p.notebook) for p in RU).lower()
    for term in ("касательные составляющие сил инерции", "центробежн", "кориолисов", "обобщённые силы",
                 "обобщённые координаты", "кинетостатик", "матрица инерции", "матричные коэффициенты",
                 "матрица преобразования однородных координат", "специальная матрица", "звено",
                 "кинематическая пара", "сосредоточенная масса", "тонкостенная труба",
                 "прямоугольный параллелепипед", "участок разгона", "усилия, развиваемые приводами",
                 "уравнение лагранжа 2-го рода", "обратная задача динамики"):
        assert term in text, term


#: the 05 exercises and the equation of the paper whose text describes each coefficient
PAPER_EQUATION = {**{n: "19" for n in "m111 m211 m311 m222 m322 m323 m333".split()},
                  **{n: "20" for n in "s221 s321 s323 s331".split()},
                  **{n: "21" for n in "k211 k311 k312".split()}, "QG3": "6"}
#: a phrase of the paper's own description of each (the meaning, never the printed value)
PAPER_PHRASE = {"m111": "момент инерции тонкостенной трубы", "m211": "момент инерции второго звена",
                "m311": "момент инерции третьего звена", "m222": "при поступательном движении самого второго звена",
                "m322": "вместе со вторым звеном", "m323": "проекция на ось второго звена силы инерции",
                "m333": "моменты сил инерции, действующие на третье звено",
                "s221": "центробежные силы инерции, действующие на второе звено",
                "s321": "центробежные силы инерции, действующие на второе звено, имеют следующие компоненты",
                "s323": "центробежные силы инерции, действующие на второе звено, имеют следующие компоненты",
                "s331": "при её вращении вместе с первым звеном",
                "k211": "кориолисовой силой действующей на второе звено",
                "k311": "в его относительном движении вместе со вторым звеном",
                "k312": "как относительного движения, а вращения первого звена вокруг своей оси как переносного",
                "QG3": "вектор обобщённых сил соответствующих силам тяжести"}


def test_each_05_exercise_shows_the_papers_own_description_with_its_equation():
    nb = nbformat.read(ROOT / "course" / "ru" / "05-three-dof-example.ipynb", as_version=4)
    seen = []
    for i, cell in enumerate(nb.cells):
        name = cell.metadata.get("lelib", {}).get("exercise")
        if not name:
            continue
        before = nb.cells[i - 1]
        assert before.cell_type == "markdown", name
        quotes = re.findall(r"^> Статья, \((\d+)\)[^:]*: (.*«.+».*)$", before.source, re.M)
        assert quotes, f"{name}: no quotation of the paper before the exercise"
        assert any(eq == PAPER_EQUATION[name] and PAPER_PHRASE[name] in text for eq, text in quotes), \
            (name, quotes)
        seen.append(name)
    assert sorted(seen) == sorted(PAPER_EQUATION)


def test_the_quotations_give_no_value_away():
    """A quotation names what a coefficient means; the value the paper prints is the exercise."""
    from lelib.teach import exercises
    import sympy as sp
    nb = nbformat.read(ROOT / "course" / "ru" / "05-three-dof-example.ipynb", as_version=4)
    quotes = "\n".join(line for c in nb.cells if c.cell_type == "markdown"
                       for line in c.source.splitlines() if line.startswith("> Статья"))
    for name in PAPER_EQUATION:
        assert sp.latex(exercises.get(name).reference) not in quotes, name
    assert "m_1 R_1^2" not in quotes and "= m_2\\ddot" not in quotes and "= m_3\\ddot" not in quotes


# ---------------------------------------------------------------------------------------
# the translation lock: an English cell changed after its translation is caught
# ---------------------------------------------------------------------------------------
def test_the_translation_lock_is_current():
    """notebooks/translations.lock records every (English, Russian) cell pair as the sources hold
    them now, written as --accept-translations writes it (sorted, one line per cell)."""
    assert build.translation_drift() == []
    lock = (ROOT / build.LOCK).read_text(encoding="utf-8")
    assert lock == build.render_lock(build.translation_pairs())
    data = json.loads(lock)
    translated = [s for s in SOURCES if s not in KNOWN_GAPS]
    assert sorted(data) == translated == list(data)
    first = data["notebooks/course/02-d-matrix.md"][0]
    import hashlib
    cells = jupytext.read(ROOT / "notebooks" / "course" / "02-d-matrix.md", fmt="md:myst").cells
    assert cells[1].metadata == {"lang": "ru"}
    assert first["en"] == hashlib.sha256(cells[0].source.encode()).hexdigest()[:12]
    assert first["ru"] == hashlib.sha256(cells[1].source.encode()).hexdigest()[:12]
    assert first["text"].startswith("# 02 · The D matrix") and set(first) == {"en", "ru", "text"}


def _copy_sources(tmp_path):
    import shutil
    root = tmp_path / "repo"
    shutil.copytree(ROOT / "notebooks", root / "notebooks", ignore=shutil.ignore_patterns("__pycache__"))
    return root, root / "notebooks" / "course" / "02-d-matrix.md"


def _edit(path, old, new):
    text = path.read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    path.write_text(text.replace(old, new), encoding="utf-8")


def test_an_english_cell_changed_without_its_translation_fails(tmp_path):
    """One English word changed: the drift names the source, the cell's first words and the
    command; the Russian changed too: still stale until accepted; accepted: current."""
    import subprocess
    root, src = _copy_sources(tmp_path)
    assert build.translation_drift(str(root)) == []
    _edit(src, "derivatives as products\n\n**Learning objectives**", "derivatives as matrix products\n\n"
          "**Learning objectives**")
    drift = build.translation_drift(str(root))
    assert drift == ['notebooks/course/02-d-matrix.md: the English cell "# 02 · The D matrix: derivatives '
                     'as matrix products" changed since its ru translation was accepted, and the translation '
                     "did not: update the ru cell after it, then run 'make accept-translations'"], drift
    r = subprocess.run([sys.executable, str(root / "notebooks" / "build.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "02-d-matrix.md: the English cell" in r.stderr, r.stderr
    _edit(src, "производные как произведения\n\n**Цели**", "производные как произведения матриц\n\n**Цели**")
    assert build.translation_drift(str(root)) == [
        'notebooks/course/02-d-matrix.md: the cell "# 02 · The D matrix: derivatives as matrix products" and '
        "its translation changed since notebooks/translations.lock: run 'make accept-translations'"]
    r = subprocess.run([sys.executable, str(root / "notebooks" / "build.py"), "--accept-translations"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "notebooks/translations.lock", r
    assert build.translation_drift(str(root)) == []
    lock = json.loads((root / build.LOCK).read_text(encoding="utf-8"))
    assert lock["notebooks/course/02-d-matrix.md"][0]["text"] == "# 02 · The D matrix: derivatives as matrix products"


def test_a_stale_lock_is_named(tmp_path):
    """A retranslated cell, a source missing from the lock and an entry the sources lack."""
    root, src = _copy_sources(tmp_path)
    _edit(src, "производные как произведения\n\n**Цели**", "производные — произведения\n\n**Цели**")
    assert build.translation_drift(str(root)) == [
        'notebooks/course/02-d-matrix.md: the translation of "# 02 · The D matrix: derivatives as products" '
        "changed: run 'make accept-translations'"]
    build.accept_translations(str(root))
    lock = json.loads((root / build.LOCK).read_text(encoding="utf-8"))
    del lock["notebooks/course/01-homogeneous-transforms.md"]
    lock["notebooks/course/02-d-matrix.md"].append({"en": "0" * 12, "ru": "1" * 12, "text": "Gone cell"})
    lock["notebooks/course/zz-removed.md"] = []
    (root / build.LOCK).write_text(build.render_lock(lock), encoding="utf-8")
    assert build.translation_drift(str(root)) == [
        "notebooks/course/01-homogeneous-transforms.md: its translations are not in notebooks/translations.lock: "
        "run 'make accept-translations'",
        'notebooks/course/02-d-matrix.md: notebooks/translations.lock lists a cell the source no longer has '
        "(\"Gone cell\"): run 'make accept-translations'",
        "notebooks/translations.lock lists notebooks/course/zz-removed.md, which has no translated cells: "
        "run 'make accept-translations'"]
    build.accept_translations(str(root))
    src.write_text(src.read_text(encoding="utf-8") + "\nA new cell.\n\n+++ {\"lang\": \"ru\"}\n\nНовая ячейка.\n",
                   encoding="utf-8")
    assert build.translation_drift(str(root)) == [
        'notebooks/course/02-d-matrix.md: the cell "A new cell." and its translation are not in '
        "notebooks/translations.lock: run 'make accept-translations'"]
    (root / build.LOCK).unlink()
    assert len(build.translation_drift(str(root))) == len(build.translation_pairs(str(root)))
