"""Build every notebook of the repository from its text source (``make notebooks``).

    python notebooks/build.py                    # write every .ipynb from its source
    python notebooks/build.py --check            # exit 1 naming each .ipynb that disagrees
    python notebooks/build.py --from-ipynb P ... # write the source of notebooks edited in JupyterLab
    python notebooks/build.py --accept-translations  # record the translations as up to date

The sources are Jupytext MyST Markdown (``format_name: myst``), the only place a cell is
written:

    notebooks/course/<name>.md         ->  course/<name>.ipynb,  course/ru/<name>.ipynb
    notebooks/assignments/<a>.md       ->  assignments/source/<a>/<a>.ipynb   (nbgrader),
                                           assignments/source/<a>-ru/<a>-ru.ipynb
    notebooks/assignments/<a>/<nb>.md  ->  assignments/source/<a>/<nb>.ipynb  (a further notebook),
                                           assignments/source/<a>-ru/<nb>.ipynb

One source, two editions.  Every markdown cell is written in English and followed by its
Russian translation, a markdown cell marked ``+++ {"lang": "ru"}``; the English edition
leaves the Russian cells out, the Russian edition puts each in place of the English cell
before it (keeping that cell's metadata, id and nbgrader marker).  Code cells are shared:
both editions have the very same code cells, by construction.  A source with no Russian
cell has no Russian edition (yet); a source with some must translate every markdown cell.
The Russian edition is a notebook of the course (``course/ru/``) or an nbgrader assignment
of its own (``<a>-ru``: the same cells, grade ids and points; graded like the English one),
whose notebook metadata says ``lelib: {language: ru}``; lelib speaks Russian there
(:mod:`lelib.i18n` reads the edition from the notebook's folder).

A code cell is a ```` ```{code-cell} ipython3 ```` fence, with its metadata as YAML
options (``:tags: [exercise]``); a markdown cell is plain Markdown, preceded by
``+++ {json metadata}`` when it has metadata.  Jupytext keeps the cell metadata exactly;
this script adds what Jupytext leaves to the notebook: stable cell ids and, in
assignments, the nbgrader metadata, expanded from one marker per cell::

    :nbgrader: tests test_m311 points=1            (code cell)
    +++ {"nbgrader": "readonly ps3-coefficients-text-02"}   (markdown cell)

``<type> <grade_id> [points=<n>]``, with nbgrader's own cell types (its "Create Assignment"
toolbar) and its own rules: ``manual`` and ``tests`` are graded and need points;
``manual`` and ``solution`` hold a solution; ``task`` is a task and needs points;
``readonly``, ``tests`` and ``task`` are locked; ``solution`` and ``tests`` are code cells
only.  A locked cell is also not editable and not deletable.  Every cell of an assignment
carries a marker; course notebooks carry none.

The translation lock ``notebooks/translations.lock`` keeps the two languages in step: for every
(English cell, its translation) pair of every source, a short hash of each.  After changing an
English cell, update its translation, then record both with ``make accept-translations``
(``python notebooks/build.py --accept-translations``).  ``--check`` (and
``tests/test_editions.py``) fails while an English cell differs from the lock and its
translation does not (the English changed, the translation was not updated), and while the lock
is stale in any other way (a translation changed, a pair added or removed: accept it).

Cell ids: an assignment cell's id is its grade_id, a course cell's is ``cell-NN`` (its
position), so rebuilding an unchanged source changes no byte.
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import sys

import jupytext
import nbformat

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SOURCES = os.path.join(ROOT, "notebooks")
LOCK = os.path.join("notebooks", "translations.lock")
ACCEPT = "make accept-translations"
FORMAT = "md:myst"
LEXER = "ipython3"          # the code fences' language, for syntax highlighting only

# nbgrader's cell types -> (grade, solution, task, locked); points iff grade or task
CELL_TYPES = {
    "readonly": (False, False, False, True),
    "solution": (False, True, False, False),
    "tests":    (True, False, False, True),
    "manual":   (True, True, False, False),
    "task":     (False, False, True, True),
}
CODE_ONLY = ("solution", "tests")
SCHEMA_VERSION = 3


#: the languages of the editions; English is the source language, the others are cells marked
#: ``{"lang": <code>}``
LANGUAGES = ("en", "ru")
TRANSLATED = ("ru",)


@dataclasses.dataclass(frozen=True)
class Pair:
    """A text source and the notebook built from it (paths relative to the repository)."""
    source: str
    notebook: str
    nbgrader: bool          # an nbgrader assignment source (markers expanded, ids = grade_id)
    lang: str = "en"        # the edition: English, or the translation it takes from the source


def pairs(root=ROOT):
    """Every (source, notebook) pair, from the sources present and the notebooks present.

    A side without its counterpart is still listed (see :func:`unpaired`)."""
    found = {}

    def add(source, notebook, nbgrader, lang="en"):
        found[notebook] = Pair(source, notebook, nbgrader, lang)

    def add_editions(source, kind, a, stem):
        """The English edition, and the translated ones that the source has."""
        nbgrader = kind == "assignments"
        add(source, _notebook_path(kind, a, stem, "en"), nbgrader)
        for lang in languages_of(os.path.join(root, source)):
            add(source, _notebook_path(kind, a, stem, lang), nbgrader, lang)

    for kind in ("course", "assignments"):
        folder = os.path.join(root, "notebooks", kind)
        for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            stem, ext = os.path.splitext(name)
            if ext == ".md":
                add_editions(f"notebooks/{kind}/{name}", kind, stem, stem)
            elif kind == "assignments" and os.path.isdir(os.path.join(folder, name)):
                # a further notebook of assignment <name>: notebooks/assignments/<name>/<nb>.md
                for sub in sorted(os.listdir(os.path.join(folder, name))):
                    sub_stem, sub_ext = os.path.splitext(sub)
                    if sub_ext == ".md":
                        add_editions(f"notebooks/assignments/{name}/{sub}", kind, name, sub_stem)
    for lang, folder in [("en", "course")] + [(lang, f"course/{lang}") for lang in TRANSLATED]:
        path = os.path.join(root, folder)
        for name in sorted(os.listdir(path)) if os.path.isdir(path) else []:
            stem, ext = os.path.splitext(name)
            if ext == ".ipynb":
                add(f"notebooks/course/{stem}.md", f"{folder}/{name}", False, lang)
    source_dir = os.path.join(root, "assignments", "source")
    for folder in sorted(os.listdir(source_dir)) if os.path.isdir(source_dir) else []:
        a, lang = _edition_folder(folder)
        for name in sorted(os.listdir(os.path.join(source_dir, folder))):
            stem, ext = os.path.splitext(name)
            if ext == ".ipynb":
                stem = a if stem == folder else stem
                add(f"notebooks/assignments/{stem}.md" if stem == a else f"notebooks/assignments/{a}/{stem}.md",
                    f"assignments/source/{folder}/{name}", True, lang)
    return sorted(found.values(), key=lambda p: p.notebook)


def _edition_folder(folder):
    """(assignment, language) of an assignment folder: ``ps1-transforms-ru`` → (``ps1-transforms``, ``ru``)."""
    for lang in TRANSLATED:
        if folder.endswith(f"-{lang}"):
            return folder[:-len(lang) - 1], lang
    return folder, "en"


def _notebook_path(kind, a, stem, lang="en"):
    """Where the ``lang`` edition of a source is built."""
    if kind == "course":
        return f"course/{stem}.ipynb" if lang == "en" else f"course/{lang}/{stem}.ipynb"
    folder = a if lang == "en" else f"{a}-{lang}"
    name = folder if stem == a else stem
    return f"assignments/source/{folder}/{name}.ipynb"


def languages_of(path):
    """The translated languages a source holds (cells marked ``{"lang": ...}``), in LANGUAGES order."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError:
        return []
    return [lang for lang in TRANSLATED if f'"lang": "{lang}"' in text]


def unpaired(root=ROOT):
    """Messages for every source without its notebook and every notebook without its source."""
    out = []
    for p in pairs(root):
        has_src = os.path.exists(os.path.join(root, p.source))
        has_nb = os.path.exists(os.path.join(root, p.notebook))
        if not has_src:
            out.append(f"{p.notebook} has no text source {p.source}: write it "
                       f"(python notebooks/build.py --from-ipynb {p.notebook}) or delete the notebook")
        elif p.lang != "en" and p.lang not in languages_of(os.path.join(root, p.source)):
            out.append(f"{p.notebook}: its source {p.source} has no {p.lang} cells: translate the "
                       "source or delete the notebook")
        elif not has_nb:
            out.append(f"{p.source} has no built notebook {p.notebook}: run 'make notebooks'")
    return out


# ---------------------------------------------------------------------------------------
# the nbgrader marker
# ---------------------------------------------------------------------------------------
def expand_marker(marker, cell_type, where):
    """The cell metadata that the marker ``<type> <grade_id> [points=<n>]`` stands for."""
    if not isinstance(marker, str):
        raise ValueError(f"{where}: the nbgrader marker must be one line '<type> <grade_id> [points=<n>]' "
                         f"(e.g. 'tests test_m311 points=1'), not {marker!r}")
    words = marker.split()
    if len(words) not in (2, 3) or words[0] not in CELL_TYPES:
        raise ValueError(f"{where}: nbgrader marker {marker!r}: write '<type> <grade_id> [points=<n>]' "
                         f"with <type> one of {', '.join(CELL_TYPES)}")
    kind, grade_id = words[0], words[1]
    grade, solution, task, locked = CELL_TYPES[kind]
    if kind in CODE_ONLY and cell_type != "code":
        raise ValueError(f"{where}: nbgrader marker {marker!r}: a '{kind}' cell must be a code cell")
    nbg = {"grade": grade, "grade_id": grade_id, "locked": locked,
           "schema_version": SCHEMA_VERSION, "solution": solution, "task": task}
    points = words[2] if len(words) == 3 else None
    if grade or task:
        if points is None or not points.startswith("points="):
            raise ValueError(f"{where}: nbgrader marker {marker!r}: a '{kind}' cell needs 'points=<n>'")
        try:
            value = float(points[7:])
        except ValueError:
            value = -1.0
        if not value > 0:
            raise ValueError(f"{where}: nbgrader marker {marker!r}: points must be a positive number")
        nbg["points"] = int(value) if value.is_integer() else value
    elif points is not None:
        raise ValueError(f"{where}: nbgrader marker {marker!r}: a '{kind}' cell has no points; remove {points!r}")
    meta = {"nbgrader": nbg}
    if locked:
        meta.update(deletable=False, editable=False)
    return meta


def compact_marker(metadata, cell_type, where):
    """The marker of a cell's full nbgrader metadata (the inverse of :func:`expand_marker`).

    Returns ``(marker, other_metadata)``; raises ValueError when the metadata is not one
    that a marker stands for (then it is written out in full nowhere: fix the cell)."""
    meta = dict(metadata)
    nbg = meta.pop("nbgrader", None)
    for key in ("deletable", "editable"):
        meta.pop(key, None)
    if not isinstance(nbg, dict):
        raise ValueError(f"{where}: no nbgrader metadata; mark the cell in JupyterLab's "
                         "'Create Assignment' toolbar (at least 'Read-only')")
    flags = (bool(nbg.get("grade")), bool(nbg.get("solution")), bool(nbg.get("task")), bool(nbg.get("locked")))
    kinds = [k for k, f in CELL_TYPES.items() if f == flags]
    if not kinds:
        raise ValueError(f"{where}: nbgrader metadata {nbg} is none of nbgrader's cell types")
    marker = f"{kinds[0]} {nbg.get('grade_id')}"
    if "points" in nbg:
        marker += f" points={nbg['points']}"
    expanded = expand_marker(marker, cell_type, where)
    full = {k: metadata[k] for k in ("nbgrader", "deletable", "editable") if k in metadata}
    if expanded != full:
        raise ValueError(f"{where}: its nbgrader metadata {full} is not what the marker {marker!r} "
                         f"gives ({expanded}); make the cell consistent in JupyterLab's toolbar")
    return marker, meta


# ---------------------------------------------------------------------------------------
# text source -> notebook, notebook -> text source
# ---------------------------------------------------------------------------------------
def edition_cells(cells, lang, source):
    """The cells of the ``lang`` edition of a source's cells (see the module's docstring).

    English: every cell not marked ``lang``.  A translation: each markdown cell replaced by the
    ``{"lang": lang}`` cell after it, which takes the English cell's metadata (and so its
    nbgrader marker); code cells as they are.  Raises ValueError naming a markdown cell without
    its translation, a translation without its English cell, or a code cell marked ``lang``."""
    for i, cell in enumerate(cells):           # every translation first: where it is, what it holds
        where = f"{source}: cell {i + 1} ({cell.source[:40]!r})"
        mark = cell.metadata.get("lang")
        if mark is not None:
            if mark not in TRANSLATED:
                raise ValueError(f"{where}: lang {mark!r}: the translated languages are {', '.join(TRANSLATED)}")
            if cell.cell_type != "markdown":
                raise ValueError(f"{where}: a code cell is shared by every edition; remove its 'lang'")
            prev = cells[i - 1] if i else None
            if prev is None or prev.cell_type != "markdown" or "lang" in prev.metadata:
                raise ValueError(f"{where}: a {mark} cell translates the English markdown cell right "
                                 "before it, and there is none")
            if set(cell.metadata) != {"lang"}:
                raise ValueError(f"{where}: a translation takes its English cell's metadata; give it "
                                 f"only {{\"lang\": \"{mark}\"}}")
    out = []
    for i, cell in enumerate(cells):
        where = f"{source}: cell {i + 1} ({cell.source[:40]!r})"
        if "lang" in cell.metadata:
            continue
        if lang != "en" and cell.cell_type == "markdown":
            nxt = cells[i + 1] if i + 1 < len(cells) else None
            if nxt is None or nxt.metadata.get("lang") != lang:
                raise ValueError(f"{where}: no {lang} translation: write it in a markdown cell "
                                 f"marked +++ {{\"lang\": \"{lang}\"}} right after this cell")
            cell = nbformat.from_dict({**cell, "source": nxt.source})
        out.append(cell)
    return out


def build(pair, root=ROOT):
    """The notebook built from ``pair.source`` (an nbformat NotebookNode, validated): the
    edition ``pair.lang``."""
    path = os.path.join(root, pair.source)
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    try:
        nb = jupytext.reads(text, fmt=FORMAT)
    except Exception as e:          # jupytext's own errors (bad YAML options, bad +++ JSON)
        raise ValueError(f"{pair.source}: not a readable MyST notebook: {e}") from e
    meta = {k: v for k, v in nb.metadata.items() if k not in ("jupytext", "jupyter")}
    if "kernelspec" not in meta:
        raise ValueError(f"{pair.source}: no kernelspec in the front matter (kernelspec: name: python3 ...)")
    meta.setdefault("language_info", {"name": meta["kernelspec"].get("language", "python")})
    if pair.lang != "en":
        meta["lelib"] = {"language": pair.lang}
    nb.metadata = nbformat.from_dict(meta)
    nb.cells = edition_cells(nb.cells, pair.lang, pair.source)
    ids = set()
    for i, cell in enumerate(nb.cells):
        where = f"{pair.source}: cell {i + 1} ({cell.source[:40]!r})"
        marker = cell.metadata.pop("nbgrader", None)
        if pair.nbgrader:
            if marker is None:
                raise ValueError(f"{where}: an assignment cell needs an nbgrader marker, e.g. "
                                 "':nbgrader: readonly <grade_id>' (see notebooks/build.py)")
            cell.metadata.update(expand_marker(marker, cell.cell_type, where))
            cell.id = cell.metadata["nbgrader"]["grade_id"]
        else:
            if marker is not None:
                raise ValueError(f"{where}: a course notebook has no nbgrader cells; remove the marker")
            cell.id = f"cell-{i:02d}"
        if cell.id in ids:
            raise ValueError(f"{where}: duplicate grade_id {cell.id!r}")
        ids.add(cell.id)
    nbformat.validate(nb)
    return nb


def to_text(nb, nbgrader):
    """The text source of a notebook: the inverse of :func:`build` (outputs are dropped)."""
    nb = nbformat.from_dict(nb)
    for i, cell in enumerate(nb.cells):
        cell.pop("id", None)
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
        if nbgrader and "lang" not in cell.metadata:
            marker, meta = compact_marker(cell.metadata, cell.cell_type, f"cell {i + 1} ({cell.source[:40]!r})")
            cell.metadata = nbformat.from_dict({"nbgrader": marker, **meta})
    nb.metadata = nbformat.from_dict({"kernelspec": nb.metadata["kernelspec"],
                                      "language_info": {"pygments_lexer": LEXER}})
    return jupytext.writes(nb, fmt=FORMAT)


def render(nb):
    """The .ipynb text as committed (nbformat's own writer)."""
    return nbformat.writes(nb) + "\n"


def differences(built, committed):
    """Where two notebooks disagree in what matters: cell types, sources, cell metadata and
    the kernel (cell ids and other notebook metadata are not compared). [] when they agree."""
    out = []
    if built.metadata.get("kernelspec") != committed.metadata.get("kernelspec"):
        out.append("the kernelspec")
    if len(built.cells) != len(committed.cells):
        out.append(f"{len(committed.cells)} cells, the source gives {len(built.cells)}")
    for i, (a, b) in enumerate(zip(built.cells, committed.cells), 1):
        for field in ("cell_type", "source", "metadata"):
            if a[field] != b[field]:
                out.append(f"cell {i}: its {field.replace('_', ' ')}")
    return out


def stale(root=ROOT):
    """Messages for every built notebook that is missing or disagrees with its source."""
    out = unpaired(root)
    for p in _buildable(root):
        src, dest = os.path.join(root, p.source), os.path.join(root, p.notebook)
        if not (os.path.exists(src) and os.path.exists(dest)):
            continue
        diff = differences(build(p, root), nbformat.read(dest, as_version=4))
        if diff:
            out.append(f"{p.notebook} disagrees with {p.source} ({'; '.join(diff[:3])}): "
                       "run 'make notebooks' (edit the source, not the notebook)")
    return out


def _buildable(root):
    """The pairs whose source holds their edition's language."""
    return [p for p in pairs(root)
            if p.lang == "en" or p.lang in languages_of(os.path.join(root, p.source))]


def write_all(root=ROOT):
    """Build every notebook that has a source; returns the paths written."""
    written = []
    for p in _buildable(root):
        if os.path.exists(os.path.join(root, p.source)):
            dest = os.path.join(root, p.notebook)
            os.makedirs(os.path.dirname(dest), exist_ok=True)
            with open(dest, "w", encoding="utf-8") as fh:
                fh.write(render(build(p, root)))
            written.append(p.notebook)
    return written


def write_source(notebook_path, root=ROOT):
    """Write the text source of a built notebook (after editing it in JupyterLab)."""
    rel = os.path.relpath(os.path.abspath(notebook_path), root).replace(os.sep, "/")
    pair = next((p for p in pairs(root) if p.notebook == rel), None)
    if pair is None:
        raise ValueError(f"{notebook_path}: not a course notebook (course/*.ipynb) or an assignment "
                         "source (assignments/source/<a>/<a>.ipynb)")
    nb = nbformat.read(os.path.join(root, rel), as_version=4)
    dest = os.path.join(root, pair.source)
    if os.path.exists(dest):
        nb.cells = with_translations(nb.cells, pair, jupytext.read(dest, fmt=FORMAT).cells)
    text = to_text(nb, pair.nbgrader)
    os.makedirs(os.path.dirname(dest), exist_ok=True)
    with open(dest, "w", encoding="utf-8") as fh:
        fh.write(text)
    return pair.source


def _groups(cells):
    """The source's cells as [English cell, {lang: translation}] groups."""
    groups = []
    for cell in cells:
        lang = cell.metadata.get("lang")
        if lang is not None and groups:
            groups[-1][1][lang] = cell
        else:
            groups.append((cell, {}))
    return groups


def with_translations(edited, pair, source_cells):
    """The cells of a source after its ``pair.lang`` edition was edited in JupyterLab: every
    other edition's translations kept.  An English edition's markdown cell keeps the
    translations of the cell at its place (the same number of cells) or of the cell with its
    very text; a translated edition must keep the number of cells (add or remove cells in the
    English edition) and its markdown becomes that language's translation."""
    groups = _groups(source_cells)
    out = []
    if pair.lang == "en":
        by_text = {g[0].source: g[1] for g in groups if g[0].cell_type == "markdown"}
        for i, cell in enumerate(edited):
            out.append(cell)
            if cell.cell_type != "markdown":
                continue
            same_place = len(edited) == len(groups) and groups[i][0].cell_type == "markdown"
            tr = groups[i][1] if same_place else by_text.get(cell.source, {})
            out += [tr[lang] for lang in TRANSLATED if lang in tr]
        return out
    if len(edited) != len(groups):
        raise ValueError(f"{pair.notebook}: has {len(edited)} cells, its source {len(groups)}: add or "
                         "remove cells in the English edition (or the source), then translate them")
    for cell, (english, tr) in zip(edited, groups):
        if cell.cell_type != english.cell_type:
            raise ValueError(f"{pair.notebook}: a cell's type changed; change it in the English edition")
        if cell.cell_type == "code":
            out.append(cell)                            # shared: the edit reaches every edition
            continue
        out.append(nbformat.from_dict({**english, "metadata": cell.metadata}))
        tr = {**tr, pair.lang: nbformat.v4.new_markdown_cell(cell.source, metadata={"lang": pair.lang})}
        out += [tr[lang] for lang in TRANSLATED if lang in tr]
    return out


# ---------------------------------------------------------------------------------------
# the translation lock: an English cell changed after its translation is caught
# ---------------------------------------------------------------------------------------
def cell_hash(text):
    """A short hash of a cell's text (12 hex digits of its SHA-256)."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]


def _first_words(text, n=10):
    """The cell's first words (of its first line), by which a message names it."""
    line = next((ln for ln in text.splitlines() if ln.strip()), "")
    return " ".join(line.split()[:n])


def translation_pairs(root=ROOT):
    """``{source: [{"en": hash, <lang>: hash, "text": first words}, ...]}``: every English markdown
    cell of every translated source with its translations, in the source's order."""
    out = {}
    for kind in ("course", "assignments"):
        for dirpath, _dirs, files in sorted(os.walk(os.path.join(root, "notebooks", kind))):
            for name in sorted(files):
                if not name.endswith(".md"):
                    continue
                path = os.path.join(dirpath, name)
                if not languages_of(path):
                    continue
                source = os.path.relpath(path, root).replace(os.sep, "/")
                try:
                    cells = jupytext.read(path, fmt=FORMAT).cells
                except Exception as e:
                    raise ValueError(f"{source}: not a readable MyST notebook: {e}") from e
                entries = []
                for english, tr in _groups(cells):
                    if english.cell_type == "markdown" and tr:
                        entry = {"en": cell_hash(english.source)}
                        entry.update({lang: cell_hash(tr[lang].source) for lang in TRANSLATED if lang in tr})
                        entry["text"] = _first_words(english.source)
                        entries.append(entry)
                out[source] = entries
    return dict(sorted(out.items()))


def render_lock(lock):
    """The lock as committed: JSON, sources sorted, one line per cell (a readable diff)."""
    lines = ["{"]
    for s, (source, entries) in enumerate(lock.items()):
        lines.append(f"  {json.dumps(source)}: [")
        lines += [f"    {json.dumps(e, ensure_ascii=False, sort_keys=True)}" + ("," if i < len(entries) - 1 else "")
                  for i, e in enumerate(entries)]
        lines.append("  ]" + ("," if s < len(lock) - 1 else ""))
    return "\n".join(lines) + "\n}\n"


def read_lock(root=ROOT):
    """The committed lock ({} when there is none)."""
    path = os.path.join(root, LOCK)
    if not os.path.exists(path):
        return {}
    with open(path, encoding="utf-8") as fh:
        try:
            return json.load(fh)
        except ValueError as e:
            raise ValueError(f"{LOCK}: not JSON ({e}); rebuild it with '{ACCEPT}'") from None


def accept_translations(root=ROOT):
    """Write the lock for the sources as they are now; returns its path."""
    path = os.path.join(root, LOCK)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(render_lock(translation_pairs(root)))
    return path


def translation_drift(root=ROOT):
    """Messages for every English cell changed since its translation was accepted (its
    translation unchanged) and for every other way the lock is stale; [] when it is current.

    A current cell and a locked one are the same cell when their English or their translation
    agree; a cell whose English differs from the lock while its translation does not is drift."""
    lock, now = read_lock(root), translation_pairs(root)
    drift, other = [], []
    for source in sorted(set(lock) | set(now)):
        if source not in now:
            other.append(f"{LOCK} lists {source}, which has no translated cells: run '{ACCEPT}'")
            continue
        if source not in lock:
            other.append(f"{source}: its translations are not in {LOCK}: run '{ACCEPT}'")
            continue
        left = [dict(e) for e in lock[source]]
        pending, new = [], []
        for entry in now[source]:
            same = next((e for e in left if all(e.get(k) == entry.get(k) for k in ("en", *TRANSLATED))), None)
            if same is not None:
                left.remove(same)
            else:
                pending.append(entry)
        for entry in pending:
            for lang in TRANSLATED:
                old = next((e for e in left if lang in entry and e.get(lang) == entry[lang]), None)
                if old is not None:
                    left.remove(old)
                    drift.append(f"{source}: the English cell \"{entry['text']}\" changed since its {lang} "
                                 f"translation was accepted, and the translation did not: update the "
                                 f"{lang} cell after it, then run '{ACCEPT}'")
                    break
            else:
                old = next((e for e in left if e.get("en") == entry["en"]), None)
                if old is not None:
                    left.remove(old)
                    other.append(f"{source}: the translation of \"{entry['text']}\" changed: run '{ACCEPT}'")
                else:
                    new.append(entry)
        for entry in new[:len(left)]:        # both languages of a cell changed: said once
            other.append(f"{source}: the cell \"{entry['text']}\" and its translation changed since "
                         f"{LOCK}: run '{ACCEPT}'")
        for entry in new[len(left):]:
            other.append(f"{source}: the cell \"{entry['text']}\" and its translation are not in "
                         f"{LOCK}: run '{ACCEPT}'")
        for e in left[len(new):]:
            other.append(f"{source}: {LOCK} lists a cell the source no longer has (\"{e.get('text', '')}\"): "
                         f"run '{ACCEPT}'")
    return drift + other


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python notebooks/build.py", description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="only check that every .ipynb agrees with its source")
    ap.add_argument("--from-ipynb", nargs="+", metavar="NOTEBOOK",
                    help="write the text source of these notebooks (an edit made in JupyterLab)")
    ap.add_argument("--accept-translations", action="store_true",
                    help=f"record every English cell and its translation as up to date in {LOCK}")
    args = ap.parse_args(argv)
    try:
        if args.accept_translations:
            print(os.path.relpath(accept_translations(), ROOT))
            return 0
        if args.from_ipynb:
            for path in args.from_ipynb:
                print(write_source(path))
            return 0
        if args.check:
            bad = stale() + translation_drift()
            for line in bad:
                print(f"notebooks: {line}", file=sys.stderr)
            if not bad:
                print("every notebook agrees with its text source, every translation with its lock")
            return 1 if bad else 0
        for path in write_all():
            print(path)
        return 0
    except (ValueError, OSError) as e:
        print(f"notebooks: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
