"""The instructor's side of per-student variants: the plan in ``nbgrader_config.py``, the course
secret, the class list, the release's table — and ``lelib variants``.

    lelib variants ASSIGNMENT [--course-dir DIR] [--student ID ...] [--write] [--json]
    lelib variants --new-secret [--course-dir DIR]

The plan (section ``LelibVariants`` of the course's ``nbgrader_config.py``)::

    c.LelibVariants.assignments = {"ps1-transforms": True, "ps3-coefficients": True}
    c.LelibVariants.secret_file = "~/.config/lelib/course-secret"    # never in the course dir
    c.LelibVariants.self_study = []         # assignments whose kernels may reveal references

An assignment maps to ``True`` (its own family of arms, :data:`lelib.teach.variants.FAMILIES`),
a family name, or ``False`` (variants off: everyone the paper's arm); unlisted ones are off.
The course id is ``CourseDirectory.course_id``.  ``lelib variants ASSIGNMENT`` lists the
gradebook's students and their arms; ``--write`` writes the release's
``lelib-variants.json`` (:mod:`lelib.teach.variants.released`) into
``release/<assignment>/`` — ``nbgrader generate_assignment`` does that by itself when the
course's configuration lists :class:`~lelib.grading.preprocessors.WriteVariantTable`.
"""
from __future__ import annotations

import json
import os
import secrets
import stat
import sys

from ..teach.variants import CourseVariants, build_table
from ..i18n import gettext as _, ngettext
from .coursedir import load_config_files

__all__ = ["load_plan", "read_secret", "new_secret", "class_list", "write_release_table",
           "register", "DEFAULT_SECRET_FILE"]

#: where ``--new-secret`` puts the secret unless the plan names another file
DEFAULT_SECRET_FILE = "~/.config/lelib/course-secret"


def _section(cfg):
    sec = cfg.get("LelibVariants", {}) if hasattr(cfg, "get") else {}
    return {k: sec[k] for k in ("assignments", "secret_file", "self_study") if k in sec}


def read_secret(path):
    """The course secret in ``path``; the file must exist and be readable by its owner only."""
    path = os.path.expanduser(str(path))
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise FileNotFoundError(_("course secret: {path} does not exist — create it with {command}, or switch "
                                  "the assignment's variants off in nbgrader_config.py").format(
            path=path, command="'lelib variants --new-secret'")) from None
    if st.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise ValueError(_("course secret: {path} can be read by others (mode {mode}); {command}").format(
            path=path, mode=f"{stat.S_IMODE(st.st_mode):o}", command=f"chmod 600 {path}"))
    with open(path, encoding="utf-8") as fh:
        secret = fh.read().strip()
    if len(secret) < 16:
        raise ValueError(_("course secret: {path} holds fewer than 16 characters; make a new one with {command} "
                           "(before any release)").format(path=path, command="'lelib variants --new-secret'"))
    return secret


def new_secret(path):
    """Write a new random secret (64 hex digits) to ``path`` with mode 600; refuses to replace
    an existing one (every released variant depends on it)."""
    path = os.path.expanduser(str(path))
    if os.path.exists(path):
        raise FileExistsError(_("course secret: {path} exists; the class's arms depend on it — delete it by "
                                "hand only before anything was released").format(path=path))
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as fh:
        fh.write(secrets.token_hex(32) + "\n")
    return path


def load_plan(course_dir, *, config=None):
    """The course's :class:`~lelib.teach.variants.CourseVariants` from its configuration; the
    secret is read (and must exist) only when some assignment has variants."""
    cfg = load_config_files([course_dir]) if config is None else config
    sec = _section(cfg)
    course = cfg.get("CourseDirectory", {}).get("course_id") or "lelib"
    assignments = dict(sec.get("assignments") or {})
    on = any(v not in (False, None) for v in assignments.values())
    # without variants no seed is ever drawn: the secret is not needed (nor read)
    secret = read_secret(sec.get("secret_file") or DEFAULT_SECRET_FILE) if on else _NO_SECRET
    return CourseVariants(course, secret, assignments, self_study=tuple(sec.get("self_study") or ()))


_NO_SECRET = "no assignment of this course has variants"


def class_list(course_dir, *, config=None):
    """The gradebook's student ids, sorted (nbgrader's ``db student list``)."""
    from nbgrader.api import Gradebook
    cfg = load_config_files([course_dir]) if config is None else config
    url = cfg.get("CourseDirectory", {}).get("db_url") or \
        f"sqlite:///{os.path.join(os.path.abspath(course_dir), 'gradebook.db')}"
    with Gradebook(url) as gb:
        return sorted(s.id for s in gb.students)


def write_release_table(course_dir, assignment, *, plan=None, students=None):
    """Write ``release/<assignment>/lelib-variants.json`` for ``students`` (default: the
    gradebook's); returns its path."""
    release = os.path.join(course_dir, "release", assignment)
    if not os.path.isdir(release):
        raise FileNotFoundError(_("{release} does not exist — run {command} first").format(
            release=f"release/{assignment}", command=f"'nbgrader generate_assignment {assignment}'"))
    plan = plan or load_plan(course_dir)
    students = class_list(course_dir) if students is None else students
    return build_table(plan, assignment, students).write(release)


# ---------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------
def register(subparsers):
    """Add ``lelib variants`` to the ``lelib`` command line."""
    p = subparsers.add_parser("variants", help=_("the students' arms of an assignment (per-student "
                                                 "variants), the release's table, the course secret"))
    p.add_argument("assignment", nargs="?", help=_("the assignment (e.g. ps3-coefficients)"))
    p.add_argument("--course-dir", default=".", help=_("nbgrader course directory (default: .)"))
    p.add_argument("--student", action="append", default=None, metavar="ID",
                   help=_("only these students (repeatable; default: the gradebook's)"))
    p.add_argument("--write", action="store_true",
                   help=_("write release/ASSIGNMENT/lelib-variants.json for the released notebook"))
    p.add_argument("--json", action="store_true", help=_("one JSON object: student -> arm"))
    p.add_argument("--new-secret", action="store_true", help=_("create the course secret file"))
    p.set_defaults(func=_cmd)


def _cmd(args):
    course_dir = args.course_dir
    if not os.path.isfile(os.path.join(course_dir, "nbgrader_config.py")):
        raise ValueError(_("--course-dir: no nbgrader_config.py in {path}").format(path=os.path.abspath(course_dir)))
    if args.new_secret:
        path = _section(load_config_files([course_dir])).get("secret_file") or DEFAULT_SECRET_FILE
        print(new_secret(path))
        return 0
    if not args.assignment:
        raise ValueError(_("give the ASSIGNMENT (e.g. {command})").format(command="lelib variants ps3-coefficients"))
    plan = load_plan(course_dir)
    a = args.assignment
    students = args.student if args.student is not None else class_list(course_dir)
    if args.write:
        print(write_release_table(course_dir, a, plan=plan, students=students))
        return 0
    rows = plan.table(a, students)
    if args.json:
        print(json.dumps({s: dict(v.to_dict(), arm_id=v.arm_id) for s, v in rows}, indent=1,
                         sort_keys=True))
        return 0
    state = ", ".join([_("variants on") if plan.enabled(a) else _("variants off"),
                       _("family {family}").format(family=plan.family_of(a)) if plan.enabled(a)
                       else _("everyone the paper's arm"),
                       _("assessed") if plan.assessed(a) else _("self-study")])
    print("# " + _("{assignment} ({course}): {state}; {students}").format(
        assignment=a, course=plan.course, state=state,
        students=ngettext("{n} student(s)", "{n} student(s)", len(rows)).format(n=len(rows))))
    width = max([len(s) for s, _ in rows] + [7])
    for s, v in rows:
        print(f"{s:<{width}}  {v.arm_id}  {v.label()}")
    if not rows:
        print(_("(no students in the gradebook: {command})").format(command="nbgrader db student add ID"),
              file=sys.stderr)
    return 0
