"""The variants of a release: one table shipped with the released notebook, so that each
student's kernel finds *its* arm without the course secret.

Why a table and not the secret: a student's kernel must know its arm (to show it and to
self-check against it), but the course secret must never reach a student.  So the release step
(:func:`build_table`, ``lelib variants ASSIGNMENT --write``) computes every enrolled student's
variant with the secret and writes only their *arms* — structure, bodies, values; no seed, no
reference, no secret — into ``lelib-variants.json`` next to the released notebook, each under
``SHA-256(canonical encoding of (course, assignment, student))`` rather than the student's id, so
that the file does not list the class.  The kernel hashes its own student id the same way
(:func:`student_id`, :func:`my_variant`).

What the table does and does not protect (the instructor guide says the same): a student cannot
*predict* a variant of an assignment not yet released, nor choose one — those need the secret.
A student who guesses a classmate's id can look up that classmate's arm: it holds no answer
(anyone can compute an arm's answers with lelib), and copying a classmate's *answers* is what
the variants expose.  The grader never reads this table: it recomputes every submission's
variant from the secret, so an edited table changes only its owner's self-checks.
"""
from __future__ import annotations

import getpass
import hashlib
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from ...i18n import without_edition
from .draw import canonical_encoding
from .variant import Variant

__all__ = ["TABLE_NAME", "VariantTable", "VariantNotFound", "table_key", "build_table",
           "student_id", "find_table", "my_variant"]

#: the table's file name, in the released assignment's directory
TABLE_NAME = "lelib-variants.json"
TABLE_SCHEMA = 1

_SUBMISSION_DIR = re.compile(r"(?:^|/)(?:submitted|autograded|feedback)/([^/]+)/([^/]+)(?:/|$)")


class VariantNotFound(LookupError):
    """The student's arm is not in the table (enrolled after the release, or a wrong id)."""


def table_key(course, assignment, student) -> str:
    """``SHA-256(canonical_encoding(course, assignment, student))`` in hex (no secret); the
    assignment without its edition's suffix (both editions: one arm per student)."""
    return hashlib.sha256(canonical_encoding(course, without_edition(assignment), student)).hexdigest()


@dataclass(frozen=True)
class VariantTable:
    """The arms of one assignment's students (``enabled`` False: everyone the paper's arm)."""

    course: str
    assignment: str
    enabled: bool
    family: str | None = None
    arms: dict = field(default_factory=dict)           # key -> Variant.to_dict() without seed
    assessed: bool = True                              # the kernel gives no reference away

    def lookup(self, student) -> Variant:
        """The arm of ``student``; :class:`VariantNotFound` when the table has none."""
        if not self.enabled:
            return Variant.paper()
        key = table_key(self.course, self.assignment, student)
        if key not in self.arms:
            raise VariantNotFound(
                f"variant: no arm for student {student!r} in this release of {self.assignment!r} "
                f"(course {self.course!r}) — enrolled after the release, or another student id? "
                "Ask your instructor to re-release the assignment; the grader uses your true arm "
                "either way.")
        return Variant.from_dict(self.arms[key])

    def to_json(self) -> str:
        return json.dumps({"schema": TABLE_SCHEMA, "course": self.course,
                           "assignment": self.assignment, "variants": self.enabled,
                           "family": self.family, "assessed": self.assessed, "arms": self.arms},
                          sort_keys=True, indent=1)

    def write(self, directory) -> Path:
        """Write ``lelib-variants.json`` into ``directory``; returns the path."""
        path = Path(directory) / TABLE_NAME
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(self.to_json() + "\n", encoding="utf-8")
        os.replace(tmp, path)
        return path

    @classmethod
    def read(cls, path) -> "VariantTable":
        try:
            d = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise ValueError(f"{path}: not a readable variants table ({e})") from None
        if not isinstance(d, dict) or d.get("schema") != TABLE_SCHEMA:
            raise ValueError(f"{path}: not a variants table of schema {TABLE_SCHEMA}")
        for k in ("course", "assignment", "variants", "arms"):
            if k not in d:
                raise ValueError(f"{path}: the field {k!r} is missing")
        if not isinstance(d["arms"], dict):
            raise ValueError(f"{path}: 'arms' must be an object")
        return cls(d["course"], d["assignment"], bool(d["variants"]), d.get("family"), d["arms"],
                   bool(d.get("assessed", True)))


def build_table(plan, assignment, students) -> VariantTable:
    """The table of ``assignment`` for ``students`` under the instructor's
    :class:`~lelib.teach.variants.CourseVariants` ``plan``; the table of either edition names
    the assignment without the edition's suffix (the notebooks of both call
    ``my_arm('<assignment>')``)."""
    assignment = without_edition(assignment)
    arms = {}
    enabled = plan.enabled(assignment)
    if enabled:
        for s in students:
            d = plan.variant(assignment, s).to_dict()
            d.pop("seed", None)                 # the seed is the secret's output: keep it home
            arms[table_key(plan.course, assignment, s)] = d
    return VariantTable(plan.course, assignment, enabled, plan.family_of(assignment), arms,
                        plan.assessed(assignment))


def student_id(environ=None, cwd=None):
    """Who is running this kernel, as nbgrader names students, or None.

    In order: ``LELIB_STUDENT`` (set by the grader for the kernels it starts, or by hand); the
    working directory when it is a submission's (``submitted/<student>/<assignment>/``,
    ``autograded/…``); ``JUPYTERHUB_USER`` (a hub's user); nbgrader's own username (the
    account's name — ``JUPYTERHUB_USER`` for the hub's shared ``jovyan`` account), which is the
    student id ``nbgrader submit`` records.
    """
    env = os.environ if environ is None else environ
    if env.get("LELIB_STUDENT", "").strip():
        return env["LELIB_STUDENT"].strip()
    m = _SUBMISSION_DIR.search(str(Path(cwd or os.getcwd()).resolve()).replace(os.sep, "/"))
    if m:
        return m.group(1)
    if env.get("JUPYTERHUB_USER", "").strip():
        return env["JUPYTERHUB_USER"].strip()
    try:
        name = getpass.getuser()
    except Exception:          # no user database entry (a container without /etc/passwd)
        return None
    return name if name and name != "jovyan" else None


def find_table(start=None) -> Path | None:
    """``lelib-variants.json`` in ``start`` (default the working directory) or a parent."""
    here = Path(start or os.getcwd()).resolve()
    for d in (here, *here.parents):
        p = d / TABLE_NAME
        if p.is_file():
            return p
    return None


def my_variant(assignment, *, table=None, student=None) -> Variant:
    """The arm of the student running this kernel in ``assignment``: looked up in the released
    table (:func:`find_table`), for :func:`student_id` unless ``student`` is given."""
    path = Path(table) if table is not None else find_table()
    if path is None:
        raise VariantNotFound(f"variant: {TABLE_NAME} is not next to this notebook — open the "
                              f"notebook in the folder nbgrader fetched for {assignment!r}")
    t = VariantTable.read(path)
    if without_edition(t.assignment) != without_edition(assignment):
        raise ValueError(f"variant: {path} is the table of {t.assignment!r}, not {assignment!r}")
    if not t.enabled:
        return Variant.paper()
    who = student or student_id()
    if not who:
        raise VariantNotFound("variant: cannot tell who you are (no JUPYTERHUB_USER, no user "
                              "name); set LELIB_STUDENT to your student id")
    return t.lookup(who)
