"""Your progress through the course: which exercises are done, tried or still open, and the
hints you have been given — from a small record the self-checks keep on your own machine.

``lelib.progress()`` shows the whole course, ``lelib.progress('05')`` one notebook (a table:
done / tried / open, attempts, hints seen, what each exercise asks — in the reader's language);
``lelib.progress.reset('ex3.1')`` forgets one exercise (``reset(notebook='03')`` a notebook's,
``reset(everything=True)`` all);
``lelib.progress.path`` is where the record lives.  Hints come in steps:
``check(name, answer, hint=True)`` adds the next hint of that exercise to the feedback.

The record is one JSON file, ``progress.json``, in ``$LELIB_DATA_DIR`` if that is set, else in
the user's data directory (``platformdirs.user_data_dir('lelib')``: ``$XDG_DATA_HOME/lelib``,
by default ``~/.local/share/lelib`` on Linux).  Nothing leaves the machine.  It is written
atomically (a temporary file renamed over the old one, under a lock); a record that cannot be
read is set aside as ``progress.json.unreadable-<time>``, said so once, and a new one is started
— a broken record never stops a notebook.

Only self-checks made in a notebook (an IPython kernel) are recorded: a script, a test or the
grader's own checks leave no trace, and inside a graded nbgrader run (``LELIB_GRADING=1``)
nothing is recorded at all.  Hints still come in steps there, remembered for the session.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import html
import json
import os
import sys
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from ..i18n import N_, gettext as _

__all__ = ["progress", "Progress", "Report", "Status", "after_check", "data_dir", "record_path",
           "VERSION"]

VERSION = 1
_FILE = "progress.json"
STATUSES = ("done", "tried", "open")
#: the statuses as the view says them (translated where they are shown)
_STATUS_WORDS = {"done": N_("done"), "tried": N_("tried"), "open": N_("open")}


# =======================================================================================
# where, and whether
# =======================================================================================
def data_dir() -> Path:
    """The directory of the record: ``$LELIB_DATA_DIR``, else the user's data directory."""
    env = os.environ.get("LELIB_DATA_DIR")
    if env:
        return Path(env).expanduser()
    import platformdirs
    return Path(platformdirs.user_data_dir("lelib", appauthor=False))


def record_path() -> Path:
    """The record file, ``data_dir() / 'progress.json'``."""
    return data_dir() / _FILE


def _recording() -> bool:
    """Self-checks are recorded in a notebook's kernel, never in a graded run."""
    if os.environ.get("LELIB_GRADING") == "1":
        return False
    ipython = sys.modules.get("IPython")
    return ipython is not None and ipython.get_ipython() is not None


def _now():
    return _dt.datetime.now().astimezone().isoformat(timespec="seconds")


# =======================================================================================
# the record
# =======================================================================================
@contextlib.contextmanager
def _locked(path: Path):
    """An exclusive lock beside ``path`` while a read-modify-write runs (POSIX; elsewhere the
    atomic rename alone keeps the file whole)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:                       # Windows
        yield
        return
    with open(path.with_name(path.name + ".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


_reported = set()


def _read(path: Path) -> dict:
    """The record's exercises (``name -> entry``); an unreadable record is set aside and
    reported once, and an empty one returned."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return {}
    except OSError as e:
        _report(path, f"it cannot be read ({e.strerror or e})")
        return {}
    try:
        data = json.loads(text)
        entries = data["exercises"]
        if not isinstance(entries, dict) or not all(isinstance(v, dict) for v in entries.values()):
            raise ValueError("'exercises' is not a table of exercises")
        return entries
    except (ValueError, KeyError, TypeError) as e:
        kept = path.with_name(f"{path.name}.unreadable-{_dt.datetime.now():%Y%m%d-%H%M%S}")
        try:
            os.replace(path, kept)
            where = f"it was kept as {kept.name} and a new record started"
        except OSError:
            where = "a new record is started"
        _report(path, f"it is not a valid record ({type(e).__name__}: {e}); {where}")
        return {}


def _report(path, why):
    key = (str(path), why.split(";")[0])
    if key not in _reported:
        _reported.add(key)
        warnings.warn(f"lelib progress record {path}: {why}.", RuntimeWarning, stacklevel=3)


def _write(path: Path, entries: dict):
    data = {"version": VERSION, "exercises": entries}
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1, sort_keys=True, ensure_ascii=False)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _update(change):
    """Apply ``change(entries)`` to the record under its lock; False when it could not be
    written (reported once, never raised)."""
    path = record_path()
    try:
        with _locked(path):
            entries = _read(path)
            change(entries)
            _write(path, entries)
        return True
    except OSError as e:
        _report(path, f"it cannot be written ({e.strerror or e}); progress is not saved")
        return False


#: hints given in this session, for runs that keep no record (``name -> count``)
_session_hints: dict = {}


def _load():
    """The record's exercises, unless this is a graded run (which neither reads nor writes it)."""
    return {} if os.environ.get("LELIB_GRADING") == "1" else _read(record_path())


# =======================================================================================
# what a check records
# =======================================================================================
def after_check(name, result, *, answered=True, hint=False, reveal=False, exercise=None):
    """Record one self-check of exercise ``name`` and, with ``hint``, add its next hint to the
    feedback; returns ``result``.  Called by :func:`lelib.teach.checker.check`.

    An unanswered exercise (``answered=False``: the placeholder ``None``) is not an attempt.
    ``exercise`` is the exercise the check ran (else looked up by ``name``).
    """
    from . import exercises
    ex = exercise if exercise is not None else exercises.get(name)
    recording = _recording()
    given = None
    if hint and not result.ok:
        shown = (_load().get(name, {}).get("hints", 0) if recording else _session_hints.get(name, 0))
        given = min(shown, len(ex.hints) - 1) if ex.hints else None
        _session_hints[name] = min(shown + 1, len(ex.hints))
        result.message += " " + _hint_text(ex, given)
        result.details["hint"] = given + 1 if given is not None else 0
    if recording and (answered or given is not None or reveal):
        def change(entries):
            e = entries.setdefault(name, {"status": "open", "attempts": 0, "hints": 0})
            if answered:
                e["attempts"] = int(e.get("attempts", 0)) + 1
                if result.ok:
                    e["status"] = "done"
                elif e.get("status") != "done":
                    e["status"] = "tried"
            if given is not None:
                e["hints"] = max(int(e.get("hints", 0)), given + 1)
            if reveal and e.get("status") != "done":
                e["revealed"] = True
            e["last"] = _now()
        _update(change)
    return result


def _hint_text(ex, given):
    if given is None:
        return _("There is no hint for this exercise; `check(…, reveal=True)` shows the answer.")
    n = len(ex.hints)
    text = _("Hint {k} of {n}: {hint}").format(k=given + 1, n=n, hint=_(ex.hints[given]))
    if given == n - 1:
        text += " " + _("(That was the last hint; `check(…, reveal=True)` shows the answer.)")
    return text


# =======================================================================================
# the view
# =======================================================================================
@dataclass(frozen=True)
class Status:
    """One exercise's state: ``status`` is 'done', 'tried' or 'open'."""
    name: str
    label: str
    notebook: str
    description: str
    status: str
    attempts: int = 0
    hints: int = 0
    hints_available: int = 0
    revealed: bool = False


@dataclass(frozen=True, repr=False)
class Report:
    """The course's exercises (or one notebook's) with their state; shows as a table."""
    rows: tuple
    notebook: str | None = None
    path: str = ""
    recording: bool = True
    counts: dict = field(default_factory=dict)

    def __repr__(self):
        return str(self)

    def __str__(self):
        head = self._title()
        lines = [head, "-" * len(head)]
        if self.notebook is None:
            for nb in _notebooks(self.rows):
                c = _count(r for r in self.rows if r.notebook == nb)
                lines.append(f"{nb:32s} " + _("{done} done  {tried} tried  {open} open").format(
                    done=f"{c['done']:2d}", tried=f"{c['tried']:2d}", open=f"{c['open']:2d}"))
        else:
            for r in self.rows:
                extra = _("{n} attempt(s)").format(n=r.attempts) + (
                    ", " + _("{n} hint(s)").format(n=r.hints) if r.hints else "")
                extra += ", " + _("answer shown") if r.revealed else ""
                lines.append(f"{r.label:6s} {r.name:12s} {_(_STATUS_WORDS[r.status]):5s}  {extra:28s} "
                             f"{_said(r.description)}")
        lines.append(self._footer())
        return "\n".join(lines)

    def _title(self):
        c = self.counts
        what = _("notebook {name}").format(name=self.notebook) if self.notebook else _("the course")
        return _("Progress, {what}: {done} done, {tried} tried, {open} open").format(
            what=what, done=c["done"], tried=c["tried"], open=c["open"])

    def _footer(self):
        if not self.recording:
            return _("(Self-checks are recorded only in a notebook, and never in a graded run.)")
        return _("(Record: {path}. Run this cell again to refresh.)").format(path=self.path)

    def _repr_html_(self):
        esc = html.escape
        style = {"done": "color:#1a7f37;font-weight:bold", "tried": "color:#9a6700;font-weight:bold",
                 "open": "color:#57606a"}
        out = [f"<div class='lelib-progress'><p><b>{esc(self._title())}</b></p><table>"]
        if self.notebook is None:
            out.append("<tr>" + "".join(f"<th>{esc(h)}</th>" for h in (
                _("notebook"), _("done"), _("tried"), _("open"))) + "</tr>")
            for nb in _notebooks(self.rows):
                c = _count(r for r in self.rows if r.notebook == nb)
                out.append(f"<tr><td>{esc(nb)}</td><td>{c['done']}</td><td>{c['tried']}</td>"
                           f"<td>{c['open']}</td></tr>")
        else:
            out.append("<tr>" + "".join(f"<th>{esc(h)}</th>" for h in (
                _("exercise"), _("name"), _("state"), _("attempts"), _("hints"), "", _("what it asks"))) + "</tr>")
            for r in self.rows:
                note = _("answer shown") if r.revealed else ""
                hints = _("{k} of {n}").format(k=r.hints, n=r.hints_available)
                out.append(f"<tr><td>{esc(r.label)}</td><td><code>{esc(r.name)}</code></td>"
                           f"<td style='{style[r.status]}'>{esc(_(_STATUS_WORDS[r.status]))}</td><td>{r.attempts}</td>"
                           f"<td>{esc(hints)}</td>"
                           f"<td>{esc(note)}</td><td>{esc(_said(r.description))}</td></tr>")
        out.append(f"</table><p><small>{esc(self._footer())}</small></p></div>")
        return "".join(out)


def _said(message):
    """An exercise's description (a message of the catalog) in the current language; gettext
    of "" would be the catalog's header."""
    return _(message) if message else ""


def _notebooks(rows):
    seen = []
    for r in rows:
        if r.notebook not in seen:
            seen.append(r.notebook)
    return seen


def _count(rows):
    c = dict.fromkeys(STATUSES, 0)
    for r in rows:
        c[r.status] += 1
    return c


def _status(ex, entry):
    s = entry.get("status", "open")
    return Status(ex.name, ex.label, ex.notebook, ex.description, s if s in STATUSES else "open",
                  int(entry.get("attempts", 0)), int(entry.get("hints", 0)), len(ex.hints),
                  bool(entry.get("revealed", False)))


class Progress:
    """``lelib.progress``: call it to see the state of the course or of one notebook."""

    def __call__(self, notebook=None) -> Report:
        """The exercises of the course (``notebook=None``) or of one notebook (its name or
        number, ``'05'``) with their state."""
        from . import course
        stem = None if notebook is None else course.notebook_of(notebook)
        entries = _load()
        rows = tuple(_status(ex, entries.get(ex.name, {})) for ex in course.exercises_of(stem))
        return Report(rows, stem, str(record_path()), _recording(), _count(rows))

    @property
    def path(self) -> Path:
        """Where the record is kept."""
        return record_path()

    def reset(self, name=None, *, notebook=None, everything=False):
        """Forget exercise ``name``, every exercise of ``notebook``, or (``everything=True``)
        the whole record; returns the names forgotten."""
        from . import course, exercises
        if sum(x is not None and x is not False for x in (name, notebook, everything)) != 1:
            raise ValueError("reset: give one of an exercise name (reset('ex3.1')), "
                             "notebook='03', or everything=True")
        if name is not None:
            names = [exercises.get(name).name]
        elif notebook is not None:
            names = [e.name for e in course.exercises_of(notebook)]
        else:
            names = None
        forgotten = []

        def change(entries):
            for n in (list(entries) if names is None else names):
                if entries.pop(n, None) is not None:
                    forgotten.append(n)
        for n in (list(_session_hints) if names is None else names):
            _session_hints.pop(n, None)
        _update(change)
        return forgotten

    def __repr__(self):
        return ("lelib.progress — call lelib.progress() for the course, lelib.progress('05') for a "
                "notebook; lelib.progress.reset('ex3.1') forgets an exercise")


#: the course's progress view (``lelib.progress``)
progress = Progress()
