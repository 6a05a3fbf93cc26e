"""Every notebook is built from its text source (notebooks/build.py, ``make notebooks``).

The course notebooks and the nbgrader assignment sources are committed as .ipynb (nbgrader,
``make lab`` and the notebook tests read them); their content is written only in
``notebooks/**/*.md`` (Jupytext MyST).  These tests rebuild every notebook from its source
into a temporary directory and fail when the two disagree, when one lacks the other, or
when a marker does not expand to the nbgrader metadata nbgrader itself would write.
"""
from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load_builder():
    spec = importlib.util.spec_from_file_location("notebooks_build", ROOT / "notebooks" / "build.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod            # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


build = _load_builder()
PAIRS = build.pairs()
# the chapters 00-…, 11-… and the self-study drill (course/drill.ipynb, run by test_practice)
COURSE = sorted(p.stem for p in (ROOT / "course").glob("*.ipynb"))
ASSIGNMENTS = sorted(p.name for p in (ROOT / "assignments" / "source").iterdir() if p.is_dir())


def test_every_notebook_has_a_source_and_every_source_a_notebook():
    assert build.unpaired() == []
    expected = {f"course/{c}.ipynb" for c in COURSE} | {f"assignments/source/{a}/{a}.ipynb" for a in ASSIGNMENTS}
    # and the Russian editions (tests/test_editions.py): course/ru/, assignments <a>-ru
    expected |= {f"course/ru/{p.name}" for p in (ROOT / "course" / "ru").glob("*.ipynb")}
    assert {p.notebook for p in PAIRS} == expected
    english = [a for a in ASSIGNMENTS if not a.endswith("-ru")]
    assert len(COURSE) >= 13 and "drill" in COURSE and len(english) == 5      # 00–11, drill
    assert sorted(ASSIGNMENTS) == sorted(english + [f"{a}-ru" for a in english])
    for p in PAIRS:
        assert (ROOT / p.source).is_file(), p.source
        assert p.nbgrader == p.notebook.startswith("assignments/")


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: p.notebook)
def test_built_notebook_agrees_with_its_source(pair, tmp_path):
    out = tmp_path / "built.ipynb"
    out.write_text(build.render(build.build(pair)), encoding="utf-8")
    built = nbformat.read(str(out), as_version=4)
    committed = nbformat.read(str(ROOT / pair.notebook), as_version=4)
    diff = build.differences(built, committed)
    assert diff == [], f"{pair.notebook} disagrees with {pair.source}: {diff[:5]} — run 'make notebooks'"
    # the fields that matter, cell by cell, stated once more without the helper
    assert [c.cell_type for c in built.cells] == [c.cell_type for c in committed.cells]
    assert [c.source for c in built.cells] == [c.source for c in committed.cells]
    assert [c.metadata for c in built.cells] == [c.metadata for c in committed.cells]


@pytest.mark.parametrize("pair", [p for p in PAIRS if p.nbgrader], ids=lambda p: p.notebook)
def test_assignment_metadata_is_what_nbgraders_cell_types_give(pair):
    """The marker's expansion against nbgrader's own schema and its toolbar's rules:
    graded = manual|tests, solution = manual|solution, locked = readonly|tests|task."""
    from nbgrader.nbgraderformat import MetadataValidator
    import jupytext
    nb = build.build(pair)
    MetadataValidator().validate_nb(nb)
    markers = [c.metadata["nbgrader"] for c in jupytext.read(ROOT / pair.source, fmt="md:myst").cells
               if "lang" not in c.metadata]          # a translation takes its English cell's marker
    assert len(markers) == len(nb.cells)
    for cell, marker in zip(nb.cells, markers):
        m = cell.metadata["nbgrader"]
        kind, grade_id = marker.split()[:2]
        assert m["grade_id"] == grade_id
        assert m["grade"] == (kind in ("manual", "tests"))
        assert m["solution"] == (kind in ("manual", "solution"))
        assert m["locked"] == (kind in ("readonly", "tests", "task"))
        assert ("points" in m) == (kind in ("manual", "tests", "task"))
        assert (cell.metadata.get("editable"), cell.metadata.get("deletable")) == \
            ((False, False) if m["locked"] else (None, None))
        assert cell.id == m["grade_id"]


@pytest.mark.parametrize("pair", [p for p in PAIRS if p.lang == "en"], ids=lambda p: p.source)
def test_a_notebook_edited_in_jupyterlab_goes_back_into_its_source(pair, tmp_path):
    """``--from-ipynb`` writes a source that builds the same notebook again."""
    committed = nbformat.read(str(ROOT / pair.notebook), as_version=4)
    root = tmp_path / "repo"
    (root / "notebooks").mkdir(parents=True)
    (root / pair.source).parent.mkdir(parents=True, exist_ok=True)
    (root / pair.source).write_text(build.to_text(committed, pair.nbgrader), encoding="utf-8")
    assert build.differences(build.build(pair, root=str(root)), committed) == []


def _copy_repo(tmp_path):
    root = tmp_path / "repo"
    shutil.copytree(ROOT / "notebooks", root / "notebooks", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "course", root / "course", ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    shutil.copytree(ROOT / "assignments" / "source", root / "assignments" / "source")
    return root


def _check(root):
    return subprocess.run([sys.executable, str(root / "notebooks" / "build.py"), "--check"],
                          capture_output=True, text=True)


def test_the_check_fails_when_a_source_or_a_notebook_is_edited_or_missing(tmp_path):
    root = _copy_repo(tmp_path)
    r = _check(root)
    assert r.returncode == 0, r.stderr
    # an edited prose line, an edited point value
    md = root / "notebooks" / "course" / "05-three-dof-example.md"
    md.write_text(md.read_text(encoding="utf-8").replace("This is the heart of the course.",
                                                         "This is the heart."), encoding="utf-8")
    ps = root / "notebooks" / "assignments" / "ps3-coefficients.md"
    ps.write_text(ps.read_text(encoding="utf-8").replace("tests test_m311 points=1", "tests test_m311 points=3"),
                  encoding="utf-8")
    # a notebook edited in JupyterLab instead of its source: a cell turned into code
    nb_path = root / "course" / "02-d-matrix.ipynb"
    nb = nbformat.read(str(nb_path), as_version=4)
    nb.cells[0] = nbformat.v4.new_code_cell(nb.cells[0].source, id="cell-00")
    nbformat.write(nb, str(nb_path))
    # a source without its notebook, a notebook without its source
    (root / "notebooks" / "course" / "11-new.md").write_text(md.read_text(encoding="utf-8"), encoding="utf-8")
    (root / "notebooks" / "assignments" / "ps5-extrema.md").unlink()
    r = _check(root)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert any("course/05-three-dof-example.ipynb disagrees" in l and "its source" in l for l in lines), r.stderr
    assert any("ps3-coefficients.ipynb disagrees" in l and "its metadata" in l for l in lines), r.stderr
    assert any("course/02-d-matrix.ipynb disagrees" in l and "cell 1: its cell type" in l for l in lines), r.stderr
    assert any("notebooks/course/11-new.md has no built notebook" in l for l in lines), r.stderr
    assert any("ps5-extrema.ipynb has no text source notebooks/assignments/ps5-extrema.md" in l for l in lines)
    # the points and the unpaired sources reach both editions (ps3, 11-new, ps5: two lines each)
    assert any("ps3-coefficients-ru.ipynb disagrees" in l and "its metadata" in l for l in lines), r.stderr
    assert any("course/ru/11-new.ipynb" in l for l in lines), r.stderr
    # the translation lock: 05's English prose changed and its Russian did not; ps5 and 11-new
    lock = [l for l in lines if "accept-translations" in l]
    assert any("05-three-dof-example.md: the English cell" in l for l in lock), r.stderr
    assert len(lock) == 3 and len(lines) == 8 + len(lock), r.stderr
    # make notebooks puts the built side right again (the unpaired notebook and the lock stay reported)
    subprocess.run([sys.executable, str(root / "notebooks" / "build.py")], check=True, capture_output=True)
    r = _check(root)
    assert r.returncode == 1 and r.stderr.strip().splitlines() == [
        l for l in lines if "ps5-extrema" in l or l in lock], r.stderr
    assert "This is the heart." in (root / "course" / "05-three-dof-example.ipynb").read_text(encoding="utf-8")


def _tiny(tmp_path, body, kind="assignments"):
    root = tmp_path / "repo"
    (root / "notebooks" / kind).mkdir(parents=True)
    (root / "course").mkdir()
    src = root / "notebooks" / kind / "tiny.md"
    src.write_text("---\nkernelspec:\n  display_name: Python 3\n  language: python\n  name: python3\n---\n\n"
                   + body, encoding="utf-8")
    rel = f"notebooks/{kind}/tiny.md"
    return build.Pair(rel, "x.ipynb", kind == "assignments"), str(root)


@pytest.mark.parametrize("body, message", [
    ("+++ {\"nbgrader\": \"tests t1 points=1\"}\n\ntext\n", "a 'tests' cell must be a code cell"),
    ("```{code-cell} ipython3\n:nbgrader: tests t1\n\nx = 1\n```\n", "needs 'points=<n>'"),
    ("```{code-cell} ipython3\n:nbgrader: tests t1 points=0\n\nx = 1\n```\n", "points must be a positive number"),
    ("```{code-cell} ipython3\n:nbgrader: readonly t1 points=1\n\nx = 1\n```\n", "has no points"),
    ("```{code-cell} ipython3\n:nbgrader: graded t1\n\nx = 1\n```\n", "<type> one of readonly, solution"),
    ("```{code-cell} ipython3\n:nbgrader: {grade: true}\n\nx = 1\n```\n", "must be one line"),
    ("```{code-cell} ipython3\n\nx = 1\n```\n", "an assignment cell needs an nbgrader marker"),
    ("+++ {\"nbgrader\": \"readonly t1\"}\n\na\n\n+++ {\"nbgrader\": \"readonly t1\"}\n\nb\n",
     "duplicate grade_id 't1'"),
])
def test_a_bad_marker_names_the_cell_and_the_fix(tmp_path, body, message):
    pair, root = _tiny(tmp_path, body)
    with pytest.raises(ValueError, match="notebooks/assignments/tiny.md: cell ") as e:
        build.build(pair, root=root)
    assert message in str(e.value)


def test_a_course_cell_has_no_marker_and_gets_a_positional_id(tmp_path):
    pair, root = _tiny(tmp_path, "# A\n\n```{code-cell} ipython3\n:tags: [exercise]\n\nx = None\n```\n", "course")
    nb = build.build(pair, root=root)
    assert [c.id for c in nb.cells] == ["cell-00", "cell-01"]
    assert nb.cells[1].metadata == {"tags": ["exercise"]} and nb.cells[1].source == "x = None"
    assert nb.metadata["language_info"] == {"name": "python"}
    pair, root = _tiny(tmp_path / "b", "```{code-cell} ipython3\n:nbgrader: readonly s\n\nx = 1\n```\n", "course")
    with pytest.raises(ValueError, match="a course notebook has no nbgrader cells"):
        build.build(pair, root=root)


def test_an_unreadable_source_is_named(tmp_path):
    pair, root = _tiny(tmp_path, "```{code-cell} ipython3\n:nbgrader: [unclosed\n\nx = 1\n```\n")
    with pytest.raises(ValueError, match=r"notebooks/assignments/tiny.md: not a readable MyST notebook"):
        build.build(pair, root=root)


def test_a_further_notebook_of_an_assignment_pairs_with_its_source(tmp_path):
    root = _copy_repo(tmp_path)
    extra = root / "notebooks" / "assignments" / "ps1-transforms" / "bonus.md"
    extra.parent.mkdir()
    extra.write_text((root / "notebooks" / "assignments" / "ps1-transforms.md").read_text(encoding="utf-8"),
                     encoding="utf-8")
    assert build.unpaired(str(root)) == [          # both editions (the source is translated)
        "notebooks/assignments/ps1-transforms/bonus.md has no built notebook "
        "assignments/source/ps1-transforms-ru/bonus.ipynb: run 'make notebooks'",
        "notebooks/assignments/ps1-transforms/bonus.md has no built notebook "
        "assignments/source/ps1-transforms/bonus.ipynb: run 'make notebooks'"]
    written = build.write_all(str(root))
    assert {"assignments/source/ps1-transforms/bonus.ipynb",
            "assignments/source/ps1-transforms-ru/bonus.ipynb"} <= set(written)
    assert build.stale(str(root)) == []
