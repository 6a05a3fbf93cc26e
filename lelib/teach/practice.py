"""Practice without end: a new arm whenever you want one, its coefficients asked one by one.

>>> p = practice("paper", difficulty=1, seed=3, log=None)
>>> p.variant == practice("paper", difficulty=1, seed=3, log=None).variant   # same seed, same arm
True
>>> p.current
'm111'

``practice(family, difficulty, seed)`` draws an arm of the family
(:data:`lelib.teach.variants.FAMILIES`: ``'paper'`` R–P–R, ``'rrp'``, ``'rrr'``, ``'scara'``,
``'three-dof'``, ``'any'``) at difficulty 1–3 (:data:`~lelib.teach.variants.DIFFICULTIES`),
shows its problem (text and figure), and asks for its non-zero per-link coefficients in the
paper's order — ``m_kij`` (eq. (2)), then ``s_kij`` (3), ``k_kih`` (4) and ``Q_G,i`` as the
difficulty asks.  Each answer is checked against the arm's own reference (computed by lelib)
with the course's checker and its diagnostic feedback; ``reveal=True`` shows the reference
(this is self-study).  Every attempt is appended to a progress log (JSON lines, by default
``practice.jsonl`` next to the course's progress record, :func:`lelib.teach.progress.data_dir`;
``LELIB_PRACTICE_LOG`` names another file; ``log=None`` keeps it in memory).  Without a seed a fresh one is drawn, and shown, so that the arm can be had again.
"""
from __future__ import annotations

import json
import os
import secrets
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..i18n import gettext as _, ngettext
from .variants import DIFFICULTIES, draw, family as _family_of

__all__ = ["practice", "Practice", "ProgressLog", "PracticeSummary", "DEFAULT_LOG"]

#: the log's file name in the course's data directory (:func:`lelib.teach.progress.data_dir`)
DEFAULT_LOG = "practice.jsonl"


@dataclass
class PracticeSummary:
    """What the log says: attempts and right answers, items and arms done, per kind of
    coefficient (``'m'``, ``'s'``, ``'k'``, ``'Q'``) ``(right, attempts)``."""

    attempts: int = 0
    right: int = 0
    items_done: int = 0
    arms: int = 0
    arms_completed: int = 0
    by_kind: dict = field(default_factory=dict)

    def __str__(self):
        """One line in the reader's language, each count with its plural form (Russian has three)."""
        kinds = ", ".join(f"{k}: {r}/{a}" for k, (r, a) in sorted(self.by_kind.items()))
        parts = [ngettext("{right} of {attempts} answers right", "{right} of {attempts} answers right",
                          self.right).format(right=self.right, attempts=self.attempts),
                 ngettext("{count} item done", "{count} items done",
                          self.items_done).format(count=self.items_done),
                 ngettext("{done} of {arms} arms completed", "{done} of {arms} arms completed",
                          self.arms_completed).format(done=self.arms_completed, arms=self.arms)]
        return ", ".join(parts) + (f" ({kinds})" if kinds else "")


class ProgressLog:
    """Attempts as JSON lines in ``path`` (None: in memory only)."""

    def __init__(self, path=None):
        self.path = None if path is None else Path(os.path.expanduser(str(path)))
        self._memory = []

    @classmethod
    def default(cls):
        from .progress import data_dir
        return cls(os.environ.get("LELIB_PRACTICE_LOG") or data_dir() / DEFAULT_LOG)

    def record(self, **entry):
        entry = {"time": time.strftime("%Y-%m-%dT%H:%M:%S"), **entry}
        self._memory.append(entry)
        if self.path is not None:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                with open(self.path, "a", encoding="utf-8") as f:
                    f.write(json.dumps(entry, sort_keys=True) + "\n")
            except OSError as e:
                # a read-only home must not stop the drill: keep the attempts in memory
                self._memory_only(e)
        return entry

    def _memory_only(self, error):
        print(_("(progress is kept in memory only: cannot write {path}: {error})").format(
            path=self.path, error=error.strerror))
        self.path = None

    def entries(self):
        """Every logged attempt (the file's, or this session's when in memory)."""
        if self.path is None or not self.path.exists():
            return list(self._memory)
        out = []
        with open(self.path, encoding="utf-8") as f:
            for line in f:
                line = line.strip()
                if line:
                    try:
                        out.append(json.loads(line))
                    except json.JSONDecodeError:
                        continue            # a torn line (two kernels writing): skip it
        return out

    def summary(self) -> PracticeSummary:
        s = PracticeSummary()
        arms, done_items = {}, set()
        for e in self.entries():
            arm = (e.get("family"), e.get("difficulty"), e.get("seed"))
            info = arms.setdefault(arm, {"items": set(e.get("items") or ()), "done": set()})
            if e.get("items"):
                info["items"] = set(e["items"])
            if e.get("event") != "answer":
                continue
            s.attempts += 1
            kind = str(e.get("item", "?"))[0]
            r, a = s.by_kind.get(kind, (0, 0))
            ok = bool(e.get("ok"))
            s.by_kind[kind] = (r + ok, a + 1)
            if ok:
                s.right += 1
                info["done"].add(e.get("item"))
                done_items.add(arm + (e.get("item"),))
        s.items_done = len(done_items)
        s.arms = len(arms)
        s.arms_completed = sum(1 for v in arms.values() if v["items"] and v["items"] <= v["done"])
        return s


class Practice:
    """One drill: an arm (:attr:`variant`) and its items, asked one by one."""

    def __init__(self, family="paper", difficulty=1, seed=None, *, log="default", items=None):
        fam = _family_of(family, difficulty)
        self.family, self.difficulty = fam.name, fam.difficulty
        self.seed = secrets.randbits(64) if seed is None else seed
        self.variant = draw(self.seed, fam)
        self.items = tuple(items) if items is not None else self.variant.items()
        for name in self.items:
            self.variant.reference(name)          # an unknown item is refused now, not later
        self.log = ProgressLog.default() if log == "default" else (
            log if isinstance(log, ProgressLog) else ProgressLog(log))
        self.done = []
        self._position = 0
        self._fam = fam
        self._record("start", items=list(self.items))

    # -- the session --------------------------------------------------------------------
    @property
    def current(self):
        """The item asked now (``'m311'``), or None when every item is done."""
        return self.items[self._position] if self._position < len(self.items) else None

    @property
    def finished(self) -> bool:
        return self.current is None

    @property
    def question(self) -> str:
        """The question of the current item, in words."""
        from .variants import describe_item
        if self.finished:
            return ngettext("The {count} item of arm {arm} is done. p = p.new() draws another arm.",
                            "All {count} items of arm {arm} are done. p = p.new() draws another arm.",
                            len(self.items)).format(count=len(self.items), arm=self.variant.arm_id)
        return _("Item {position} of {count}: {name} — {what}").format(
            position=self._position + 1, count=len(self.items), name=f"`{self.current}`",
            what=describe_item(self.variant, self.current))

    def answer(self, expr, *, reveal=False):
        """Check ``expr`` as the answer to the current item; when right, the next item is asked.
        Returns the :class:`~lelib.teach.checker.CheckResult`."""
        if self.finished:
            raise ValueError(_("answer: every item of this arm is done; p.new() draws another arm"))
        name = self.current
        res = self.variant.check(name, expr, reveal=reveal)
        self._record("answer", item=name, ok=bool(res.ok), kind=res.details.get("kind"))
        if res.ok:
            self.done.append(name)
            self._position += 1
        return res

    def check(self, name, expr, *, reveal=False):
        """Check an answer to any item of this arm (does not move the drill on)."""
        res = self.variant.check(name, expr, reveal=reveal)
        self._record("answer", item=name, ok=bool(res.ok), kind=res.details.get("kind"))
        return res

    def skip(self):
        """Leave the current item for later (it is asked again at the end)."""
        if self.finished:
            return self.question
        name = self.current
        self.items = self.items[:self._position] + self.items[self._position + 1:] + (name,)
        self._record("skip", item=name)
        return self.question

    def reveal(self):
        """The reference of the current item (self-study: you may look)."""
        if self.finished:
            raise ValueError(_("reveal: every item of this arm is done"))
        self._record("reveal", item=self.current)
        return self.variant.reference(self.current)

    def new(self, seed=None) -> "Practice":
        """Another arm of the same family and difficulty (a fresh seed unless given)."""
        return Practice(self._fam, self.difficulty, seed, log=self.log)

    def progress(self) -> PracticeSummary:
        """The summary of the progress log."""
        return self.log.summary()

    # -- display ------------------------------------------------------------------------
    def text(self) -> str:
        """The problem (Markdown) with the seed to get the same arm again."""
        title = _("Practice arm — {title}").format(title=_(self.variant.spec.title))
        again = f"`lelib.practice({self.family!r}, {self.difficulty}, seed={self.seed})`"
        return (self.variant.text(self.items, title=title) + "\n*"
                + _("Seed {seed} (family {family}, difficulty {difficulty}): {call} gives this arm "
                    "again.").format(seed=self.seed, family=f"`{self.family}`",
                                     difficulty=self.difficulty, call=again) + "*\n")

    def figure(self, **kw):
        return self.variant.figure(**kw)

    def show(self):
        """Display the problem text and the figure (in a notebook)."""
        from IPython.display import Markdown, display
        import matplotlib.pyplot as plt
        display(Markdown(self.text()))
        fig = self.figure()
        display(fig)
        plt.close(fig)
        display(Markdown(self.question))

    def _repr_markdown_(self):
        return self.text() + "\n" + self.question

    def _done(self):
        return _("{done}/{count} done").format(done=len(self.done), count=len(self.items))

    def __repr__(self):
        return (f"Practice({self.family!r}, difficulty={self.difficulty}, seed={self.seed}: "
                f"{self.variant.label()}; {self._done()})")

    def __str__(self):
        """One line in the reader's language: the family, difficulty, seed, arm and what is done."""
        return _("drill '{family}', difficulty {difficulty}, seed {seed}: {arm}; {done}").format(
            family=self.family, difficulty=self.difficulty, seed=self.seed, arm=self.variant.label(),
            done=self._done())

    def _record(self, event, **kw):
        if self.log is None:
            return
        self.log.record(event=event, family=self.family, difficulty=self.difficulty,
                        seed=str(self.seed), arm=self.variant.arm_id, **kw)


def practice(family="paper", difficulty=1, seed=None, *, log="default", items=None) -> Practice:
    """A new practice arm: see the module.  ``difficulty`` 1 (inertia coefficients, point
    masses and rods), 2 (all bodies, with gravity) or 3 (every coefficient);
    ``log`` a path, a :class:`ProgressLog`, None (memory) or ``'default'``."""
    if difficulty not in DIFFICULTIES:
        raise ValueError(f"difficulty: expected one of {sorted(DIFFICULTIES)}, got {difficulty!r}")
    return Practice(family, difficulty, seed, log=ProgressLog(None) if log is None else log,
                    items=items)
