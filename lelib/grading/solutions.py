"""Worked solutions for self-study, generated from the assignment sources: ``lelib solutions``.

    lelib solutions [--course-dir assignments] [--out solutions] [--check]
    lelib solutions --student ID [--assignment A ...] [--course-dir assignments] [--out DIR]

Each ``<course-dir>/source/<assignment>/<assignment>.ipynb`` becomes
``<out>/<assignment>.ipynb``: the solution regions are kept (their ``### BEGIN/END
SOLUTION`` markers removed), hidden tests are removed, the visible self-checks stay
(they run with lelib installed), nbgrader's metadata and all outputs are stripped.
There is no second, hand-kept copy: ``--check`` exits with status 1 when a file in
``<out>`` differs from what the sources give (a test runs it).  These are the paper's arm's
solutions — what a student whose assignment has variants off must derive.

``--student ID`` writes that student's own worked solutions instead (the arm of their
variant, :mod:`lelib.teach.variants`; the paper's where variants are off) into
``<course-dir>/student-solutions/<ID>/`` by default: each answer cell holds the reference of
the student's arm, the setup cell registers that arm, so the self-checks run against it.
They are the instructor's: keep them out of ``solutions/`` and out of the release.
"""
from __future__ import annotations

import glob
import os
import re
import sys

from ..i18n import gettext as _, edition_of, use

__all__ = ["solution_notebook", "student_solution", "generate", "generate_for_student",
           "register", "stale"]

_BEGIN_HIDDEN, _END_HIDDEN = "BEGIN HIDDEN TESTS", "END HIDDEN TESTS"
_SOLUTION_MARK = re.compile(r"^[ \t]*(###|<!--)?\s*(BEGIN|END) SOLUTION\s*(-->)?[ \t]*\n?", re.M)
_HANDOVER = re.compile(r"^from lelib\.answers import submit_answer[^\n]*\n", re.M)
_MY_ARM = re.compile(r"""^(\w+) = my_arm\((['"])([\w.-]+)\2\)[ \t]*$""", re.M)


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


def student_solution(source_nb, assignment, variant, student):
    """The worked solution of ``student``'s arm ``variant`` (nbformat node): the self-study
    version of the source with every answer of an item of the arm replaced by the arm's
    reference (exact), and the setup's ``my_arm`` given that arm."""
    import nbformat
    from ..teach.variants import exercise_for
    from ..teach.variants.text import answer_code
    nb = nbformat.from_dict(source_nb)
    arm = repr(variant.to_dict())
    for cell in nb.cells:
        gid = (cell.metadata.get("nbgrader") or {}).get("grade_id", "")
        if cell.cell_type == "code" and _MY_ARM.search(cell.source):
            cell.source = _MY_ARM.sub(lambda m: f"{m.group(1)} = my_arm({m.group(2)}{m.group(3)}"
                                                f"{m.group(2)}, student={student!r},\n"
                                                f"{' ' * (len(m.group(1)) + 10)}variant={arm})",
                                      cell.source)
        if cell.cell_type == "code" and gid.startswith("answer_") and not variant.is_paper:
            name = gid[len("answer_"):]
            ex = exercise_for(name, assignment, variant)
            if ex is not None:
                cell.source = (f"### BEGIN SOLUTION\n{name} = {answer_code(ex.reference)}\n"
                               "### END SOLUTION")
    out = solution_notebook(nb, assignment)
    out.cells[0].source = (f"*Worked solutions of **{assignment}** for **{student}**'s arm "
                           f"({'the paper' + chr(39) + 's' if variant.is_paper else variant.arm_id}) — "
                           "generated by `lelib solutions --student`; the instructor's, not for "
                           "the release.*")
    return out


def _sources(course_dir):
    pattern = os.path.join(course_dir, "source", "*", "*.ipynb")
    out = {}
    for path in sorted(glob.glob(pattern)):
        assignment = os.path.basename(os.path.dirname(path))
        if os.path.splitext(os.path.basename(path))[0] == assignment:
            out[assignment] = path
    if not out:
        raise FileNotFoundError(_("--course-dir: no {pattern} under {path}").format(
            pattern="source/<assignment>/<assignment>.ipynb", path=course_dir))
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


def generate_for_student(student, course_dir="assignments", out=None, assignments=None, plan=None):
    """Write ``student``'s worked solutions (default into ``<course-dir>/student-solutions/
    <student>/``); returns the paths."""
    import nbformat
    from .variantplan import load_plan
    plan = plan or load_plan(course_dir)
    sources = _sources(course_dir)
    chosen = list(assignments or sources)
    unknown = [a for a in chosen if a not in sources]
    if unknown:
        raise ValueError(_("--assignment: {unknown} not among {known}").format(unknown=", ".join(unknown),
                                                                             known=", ".join(sources)))
    out = out or os.path.join(course_dir, "student-solutions", student)
    os.makedirs(out, exist_ok=True)
    paths = []
    for a in chosen:
        nb = nbformat.read(sources[a], as_version=4)
        sol = student_solution(nb, a, plan.variant(a, student), student)
        dest = os.path.join(out, f"{a}.ipynb")
        with open(dest, "w", encoding="utf-8") as fh:
            fh.write(nbformat.writes(sol) + "\n")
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
    p = subparsers.add_parser("solutions", help=_("write the worked solutions from the assignment sources"))
    p.add_argument("--course-dir", default="assignments", help=_("nbgrader course directory (default: assignments)"))
    p.add_argument("--out", default="solutions", help=_("output directory (default: solutions)"))
    p.add_argument("--check", action="store_true", help=_("only check that the solutions are up to date"))
    p.add_argument("--student", metavar="ID", help=_("write this student's worked solutions (their "
                     "own arms) into COURSE-DIR/student-solutions/ID (or --out)"))
    p.add_argument("--assignment", action="append", metavar="A", help=_("with --student: only these"))
    p.set_defaults(func=_cmd)


def _cmd(args):
    if args.student:
        if args.check:
            raise ValueError(_("--check and --student: check the self-study set without --student"))
        out = None if args.out == "solutions" else args.out
        for p in generate_for_student(args.student, args.course_dir, out, args.assignment):
            print(p)
        return 0
    if args.check:
        bad = stale(args.course_dir, args.out)
        if bad:
            print(_("lelib solutions: stale: {assignments} — run {command}").format(
                assignments=", ".join(bad), command="'lelib solutions'"), file=sys.stderr)
            return 1
        print(_("solutions are up to date"))
        return 0
    for p in generate(args.course_dir, args.out):
        print(p)
    return 0
