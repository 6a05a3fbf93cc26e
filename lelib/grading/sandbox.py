"""A bubblewrap sandbox for the kernel that runs one submission during grading.

Every grading kernel gets a sandbox of its own, built by bubblewrap (``bwrap``,
Debian/Ubuntu package ``bubblewrap``) and entered by the kernel before any student
code runs:

* **namespaces** — new mount, PID, network, IPC and UTS namespaces (bwrap) and a user
  namespace of the kernel's own; the kernel's uid is an unprivileged uid that owns no
  file on the machine (``UID_BASE`` + the launcher's pid, so no two live sandboxes share
  it), shown as uid 1000 inside; all capabilities, the bounding set and new privileges
  (``no_new_privs``) are dropped, and it can create no further user namespace;
* **what it sees** — a read-only root made of the system directories (``/usr``, the
  ``/bin``, ``/lib*`` links), the Python environment (``sys.prefix``,
  ``sys.base_prefix`` and the directories of packages installed elsewhere, such as an
  editable ``lelib``) read-only; ``/etc`` holds only the dynamic linker cache, the time
  zone and a passwd/group naming the sandbox user; its own ``/proc`` (its PID
  namespace: ``/proc/1`` is the sandbox's init, no grader process is visible), a
  minimal ``/dev``, and one writable tmpfs, ``/box``, capped in size (``disk_mb``):
  ``/box/work`` (a private copy of its submission directory without the notebooks — the
  one being graded holds the hidden tests by then —, the working directory),
  ``/box/tmp`` (``/tmp`` points there; when the Python environment itself lives under
  ``/tmp``, ``/tmp`` is a capped tmpfs of its own holding that mount), ``/box/home`` and ``/box/run`` (its connection
  file and ZMQ sockets).  The course directory, the gradebook, the exchange, other
  students, ``$HOME`` and the grader's temporary directories are not in it; a path of
  ``hide`` that lies inside a mounted directory is covered by an empty tmpfs;
* **no network** — only the loopback interface of its own network namespace;
* **limits** (:class:`Limits`) — address space, CPU time, processes and threads,
  file size, disk (the size of ``/box`` and of ``/dev/shm``), open files, wall time;
* **no orphans** — the kernel joins the sandbox's PID namespace; the launcher kills
  the sandbox's init (bwrap) when the kernel exits, when the wall time is up, or when
  the launcher itself dies (``--die-with-parent``), and the kernel kills every
  process of a PID namespace whose init dies: detached (``setsid``, double-forked)
  children included.

Why the uid changes after bwrap, not before: bwrap runs as root ("privileged" mode) so
that it can mount the Python environment wherever it lives (under ``/root``, mode 0700,
with pyenv); the kernel then drops to its own uid itself.  A uid other than 0 matters for
the process limit: Linux never applies ``RLIMIT_NPROC`` to the user of uid 0, and counts it
per user namespace (since 5.14) — the kernel's own user namespace makes the limit per
sandbox, its unique uid makes it so on older kernels too.

How the kernel talks to the grader: ZMQ over the ``ipc`` transport.  The kernel binds
its sockets in ``/box/run``; the grader reaches them through ``/proc/<init>/root/box/run``
(symbolic links that the launcher puts where the kernel manager expects the sockets),
so no directory of the grader is writable from inside.  The links are made only after
the kernel has bound its sockets and ``/box/run`` has been given back to root: a
symbolic link the kernel planted there would otherwise lead the grader's connections
to a socket of the host.

**Warm kernels.**  Importing ipykernel, sympy and numpy costs about a second per kernel
start; bwrap and the namespaces cost milliseconds.  So the sandbox is started empty
(its init and an idle holder process) and the kernel *enters* it: a process forked
from a preloaded zygote (or, cold, from the launcher) joins the sandbox's namespaces
with ``setns(2)``, changes its root to the sandbox's, forks once more into the PID
namespace, drops to the sandbox's uid in a new user namespace, applies the limits
and only then becomes the kernel (:func:`enter`).  Every submission still gets a
sandbox and PID namespace of its own; only the imports are shared.

Run as root (the grader's uid change needs it).  This module uses the standard library
only: the launcher runs it with ``python -S``.

    python -S lelib/grading/sandbox.py kernel [--zygote SOCKET] [--limits JSON] [--hide PATH ...]
                                              -f HOST_CONNECTION_FILE -- KERNEL_ARGV ...
"""
from __future__ import annotations

import ctypes
import json
import os
import resource
import select
import shutil
import signal
import socket
import stat
import subprocess
import sys
import time
import traceback
from dataclasses import asdict, dataclass

try:
    from .proxy import forward_signals
    from ..i18n import N_, gettext as _
except ImportError:         # run as the launcher script (python -S sandbox.py): its folder is on sys.path
    from proxy import forward_signals

    def _(message):         # the launcher says nothing to a person: its messages stay English
        return message
    N_ = _

__all__ = ["Limits", "Sandbox", "SandboxUnavailable", "unavailable_reason", "require", "start",
           "enter", "launch_kernel", "submission_files", "readonly_paths", "kernel_env", "INSTALL_HINT",
           "LAUNCHER"]

BOX, WORK, TMP, HOME, RUN = "/box", "/box/work", "/box/tmp", "/box/home", "/box/run"
CONNECTION = RUN + "/connection.json"
#: the launcher a kernel manager starts (``python -S LAUNCHER kernel ...``): this file
LAUNCHER = os.path.abspath(__file__)
INSIDE_UID = 1000                 # the sandbox user as the kernel sees itself
UID_BASE = 1 << 30                # + the launcher's pid: unique among live sandboxes, owns no file
INSTALL_HINT = N_("install bubblewrap: 'apt-get install bubblewrap' (Debian/Ubuntu), "
                  "'dnf install bubblewrap' (Fedora)")

_CLONE_NEWNS, _CLONE_NEWUTS, _CLONE_NEWIPC = 0x00020000, 0x04000000, 0x08000000
_CLONE_NEWUSER, _CLONE_NEWPID, _CLONE_NEWNET = 0x10000000, 0x20000000, 0x40000000
_PR_SET_PDEATHSIG, _PR_SET_DUMPABLE, _PR_CAPBSET_DROP = 1, 4, 24
_PR_SET_NO_NEW_PRIVS, _PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL = 38, 47, 4


class SandboxUnavailable(RuntimeError):
    """bubblewrap is missing or cannot create the namespaces here."""


@dataclass(frozen=True)
class Limits:
    """Resource limits of one sandboxed kernel (0 means no limit).

    Attributes
    ----------
    memory_mb : address space of each process (``RLIMIT_AS``)
    cpu_s : CPU seconds of each process (``RLIMIT_CPU``)
    processes : processes and threads of the sandbox together (``RLIMIT_NPROC``,
        counted in the kernel's own user namespace; an ipykernel uses about ten)
    file_mb : size of one written file (``RLIMIT_FSIZE``; writing more fails with EFBIG)
    disk_mb : size of the writable ``/box`` (work, tmp, home, run); ``/dev/shm``
        gets ``shm_mb``
    open_files : open file descriptors of each process (``RLIMIT_NOFILE``)
    wall_s : seconds the sandbox may live; the launcher kills it after that
    """

    memory_mb: int = 4096
    cpu_s: int = 900
    processes: int = 128
    file_mb: int = 256
    disk_mb: int = 512
    shm_mb: int = 64
    open_files: int = 1024
    wall_s: float = 0.0

    def __post_init__(self):
        for name, value in asdict(self).items():
            kind = (int, float) if name == "wall_s" else int
            if isinstance(value, bool) or not isinstance(value, kind) or value < 0:
                what = "a number" if name == "wall_s" else "a whole number"
                raise ValueError(f"Limits.{name}: expected {what} >= 0, got {value!r}")
        if self.disk_mb == 0 or self.shm_mb == 0:
            raise ValueError("Limits.disk_mb / shm_mb: the writable space needs a size cap (> 0)")


# =======================================================================================
# availability
# =======================================================================================
_REASON = []


def unavailable_reason():
    """Why sandboxed kernels cannot run here (one sentence with the fix), or None.

    Probes once per process: a real sandbox is started and entered.
    """
    if _REASON:
        return _REASON[0]
    reason = None
    if not sys.platform.startswith("linux"):
        reason = _("the grading sandbox needs Linux (bubblewrap and namespaces)")
    elif shutil.which("bwrap") is None:
        reason = _not_installed()
    elif os.geteuid() != 0:
        reason = _("the grading sandbox runs every kernel under an unprivileged uid of its own, "
                   "which needs root: run lelib grade as root (e.g. with sudo)")
    else:
        try:
            _probe()
        except (OSError, SandboxUnavailable) as e:
            reason = _("bubblewrap cannot build the sandbox here: {error}").format(error=e)   # the system's words
    _REASON.append(reason)
    return reason


def require():
    """Raise :class:`SandboxUnavailable` (with how to fix it) unless sandboxes work."""
    reason = unavailable_reason()
    if reason:
        raise SandboxUnavailable(reason)


def _probe():
    """Start a sandbox and enter it the way a kernel does; raise on failure."""
    with start(limits=Limits(processes=16, wall_s=30)) as box:
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:                                           # pragma: no cover - child
            try:
                os.close(r)
                try:
                    enter(box.spec(), stdio=w)
                    os.write(1, b"ok %d" % os.getuid())
                except BaseException as e:
                    for fd in (w, 1):               # w itself is closed once enter() is done
                        try:
                            os.write(fd, f"{type(e).__name__}: {e}".encode()[:500])
                            break
                        except OSError:
                            continue
            finally:
                os._exit(0)
        os.close(w)
        with os.fdopen(r, "rb") as fh:
            out = fh.read().decode(errors="replace")
        os.waitpid(pid, 0)
    if out != f"ok {INSIDE_UID}":
        if "Invalid argument" in out or "Operation not permitted" in out or "Permission" in out:
            out += (" (are user namespaces disabled? see sysctl user.max_user_namespaces, "
                    "kernel.unprivileged_userns_clone and, on Ubuntu, "
                    "kernel.apparmor_restrict_unprivileged_userns)")
        raise SandboxUnavailable(out or "the probe kernel printed nothing")


# =======================================================================================
# what the sandbox sees
# =======================================================================================
def readonly_paths(packages=(), interpreters=()):
    """Host directories mounted read-only at the same path inside the sandbox.

    The Python environment comes from ``sys.*`` at run time — the prefixes, a venv
    found by its ``pyvenv.cfg`` (also for the interpreters in ``interpreters``, such as
    the kernel's), every ``site-packages`` directory on ``sys.path`` — wherever they
    live; ``lelib`` and each importable package of ``packages`` installed elsewhere (an
    editable install) add their own directory, never its parent, which may be a
    repository that holds a course.
    """
    paths = []

    def add(p):
        if p and os.path.isdir(p):
            p = os.path.realpath(p)
            if not any(p == q or p.startswith(q + os.sep) for q in paths):
                paths[:] = [q for q in paths if not q.startswith(p + os.sep)] + [p]

    add("/usr")
    for p in (sys.prefix, sys.base_prefix, sys.exec_prefix, getattr(sys, "base_exec_prefix", "")):
        add(p)
    for exe in (sys.executable,) + tuple(interpreters):
        venv = os.path.dirname(os.path.dirname(os.path.abspath(exe)))
        if os.path.isfile(os.path.join(venv, "pyvenv.cfg")):
            add(venv)
        add(os.path.dirname(os.path.dirname(os.path.realpath(exe))))   # the interpreter's own prefix
    for p in sys.path:
        if os.path.basename(p) in ("site-packages", "dist-packages"):
            add(p)
    add(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))   # lelib (this is lelib/grading)
    import importlib.util
    for name in packages:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            spec = None
        for loc in (getattr(spec, "submodule_search_locations", None) or []):
            add(loc)
    return sorted(paths)


def _passwd():
    return (f"student:x:{INSIDE_UID}:{INSIDE_UID}:student:{HOME}:/bin/sh\n"
            "nobody:x:65534:65534:nobody:/nonexistent:/usr/sbin/nologin\n").encode()


def _group():
    return f"student:x:{INSIDE_UID}:\nnogroup:x:65534:\n".encode()


def submission_files(directory, inside=WORK, max_files=2000, max_bytes=None, skip=(".ipynb",)):
    """``{inside path: host path}`` of the regular files under ``directory``.

    Symbolic links and special files are left out (the copy is the sandbox's; nothing in
    it may point back to the host), and so are files ending in ``skip``: the notebook
    being graded is the instructor's version by then, hidden tests included, and the
    kernel gets its cells from the grader anyway.  ``max_bytes`` defaults to the disk limit.
    """
    files = {}
    total = 0
    directory = os.path.abspath(directory)
    for root, dirs, names in os.walk(directory, followlinks=False):
        dirs[:] = sorted(d for d in dirs if not os.path.islink(os.path.join(root, d)))
        rel = os.path.relpath(root, directory)
        for n in sorted(names):
            host = os.path.join(root, n)
            st = os.lstat(host)
            if not stat.S_ISREG(st.st_mode) or n.endswith(tuple(skip)):
                continue
            total += st.st_size
            if len(files) >= max_files or (max_bytes is not None and total > max_bytes):
                raise ValueError(f"submission: {directory} holds more than {max_files} files or "
                                 f"{max_bytes} bytes; it does not fit the sandbox")
            files[os.path.normpath(os.path.join(inside, rel, n))] = host
    return files


def kernel_env(env=None, interpreter=None):
    """The kernel's environment: fixed paths inside the sandbox, plus the grading
    settings of ``env`` (``_KERNEL_SETTINGS``: limits, warning and thread settings) —
    nothing else of the grader's environment.  ``PATH`` starts with the directory of
    ``interpreter`` (the kernel's Python; default ``sys.prefix/bin``)."""
    first = os.path.dirname(interpreter) if interpreter else os.path.join(sys.prefix, "bin")
    out = {"PATH": os.pathsep.join([first, "/usr/local/bin", "/usr/bin", "/bin"]),
           "HOME": HOME, "USER": "student", "LOGNAME": "student", "TMPDIR": TMP, "LANG": "C.UTF-8",
           "IPYTHONDIR": HOME + "/.ipython", "MPLCONFIGDIR": TMP + "/matplotlib",
           "JUPYTER_RUNTIME_DIR": TMP + "/jupyter", "JUPYTER_DATA_DIR": HOME + "/.local/share/jupyter",
           "JUPYTER_CONFIG_DIR": HOME + "/.jupyter", "PYTHONDONTWRITEBYTECODE": "1",
           # ipykernel: no parent poller (the PID namespace ends it) and no Ctrl-C notice
           "JPY_PARENT_PID": "1"}
    for k, v in (env or {}).items():
        if k in _KERNEL_SETTINGS:
            out[k] = v
    return out


# what a grading kernel may learn from the grader's environment (nothing that names a path;
# LELIB_STUDENT: whose submission it runs, so that it shows that student's arm)
_KERNEL_SETTINGS = ("LELIB_GRADING", "LELIB_KERNEL_MEMORY_MB", "LELIB_KERNEL_CPU_S", "PYTHONWARNINGS",
                    "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "MPLBACKEND",
                    "PYDEVD_DISABLE_FILE_VALIDATION", "LELIB_STUDENT")


def _bwrap_argv(limits, ro, hide, files, info_fd):
    """bwrap's command line and the fds it must inherit (privileged mode: run as root,
    so that it can read every path it mounts; the kernel drops to its uid itself)."""
    a = ["bwrap", "--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
         "--unshare-cgroup-try", "--hostname", "sandbox", "--die-with-parent", "--new-session",
         "--cap-drop", "ALL", "--info-fd", str(info_fd)]
    # an environment under /tmp (a clone in /tmp, a CI runner's work dir) is mounted inside the
    # sandbox's own /tmp: a capped tmpfs of its own instead of the link to /box/tmp
    tmp_holds_ro = any(p.startswith("/tmp/") for p in ro)
    if tmp_holds_ro:
        a += ["--perms", "1777", "--size", str(limits.disk_mb << 20), "--tmpfs", "/tmp"]
    parents = sorted({d for p in ro for d in _ancestors(p)} - ({"/tmp"} if tmp_holds_ro else set()))
    for d in parents:               # bwrap would create them 0700: unreachable for the kernel
        a += ["--perms", "0755", "--dir", d]
    for p in ro:
        a += ["--ro-bind", p, p]
    for link in ("/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32"):
        if os.path.islink(link):
            a += ["--symlink", os.readlink(link), link]
        elif os.path.isdir(link) and not any(link == q or link.startswith(q + "/") for q in ro):
            a += ["--ro-bind", link, link]
    for f in ("/etc/ld.so.cache", "/etc/localtime"):
        if os.path.exists(f):
            a += ["--ro-bind", f, f]
    a += ["--proc", "/proc", "--dev", "/dev",
          "--perms", "1777", "--size", str(limits.shm_mb << 20), "--tmpfs", "/dev/shm",
          "--perms", "0755", "--size", str(limits.disk_mb << 20), "--tmpfs", BOX]
    for d in (WORK, TMP, HOME, RUN):
        a += ["--perms", "0755", "--dir", d]
    if not tmp_holds_ro:
        a += ["--symlink", TMP, "/tmp"]
    pass_fds = [info_fd]
    made = {BOX, WORK, TMP, HOME, RUN}
    for inside, content in sorted(files.items()):
        parent = os.path.dirname(inside)
        missing = []
        while parent not in made and parent != "/":
            missing.append(parent)
            parent = os.path.dirname(parent)
        for d in reversed(missing):
            a += ["--perms", "0755", "--dir", d]
            made.add(d)
        fd = _content_fd(content)
        pass_fds.append(fd)
        a += ["--perms", "0600" if inside == CONNECTION else "0644", "--file", str(fd), inside]
    for h in hide:                 # a secret inside a mounted directory: covered, empty
        h = os.path.realpath(h)
        if any(h.startswith(q + os.sep) for q in ro) and os.path.lexists(h):
            a += ["--tmpfs", h] if os.path.isdir(h) else ["--ro-bind", "/dev/null", h]
    a += ["--remount-ro", "/"]
    return a, pass_fds


def _ancestors(path):
    out = []
    d = os.path.dirname(path)
    while d not in ("/", ""):
        out.append(d)
        d = os.path.dirname(d)
    return out


def _content_fd(content):
    if isinstance(content, (bytes, str)) and not (isinstance(content, str) and content.startswith("/")):
        data = content.encode() if isinstance(content, str) else content
        fd = os.memfd_create("lelib-sandbox-file", 0)
        os.write(fd, data)
        os.lseek(fd, 0, os.SEEK_SET)
        return fd
    return os.open(content, os.O_RDONLY | os.O_NOFOLLOW)


# =======================================================================================
# a started sandbox
# =======================================================================================
class Sandbox:
    """A sandbox that bwrap has set up: its init and an idle holder process, waiting
    for a kernel to :func:`enter` it.  Killing it (:meth:`kill`, or the death of the
    process that started it) ends every process inside.

    Attributes
    ----------
    proc : the bwrap process (``subprocess.Popen``)
    pid : host pid of the sandbox's init (pid 1 inside)
    uid : host uid the kernel will run under
    limits : :class:`Limits`
    """

    def __init__(self, proc, pid, uid, limits, holder_in):
        self.proc, self.pid, self.uid, self.limits = proc, pid, uid, limits
        self._holder_in = holder_in
        self.started = time.monotonic()

    @property
    def root(self):
        """The sandbox's root directory as the host reaches it."""
        return f"/proc/{self.pid}/root"

    def host_path(self, inside):
        """Host path of the sandbox path ``inside`` (e.g. a socket in ``/box/run``)."""
        return self.root + inside

    def spec(self):
        """What :func:`enter` needs, as JSON-able data (sent to a zygote)."""
        return {"pid": self.pid, "uid": self.uid, "limits": asdict(self.limits)}

    def alive(self):
        return self.proc.poll() is None

    def kill(self):
        """End the sandbox and everything in it; idempotent."""
        if self.proc.poll() is None:
            try:
                self.proc.kill()
            except ProcessLookupError:
                pass
        self.proc.wait()
        if self._holder_in is not None:
            os.close(self._holder_in)
            self._holder_in = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.kill()


def start(files=None, *, limits=None, hide=(), packages=(), interpreters=(), uid=None, timeout=30.0):
    """Start an empty sandbox (its init and a holder) and wait until it is set up.

    Parameters
    ----------
    files : ``{inside path: host file path or bytes}`` copied into the sandbox's tmpfs
        (paths under ``/box``; see :func:`submission_files`)
    limits : :class:`Limits` (default ``Limits()``)
    hide : host paths that must not be visible even if they lie inside a mounted
        directory (the course directory, the exchange, the grader's home)
    packages, interpreters : see :func:`readonly_paths`
    uid : host uid of the kernel (default ``UID_BASE`` + this process's pid)

    Returns
    -------
    Sandbox
    """
    require_bwrap()
    limits = Limits() if limits is None else limits
    files = dict(files or {})
    files.setdefault("/etc/passwd", _passwd())
    files.setdefault("/etc/group", _group())
    for inside in files:
        if not (inside.startswith(BOX + "/") or inside in ("/etc/passwd", "/etc/group")):
            raise ValueError(f"files: {inside} is outside {BOX}; the sandbox's writable space is {BOX}")
    uid = UID_BASE + os.getpid() if uid is None else int(uid)
    ro = readonly_paths(packages, interpreters)
    ready_r, ready_w = os.pipe()
    info_r, info_w = os.pipe()
    hold_r, hold_w = os.pipe()
    argv, fds = _bwrap_argv(limits, ro, hide, files, info_w)
    # the holder: says it is running (so the mounts are done), then waits for EOF on
    # stdin — the end of the process that started the sandbox
    argv += ["--", "/bin/sh", "-c", "echo ready; exec cat >/dev/null"]
    try:
        proc = subprocess.Popen(argv, stdin=hold_r, stdout=ready_w, stderr=subprocess.PIPE,
                                pass_fds=fds, close_fds=True, start_new_session=True)
    finally:
        for fd in fds:
            os.close(fd)
        os.close(hold_r)
        os.close(ready_w)
    try:
        info = _read_until(info_r, timeout, lambda b: b.count(b"{") and b.count(b"{") == b.count(b"}"))
        ready = _read_until(ready_r, timeout, lambda b: b"ready\n" in b)
        if proc.poll() is not None or b"ready" not in ready:
            err = proc.stderr.read().decode(errors="replace").strip() if proc.poll() is not None else ""
            raise SandboxUnavailable(f"bwrap did not start the sandbox: {err or 'no reason given'}")
        pid = json.loads(info.decode())["child-pid"]
    except BaseException:
        os.close(hold_w)
        proc.kill()
        proc.wait()
        raise
    finally:
        os.close(info_r)
        os.close(ready_r)
    proc.stderr.close()
    return Sandbox(proc, pid, uid, limits, hold_w)


def require_bwrap():
    if shutil.which("bwrap") is None:
        raise SandboxUnavailable(_not_installed())


def _not_installed():
    return _("bubblewrap (bwrap) is not installed; {hint}").format(hint=_(INSTALL_HINT))


def _read_until(fd, timeout, done):
    """Read from ``fd`` until ``done(data)``, EOF or ``timeout``."""

    out = b""
    deadline = time.monotonic() + timeout
    while not done(out):
        left = deadline - time.monotonic()
        if left <= 0:
            raise SandboxUnavailable(f"the sandbox was not ready within {timeout:g} s")
        r, _, _ = select.select([fd], [], [], left)
        if r:
            chunk = os.read(fd, 4096)
            if not chunk:
                break
            out += chunk
    return out


# =======================================================================================
# entering a sandbox (in a forked child of a zygote or of the launcher)
# =======================================================================================
def _libc():
    return ctypes.CDLL(None, use_errno=True)


def _check(ret, what):
    if ret != 0:
        e = ctypes.get_errno()
        raise OSError(e, f"{what}: {os.strerror(e)}")


def enter(spec, stdio=None, keep_fds=()):
    """Move the calling process into the sandbox described by ``spec`` (:meth:`Sandbox.spec`).

    Call it in a freshly forked, single-threaded child running as root.  It joins the
    sandbox's namespaces and forks: this call returns **only in the grandchild**, which
    is inside the sandbox's PID namespace, in ``/box/work``, under the sandbox's uid
    with no capabilities and the limits applied — ready to become the kernel.  The
    intermediate process stays outside, forwards SIGINT/SIGTERM/SIGQUIT/SIGHUP to it,
    and exits with its exit status.

    Parameters
    ----------
    spec : dict with ``pid`` (host pid of the sandbox's init), ``uid`` and ``limits``
    stdio : fd that becomes the kernel's stdout and stderr (default ``/dev/null``)
    keep_fds : further fds to keep open (and inheritable) in the kernel; all others are closed
    """
    libc = _libc()
    pid, uid = int(spec["pid"]), int(spec["uid"])
    limits = Limits(**spec.get("limits", {}))
    # open everything of the sandbox first: after the mount namespace changes, the
    # host's /proc is out of reach
    root = os.open(f"/proc/{pid}/root", os.O_RDONLY | os.O_DIRECTORY)
    ns = [(os.open(f"/proc/{pid}/ns/{n}", os.O_RDONLY), flag) for n, flag in
          (("uts", _CLONE_NEWUTS), ("ipc", _CLONE_NEWIPC), ("net", _CLONE_NEWNET),
           ("pid", _CLONE_NEWPID), ("mnt", _CLONE_NEWNS))]
    try:
        cgroup = os.open(f"/proc/{pid}/ns/cgroup", os.O_RDONLY)
    except OSError:
        cgroup = None
    if cgroup is not None and os.stat(f"/proc/{pid}/ns/cgroup").st_ino != os.stat("/proc/self/ns/cgroup").st_ino:
        ns.insert(0, (cgroup, 0x02000000))
    elif cgroup is not None:
        os.close(cgroup)
    for fd, flag in ns:
        _check(libc.setns(fd, flag), "setns")
        os.close(fd)
    os.fchdir(root)                 # the sandbox's root, whatever the namespace's root is
    os.chroot(".")
    os.close(root)
    os.chdir("/")
    for d in (WORK, TMP, HOME, RUN):   # its writable space; /box itself stays root's
        _chown_tree(d, uid)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)  # the intermediate dies with its parent
    os.setpgid(0, 0)                # a signal to the launcher's group reaches the kernel once
    child = os.fork()               # the first child in the PID namespace
    if child:
        _forward_and_wait(child)    # never returns
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)   # dies with the intermediate
    os.setsid()
    _drop(libc, uid)
    _limit(limits)
    devnull = os.open("/dev/null", os.O_RDWR)
    os.dup2(devnull, 0)
    os.dup2(devnull if stdio is None else stdio, 1)
    os.dup2(devnull if stdio is None else stdio, 2)
    keep = sorted({int(f) for f in keep_fds if int(f) > 2})
    for f in keep:
        os.set_inheritable(f, True)
    lo = 3
    for f in keep + [_max_fd()]:
        if f > lo:
            os.closerange(lo, f)
        lo = f + 1
    os.chdir(WORK)
    for sig in range(1, signal.NSIG):
        if sig in (signal.SIGKILL, signal.SIGSTOP):
            continue
        try:
            signal.signal(sig, signal.SIG_DFL)
        except (OSError, ValueError):
            pass
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # over the file size: EFBIG, not death
    signal.pthread_sigmask(signal.SIG_SETMASK, [])


def _max_fd():
    try:
        return max(int(f) for f in os.listdir("/proc/self/fd")) + 1
    except (OSError, ValueError):
        return 65536


def _chown_tree(top, uid):
    """Give the sandbox user a writable directory (before it runs anything)."""
    os.chown(top, uid, uid, follow_symlinks=False)
    for root, dirs, names in os.walk(top):
        for n in dirs + names:
            os.chown(os.path.join(root, n), uid, uid, follow_symlinks=False)


def _drop(libc, uid):
    """Become ``uid`` in a user namespace of one's own, with no capabilities."""
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)
    libc.prctl(_PR_SET_DUMPABLE, 1, 0, 0, 0)    # a uid change clears it; uid_map needs it
    # the user namespace: processes are counted per namespace for RLIMIT_NPROC, and the
    # host uid appears as INSIDE_UID; it owns no other namespace of the sandbox
    _check(libc.unshare(_CLONE_NEWUSER), "unshare(CLONE_NEWUSER)")
    for name, text in (("setgroups", "deny"), ("uid_map", f"{INSIDE_UID} {uid} 1"),
                       ("gid_map", f"{INSIDE_UID} {uid} 1")):
        with open(f"/proc/self/{name}", "w") as fh:
            fh.write(text)
    try:                            # no further user namespaces from inside
        with open("/proc/sys/user/max_user_namespaces", "w") as fh:
            fh.write("0")
    except OSError:                 # pragma: no cover - older kernels
        pass
    try:
        last = int(open("/proc/sys/kernel/cap_last_cap").read())
    except (OSError, ValueError):   # pragma: no cover
        last = 63
    for cap in range(last + 1):
        libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0)
    libc.prctl(_PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0)

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32),
                    ("inheritable", ctypes.c_uint32)]

    hdr, data = Header(0x20080522, 0), (Data * 2)()
    _check(libc.capset(ctypes.byref(hdr), data), "capset")
    _check(libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0), "no_new_privs")
    if os.getuid() != INSIDE_UID:   # pragma: no cover - the mapping did not apply
        raise OSError("the sandbox user was not set up")


def _limit(limits):

    pairs = [(resource.RLIMIT_AS, limits.memory_mb << 20), (resource.RLIMIT_CPU, int(limits.cpu_s)),
             (resource.RLIMIT_NPROC, limits.processes), (resource.RLIMIT_FSIZE, limits.file_mb << 20),
             (resource.RLIMIT_NOFILE, limits.open_files), (resource.RLIMIT_CORE, 0)]
    for res, value in pairs:
        if value <= 0 and res != resource.RLIMIT_CORE:
            continue
        soft, hard = resource.getrlimit(res)
        if hard != resource.RLIM_INFINITY:
            value = min(value, hard)
        resource.setrlimit(res, (value, value))   # hard too: the kernel cannot raise it


def _forward_and_wait(child):
    """The intermediate process: relay signals to the kernel, exit with its status."""
    forward_signals(child)
    while True:
        try:
            _, status = os.waitpid(child, 0)
            break
        except InterruptedError:    # pragma: no cover - PEP 475 retries
            continue
        except ChildProcessError:   # pragma: no cover
            os._exit(1)
    code = os.waitstatus_to_exitcode(status)
    os._exit(code if code >= 0 else 128 - code)


# =======================================================================================
# the launcher: the process a kernel manager starts
# =======================================================================================
_PORTS = ("shell_port", "iopub_port", "stdin_port", "control_port", "hb_port")


class _Sockets:
    """The kernel's ZMQ sockets, made reachable for the kernel manager once they are safe.

    The kernel binds them in ``/box/run``; the grader reaches them through
    ``/proc/<init>/root/box/run``.  Before the links from where the kernel manager
    expects them are made, ``/box/run`` is given back to root (read-only for the
    kernel) and every entry is checked to be a socket: a symbolic link planted there
    would otherwise send the grader's connections to a socket of the host.
    """

    def __init__(self, conn, box):
        self.box, self.done, self.links = box, False, []
        self.names = {f"{conn['ip']}-{conn[k]}": f"k-{conn[k]}" for k in _PORTS}

    def poll(self):
        """Make the links once all sockets exist; False while waiting, True when done."""
        if self.done:
            return True
        run = self.box.host_path(RUN)
        if not all(os.path.lexists(os.path.join(run, n)) for n in self.names.values()):
            return False
        os.chown(run, 0, 0)
        os.chmod(run, 0o755)                    # from now on the kernel cannot change it
        for n in self.names.values():
            if not stat.S_ISSOCK(os.lstat(os.path.join(run, n)).st_mode):
                raise OSError(f"the kernel put something else than its socket at {RUN}/{n}")
        for host, n in self.names.items():
            try:
                os.unlink(host)
            except FileNotFoundError:
                pass
            os.symlink(os.path.join(run, n), host)
            self.links.append(host)
        self.done = True
        return True

    def remove(self):
        for p in self.links:
            try:
                os.unlink(p)
            except OSError:
                pass


def launch_kernel(connection_file, argv, *, zygote=None, limits=None, hide=(), env=None,
                  workdir=None, log=None):
    """Run one kernel in a fresh sandbox and return its exit code (the launcher's work).

    Parameters
    ----------
    connection_file : the kernel manager's connection file (``transport`` must be
        ``ipc``); the kernel gets a copy whose sockets live in ``/box/run``
    argv : the kernel's command line (cold start); the connection file's path, or
        ``{connection_file}``, is replaced by the copy's
    zygote : unix socket of a warm-kernel zygote that forks the kernel (None: cold)
    limits, hide : see :func:`start`
    env : environment to take the grading settings from (default ``os.environ``)
    workdir : directory whose files are the kernel's ``/box/work`` (default: the cwd)
    log : binary stream that receives the kernel's stdout/stderr (capped; default stderr)
    """
    limits = Limits() if limits is None else limits
    with open(connection_file) as fh:
        conn = json.load(fh)
    if conn.get("transport") != "ipc":
        raise ValueError(f"connection file {connection_file}: the sandboxed kernel needs transport "
                         f"'ipc', got {conn.get('transport')!r}")
    files = submission_files(workdir or os.getcwd(), max_bytes=(limits.disk_mb << 20) // 2)
    # the protocol's fields only (the manager's copy also names the notebook's host path)
    inside = {k: conn[k] for k in _PORTS + ("key", "transport", "signature_scheme", "kernel_name") if k in conn}
    files[CONNECTION] = json.dumps(dict(inside, ip=f"{RUN}/k")).encode()
    # no history database: it would only take the sandbox's disk (and complain when full)
    files[HOME + "/.ipython/profile_default/ipython_kernel_config.py"] = b"c.HistoryManager.enabled = False\n"
    argv = [CONNECTION if a == connection_file else a.replace("{connection_file}", CONNECTION) for a in argv]
    kenv = kernel_env(os.environ if env is None else env, interpreter=argv[0] if argv else None)
    out_r, out_w = os.pipe()
    box = start(files, limits=limits, hide=hide, interpreters=argv[:1])
    sockets = _Sockets(conn, box)
    zf = None
    try:
        if zygote:
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            s.connect(zygote)
            # the zygote already is the interpreter: it needs ipykernel's arguments only
            req = {"argv": ["-f", CONNECTION], "cwd": WORK, "env": kenv, "sandbox": box.spec()}
            socket.send_fds(s, [json.dumps(req).encode() + b"\n"], [out_w])
            zf = s.makefile("rb")
            pid = json.loads(zf.readline())["pid"]
        else:
            pid = os.fork()
            if pid == 0:                                             # pragma: no cover - child
                try:
                    os.close(out_r)
                    enter(box.spec(), stdio=out_w)
                    os.execve(argv[0], argv, kenv)
                except BaseException:
                    os.write(2, f"lelib sandbox: the kernel could not start:\n{traceback.format_exc()}".encode())
                finally:
                    os._exit(127)
        os.close(out_w)
        return _supervise(pid, box, sockets, out_r, limits, log or sys.stderr.buffer, zf)
    finally:
        box.kill()
        sockets.remove()


def _supervise(pid, box, sockets, out_r, limits, log, zygote_file, cap=1 << 20):
    """Forward signals to the kernel, relay its output (up to ``cap`` bytes), make its
    sockets reachable, end the sandbox when it exits or its wall time is up."""
    forward_signals(pid)
    written = 0
    watch = [out_r] + ([zygote_file] if zygote_file else [])
    while True:
        if limits.wall_s and time.monotonic() - box.started > limits.wall_s:
            return 124
        try:
            sockets.poll()
        except OSError as e:
            log.write(f"lelib sandbox: {e}; the kernel is stopped\n".encode())
            return 1
        r, _, _ = select.select(watch, [], [], 0.01 if not sockets.done else 0.2)
        if out_r in r:
            chunk = os.read(out_r, 65536)
            if not chunk:
                watch.remove(out_r)
            elif written < cap:
                log.write(chunk[:cap - written])
                log.flush()
                written += len(chunk)
        if zygote_file is not None:
            if zygote_file in r:
                line = zygote_file.readline()
                if not line:
                    return 1
                msg = json.loads(line)
                if "exit" in msg:
                    code = msg["exit"]
                    return code if code >= 0 else 128 - code
        else:
            try:
                done, status = os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:
                return 1
            if done:
                code = os.waitstatus_to_exitcode(status)
                return code if code >= 0 else 128 - code


def main(argv=None):
    """``python -S sandbox.py kernel ... -f CONNECTION -- KERNEL_ARGV``."""
    argv = sys.argv[1:] if argv is None else argv
    if "--" not in argv:
        print("usage: sandbox.py kernel [options] -f CONNECTION_FILE -- KERNEL_ARGV", file=sys.stderr)
        return 2
    import argparse
    i = argv.index("--")
    p = argparse.ArgumentParser(prog="sandbox.py")
    p.add_argument("command", choices=["kernel"])
    p.add_argument("-f", dest="connection_file", required=True)
    p.add_argument("--zygote", default=os.environ.get("LELIB_KERNEL_ZYGOTE") or None)
    p.add_argument("--limits", default="{}", help="JSON of Limits fields")
    p.add_argument("--hide", action="append", default=[])
    args = p.parse_args(argv[:i])
    # the launcher dies with the kernel manager that started it, and takes the sandbox along
    _libc().prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    parent = os.environ.get("JPY_PARENT_PID", "")
    if parent.isdigit() and os.getppid() != int(parent):
        return 1
    try:
        limits = Limits(**json.loads(args.limits))
    except (TypeError, ValueError) as e:
        print(f"sandbox.py: --limits: {e}", file=sys.stderr)
        return 2
    return launch_kernel(args.connection_file, argv[i + 1:], zygote=args.zygote, limits=limits,
                         hide=args.hide)


if __name__ == "__main__":
    sys.exit(main())
