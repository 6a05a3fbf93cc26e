"""Which nbgrader course directory a ``lelib`` grading command works on, and whether the
disk and the exchange it needs can take the work.

nbgrader itself runs in the course directory (the one holding ``nbgrader_config.py``) or reads
``CourseDirectory.root`` from the account's Jupyter configuration (``~/.jupyter``, as on a
grader account of a hub); ``lelib grade`` and ``lelib release-feedback`` find it the same
way, so the guide's ``cd assignments && lelib grade ps3-coefficients`` works, and so does the
command run from the home directory of a hub's grader account.
"""
from __future__ import annotations

import errno
import os
import shutil

from ..i18n import gettext as _

__all__ = ["find_course_dir", "load_course_config", "load_config_files", "check_disk", "check_exchange", "disk_full_message",
           "DiskFull", "MIN_FREE_MB"]

#: free space below which a grading run refuses to start (its copies and logs need room)
MIN_FREE_MB = 100


class DiskFull(OSError):
    """The disk a grading command writes to is (nearly) full: a clear message, no traceback."""


def load_config_files(dirs):
    """nbgrader's configuration from the ``nbgrader_config.py`` of each of ``dirs`` (lowest
    priority first, as nbgrader merges them); an empty ``Config`` when none has one."""
    from traitlets.config import Config
    from traitlets.config.loader import PyFileConfigLoader
    cfg = Config()
    for d in dirs:                                      # lowest priority first, like nbgrader
        if os.path.isfile(os.path.join(d, "nbgrader_config.py")):
            cfg.merge(PyFileConfigLoader("nbgrader_config.py", path=d).load_config())
    return cfg


def _configured_root():
    """``CourseDirectory.root`` from the Jupyter configuration path (not the current directory)."""
    from jupyter_core.paths import jupyter_config_path
    try:
        cfg = load_config_files(list(reversed(jupyter_config_path())))
    except Exception:                                   # a broken file is nbgrader's to report
        return None
    return cfg.CourseDirectory.root if "root" in cfg.get("CourseDirectory", {}) else None


def load_course_config(course_dir):
    """The configuration nbgrader uses in ``course_dir``: the Jupyter configuration path's
    ``nbgrader_config.py`` files (e.g. a hub's exchange settings), then the course's own."""
    from jupyter_core.paths import jupyter_config_path
    return load_config_files(list(reversed(jupyter_config_path())) + [course_dir])


def find_course_dir(explicit=None):
    """The course directory: ``explicit`` if given, else the current directory when it holds
    ``nbgrader_config.py``, else ``CourseDirectory.root`` of the Jupyter configuration, else
    ``./assignments`` (this project's layout).

    Raises
    ------
    FileNotFoundError
        naming what was looked for and the fix (``--course-dir``).
    """
    if explicit:
        if not os.path.isdir(explicit):
            raise FileNotFoundError(_("--course-dir: {path} is not a directory").format(path=explicit))
        return os.path.abspath(explicit)
    here = os.getcwd()
    if os.path.isfile(os.path.join(here, "nbgrader_config.py")):
        return here
    root = _configured_root()
    if root and os.path.isdir(root):
        return os.path.abspath(root)
    if os.path.isfile(os.path.join(here, "assignments", "nbgrader_config.py")):
        return os.path.join(here, "assignments")
    raise FileNotFoundError(_("--course-dir: no course directory here (no nbgrader_config.py in {here}, no "
                              "CourseDirectory.root configured, no ./assignments); run the command in the "
                              "course directory or pass --course-dir").format(here=here))


def check_disk(path, need_mb=MIN_FREE_MB):
    """Raise :class:`DiskFull` when the disk holding ``path`` has less than ``need_mb`` free."""
    free = shutil.disk_usage(path).free / 2**20
    if free < need_mb:
        raise DiskFull(errno.ENOSPC, _("the disk of {path} has {free} MB free, less than the {need} MB this "
                                       "needs; free some space and run it again").format(
            path=path, free=f"{free:.0f}", need=f"{need_mb:.0f}"))


def check_exchange(root):
    """Raise ``FileNotFoundError``/``PermissionError`` unless the nbgrader exchange ``root``
    exists and this account can write to it (students then can too: it must be mode 0777)."""
    if not os.path.isdir(root):
        raise FileNotFoundError(_("the nbgrader exchange {root} does not exist: create it ({command}) or point "
                                  "c.Exchange.root / LELIB_EXCHANGE at the right one").format(
            root=root, command=f"sudo mkdir -p {root} && sudo chmod 777 {root}"))
    if not os.access(root, os.W_OK | os.X_OK):
        raise PermissionError(_("the nbgrader exchange {root} is not writable by this account: {command}").format(
            root=root, command=f"sudo chmod 777 {root}"))
    check_disk(root)


def disk_full_message(exc, what):
    """One line for an ``ENOSPC`` raised while doing ``what``, or None for another error."""
    if isinstance(exc, OSError) and exc.errno == errno.ENOSPC:
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        return _("{what}: the disk is full{where}; free some space and run it again").format(what=what, where=where)
    return None
