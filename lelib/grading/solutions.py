"""Worked solutions for self-study, generated from the assignment sources: ``lelib solutions``.

    lelib solutions [--course-dir assignments] [--out solutions] [--check]

Each ``<course-dir>/source/<assignment>/<assignment>.ipynb`` becomes
``<out>/<assignment>.ipynb``: the solution regions are kept (their ``### BEGIN/END
SOLUTION`` markers removed), hidden tests are removed, the visible self-checks stay
(they run with lelib installed), nbgrader's metadata and all outputs are stripped.
There is no second, hand-kept copy: ``--check`` exits with status 1 when a file in
``<out>`` differs from what the sources give (a test runs it).
"""
from __future__ import annotations

import glob
import os
import re
import sys

from ..i18n import gettext as _, edition_of, use

__all__ = ["solution_notebook", "generate", "register", "stale"]

_BEGIN_HIDDEN, _END_HIDDEN = "BEGIN HIDDEN TESTS", "END HIDDEN TESTS"
_SOLUTION_MARK = re.compile(r"^[ \t]*(###|<!--)?\s*(BEGIN|END) SOLUTION\s*(-->)?[ \t]*\n?", re.M)
_HANDOVER = re.compile(r"^from lelib\.answers import submit_answer[^\n]*\n", re.M)


def _strip_hidden(source):
    out, hidden = [], False
    for line in source.split("\n"):
        if _BEGIN_HIDDEN in line:
            hidden = True
        elif _END_HIDDEN in line:
            hidden = False
        elif not hidden:
            out.append(line)
    return "\n".join(out)


def solution_notebook(source_nb, assignment):
    """The self-study version of an assignment's source notebook (nbformat node)."""
    import nbformat
    nb = nbformat.from_dict(source_nb)
    cells = []
    for cell in nb.cells:
        src = _strip_hidden(cell.source)
        src = _SOLUTION_MARK.sub("", src)
        src = _HANDOVER.sub("", src)         # the grader's hand-over is not needed here
        cell.source = src.strip("\n")
        for key in ("nbgrader", "deletable", "editable"):
            cell.metadata.pop(key, None)
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        cells.append(cell)
    lang = edition_of(assignment)
    source = assignment[:-len(lang) - 1] if lang else assignment     # one source, both editions
    with use(lang or "en"):
        head = nbformat.v4.new_markdown_cell(_(
            "*Worked solutions of **{assignment}** — generated from `{source}` (through `make "
            "notebooks`); edit that source, not this file.*").format(
                assignment=assignment, source=f"notebooks/assignments/{source}.md"))
    head.id = "generated-note"
    nb.cells = [head] + cells
    nb.metadata.pop("celltoolbar", None)
    return nb


def _sources(course_dir):
    pattern = os.path.join(course_dir, "source", "*", "*.ipynb")
    out = {}
    for path in sorted(glob.glob(pattern)):
        assignment = os.path.basename(os.path.dirname(path))
        if os.path.splitext(os.path.basename(path))[0] == assignment:
            out[assignment] = path
    if not out:
        raise FileNotFoundError(f"--course-dir: no source/<assignment>/<assignment>.ipynb under {course_dir}")
    return out


def _render(path, assignment):
    import nbformat
    nb = nbformat.read(path, as_version=4)
    return nbformat.writes(solution_notebook(nb, assignment)) + "\n"


def generate(course_dir="assignments", out="solutions"):
    """Write ``<out>/<assignment>.ipynb`` for every assignment; returns the paths."""
    os.makedirs(out, exist_ok=True)
    paths = []
    for assignment, path in _sources(course_dir).items():
        dest = os.path.join(out, f"{assignment}.ipynb")
        with open(dest, "w", encoding="utf-8") as fh:
            fh.write(_render(path, assignment))
        paths.append(dest)
    return paths


def stale(course_dir="assignments", out="solutions"):
    """Assignments whose file in ``out`` is missing or differs from the sources."""
    bad = []
    for assignment, path in _sources(course_dir).items():
        dest = os.path.join(out, f"{assignment}.ipynb")
        try:
            with open(dest, encoding="utf-8") as fh:
                current = fh.read()
        except FileNotFoundError:
            bad.append(assignment)
            continue
        if current != _render(path, assignment):
            bad.append(assignment)
    return bad


def register(subparsers):
    """Add ``lelib solutions`` to the ``lelib`` command line."""
    p = subparsers.add_parser("solutions", help="write the worked solutions from the assignment sources")
    p.add_argument("--course-dir", default="assignments", help="nbgrader course directory (default: assignments)")
    p.add_argument("--out", default="solutions", help="output directory (default: solutions)")
    p.add_argument("--check", action="store_true", help="only check that the solutions are up to date")
    p.set_defaults(func=_cmd)


def _cmd(args):
    if args.check:
        bad = stale(args.course_dir, args.out)
        if bad:
            print(f"lelib solutions: stale: {', '.join(bad)} — run 'lelib solutions'", file=sys.stderr)
            return 1
        print("solutions are up to date")
        return 0
    for p in generate(args.course_dir, args.out):
        print(p)
    return 0
