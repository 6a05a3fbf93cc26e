"""The documentation runs: the README's ten-line example prints what its comments say, and the
docstring examples of the core modules pass (the analysis modules' are in test_extrema.py)."""
from __future__ import annotations

import contextlib
import doctest
import importlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _readme_example():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"## Ten lines of Python\s+```python\n(.*?)```", text, re.S)
    assert m, "README: the '## Ten lines of Python' block is missing"
    return m.group(1)


def test_readme_ten_line_example_runs_and_prints_what_it_says():
    code = _readme_example()
    lines = [l for l in code.splitlines() if l.strip()]
    assert len(lines) <= 10, f"the 'ten lines' are {len(lines)}"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    printed = out.getvalue().splitlines()
    # each print's output is the text its comment promises (the README stays truthful)
    assert printed[0] == "m3*(l2 + l3*cos(q3) + q2)**2"
    assert printed[1] == "-l3*m3*(l2 + l3*cos(q3) + q2)*sin(q3)"
    assert float(printed[2]) < 1e-12                     # the balance (7) is zero
    assert printed[3] == "Matrix([[0], [0], [-g*l3*m3*cos(q3)]])"
    for shown in (printed[0], printed[1].lstrip("-").split("*")[0], printed[3]):
        assert shown in code, f"README comment does not show {shown!r}"
    assert "k312 = " + printed[1] in code


def _modules():
    import pkgutil
    import lelib
    return sorted(m.name for m in pkgutil.walk_packages(lelib.__path__, "lelib.")
                  if not m.name.endswith("__main__"))


#: the method's modules: each shows a worked example of its formulas
CORE = {"lelib.transforms", "lelib.bodies", "lelib.model", "lelib.kinematics", "lelib.dynamics",
        "lelib.loads", "lelib.notation", "lelib.models", "lelib.paper", "lelib.expressions"}


@pytest.mark.parametrize("module", _modules())
def test_docstring_examples_of_every_module(module):
    """Every module's examples run (found by walking the package, so none is forgotten)."""
    mod = importlib.import_module(module)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert res.failed == 0, res
    assert res.attempted > 0 or module not in CORE, f"{module} shows no example"
