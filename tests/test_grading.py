"""Grading parts on their own: the answer wire format, the grading kernel's limits, and
SafeExecute surviving runaway cells.  The whole nbgrader pipeline is in
test_grading_pipeline.py."""
import io
import json
import os
import subprocess
import sys
import textwrap
import time
from contextlib import redirect_stdout

import nbformat
import numpy as np
import pytest
import sympy as sp

from lelib import answers
from lelib.grading.answers import AnswerFormatError, decode, encode, find_answers, parse_srepr, submit_answer

PY = sys.executable


# ---------------------------------------------------------------------------------------
# wire format
# ---------------------------------------------------------------------------------------
x = sp.Symbol("x", positive=True)
q3 = sp.Symbol("q3", real=True)


@pytest.mark.parametrize("value", [
    sp.cos(q3) ** 2 / 3 + x, sp.Matrix([[x, sp.pi], [sp.sqrt(2) * sp.I, sp.Float(0.1)]]),
    sp.Rational(-7, 3), sp.E ** x, sp.atan2(x, q3), sp.Abs(q3), sp.oo, sp.Integer(-5),
    1, -2.5, 1 + 2j, "minimum", None, True, [1, x], (1.5, 2), np.array([[1.0, 2.0], [3.0, 4.0]]),
])
def test_roundtrip(value):
    back = decode(json.loads(json.dumps(encode(value))))
    if isinstance(value, np.ndarray):
        assert np.array_equal(back, value)
    elif isinstance(value, sp.MatrixBase):
        assert sp.Matrix(back) == value
    else:
        assert back == value and type(back) in (type(value), sp.Integer, sp.Rational, sp.Float) or \
            isinstance(value, sp.Basic) and back == value


def test_unserializable_values_keep_their_type_name():
    f = decode(encode(lambda: 0))
    assert callable(f)
    o = decode(encode(object()))
    assert "object" in repr(o)
    assert decode(encode(sp.Function("f")(x))).func.__name__ == "f"


@pytest.mark.parametrize("text,why", [
    ("__import__('os').system('true')", "only sympy constructors"),
    ("Symbol('x').subs", "unexpected syntax"),
    ("eval('1')", "'eval' is not a sympy constructor"),
    ("lambda: 0", "unexpected syntax"),
    ("[c for c in ()]", "unexpected syntax"),
    ("Pow(Integer(3), Integer(1000000000))", "too large"),
    ("Integer(10**10)", "malformed Integer"),
    ("Symbol('a b')", "identifiers"),
    ("Function('__import__')(Integer(1))", "function name"),
    ("Symbol('x', evil=lambda: 0)", "unexpected keyword"),
    ("Add(" * 500 + ")" * 500, "nested too deeply|not a valid"),
    ("x" * (answers.MAX_CHARS + 1), "too large"),
    ("Float('1', precision=10**9)", "literals"),
    ("Float('1', precision=100000)", "precision"),
])
def test_parse_srepr_rejects_anything_but_sympy(text, why, tmp_path):
    with pytest.raises(AnswerFormatError, match=why):
        parse_srepr(text)


def test_find_answers_reads_only_well_formed_marker_lines():
    buf = io.StringIO()
    with redirect_stdout(buf):
        print("noise @@lelib-answer@@ {}")
        submit_answer("m311", x ** 2)
        print("@@lelib-answer@@ {not json")
        print('@@lelib-answer@@ {"type": "str"}')            # no name
        submit_answer("m311", x ** 3)                      # the last one wins
        submit_answer("k", "max")
    got = find_answers(buf.getvalue())
    assert sorted(got) == ["k", "m311"]
    assert decode(got["m311"]) == x ** 3


def test_submit_answer_never_raises():
    class Broken:
        def __repr__(self):
            raise RuntimeError("no")

    buf = io.StringIO()
    with redirect_stdout(buf):
        submit_answer("a", Broken())
        submit_answer("b", sp.Symbol("y") ** (10 ** 7) + 0 * x)   # big but serializable
        submit_answer("c", "z" * 10 ** 6)
    got = find_answers(buf.getvalue())
    assert set(got) == {"a", "b", "c"}
    assert got["a"]["type"] == "other"


# ---------------------------------------------------------------------------------------
# the grading kernel: limits, dies with its parent
# ---------------------------------------------------------------------------------------
def test_memory_limit_turns_a_hog_into_memory_error():
    code = textwrap.dedent("""
        from lelib.grading.kernel import apply_limits
        apply_limits(memory_mb=600, cpu_s=60)
        try:
            hog = [b"x" * 2**26 for _ in range(40)]     # 2.5 GB, touched
            print("no limit")
        except MemoryError:
            print("MemoryError")
    """)
    out = subprocess.run([PY, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "MemoryError", out.stderr


def test_kernel_dies_with_its_parent(tmp_path):
    pidfile = tmp_path / "pid"
    armed = tmp_path / "armed"
    # the parent leaves only once the child has armed its watch (importing lelib takes
    # a while on a loaded machine)
    parent = textwrap.dedent(f"""
        import os, subprocess, sys, time
        child = subprocess.Popen([sys.executable, "-c",
            "from lelib.grading.kernel import _die_with_parent; _die_with_parent();"
            "open({str(armed)!r}, 'w').close();"
            "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); time.sleep(120)"])
        open({str(pidfile)!r}, "w").write(str(child.pid))
        for _ in range(600):
            if os.path.exists({str(armed)!r}):
                break
            time.sleep(0.05)
    """)
    subprocess.run([PY, "-c", parent], timeout=60)
    pid = int(pidfile.read_text())
    for _ in range(50):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(pid, 9)
        pytest.fail("the kernel outlived the process that launched it")


# ---------------------------------------------------------------------------------------
# SafeExecute: a runaway cell costs that cell only
# ---------------------------------------------------------------------------------------
@pytest.fixture
def zygote(tmp_path, monkeypatch):
    """A warm-kernel zygote, as lelib grade's workers start one."""
    from lelib.grading.kernel import start_zygote
    proc, sock = start_zygote(str(tmp_path))
    monkeypatch.setenv("LELIB_KERNEL_ZYGOTE", sock)
    yield proc
    proc.kill()
    proc.wait()


@pytest.mark.slow
@pytest.mark.parametrize("warm", [False, True], ids=["cold", "warm"])
def test_safe_execute_survives_hangs_crashes_and_hogs(tmp_path, warm, request, monkeypatch):
    from lelib.grading.preprocessors import GradingKernelManager, SafeExecute
    from traitlets.config import Config
    if warm:
        request.getfixturevalue("zygote")
    else:
        monkeypatch.delenv("LELIB_KERNEL_ZYGOTE", raising=False)
    cells = [
        "x = 41",
        "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\nwhile True:\n    pass",
        "x += 1\nprint(x)",
        "import os\nos._exit(3)",
        "print(x)",
        "hog = [b'x' * 2**26 for _ in range(40)]",
        "print('alive', x)",
        "while True:\n    pass",                                # interruptible: no restart
        "print('still', x)",
        "import ctypes\nctypes.string_at(0)",                     # segfault
        "print('after segfault', x)",
    ]
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    cfg = Config()
    cfg.Execute.timeout = 3
    cfg.GradingKernelManager.memory_limit_mb = 1200
    ex = SafeExecute(config=cfg)
    t0 = time.monotonic()
    nb, _ = ex.preprocess(nb, {"metadata": {"path": str(tmp_path)}})
    took = time.monotonic() - t0

    def text(i):
        return "".join(o.get("text", "") for o in nb.cells[i].outputs if o.output_type == "stream")

    def enames(i):
        return [o.ename for o in nb.cells[i].outputs if o.output_type == "error"]

    assert "CellTimeoutError" in enames(1)
    assert text(2).strip() == "42"                      # the state before the hang was replayed
    assert enames(3) == ["KernelDied"]
    assert text(4).strip() == "42"
    assert "MemoryError" in enames(5)
    assert text(6).strip() == "alive 42"
    assert enames(7) and "KernelDied" not in enames(7)
    assert text(8).strip() == "still 42"
    assert enames(9) == ["KernelDied"]
    assert text(10).strip() == "after segfault 42"
    assert ex._restarts == 3
    assert took < 120


@pytest.mark.slow
@pytest.mark.parametrize("sandboxed", ["0", "1"], ids=["proxy", "sandbox"])
def test_warm_kernels_are_fresh_and_die_with_their_proxy(zygote, tmp_path, sandboxed, monkeypatch):
    """Each forked kernel starts clean (no state, own random stream) and dies when killed —
    through the proxy (no sandbox) or the sandbox launcher."""
    import asyncio
    from lelib.grading import kernel, sandbox
    from lelib.grading.preprocessors import GradingKernelManager
    monkeypatch.setenv("LELIB_SANDBOX", sandboxed)

    async def one():
        km = GradingKernelManager(kernel_name="python3")
        launcher = sandbox.LAUNCHER if sandboxed == "1" else kernel.PROXY
        assert km.kernel_spec.argv[2] == launcher and os.path.exists(launcher)
        await km.start_kernel(cwd=str(tmp_path))
        kc = km.client()
        kc.start_channels()
        await kc.wait_for_ready(timeout=60)
        code = ("import os, random, sys; print(globals().get('leak'), 'sympy' in sys.modules, "
                "random.random(), os.environ.get('LELIB_GRADING'), os.getcwd()); leak = 1")
        out = []
        await kc.execute_interactive(code, output_hook=lambda m: out.append(m["content"].get("text", "")),
                                     timeout=60)
        kc.stop_channels()
        await km.shutdown_kernel(now=True)              # kills the proxy: the zygote kills the kernel
        return "".join(out).split()

    def kernels():
        r = subprocess.run(["ps", "-o", "pid=", "--ppid", str(zygote.pid)], capture_output=True, text=True)
        return r.stdout.split()

    seen = []
    for _ in range(2):
        seen.append(asyncio.run(one()))
        for _ in range(40):
            if not kernels():
                break
            time.sleep(0.1)
        assert kernels() == []
    cwd = sandbox.WORK if sandboxed == "1" else str(tmp_path)
    for words in seen:
        assert words[0] == "None" and words[1] == "True" and words[3] == "1" and words[4] == cwd
    assert seen[0][2] != seen[1][2]


def test_grading_kernel_manager_launches_the_limited_kernel(monkeypatch):
    monkeypatch.delenv("LELIB_KERNEL_ZYGOTE", raising=False)
    monkeypatch.setenv("LELIB_SANDBOX", "0")
    from lelib.grading.preprocessors import GradingKernelManager
    km = GradingKernelManager(kernel_name="python3")
    spec = km.kernel_spec
    assert spec.argv[:3] == [sys.executable, "-m", "lelib.grading.kernel"] and km.transport == "tcp"
    assert spec.env["LELIB_GRADING"] == "1" and spec.env["PYTHONWARNINGS"] == "ignore"
    assert spec.env["LELIB_KERNEL_MEMORY_MB"] == "4096"


def test_grading_kernel_manager_launches_it_in_a_sandbox(monkeypatch, tmp_path):
    """Sandboxed (the default where bubblewrap works, required by lelib grade): the launcher
    with the limits, the paths to hide, the kernel's command; ZMQ over ipc."""
    import json
    from traitlets.config import Config
    from lelib.grading import sandbox
    from lelib.grading.preprocessors import GradingKernelManager
    monkeypatch.delenv("LELIB_KERNEL_ZYGOTE", raising=False)
    monkeypatch.setenv("LELIB_SANDBOX", "1")
    cfg = Config()
    cfg.CourseDirectory.root = str(tmp_path)
    cfg.GradingKernelManager.process_limit = 64
    km = GradingKernelManager(kernel_name="python3", config=cfg)
    argv = km.kernel_spec.argv
    assert argv[:4] == [sys.executable, "-S", sandbox.LAUNCHER, "kernel"]
    assert argv[argv.index("--") + 1:] == [sys.executable, "-m", "lelib.grading.kernel", "-f", "{connection_file}"]
    limits = json.loads(argv[argv.index("--limits") + 1])
    assert limits["processes"] == 64 and limits["memory_mb"] == 4096
    assert argv[argv.index("--hide") + 1] == str(tmp_path)
    assert km.transport == "ipc"
    import asyncio
    asyncio.run(km.pre_start_kernel())               # the connection file, the sockets' place
    assert os.path.isdir(os.path.dirname(km.ip)) and len(km.ip) < 80
    asyncio.run(km.cleanup_resources())
    assert not os.path.exists(os.path.dirname(km.ip))


def test_submitted_names_reads_the_instructor_source():
    from lelib.grading.preprocessors import submitted_names
    src = '### BEGIN HIDDEN TESTS\nsubmit_answer("m111", m111)\nsubmit_answer(\'QG3\', QG3)\n' \
          '### END HIDDEN TESTS\nassert_answer("m111", m111)'
    assert submitted_names(src) == ["m111", "QG3"]
    assert submitted_names("assert x == 1") == []


def test_verdicts_come_from_the_instructors_tests_never_from_the_kernel(caplog):
    """The instructor's test sources (kept in memory) decide: a test cell whose source hands no
    answer over scores 0 and is logged, whatever the submission's copy says or printed; a
    submitted answer is checked in the grader; an output claiming success counts for nothing."""
    import logging
    from nbgrader.utils import determine_grade
    from lelib.grading.instructor import remember
    from lelib.grading.preprocessors import VerifyAnswers
    from lelib.grading.preprocessors.verifyanswers import UNVERIFIABLE

    def cell(gid, grade, solution, source):
        return {"cell_type": "code", "source": source, "checksum": "", "locked": not solution, "grade": grade,
                "solution": solution, "task": False, "points": 1.0 if grade else None}
    remember("hostile-a", {"nb": {
        "answer_m111": cell("answer_m111", False, True, "m111 = ..."),
        "test_m111": cell("test_m111", True, False, 'submit_answer("m111", m111)'),
        "test_plain": cell("test_plain", True, False, "assert m111 == m111"),     # hands nothing over
    }})
    m1, R1 = sp.symbols("m1 R1", positive=True)     # as ps3's notebook declares them
    with redirect_stdout(io.StringIO()) as right:
        submit_answer("m111", m1 * R1 ** 2)             # ps3's m111
    with redirect_stdout(io.StringIO()) as wrong:
        submit_answer("m111", m1 * R1 ** 2 / 3)
    right, wrong = right.getvalue(), wrong.getvalue()

    def graded(gid, source, stdout):
        c = nbformat.v4.new_code_cell(source)
        c.metadata["nbgrader"] = {"grade": True, "grade_id": gid, "locked": True, "points": 1,
                                  "schema_version": 3, "solution": False, "task": False}
        c.outputs = [nbformat.v4.new_output("stream", name="stdout", text=stdout)]
        return c
    nb = nbformat.v4.new_notebook(cells=[
        graded("test_m111", 'submit_answer("m111", m111)', right),
        graded("test_plain", 'submit_answer("m111", m111)', right + "all tests passed\n"),  # edited copy
        graded("test_m111", "print('ok')", wrong),                                         # wrong answer
    ])
    resources = {"nbgrader": {"assignment": "hostile-a", "notebook": "nb", "student": "s", "db_url": None}}
    pp = VerifyAnswers()
    pp.log = logging.getLogger("verify-test")
    with caplog.at_level(logging.WARNING, logger="verify-test"):
        nb, _ = pp.preprocess(nb, resources)
    scores = [determine_grade(c, pp.log)[0] for c in nb.cells]
    assert scores == [1, 0, 0]
    assert [o.output_type for o in nb.cells[1].outputs] == ["error"]
    assert "could not be checked by the grader" in nb.cells[1].outputs[0].evalue
    assert any(UNVERIFIABLE in r.getMessage() and "test_plain" in r.getMessage() for r in caplog.records)
    assert all("all tests passed" not in o.get("text", "") for o in nb.cells[1].outputs)


def test_lelib_grade_refuses_to_run_without_the_sandbox(tmp_path):
    """No bubblewrap on PATH: one line saying why and how to install it, exit 2, nothing run."""
    env = dict(os.environ, PATH=os.path.dirname(sys.executable))
    r = subprocess.run([PY, "-m", "lelib", "grade", "ps3-coefficients", "--course-dir", str(tmp_path)],
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "no sandbox" in r.stderr and "apt-get install bubblewrap" in r.stderr
    assert "--no-sandbox" in r.stderr and "hidden tests" in r.stderr
    assert os.listdir(tmp_path) == []
    # --no-sandbox goes on (here to the missing gradebook)
    r = subprocess.run([PY, "-m", "lelib", "grade", "ps3-coefficients", "--course-dir", str(tmp_path),
                        "--no-sandbox"], capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 2 and "gradebook.db does not exist" in r.stderr


def test_lelib_grade_bad_input_is_one_line_and_exit_2(tmp_path):
    def run(*args):
        r = subprocess.run([PY, "-m", "lelib", "grade", *args], capture_output=True, text=True, timeout=120)
        return r.returncode, r.stderr.strip()

    code, err = run("ps3-coefficients", "--course-dir", str(tmp_path / "nope"))
    assert code == 2 and err.count("\n") == 0 and "is not a directory" in err
    code, err = run("ps3-coefficients", "--course-dir", str(tmp_path))
    assert code == 2 and "gradebook.db does not exist" in err and "generate_assignment" in err
    code, err = run("ps3 coefficients", "--course-dir", str(tmp_path))
    assert code == 2 and "assignment id" in err
    code, err = run("ps3-coefficients", "--course-dir", str(tmp_path), "--workers", "0")
    assert code == 2 and "--workers" in err
