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
    assert printed[0] == "l2*m2*(3*l1*cos(q2) + 2*l2)/6"          # m12 of two uniform rods
    assert printed[1] == "l1**2*m1/3"                              # a rod about its end
    assert float(printed[2]) < 1e-12                     # the balance (7) is zero
    assert printed[3] == "-g*l2*m2*cos(q1 + q2)/2"
    for shown in printed[:2] + printed[3:]:
        assert shown in code, f"README comment does not show {shown!r}"
    assert "m111 = " + printed[1] in code


def _links(src, text):
    """(folder the link is read from, target) of every Markdown link of a source: a course
    source's English cells are read in course/, its Russian cells in course/ru/ (the editions)."""
    if src.parent != ROOT / "notebooks" / "course":
        return [(src.parent, t) for t in re.findall(r"\]\(([^)#\s]+)\)", text)]
    import jupytext
    out = []
    for cell in jupytext.reads(text, fmt="md:myst").cells:
        base = ROOT / "course" / cell.metadata["lang"] if "lang" in cell.metadata else ROOT / "course"
        out += [(base, t) for t in re.findall(r"\]\(([^)#\s]+)\)", cell.source)]
    return out


def test_method_description_is_in_the_repository():
    """The method description the README and the notebooks link to is the project's own
    docs/method.md — every relative link of the README and of the course resolves inside the
    repository, and docs/method.md walks through the paper's equations (1)–(23)."""
    method = (ROOT / "docs" / "method.md").read_text(encoding="utf-8")
    numbers = {int(n) for n in re.findall(r"\((\d{1,2})\)", method)}
    assert set(range(1, 24)) <= numbers, f"docs/method.md lacks equations {sorted(set(range(1, 24)) - numbers)}"
    sources = [ROOT / "README.md"] + sorted((ROOT / "notebooks" / "course").glob("*.md"))
    linked = 0
    for src in sources:
        text = src.read_text(encoding="utf-8")
        assert "shared/paper" not in text and "METHOD.md" not in text, f"{src.name} points outside the repository"
        for base, target in _links(src, text):
            if "://" in target:
                continue
            path = (base / target).resolve()
            assert path.exists(), f"{src.name}: the link {target} goes nowhere"
            assert ROOT in path.parents or path == ROOT, f"{src.name}: {target} is outside the repository"
            linked += target.endswith("method.md")
    assert linked >= 5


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
