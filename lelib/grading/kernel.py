"""The kernel that runs a submission during autograding: an IPython kernel with limits.

``python -m lelib.grading.kernel -f CONNECTION_FILE`` starts an ordinary ipykernel
after

* capping its address space (``LELIB_KERNEL_MEMORY_MB``, default 4096): a memory hog
  gets ``MemoryError`` in its own cell instead of exhausting the machine;
* capping its CPU time (``LELIB_KERNEL_CPU_S``, default 900 s): a kernel that survives
  its grader still stops;
* disabling core dumps (a crash leaves no multi-GB file);
* tying its life to the grader: ``PR_SET_PDEATHSIG`` (Linux) and a watchdog thread
  end it when the process that launched it dies, so a killed grading worker never
  leaves a runaway kernel behind;
* silencing warnings (``PYTHONWARNINGS=ignore``): anything on stderr in a test cell
  would cost points in nbgrader's own scoring.

It is launched by :class:`lelib.grading.kernelmanager.GradingKernelManager`, inside the
submission's sandbox (:mod:`lelib.grading.sandbox`) unless sandboxing is off (``lelib grade
--no-sandbox``, or bubblewrap missing under plain ``nbgrader autograde``).

**Warm kernels** (``lelib grade``): ``python -m lelib.grading.kernel zygote SOCKET`` (or ``-``:
the path on stdin)
starts a *zygote* that imports ipykernel, sympy, numpy and lelib once and then forks
one fresh kernel per request.  The kernel manager launches ``lelib/grading/proxy.py``
instead of a whole interpreter: the proxy asks the zygote for a kernel, forwards
signals to it (interrupts) and exits with it; when the proxy is killed the zygote kills
the kernel.  Every kernel is a fresh child of a process that never ran student code,
so nothing leaks from one submission to the next — only the imports are saved.  Sandboxed,
the launcher (:mod:`lelib.grading.sandbox`) starts the submission's sandbox first and asks
the zygote for a kernel *inside* it: the forked child enters the sandbox's namespaces
before it becomes the kernel, so each submission keeps a sandbox and a PID namespace of
its own at the speed of a fork.
"""
from __future__ import annotations

import importlib.util
import os
import sys
import threading
import time

from .exits import EXEC_LINE        # imported here: a warm zygote's children have it loaded


def _env_int(name, default):
    try:
        return int(os.environ.get(name, default))
    except ValueError:
        return int(default)


def apply_limits(memory_mb=None, cpu_s=None):
    """Address-space and CPU-time limits for this process (POSIX; no-op elsewhere)."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX
        return
    memory_mb = _env_int("LELIB_KERNEL_MEMORY_MB", 4096) if memory_mb is None else memory_mb
    cpu_s = _env_int("LELIB_KERNEL_CPU_S", 900) if cpu_s is None else cpu_s
    if memory_mb > 0:
        limit = memory_mb * 2 ** 20
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        if hard != resource.RLIM_INFINITY:
            limit = min(limit, hard)
        resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    if cpu_s > 0:
        soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
        lim = cpu_s if hard == resource.RLIM_INFINITY else min(cpu_s, hard)
        resource.setrlimit(resource.RLIMIT_CPU, (lim, hard))
    try:
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    except (ValueError, OSError):  # pragma: no cover
        pass


def _die_with_parent(parent=None):
    """End this process when ``parent`` (default: the current parent) dies."""
    parent = os.getppid() if parent is None else parent
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)      # PR_SET_PDEATHSIG
        except Exception:  # pragma: no cover - no libc / prctl
            pass
    if os.getppid() != parent:  # parent already gone between fork and prctl
        os._exit(1)

    getppid, sleep, exit_ = os.getppid, time.sleep, os._exit   # bound now: immune to patching

    def watch():
        while True:
            sleep(1.0)
            if getppid() != parent:
                exit_(1)

    threading.Thread(target=watch, name="lelib-parent-watchdog", daemon=True).start()


def _environment():
    os.environ.setdefault("PYTHONWARNINGS", "ignore")
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")                 # parallel graders share the cores
    os.environ.setdefault("MPLBACKEND", "Agg")
    import logging
    import warnings
    warnings.simplefilter("ignore")
    # ipykernel's "running over TCP without encryption" notice: the kernel talks only to
    # the local grader, and stderr noise is what this launcher exists to avoid
    logging.getLogger("IPKernelApp").addFilter(lambda r: "without encryption" not in r.getMessage())


def _ipykernel_argv(argv):
    """ipykernel's arguments, with ``exit()``'s one outcome installed at start-up
    (:mod:`.exits`) — here, where every grading kernel starts, cold or forked warm."""
    return list(argv) + [f"--IPKernelApp.exec_lines={[EXEC_LINE]!r}"]


def main(argv=None):
    """Apply the limits, then run ipykernel with ``argv``."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["zygote"]:
        # "-": the socket's path comes on stdin, so that no kernel forked from here finds
        # it in its /proc/self/cmdline
        return serve_zygote(sys.stdin.readline().strip() if argv[1] == "-" else argv[1])
    _environment()
    apply_limits()
    _die_with_parent()
    from ipykernel import kernelapp
    kernelapp.launch_new_instance(argv=_ipykernel_argv(argv))


# =======================================================================================
# warm kernels: a zygote that forks them
# =======================================================================================
#: this module's name for ``python -m`` (``__main__`` when run that way: then the spec's name)
_MODULE = (__spec__.name if __spec__ is not None else __name__)

PRELOAD = ("ipykernel.kernelapp", "ipykernel.ipkernel", "ipykernel.debugger",
           "IPython.core.interactiveshell", "IPython.core.completerlib", "IPython.core.debugger",
           "IPython.core.logger", "IPython.core.oinspect", "IPython.extensions.storemagic",
           "tornado.locks", "tornado.queues", "tornado.platform.asyncio", "psutil", "sqlite3", "pdb",
           "pydoc", "xmlrpc.client", "xmlrpc.server", "numpy", "numpy.random", "sympy",
           # what a course notebook imports first (resolved from this module's place, so a
           # move of the package cannot leave a stale name here)
           importlib.util.resolve_name("..", __package__),
           importlib.util.resolve_name("..teach.checker", __package__),
           importlib.util.resolve_name(".answers", __package__),
           importlib.util.resolve_name("..teach.exercises", __package__))
#: the stand-in process a kernel manager launches for a warm kernel (stdlib only, run with -S)
PROXY = os.path.join(os.path.dirname(os.path.abspath(__file__)), "proxy.py")


def _child(conn_fds, request, zygote, stdio=None):
    """In the forked child: become a fresh grading kernel for ``request`` (never returns).

    A request with a ``sandbox`` (:meth:`lelib.grading.sandbox.Sandbox.spec`) first enters
    that submission's sandbox — its namespaces, its uid, its limits, ``/box/work`` — with
    ``stdio`` as its stdout/stderr; the others run here, limited, in ``cwd``.
    """
    import random
    import signal
    import traceback
    try:
        for fd in conn_fds:
            try:
                os.close(fd)
            except OSError:
                pass
        boxed = "sandbox" in request
        if boxed:
            from . import sandbox
            sandbox.enter(request["sandbox"], stdio=stdio)
        else:
            os.setsid()                             # its own group: kill takes its children too
            os.chdir(request["cwd"])
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGCHLD, signal.SIGPIPE):
            signal.signal(sig, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        os.environ.clear()
        os.environ.update(request["env"])
        random.seed()                               # not the zygote's sequence
        sys.modules["numpy"].random.seed()
        if not boxed:                               # in a sandbox: its PID namespace and limits
            os.environ["JPY_PARENT_PID"] = str(zygote)   # ipykernel watches its real parent
            apply_limits()
            _die_with_parent(zygote)
        sys.argv = ["lelib-grading-kernel"] + list(request["argv"])
        from ipykernel import kernelapp
        kernelapp.launch_new_instance(argv=_ipykernel_argv(request["argv"]))
    except BaseException:
        try:
            os.write(2, f"lelib grading kernel: could not start:\n{traceback.format_exc()}".encode())
        except OSError:
            pass
    finally:
        os._exit(0)


def serve_zygote(path):
    """Preload, then fork a kernel for every proxy that connects to the unix socket ``path``."""
    import importlib
    import json
    import select
    import signal
    import socket
    _die_with_parent()                              # armed before the slow imports
    _environment()
    # no debugger in grading kernels: importing debugpy is half of a kernel's start-up
    if "debugpy" not in sys.modules:
        sys.modules["debugpy"] = None
    for mod in PRELOAD:
        importlib.import_module(mod)
    me = os.getpid()
    srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    srv.bind(path + ".tmp")
    os.rename(path + ".tmp", path)                  # appears only once it is ready
    srv.listen(16)
    kids = {}                                       # conn -> pid
    while True:
        ready, _, _ = select.select([srv] + list(kids), [], [], 0.2)
        for s in ready:
            if s is srv:
                conn, _ = srv.accept()
                buf, fds = b"", []
                while not buf.endswith(b"\n"):
                    chunk, got, _, _ = socket.recv_fds(conn, 1 << 16, 4)
                    fds += got
                    if not chunk:
                        break
                    buf += chunk
                try:
                    request = json.loads(buf)
                except ValueError:
                    request = None
                if not isinstance(request, dict):
                    conn.close()
                    for fd in fds:
                        os.close(fd)
                    continue
                pid = os.fork()
                if pid == 0:
                    _child([srv.fileno(), conn.fileno()] + [c.fileno() for c in kids] + fds[1:], request, me,
                           stdio=fds[0] if fds else None)
                for fd in fds:                      # the kernel's output pipe: the child's now
                    os.close(fd)
                kids[conn] = pid
                conn.sendall(json.dumps({"pid": pid}).encode() + b"\n")
            else:                                   # the proxy went away: so does its kernel
                if not s.recv(1):
                    _kill_group(kids.pop(s))
                    s.close()
        while True:                                 # reap, and tell the proxies
            try:
                pid, status = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                break
            if pid == 0:
                break
            for c, p in list(kids.items()):
                if p == pid:
                    try:
                        c.sendall(json.dumps({"exit": os.waitstatus_to_exitcode(status)}).encode() + b"\n")
                    except OSError:
                        pass
                    c.close()
                    del kids[c]


def _kill_group(pid):
    import signal
    for kill in (os.killpg, os.kill):
        try:
            kill(pid, signal.SIGKILL)
            return
        except OSError:
            continue


def start_zygote(directory, wait=True, env=None):
    """Start a zygote whose socket lives in ``directory``; returns (Popen, socket path).

    ``wait=False`` returns at once (see :func:`wait_zygote`): it preloads meanwhile.
    ``env``: its environment (default this process's) — a sandboxed kernel forked from it
    can read it in ``/proc/self/environ``, so ``lelib grade`` gives it a kernel's only.
    """
    import subprocess
    import tempfile
    path = os.path.join(directory, "zygote.sock")
    if len(path) > 100:                             # AF_UNIX path limit
        path = os.path.join(tempfile.mkdtemp(prefix="lz", dir="/tmp"), "z.sock")
    proc = subprocess.Popen([sys.executable, "-m", _MODULE, "zygote", "-"], env=env, cwd="/",
                            stdin=subprocess.PIPE)
    proc.stdin.write(path.encode() + b"\n")
    proc.stdin.close()
    if wait:
        wait_zygote(proc, path)
    return proc, path


def wait_zygote(proc, path, timeout=120):
    """Block until the zygote started by :func:`start_zygote` listens on ``path``."""
    deadline = time.monotonic() + timeout
    while not os.path.exists(path):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError("the warm-kernel zygote did not start")
        time.sleep(0.02)


if __name__ == "__main__":
    main()
