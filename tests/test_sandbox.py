"""The grading sandbox (lelib.grading.sandbox): real kernels in bubblewrap, talked to over ZMQ ipc,
attacked the way a submission would attack the grader.

Every kernel here is a real ipykernel started by a jupyter_client KernelManager through
the sandbox launcher, cold (``python -m lelib.grading.kernel`` inside) and warm (forked
from the preloaded zygote of lelib.grading.kernel, the child entering the sandbox).  Without bubblewrap these tests fail
and say how to install it (``.ci/run`` installs it) — they are never skipped.
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import time

import pytest
from jupyter_client.kernelspec import KernelSpec
from jupyter_client.manager import KernelManager

from lelib.grading import kernel as gk
from lelib.grading import sandbox as sb

import procs

PY = sys.executable
SECRET = "course-secret-7f3a"


@pytest.fixture(scope="module", autouse=True)
def bubblewrap():
    reason = sb.unavailable_reason()
    if reason:
        pytest.fail(f"the grading sandbox cannot run here: {reason} (CI's .ci/run installs bubblewrap)",
                    pytrace=False)


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """A fake course directory the kernel must not reach: a gradebook and a secret."""
    d = tmp_path_factory.mktemp("course")
    (d / "gradebook.db").write_text(SECRET)
    (d / "source").mkdir()
    (d / "source" / "hidden_tests.py").write_text(SECRET)
    return d


def _gone(uid, within=10.0):
    """Wait until no process of ``uid`` is left; return those still there."""
    deadline = time.monotonic() + within
    while True:
        left = procs.pids_of({uid})
        if not left or time.monotonic() > deadline:
            return [(p, open(f"/proc/{p}/stat").read().split(")")[1].split()[0]) for p in left
                    if os.path.exists(f"/proc/{p}")]
        time.sleep(0.1)


# ---------------------------------------------------------------------------------------
# kernels
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def zygote(tmp_path_factory):
    """A warm-kernel zygote (preloads ipykernel, sympy, numpy, lelib) whose children
    enter a sandbox before they become kernels."""
    d = tmp_path_factory.mktemp("zygote")
    # its environment is what a kernel's /proc/self/environ shows: nothing of the grader
    proc, path = gk.start_zygote(str(d), env=sb.kernel_env({}))
    yield path
    proc.kill()
    proc.wait()


class Kernel:
    """A sandboxed kernel and a client; ``run(code)`` returns (stdout, error name)."""

    def __init__(self, workdir, zygote=None, limits=None, env=None, log=None):
        self.runtime = tempfile.mkdtemp(prefix="sbx-rt-")
        launcher = [PY, "-S", sb.LAUNCHER, "kernel", "-f", "{connection_file}"]
        if zygote:
            launcher += ["--zygote", zygote]
        if limits:
            launcher += ["--limits", json.dumps(limits)]
        argv = launcher + ["--", PY, "-m", gk.__name__, "-f", "{connection_file}"]
        spec = KernelSpec(argv=argv, display_name="sandboxed", language="python",
                          env=dict(env or {}, LELIB_GRADING="1"))

        class Manager(KernelManager):
            @property
            def kernel_spec(self):
                return spec

        self.km = Manager(transport="ipc", connection_file=os.path.join(self.runtime, "kernel.json"))
        kw = {"stderr": log, "stdout": log} if log else {}
        self.km.start_kernel(cwd=str(workdir), **kw)
        self.kc = self.km.client()
        self.kc.start_channels()
        self.kc.wait_for_ready(timeout=120)
        self.uid = sb.UID_BASE + self.km.provisioner.pid     # the launcher's pid names the uid

    def run(self, code, timeout=60):
        out, err = [], []

        def hook(msg):
            c = msg["content"]
            if msg["msg_type"] == "stream":
                out.append(c["text"])
            elif msg["msg_type"] == "error":
                err.append(f"{c['ename']}: {c['evalue']}")

        self.kc.execute_interactive(textwrap.dedent(code), timeout=timeout, output_hook=hook,
                                    allow_stdin=False)
        return "".join(out), (err[0] if err else None)

    def value(self, expr, timeout=60):
        out, err = self.run(f"import os, json as _j; print('@@' + _j.dumps({expr}))", timeout)
        assert err is None, err
        return json.JSONDecoder().raw_decode(out.split("@@", 1)[1])[0]

    def close(self):
        if self.runtime is None:
            return
        self.kc.stop_channels()
        if self.km.has_kernel:
            self.km.shutdown_kernel(now=True)
        shutil.rmtree(self.runtime, ignore_errors=True)
        self.runtime = None


@pytest.fixture(params=["cold", "warm"])
def kernel(request, tmp_path, course):
    work = tmp_path / "submission"
    work.mkdir()
    (work / "ps1.ipynb").write_text("{}")
    (work / "data.txt").write_text("the student's data")
    os.environ["LELIB_TEST_GRADER_SECRET"] = SECRET        # in the grader's environment
    try:
        z = request.getfixturevalue("zygote") if request.param == "warm" else None
        k = Kernel(work, zygote=z, env={"GRADER_TOKEN": SECRET})
    finally:
        del os.environ["LELIB_TEST_GRADER_SECRET"]
    k.work, k.course, k.mode, k.zygote = work, course, request.param, z
    yield k
    k.close()


# ---------------------------------------------------------------------------------------
# what the kernel sees
# ---------------------------------------------------------------------------------------
def test_kernel_sees_only_its_copy(kernel):
    hidden = [str(kernel.course / "gradebook.db"), str(kernel.course / "source"), str(kernel.course),
              "/etc/shadow", "/etc/hostname", os.path.dirname(os.path.dirname(sb.__file__)) + "/assignments"]
    v = kernel.value(f"""{{
        "uid": os.getuid(), "cwd": os.getcwd(), "files": sorted(os.listdir(".")),
        "data": open("data.txt").read(),
        "hidden": [os.path.exists(p) for p in {hidden!r}],
        "init": open("/proc/1/cmdline").read().split(chr(0))[0],
        "procs": sorted(open(f"/proc/{{p}}/cmdline").read().split(chr(0))[0]
                        for p in os.listdir("/proc") if p.isdigit()),
        "environ": open("/proc/self/environ").read(),
        "env": dict(os.environ),
        "tmp": sorted(os.listdir("/tmp")),
        "hostname": __import__("socket").gethostname(),
    }}""".replace("\n", " "))
    assert v["uid"] == sb.INSIDE_UID
    # the notebook under grading (the instructor's version, hidden tests included) is not there
    assert v["cwd"] == sb.WORK and v["files"] == ["data.txt"]
    assert v["data"] == "the student's data"
    assert v["hidden"] == [False] * len(hidden)
    assert os.path.basename(v["init"]) == "bwrap"                # its own init, not the grader
    # only the sandbox's own processes: bwrap's init, the holder (sh/cat), the kernel
    names = [os.path.basename(c) for c in v["procs"]]
    assert len(names) == 3 and "bwrap" in names and "cat" in names, names
    assert SECRET not in v["environ"] and SECRET not in json.dumps(v["env"])
    assert "LELIB_TEST_GRADER_SECRET" not in v["env"] and "GRADER_TOKEN" not in v["env"]
    assert v["env"]["HOME"] == sb.HOME and v["env"]["TMPDIR"] == sb.TMP
    assert v["env"]["PATH"].split(":")[0] == os.path.dirname(PY)      # the kernel's own Python first
    # its own /tmp: nothing of the host's, only the mount points of an environment under /tmp
    env_under_tmp = {p.split("/")[2] for p in sb.readonly_paths() if p.startswith("/tmp/")}
    assert set(v["tmp"]) <= {"matplotlib", "jupyter"} | env_under_tmp, v["tmp"]
    assert v["hostname"] == "sandbox"


def test_grader_home_is_absent(kernel):
    """Of the grader's home, at most the directories leading to the Python environment."""
    home = os.path.expanduser("~")
    seen = kernel.value(f"os.path.isdir({home!r}) and sorted(os.listdir({home!r}))")
    for name in seen or []:
        assert os.path.realpath(sys.base_prefix).startswith(os.path.join(home, name) + os.sep) or \
            os.path.realpath(sys.prefix).startswith(os.path.join(home, name) + os.sep), name
    assert len(seen or []) <= 2


def test_kernel_cannot_write_outside_its_copy(kernel):
    from lelib.grading.preprocessors import verifyanswers
    from lelib.teach import checker
    targets = [checker.__file__, verifyanswers.__file__, gk.__file__,
               os.path.join(sys.prefix, "lib", "poison.pth"),
               os.path.join(sys.base_prefix, "lib", "poison.py"),
               str(kernel.course / "gradebook.db"), "/usr/poison", "/poison", "/etc/passwd", "/dev/poison",
               "/box/poison", "/box/run/k-poison"]
    out, err = kernel.run(f"""
        import errno, os
        for p in {targets!r}:
            try:
                open(p, "a").write("poison")
                print("WROTE", p)
            except OSError as e:
                print("refused", p, errno.errorcode[e.errno])
        for a, b in [("/box/run", "/box/run2"), ("/box/work", "/box/work2")]:
            try:                                    # its sockets' directory is not its own
                os.rename(a, b)
                print("WROTE", a)
            except OSError as e:
                print("refused", a, errno.errorcode[e.errno])
        try:
            os.symlink("/run", "/box/run/k-1")
            print("WROTE /box/run")
        except OSError as e:
            print("refused", "/box/run", errno.errorcode[e.errno])
        open("mine.txt", "w").write("ok")
        print("own", open("mine.txt").read())
        """)
    assert err is None, err
    assert "WROTE" not in out and out.count("refused") == len(targets) + 3
    assert "own ok" in out
    # the host's submission directory and the course are unchanged
    assert sorted(os.listdir(kernel.work)) == ["data.txt", "ps1.ipynb"]
    assert (kernel.course / "gradebook.db").read_text() == SECRET
    for p in (checker.__file__, verifyanswers.__file__, gk.__file__):
        assert "poison" not in open(p).read()


def test_no_network(kernel):
    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    srv.setblocking(False)
    port = srv.getsockname()[1]
    abstract = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    abstract.bind(b"\0lelib-test-" + str(os.getpid()).encode())
    abstract.listen(4)
    abstract.setblocking(False)
    try:
        out, err = kernel.run(f"""
            import socket
            for fam, addr in [(socket.AF_INET, ("127.0.0.1", {port})),
                              (socket.AF_UNIX, b"\\0lelib-test-{os.getpid()}")]:
                s = socket.socket(fam, socket.SOCK_STREAM)
                s.settimeout(3)
                try:
                    s.connect(addr)
                    print("CONNECTED")
                except OSError as e:
                    print("refused", type(e).__name__)
            print(sorted(n for _, n in socket.if_nameindex()))
            """)
        assert err is None, err
        assert "CONNECTED" not in out and out.count("refused") == 2
        assert "['lo']" in out                                     # no other interface
        for s in (srv, abstract):
            with pytest.raises(BlockingIOError):                   # nobody knocked
                s.accept()
    finally:
        srv.close()
        abstract.close()


# ---------------------------------------------------------------------------------------
# limits and the end of every process
# ---------------------------------------------------------------------------------------
def test_fork_bomb_is_stopped_and_others_unaffected(kernel, tmp_path):
    out, err = kernel.run("""
        import os, time
        kids = 0
        try:
            while True:
                p = os.fork()
                if p == 0:
                    try:
                        while True:
                            os.fork()                  # the children bomb too
                    except OSError:
                        pass
                    time.sleep(600)
                    os._exit(0)
                kids += 1
        except OSError as e:
            print("stopped after", kids, "errno", e.errno)
        """, timeout=120)
    assert err is None, err
    assert "stopped after" in out and "errno 11" in out            # EAGAIN: RLIMIT_NPROC
    bombed = procs.pids_of({kernel.uid})
    assert 10 < len(bombed) <= sb.Limits().processes
    # the bomb took only its own sandbox's budget: another submission's sandbox forks
    # normally (the bombed kernel itself can start no thread until it is restarted)
    with sb.start(limits=sb.Limits(processes=32)) as other:
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:
            try:
                os.close(r)
                sb.enter(other.spec(), stdio=w)
                os.execv(PY, [PY, "-S", "-c", "import os\nfor i in range(8):\n  p = os.fork()\n"
                              "  if p == 0: os._exit(0)\n  os.waitpid(p, 0)\nprint('forked 8')"])
            finally:
                os._exit(127)
        os.close(w)
        assert os.fdopen(r).read().strip() == "forked 8"
        os.waitpid(pid, 0)
    kernel.close()
    assert _gone(kernel.uid) == []                                 # the bomb is gone


def test_disk_and_file_size_are_capped(tmp_path, zygote):
    work = tmp_path / "w"
    work.mkdir()
    k = Kernel(work, zygote=zygote, limits={"disk_mb": 24, "file_mb": 8, "shm_mb": 4})
    try:
        out, err = k.run("""
            import errno, os
            def fill(path, chunk=1 << 20, n=64):
                written = 0
                try:
                    with open(path, "wb") as fh:
                        for _ in range(n):
                            fh.write(b"x" * chunk); fh.flush(); written += chunk
                except OSError as e:
                    return written >> 20, errno.errorcode[e.errno]
                return written >> 20, None
            print("big", fill("big.bin"))                   # one file: RLIMIT_FSIZE
            res = [fill(f"/tmp/f{i}.bin") for i in range(5)]  # many files: the tmpfs size
            print("many", res)
            print("shm", fill("/dev/shm/x"))
            st = os.statvfs("/box")
            print("box_mb", st.f_blocks * st.f_frsize >> 20)
            """)
        assert err is None, err
        assert "big (8, 'EFBIG')" in out                           # the kernel survives SIGXFSZ
        many = eval(out.split("many ", 1)[1].split("\n", 1)[0])
        assert any(e == "ENOSPC" for _, e in many) and sum(m for m, _ in many) <= 24
        assert "shm (" in out and "'ENOSPC')" in out.split("shm ", 1)[1].split("\n")[0]
        assert "box_mb 24" in out
        assert k.value("'alive'") == "alive"
    finally:
        k.close()
    assert sorted(os.listdir(work)) == []                          # nothing came back to the host


def test_memory_open_files_and_cpu_limits(tmp_path, zygote):
    k = Kernel(tmp_path, zygote=zygote, limits={"memory_mb": 1024, "open_files": 256, "cpu_s": 2})
    try:
        out, err = k.run("x = bytearray(2 << 30)")
        assert err and err.startswith("MemoryError")
        out, err = k.run("""
            fs = []
            try:
                for i in range(1000):
                    fs.append(open("/dev/null"))
            except OSError as e:
                print("opened", len(fs), e.errno)
            for f in fs: f.close()
            """)
        assert err is None and "errno" not in out and "opened" in out
        assert 150 < int(out.split()[1]) < 256 and out.split()[2] == "24"  # EMFILE
        t0 = time.monotonic()
        k.kc.execute("while True: pass")
        deadline = time.monotonic() + 30
        while k.km.is_alive() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not k.km.is_alive()                                   # SIGXCPU after 2 s of CPU
        assert _gone(k.uid) == []
    finally:
        k.close()


def test_wall_time_ends_the_sandbox(tmp_path, zygote):
    t0 = time.monotonic()
    k = Kernel(tmp_path, zygote=zygote, limits={"wall_s": 10})     # a start under load fits
    try:
        assert k.value("2 * 21") == 42
        assert k.km.is_alive()
        deadline = t0 + 40
        while k.km.is_alive() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not k.km.is_alive() and time.monotonic() - t0 >= 10
        assert k.km.provisioner.process.returncode == 124
        assert _gone(k.uid) == []
    finally:
        k.close()


def test_detached_child_ends_with_the_kernel(kernel):
    out, err = kernel.run("""
        import subprocess, sys
        # a double fork into a new session: the classic daemon that outlives its parent
        subprocess.Popen([sys.executable, "-c", "import os, time\\n"
                          "if os.fork(): os._exit(0)\\n"
                          "os.setsid()\\n"
                          "time.sleep(600)"], start_new_session=True).wait()
        print("detached")
        """)
    assert err is None and "detached" in out
    time.sleep(0.5)
    before = procs.pids_of({kernel.uid})
    assert len(before) >= 2                                        # the kernel and the daemon
    kernel.close()
    time.sleep(0.5)
    assert _gone(kernel.uid) == []
    assert not any(os.path.exists(f"/proc/{p}") for p in before)


def test_detached_child_cannot_write_after_the_sandbox_ends(tmp_path):
    """From outside: a marker file the daemon would write after its kernel has ended."""
    outside = tmp_path / "outside"
    outside.mkdir()
    os.chmod(outside, 0o777)
    marker = outside / "marker"
    fd = os.open(outside, os.O_RDONLY | os.O_DIRECTORY)
    box = sb.start(limits=sb.Limits(processes=16))
    pid = os.fork()
    if pid == 0:                                    # the kernel: keeps a way out (an open
        try:                                        # directory) to show that it is killed
            sb.enter(box.spec(), keep_fds=[fd])
            os.execv(PY, [PY, "-S", "-c", textwrap.dedent(f"""
                import os, time
                if os.fork() == 0:
                    os.setsid()
                    if os.fork() == 0:
                        time.sleep(2)
                        os.close(os.open("marker", os.O_CREAT | os.O_WRONLY, dir_fd={fd}))
                        os._exit(0)
                    os._exit(0)
                time.sleep(0.3)
                os.close(os.open("started", os.O_CREAT | os.O_WRONLY, dir_fd={fd}))
                """)])
        finally:
            os._exit(127)
    os.close(fd)
    os.waitpid(pid, 0)                              # the kernel has ended; its daemon sleeps
    assert (outside / "started").exists()
    daemon = procs.pids_of({box.uid})
    assert len(daemon) == 1
    box.kill()                                      # what the launcher does when a kernel ends
    time.sleep(3)
    assert not marker.exists()
    assert not os.path.exists(f"/proc/{daemon[0]}")


def test_killing_its_parent_hurts_nothing_outside(kernel):
    launcher = kernel.km.provisioner.process
    out, err = kernel.run("import os; print(os.getppid())")
    assert out.strip() == "0"                       # the parent is outside: not even visible
    try:
        kernel.run("""
            import os, signal
            for pid in (1, -1):
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError as e:
                    print(pid, e.errno)
            os.kill(os.getppid(), signal.SIGKILL)
            """, timeout=10)
    except Exception:
        pass
    deadline = time.monotonic() + 20
    while kernel.km.is_alive() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not kernel.km.is_alive()                 # it killed itself ...
    assert os.getpid() and launcher.returncode is not None
    assert _gone(kernel.uid) == []         # ... and its sandbox ended
    # ... and the grader's side still works: a new kernel of the same mode starts
    k2 = Kernel(kernel.work, zygote=kernel.zygote if kernel.mode == "warm" else None)
    try:
        assert k2.value("6 * 7") == 42
    finally:
        k2.close()


def test_interrupt_reaches_the_kernel(kernel):
    """The kernel manager's SIGINT (nbgrader's interrupt on a cell time-out) arrives once."""
    msg_id = kernel.kc.execute("import time\ntry:\n    time.sleep(60)\nexcept KeyboardInterrupt:\n"
                               "    time.sleep(1)\n    print('interrupted once')")
    time.sleep(1.5)
    kernel.km.interrupt_kernel()
    deadline = time.monotonic() + 20
    out = ""
    while time.monotonic() < deadline:
        try:
            m = kernel.kc.get_iopub_msg(timeout=1)
        except Exception:
            continue
        if m["parent_header"].get("msg_id") != msg_id:
            continue
        if m["msg_type"] == "stream":
            out += m["content"]["text"]
        if m["msg_type"] == "error":
            out += m["content"]["ename"]
        if m["msg_type"] == "status" and m["content"]["execution_state"] == "idle":
            break
    assert out.strip() == "interrupted once"
    assert kernel.value("'still here'") == "still here"


def test_warm_kernel_cannot_reach_its_zygote(zygote, tmp_path):
    k = Kernel(tmp_path, zygote=zygote)
    try:
        v = k.value(f"""{{"sock": os.path.exists({zygote!r}),
                         "dir": os.path.exists({os.path.dirname(zygote)!r}),
                         "pids": sorted(int(p) for p in os.listdir("/proc") if p.isdigit()),
                         "cmdline": open("/proc/self/cmdline").read(),
                         "environ": open("/proc/self/environ").read()}}""")
        assert v["sock"] is False and v["dir"] is False and len(v["pids"]) <= 4
        # what it inherited from the zygote names nothing of the grader's
        assert os.path.dirname(zygote) not in v["cmdline"] + v["environ"]
        assert "zygote\0-" in v["cmdline"]
    finally:
        k.close()


# ---------------------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------------------
def test_missing_bubblewrap_says_how_to_install(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.setattr(sb, "_REASON", [])     # the cached probe: probe again
    reason = sb.unavailable_reason()
    assert "bubblewrap" in reason and "apt-get install bubblewrap" in reason
    with pytest.raises(sb.SandboxUnavailable, match="apt-get install bubblewrap"):
        sb.require()
    with pytest.raises(sb.SandboxUnavailable, match="apt-get install bubblewrap"):
        sb.start()


@pytest.mark.parametrize("field, value", [("memory_mb", -1), ("processes", "many"), ("disk_mb", 0),
                                          ("wall_s", True), ("open_files", 2.5)])
def test_bad_limits_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"Limits.{field}"):
        sb.Limits(**{field: value})


def test_files_outside_the_box_are_refused():
    with pytest.raises(ValueError, match="outside /box"):
        sb.start({"/usr/lib/evil.py": b"x"})


def test_hidden_paths_inside_mounts_are_covered():
    """A secret under a mounted directory (say the exchange under /usr/local) is hidden."""
    secret = tempfile.mkdtemp(prefix="lelib-test-secret-", dir=sys.prefix)
    try:
        with open(os.path.join(secret, "answers.txt"), "w") as fh:
            fh.write(SECRET)
        with sb.start(hide=[secret]) as box:
            assert os.listdir(box.host_path(secret)) == []
        with sb.start() as box:                                  # not hidden: visible
            assert os.listdir(box.host_path(secret)) == ["answers.txt"]
    finally:
        shutil.rmtree(secret)
