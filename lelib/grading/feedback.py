"""Release feedback to every student of an assignment: ``lelib release-feedback ASSIGNMENT``.

    lelib release-feedback ps3-coefficients [--course-dir DIR] [--student ID ...] [--allow-ungraded]

nbgrader's ``release_feedback`` for a whole class releases whatever ``feedback/`` holds — also
the feedback of a submission whose written answers are not graded yet ("Written response
0.0 / 2.0") — and stops with a traceback at the first submission placed in ``submitted/`` by
hand (it has no ``submission_secret.txt``), after releasing some. This command, per student:

* **withholds** the feedback while a manually graded part is open (the formgrader's "needs
  manual grade"), naming the cells, unless ``--allow-ungraded``;
* **regenerates** it (nbgrader's ``generate_feedback``), so it carries the manual grades;
* **releases** it through the exchange (nbgrader's ``release_feedback``) when the student
  submitted through the exchange, and otherwise says where the file is, to hand out;
* skips a submission that is not graded (failed or not autograded yet), saying why;

then prints one line per student and a summary. The exchange is checked first: a missing or
unwritable exchange, or a full disk, is one clear line, before anything is released.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field

from ..i18n import N_, gettext as _
from .coursedir import check_exchange, disk_full_message, find_course_dir, load_course_config
from .export import status_of
from .failures import telling_line

__all__ = ["release_feedback", "FeedbackReport", "register"]


@dataclass
class FeedbackReport:
    """What happened to each student's feedback: ``released``, ``hand-out``, ``withheld``,
    ``skipped`` or ``failed`` (the key), with one line each."""

    assignment: str
    results: dict = field(default_factory=dict)     # student -> (outcome, message)

    def count(self, outcome):
        return sum(o == outcome for o, _ in self.results.values())


def _last_error(res):
    """What nbgrader said of a failed feedback step: the telling line of its log and error."""
    return telling_line((res.get("log", "") or "") + "\n" + (res.get("error", "") or ""))


#: the outcomes' words in the listing (the report keeps the keys)
_OUTCOMES = {"released": N_("released"), "hand-out": N_("hand-out"), "withheld": N_("withheld"),
             "skipped": N_("skipped"), "failed": N_("failed")}


def release_feedback(assignment, course_dir=None, *, students=None, allow_ungraded=False, out=None):
    """Generate and release the feedback of ``assignment``; see the module docstring.

    Returns
    -------
    FeedbackReport
    """
    import logging

    from nbgrader.api import Gradebook, MissingEntry
    from nbgrader.apps import NbGraderAPI
    from nbgrader.coursedir import CourseDirectory
    from nbgrader.exchange.default.exchange import Exchange

    out = out or sys.stdout
    course_dir = find_course_dir(course_dir)
    cfg = load_course_config(course_dir)
    cfg.CourseDirectory.root = course_dir
    exchange = cfg.Exchange.root if "root" in cfg.get("Exchange", {}) else Exchange.root.default_value
    check_exchange(exchange)
    cd = CourseDirectory(config=cfg)
    if not cd.course_id:
        raise ValueError(_("course id: {config} sets no c.CourseDirectory.course_id; nbgrader needs it to "
                           "release feedback").format(config=f"{course_dir}/nbgrader_config.py"))
    api = NbGraderAPI(coursedir=cd, config=cfg)
    api.log.setLevel(logging.ERROR)
    report = FeedbackReport(assignment)
    with Gradebook(cd.db_url) as gb:
        try:
            gb.find_assignment(assignment)
        except MissingEntry:
            raise ValueError(_("assignment {assignment} is not in the gradebook of {course}").format(
                assignment=repr(assignment), course=course_dir)) from None
        roster = sorted(s.id for s in gb.students)
        if students:
            unknown = sorted(set(students) - set(roster))
            if unknown:
                raise ValueError(_("--student: {students} not in the gradebook").format(students=", ".join(unknown)))
            roster = [s for s in roster if s in set(students)]
        plan = {}
        for s in roster:
            try:
                sub = gb.find_submission(assignment, s)
            except MissingEntry:
                sub = None
            status = status_of(course_dir, assignment, s, sub is not None)
            if status != "graded":
                if status != "missing":
                    why = (_("the last grading failed; run {command} again") if status == "failed"
                           else _("not graded; run {command} first"))
                    plan[s] = ("skipped", why.format(command=f"lelib grade {assignment}"))
                continue
            open_cells = sorted(g.name for nb in sub.notebooks for g in nb.grades if g.needs_manual_grade)
            if open_cells and not allow_ungraded:
                plan[s] = ("withheld", _("manual grading open ({cells}): grade it in the formgrader first "
                                         "(or --allow-ungraded)").format(cells=", ".join(open_cells)))
            else:
                plan[s] = ("release", "")
    for s, (what, why) in plan.items():
        if what != "release":
            report.results[s] = (what, why)
            continue
        try:
            res = api.generate_feedback(assignment, s, force=True)
            if not res.get("success"):
                report.results[s] = ("failed", _("generating the feedback failed: {error}").format(
                    error=_last_error(res)))
                continue
            fb_dir = os.path.join(course_dir, cd.feedback_directory, s, assignment)
            if not os.path.exists(os.path.join(fb_dir, "submission_secret.txt")):
                report.results[s] = ("hand-out", _("submitted outside the exchange: hand out {files} yourself "
                                                   "(e.g. through the LMS)").format(files=f"{fb_dir}/*.html"))
                continue
            res = api.release_feedback(assignment, s)
            if res.get("success"):
                report.results[s] = ("released", "")
            else:
                report.results[s] = ("failed", _("releasing failed: {error}").format(error=_last_error(res)))
        except OSError as e:
            msg = disk_full_message(e, _("feedback for {student}").format(student=s))
            if msg is None:
                raise
            raise OSError(msg) from None
    width = max(9, *(len(_(w)) for w in _OUTCOMES.values()))
    for s, (what, why) in report.results.items():
        print(f"{s:<16} {_(_OUTCOMES[what]):<{width}} {why}".rstrip(), file=out, flush=True)
    print(_("lelib release-feedback {assignment}: {released} released, {hand_out} to hand out, {withheld} "
            "withheld, {skipped} not graded, {failed} failed").format(
        assignment=assignment, released=report.count("released"), hand_out=report.count("hand-out"),
        withheld=report.count("withheld"), skipped=report.count("skipped"), failed=report.count("failed")),
        file=out, flush=True)
    return report


def register(subparsers):
    """Add ``lelib release-feedback`` to the ``lelib`` command line."""
    p = subparsers.add_parser("release-feedback", help=_("generate and release nbgrader feedback, once the "
                                                        "manual grading is done"))
    p.add_argument("assignment", help=_("assignment id, e.g. ps3-coefficients"))
    p.add_argument("--course-dir", default=None, help=_("nbgrader course directory (default: found as for lelib grade)"))
    p.add_argument("--student", action="append", default=None, help=_("only this student (repeatable)"))
    p.add_argument("--allow-ungraded", action="store_true",
                   help=_("release even while a manually graded part is open (it shows 0 points)"))
    p.set_defaults(func=_cmd)


def _cmd(args):
    report = release_feedback(args.assignment, args.course_dir, students=args.student,
                              allow_ungraded=args.allow_ungraded)
    return 1 if report.count("failed") else 0
