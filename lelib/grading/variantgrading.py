"""Grading with per-student variants: each submission checked against its student's arm, the
facts the integrity report compares, the report itself, and the release's table checked.

* :func:`submission_variant` — the arm of a submission's student, recomputed from the course
  secret (the grader never trusts the table that went out with the release);
* :func:`grading_exercise` — the exercise that checks an answer on that arm (None: the
  registry's, the same for everyone);
* :data:`FACTS_KEY` — where :class:`~lelib.grading.preprocessors.VerifyAnswers` keeps, in the
  autograded notebook's test cells, what :mod:`lelib.grading.integrity` compares (fingerprints
  of the answer and of the arm's reference; the cell's metadata, never shown in feedback);
* :func:`integrity_report` — the report of an assignment from the release, the submissions and
  the autograded notebooks; written by ``lelib grade`` next to the grades;
* :func:`check_release_table` — ``lelib grade`` refuses to grade an assignment with variants
  whose release handed out no table, or another one (a new secret, a changed plan).
"""
from __future__ import annotations

import glob
import os

from ..teach.variants import VariantTable, TABLE_NAME, exercise_for, table_key
from . import integrity
from .variantplan import load_plan

__all__ = ["FACTS_KEY", "submission_variant", "grading_exercise", "facts_of",
           "integrity_report", "check_release_table"]

#: the key of the facts in a test cell's metadata (``cell.metadata["lelib"][FACTS_KEY]``)
FACTS_KEY = "integrity"


def submission_variant(plan, assignment, student):
    """The arm ``student`` was given in ``assignment``, or None when its variants are off."""
    if not plan.enabled(assignment):
        return None
    return plan.variant(assignment, student)


def grading_exercise(name, assignment, variant):
    """The exercise checking answer ``name`` on ``variant``'s arm, or None (then the registry's
    exercise — the paper's, the same for everyone — applies)."""
    if variant is None:
        return None
    return exercise_for(name, assignment, variant)


def facts_of(name, value, assignment, variant):
    """The facts of one answer for the integrity report (JSON), or None without a variant."""
    if variant is None:
        return None
    ex = exercise_for(name, assignment, variant)
    if ex is None:
        return None
    return integrity.answer_facts(ex.item, value, variant)


# ---------------------------------------------------------------------------------------
# the integrity report
# ---------------------------------------------------------------------------------------
def _read(path):
    import nbformat
    try:
        return nbformat.read(path, as_version=4)
    except Exception:                       # an unreadable submission is reported, not fatal
        return None


def _gid(cell):
    md = (cell.get("metadata") or {}).get("nbgrader") or {}
    return md.get("grade_id")


def integrity_report(course_dir, assignment, *, students=None):
    """The :class:`~lelib.grading.integrity.IntegrityReport` of ``assignment`` over every
    autograded submission (or ``students``)."""
    rel_dir = os.path.join(course_dir, "release", assignment)
    releases = {os.path.basename(p): _read(p) for p in sorted(glob.glob(os.path.join(rel_dir, "*.ipynb")))}
    if students is None:
        students = sorted(os.path.basename(os.path.dirname(p)) for p in
                          glob.glob(os.path.join(course_dir, "autograded", "*", assignment)))
    flags, facts, sources, templates = [], {}, {}, {}
    for nbname, rel in releases.items():
        if rel is None:
            continue
        answer_ids = {_gid(c) for c in rel.cells
                      if ((c.get("metadata") or {}).get("nbgrader") or {}).get("solution")} - {None}
        templates.update({_gid(c): c.source for c in rel.cells if _gid(c) in answer_ids})
        for s in students:
            sub = _read(os.path.join(course_dir, "submitted", s, assignment, nbname))
            if sub is None:
                if os.path.exists(os.path.join(course_dir, "submitted", s, assignment, nbname)):
                    flags.append(integrity.Flag(s, "metadata", nbname, f"{nbname} could not be read"))
                continue
            flags += integrity.metadata_edits(s, rel, sub)
            mine = sources.setdefault(s, {})
            for c in sub.cells:
                g = _gid(c)
                if g in answer_ids and g not in mine:
                    mine[g] = c.source
            auto = _read(os.path.join(course_dir, "autograded", s, assignment, nbname))
            for c in (auto.cells if auto is not None else []):
                f = ((c.get("metadata") or {}).get("lelib") or {}).get(FACTS_KEY)
                if isinstance(f, dict) and isinstance(f.get("items"), dict):
                    entry = facts.setdefault(s, {"arm": f.get("arm"), "items": {}})
                    entry["items"].update(f["items"])
    flags += integrity.copied_answers(facts)
    flags += integrity.identical_sources(sources, templates)
    flags += integrity.answer_cell_flags(sources)
    return integrity.IntegrityReport(assignment, flags, list(students))


# ---------------------------------------------------------------------------------------
# the release's table
# ---------------------------------------------------------------------------------------
def check_release_table(course_dir, assignment, plan, students):
    """Raise ``ValueError`` (one line, with the fix) when ``assignment`` has variants but its
    release handed out no table, or one whose arms are not the plan's for ``students``."""
    if not plan.enabled(assignment):
        return
    path = os.path.join(course_dir, "release", assignment, TABLE_NAME)
    fix = (f"run 'nbgrader generate_assignment {assignment} --force' (or 'lelib variants "
           f"{assignment} --write') and release again")
    if not os.path.isfile(path):
        raise ValueError(f"{assignment} has variants but release/{assignment}/{TABLE_NAME} is "
                         f"missing: its students saw no arm of their own — {fix}")
    t = VariantTable.read(path)
    bad = []
    for s in students:
        key = table_key(plan.course, assignment, s)
        if key in t.arms and t.lookup(s).arm_id != plan.variant(assignment, s).arm_id:
            bad.append(s)
    if bad:
        raise ValueError(f"release/{assignment}/{TABLE_NAME} gives {', '.join(bad[:5])}"
                         f"{' …' if len(bad) > 5 else ''} another arm than the course secret does "
                         f"(a new secret or plan since the release?) — {fix}")
