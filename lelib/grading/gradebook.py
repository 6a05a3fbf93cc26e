"""The course's gradebook checked and backed up before ``lelib grade`` writes to it.

nbgrader's SQLite gradebook holds tables and their automatic indexes — no triggers, no
views.  Anything else in it was not put there by nbgrader: a trigger can rewrite scores
on every later write (full marks put back after the instructor set zeros by hand), so
``lelib grade`` refuses such a gradebook before it runs any submission.

* :func:`gradebook_problems` — what differs from the schema nbgrader creates (objects,
  tables, columns), plus SQLite's own integrity check;
* :func:`check_gradebook` — raise :class:`GradebookTampered` with one line per problem
  and how to recover;
* :func:`backup_gradebook` — a consistent copy (SQLite's backup API) in
  ``gradebook-backups/`` next to it, the newest ``keep`` kept.
"""
from __future__ import annotations

import os
import sqlite3
import time

from ..i18n import N_, gettext as _

__all__ = ["GradebookTampered", "gradebook_problems", "check_gradebook", "backup_gradebook"]


class GradebookTampered(ValueError):
    """The gradebook holds something that nbgrader does not create."""


#: SQLite's kinds of schema objects, as a message names them
_KINDS = {"table": N_("table"), "index": N_("index"), "trigger": N_("trigger"), "view": N_("view")}

_ALEMBIC = "alembic_version"          # nbgrader's migrations; its exact DDL depends on alembic


def _reference():
    """(objects, columns) of a gradebook as the installed nbgrader creates it."""
    from nbgrader.api import Base
    from sqlalchemy import create_engine
    engine = create_engine("sqlite://")
    Base.metadata.create_all(engine)
    raw = engine.raw_connection()
    try:
        return _schema(raw.driver_connection)
    finally:
        raw.close()
        engine.dispose()


def _schema(con):
    objects = {(t, n) for t, n in con.execute("SELECT type, name FROM sqlite_master")}
    columns = {}
    for (name,) in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'"):
        columns[name] = [(r[1], r[2].upper(), r[3], r[5])
                         for r in con.execute(f'PRAGMA table_info("{name}")')]
    return objects, columns


def gradebook_problems(path):
    """One sentence per way the SQLite gradebook at ``path`` differs from nbgrader's schema.

    Parameters
    ----------
    path : the gradebook file

    Returns
    -------
    list of str (empty: the gradebook is as nbgrader makes it)
    """
    ref_objects, ref_columns = _reference()
    ref_objects.add(("table", _ALEMBIC))
    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        problems = []
        for (check,) in con.execute("PRAGMA integrity_check"):
            if check != "ok":
                problems.append(_("SQLite integrity check: {result}").format(result=check))   # SQLite's words
        objects, columns = _schema(con)
    finally:
        con.close()
    for kind, name in sorted(objects - ref_objects):
        problems.append(_("{kind} {name} is not part of nbgrader's gradebook").format(
            kind=_(_KINDS[kind]) if kind in _KINDS else kind, name=repr(name)))
    for kind, name in sorted(ref_objects - objects):
        if kind == "table":
            problems.append(_("table {name} of nbgrader's gradebook is missing").format(name=repr(name)))
    if [c[0] for c in columns.get(_ALEMBIC, [("version_num",)])] != ["version_num"]:
        problems.append(_("the columns of table {name} differ from nbgrader's").format(name=repr(_ALEMBIC)))
    for name in sorted(set(columns) & set(ref_columns)):
        if sorted(columns[name]) != sorted(ref_columns[name]):
            problems.append(_("the columns of table {name} differ from nbgrader's").format(name=repr(name)))
    return problems


def check_gradebook(path):
    """Raise :class:`GradebookTampered` unless the gradebook at ``path`` is nbgrader's own."""
    problems = gradebook_problems(path)
    if problems:
        raise GradebookTampered(
            _("gradebook: {path} was changed outside nbgrader — {problems}. Nothing was graded. Restore a backup "
              "from gradebook-backups/ (lelib grade makes one before every run) or remove the extra objects with "
              "sqlite3, then run again.").format(path=path, problems="; ".join(problems)))


def backup_gradebook(path, keep=20):
    """Copy the gradebook to ``gradebook-backups/<name>-<time>.db`` beside it; return the copy.

    The copy is consistent even while another process reads the gradebook (SQLite's
    backup API); the ``keep`` newest backups are kept, older ones removed.
    """
    d = os.path.join(os.path.dirname(os.path.abspath(path)), "gradebook-backups")
    os.makedirs(d, exist_ok=True)
    stem = os.path.splitext(os.path.basename(path))[0]
    stamp = time.strftime("%Y%m%d-%H%M%S")
    dst = os.path.join(d, f"{stem}-{stamp}.db")
    k = 1
    while os.path.exists(dst):
        k += 1
        dst = os.path.join(d, f"{stem}-{stamp}-{k}.db")
    a, b = sqlite3.connect(f"file:{path}?mode=ro", uri=True), sqlite3.connect(dst)
    try:
        a.backup(b)
    finally:
        a.close()
        b.close()
    old = sorted((f for f in os.listdir(d) if f.startswith(stem + "-") and f.endswith(".db")),
                 key=lambda f: os.path.getmtime(os.path.join(d, f)))
    for f in old[:-keep] if keep > 0 else []:
        os.remove(os.path.join(d, f))
    return dst
