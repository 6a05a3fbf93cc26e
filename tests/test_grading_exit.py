"""exit(), quit(), sys.exit() and raise SystemExit in a graded notebook: each is an error in
its own cell, the kernel lives on, the next cells run (cold and warm grading kernels)."""
import nbformat
import pytest
from test_grading import zygote  # noqa: F401 - the warm-kernel fixture, shared

CELLS = ["x = 41", "exit()", "x += 1\nprint(x)", "quit()", "print(x)", "raise SystemExit(3)",
         "import sys\nsys.exit(0)", "print('alive', x)"]


@pytest.mark.slow
@pytest.mark.parametrize("warm", [False, True], ids=["cold", "warm"])
def test_exit_is_an_error_in_its_cell(tmp_path, warm, request, monkeypatch):
    from traitlets.config import Config
    from lelib.grading.preprocessors import SafeExecute
    if warm:
        request.getfixturevalue("zygote")
    else:
        monkeypatch.delenv("LELIB_KERNEL_ZYGOTE", raising=False)
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in CELLS])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    cfg = Config()
    cfg.Execute.timeout = 20
    ex = SafeExecute(config=cfg)
    for _ in range(2):                                   # the same outcome every time
        out, _ = ex.preprocess(nbformat.from_dict(nb), {"metadata": {"path": str(tmp_path)}})

        def errors(i):
            return [(o.ename, o.evalue) for o in out.cells[i].outputs if o.output_type == "error"]

        def text(i):
            return "".join(o.get("text", "") for o in out.cells[i].outputs if o.output_type == "stream")

        assert [e for e, _ in errors(1)] == ["SystemExit"] and "graded notebook" in errors(1)[0][1]
        assert text(2).strip() == "42"
        assert [e for e, _ in errors(3)] == ["SystemExit"]
        assert text(4).strip() == "42"
        assert errors(5) == [("SystemExit", "3")]
        assert [e for e, _ in errors(6)] == ["SystemExit"]
        assert text(7).strip() == "alive 42"
        assert all(e != "KernelDied" for c in range(len(CELLS)) for e, _ in errors(c))
    assert ex._restarts == 0
