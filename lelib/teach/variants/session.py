"""The student's kernel: which arm each assignment shows and self-checks against, and whether
the assignment is assessed.

The released notebook's locked setup cell calls :func:`my_arm`: it finds the student's arm in
the release's table (:mod:`~lelib.teach.variants.released`), shows it (problem text and figure)
and registers it for the assignment, so that the notebook's self-checks
(``assert_answer("m311", m311)``, through :func:`lelib.teach.exercises.get`) check against the
student's own arm.  An **assessed** assignment (the default of the nbgrader course) gives
nothing away in the kernel: ``check(..., reveal=True)`` does not show the reference of its
graded items and the registry does not return it — the student is told why.

The grader does not use this state: it builds the exercise of each submission's arm itself
(:func:`exercise_for` with an explicit variant).
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from ...i18n import gettext as _, without_edition
from .released import TABLE_NAME, VariantNotFound, VariantTable, find_table, student_id
from .variant import Variant

__all__ = ["ITEM_ALIASES", "VariantExercise", "GatedExercise", "AssessedError", "Session",
           "use", "active", "exercise_for", "gate", "my_arm", "StudentArm", "clear"]

#: an assignment's item names that are another name of a variant's item
ITEM_ALIASES = {
    "ps2-pseudo-inertia": {"H_tube": "H1", "H_bar": "H2", "H_point": "H3", "Izz_tube": "Izz1"},
}


class AssessedError(PermissionError):
    """A reference of an assessed assignment's graded item was asked for in a student's kernel."""


def _assessed_text(assignment):
    return _("{assignment} is assessed: the reference of its graded items is not shown in your "
             "kernel (the grader checks your answers against your own arm)").format(
                 assignment=assignment)


@dataclass(frozen=True)
class Session:
    """One assignment's state in this kernel."""

    assignment: str
    variant: Variant | None        # None: the arm could not be found (see ``note``)
    assessed: bool = True
    student: str | None = None
    note: str = ""


_ACTIVE: dict = {}


def use(assignment, variant, *, assessed=True, student=None, note="") -> Session:
    """Register ``variant`` (None: unknown arm) as ``assignment``'s arm in this kernel."""
    s = Session(assignment, variant, bool(assessed), student, note)
    _ACTIVE[assignment] = s
    return s


def active(assignment) -> Session | None:
    return _ACTIVE.get(assignment)


def clear():
    """Forget every registered arm (tests; a kernel restart does the same)."""
    _ACTIVE.clear()


def _item(assignment, name):
    return ITEM_ALIASES.get(assignment, {}).get(name, name)


def _is_item(variant, item):
    try:
        variant.reference(item)
    except (ValueError, TypeError):
        return False
    return True


@dataclass(frozen=True)
class VariantExercise:
    """An assignment's item on one arm: the interface of :class:`lelib.teach.exercises.Exercise`
    (``name``, ``kind``, ``assignment``, ``reference``, ``check``), checked by
    :meth:`Variant.check` (the course's checker, with the arm's symbols)."""

    name: str
    assignment: str
    variant: Variant
    item: str
    hints = ()          # the course's hints are written for the paper's arm, not for this one
    assessed: bool = False
    kind: str = "expression"

    @property
    def description(self):
        from .variant import describe_item
        return describe_item(self.variant, self.item)

    @property
    def reference(self):
        if self.assessed:
            raise AssessedError(_assessed_text(self.assignment))
        return self.variant.reference(self.item)

    def check(self, answer, *, reveal=False, **_ignored):
        res = self.variant.check(self.item, answer, reveal=reveal and not self.assessed)
        if res.name != self.name:
            res.message = res.message.replace(self.item, self.name, 1)
            res.name = self.name
        if reveal and self.assessed:
            res.message += _(" (reveal=True is off: {why}.)").format(why=_assessed_text(self.assignment))
            res.details["reveal"] = "assessed"
        return res


class GatedExercise:
    """An exercise of an assessed assignment that is not an arm's item (a number along the
    paper's motion, a choice …): checked as usual, but never revealed."""

    def __init__(self, exercise):
        self._ex = exercise

    def __getattr__(self, name):
        return getattr(self._ex, name)

    @property
    def reference(self):
        raise AssessedError(_assessed_text(self._ex.assignment))

    def check(self, answer, *, reveal=False, **kw):
        res = self._ex.check(answer, reveal=False, **kw)
        if reveal:
            res.message += _(" (reveal=True is off: {why}.)").format(
                why=_assessed_text(self._ex.assignment))
            res.details["reveal"] = "assessed"
        return res


def exercise_for(name, assignment, variant, *, assessed=False):
    """The exercise ``name`` of ``assignment`` on ``variant``'s arm, or None when ``name`` is not
    an item of the arm (then the registry's exercise applies)."""
    item = _item(assignment, name)
    if variant is None or not _is_item(variant, item):
        return None
    return VariantExercise(name, assignment, variant, item, assessed)


class _UnknownArm:
    """The item of an assignment whose arm this kernel could not find: every check says so."""

    kind = "expression"
    hints = ()

    def __init__(self, name, session):
        self.name, self.assignment, self._s = name, session.assignment, session

    @property
    def reference(self):
        raise VariantNotFound(self._s.note)

    def check(self, answer, *, reveal=False, **_ignored):
        from ..checker.result import CheckResult
        return CheckResult(False, _("{name}: not checked — {why}").format(name=self.name,
                                                                          why=self._s.note),
                           {"kind": "no_arm"}, self.name)


def gate(exercise):
    """The registry's ``exercise`` as this kernel must use it: on the registered arm of its
    assignment, and gated when the assignment is assessed.  (Called by
    :func:`lelib.teach.exercises.get`.)"""
    s = _ACTIVE.get(getattr(exercise, "assignment", ""))
    if s is None:
        return exercise
    if s.variant is None:
        return _UnknownArm(exercise.name, s) if exercise.kind == "expression" else exercise
    v = exercise_for(exercise.name, s.assignment, s.variant, assessed=s.assessed)
    if v is not None:
        return v
    return GatedExercise(exercise) if s.assessed else exercise


# ---------------------------------------------------------------------------------------
# the setup cell
# ---------------------------------------------------------------------------------------
class StudentArm:
    """What :func:`my_arm` returns: the student's arm, shown in the notebook (text and figure)."""

    def __init__(self, session, shown_note=""):
        self.session = session
        self.note = shown_note

    @property
    def variant(self):
        return self.session.variant

    def text(self):
        if self.variant is None:
            return _("**Your arm could not be found.** {why}").format(why=self.session.note) + "\n"
        head = f"*{self.note}*\n\n" if self.note else ""
        return head + self.variant.text(items=())

    def figure(self, **kw):
        return None if self.variant is None else self.variant.figure(**kw)

    def _repr_markdown_(self):
        return self.text()

    def show(self, figure=True):
        """Display the text and (unless ``figure`` is False) the figure."""
        from IPython.display import Markdown, display
        display(Markdown(self.text()))
        fig = self.figure() if figure else None
        if fig is not None:
            import matplotlib.pyplot as plt
            display(fig)
            plt.close(fig)

    def __repr__(self):
        return f"StudentArm({self.session.assignment!r}, {self.variant!r})"


def my_arm(assignment, *, table=None, student=None, variant=None, show=True) -> StudentArm:
    """Find, register and show the arm of the student running this kernel in ``assignment``.

    The arm comes from ``lelib-variants.json`` next to the notebook (written by the release).
    Without that file — the instructor's source, the self-study worked solutions — it is the
    paper's arm, and the assignment is not assessed.  An arm that cannot be found (a student
    enrolled after the release) is said in one line, and the self-checks say it again, instead
    of checking against another arm.  ``variant`` (a :class:`Variant` or its
    :meth:`~Variant.to_dict`) gives the arm explicitly — a student's worked solution does.
    """
    if os.environ.get("LELIB_GRADING") == "1":
        # in a grading kernel the verdicts are computed outside: an unreadable (edited) table
        # must not stop the notebook; the feedback shows the arm's text (no figure: cheaper)
        try:
            arm = _my_arm(assignment, table, student, variant)
        except Exception as e:                      # noqa: BLE001 - reported, never fatal here
            print(_("(your arm could not be shown: {error})").format(error=e))
            return StudentArm(use(assignment, None, note=str(e)))
        if show:
            arm.show(figure=False)
        return arm
    arm = _my_arm(assignment, table, student, variant)
    if show:
        try:
            get_ipython  # noqa: F821 - defined in IPython
        except NameError:
            return arm
        arm.show()
    return arm


def _my_arm(assignment, table, student, variant):
    path = table if table is not None else find_table()
    who = student
    if variant is not None:
        v = variant if isinstance(variant, Variant) else Variant.from_dict(variant)
        s = use(assignment, v, assessed=False, student=student)
        arm = StudentArm(s, _("The worked solution of {student}'s arm.").format(student=student)
                         if student else "")
    elif path is None:
        s = use(assignment, Variant.paper(), assessed=False)
        arm = StudentArm(s, _("No {table} here: this is the paper's arm (the instructor's source "
                              "or the worked solution).").format(table=TABLE_NAME))
    else:
        t = VariantTable.read(path)
        if without_edition(t.assignment) != without_edition(assignment):
            raise ValueError(f"my_arm: {path} is the table of {t.assignment!r}, not {assignment!r}")
        who = student or student_id()
        try:
            if not t.enabled:
                v = Variant.paper()
            elif not who:
                raise VariantNotFound("variant: cannot tell who you are (no JUPYTERHUB_USER, no "
                                      "user name); set LELIB_STUDENT to your student id")
            else:
                v = t.lookup(who)
            s = use(assignment, v, assessed=t.assessed, student=who)
            arm = StudentArm(s, "" if t.enabled else _("Variants are off for this assignment: "
                                                       "everyone has the paper's arm."))
        except VariantNotFound as e:
            s = use(assignment, None, assessed=t.assessed, student=who, note=str(e))
            arm = StudentArm(s)
    return arm
