"""The package's shape: sub-packages depend only downward, no module reaches into another's
private names, module paths written as strings resolve, and the old import paths that
released notebooks and instructors' configs use keep working.

Parsed from the source (``ast``), so a new module is checked without being listed here.
"""
from __future__ import annotations

import ast
import copy
import importlib
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

import lelib

PKG = Path(lelib.__file__).resolve().parent

# which rooms a room may import from (the method's core is everything at the top level
# except the command line, the reproduction run and the package's own __init__)
ROOMS = {
    "core": {"core"},
    "analysis": {"core", "analysis"},
    "compiled": {"core", "compiled"},
    "viz": {"core", "analysis", "viz"},
    "teach": {"core", "analysis", "viz", "compiled", "teach"},
    "grading": {"core", "teach", "grading"},
    "entry": {"core", "analysis", "compiled", "viz", "teach", "grading", "entry"},
}
ENTRY = {"cli", "reproduce", "__init__", "__main__", "_moved"}


def _modules():
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).with_suffix("")
        parts = list(rel.parts)
        name = ".".join(["lelib"] + [p for p in parts if p != "__init__"])
        yield name, path, parts


def _is_module(name):
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:            # the parent is a module, not a package
        return False


def _room(parts):
    if len(parts) == 1:
        return "entry" if parts[0] in ENTRY else "core"
    return parts[0]


def _resolve(module_name, path, node):
    """Absolute module name of an ImportFrom (relative ones resolved against the file)."""
    if node.level == 0:
        return node.module or ""
    pkg = module_name if path.name == "__init__.py" else module_name.rpartition(".")[0]
    return importlib.util.resolve_name("." * node.level + (node.module or ""), pkg)


def _room_of(absname):
    parts = absname.split(".")[1:]
    if not parts:
        return "entry"                       # the package itself
    if len(parts) == 1 and (PKG / f"{parts[0]}.py").exists():
        return "entry" if parts[0] in ENTRY else "core"
    return parts[0]


def _lelib_imports(module_name, path, tree):
    """(absolute lelib module, names, node) for every import of a lelib module, at any depth."""
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = _resolve(module_name, path, node)
            if base == "lelib" or base.startswith("lelib."):
                yield base, [a.name for a in node.names], node
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "lelib" or a.name.startswith("lelib."):
                    yield a.name, [], node


def test_sub_packages_depend_only_downward():
    bad = []
    for name, path, parts in _modules():
        room = _room(parts)
        tree = ast.parse(path.read_text())
        for base, names, node in _lelib_imports(name, path, tree):
            targets = [base] if not names else [
                f"{base}.{n}" if _is_module(f"{base}.{n}") else base for n in names]
            for t in targets:
                if t == "lelib" and names == ["__version__"]:
                    continue
                if _room_of(t) not in ROOMS[room]:
                    bad.append(f"{path.relative_to(PKG)}:{node.lineno} ({room}) imports {t} "
                               f"({_room_of(t)})")
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_no_module_imports_another_modules_private_names():
    bad = []
    for name, path, parts in _modules():
        tree = ast.parse(path.read_text())
        modules = set()                       # local names bound to lelib modules
        for base, names, node in _lelib_imports(name, path, tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    modules.add((a.asname or a.name).split(".")[0] if not a.asname else a.asname)
                continue
            for a in node.names:
                private = a.name.startswith("_") and not a.name.startswith("__")
                is_mod = _is_module(f"{base}.{a.name}")
                if private and not is_mod:
                    bad.append(f"{path.relative_to(PKG)}:{node.lineno} imports {base}.{a.name}")
                if is_mod:
                    modules.add(a.asname or a.name)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in modules and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                bad.append(f"{path.relative_to(PKG)}:{node.lineno} uses {node.value.id}.{node.attr}")
    assert not bad, "private reach-ins:\n" + "\n".join(bad)


def test_the_checker_of_the_test_itself_sees_a_reach_in(tmp_path, monkeypatch):
    """The two checks above would report a module that does what they forbid."""
    src = "from ..dynamics import _secret\nfrom .. import dynamics as d\nx = d._hidden\n"
    tree = ast.parse(src)
    found = [(b, n) for b, n, _ in _lelib_imports("lelib.analysis.fake",
                                                  PKG / "analysis" / "fake.py", tree)]
    assert ("lelib.dynamics", ["_secret"]) in found and ("lelib", ["dynamics"]) in found


def test_module_paths_written_as_strings_resolve():
    from lelib.grading import grader, kernel, kernelmanager, sandbox
    for mod in kernel.PRELOAD:
        assert importlib.util.find_spec(mod) is not None, mod
    assert Path(kernel.PROXY).is_file() and Path(sandbox.LAUNCHER).is_file()
    assert kernel._MODULE == "lelib.grading.kernel" and grader._MODULE == "lelib.grading.grader"
    km = kernelmanager.GradingKernelManager(kernel_name="python3")
    argv = km.kernel_spec.argv
    assert (argv[1:3] == ["-m", "lelib.grading.kernel"] or argv[2] == kernel.PROXY
            or argv[2] == sandbox.LAUNCHER and argv[-4:-2] == ["-m", "lelib.grading.kernel"])
    # the worker's entry point is importable under the name the command line gives it
    assert callable(getattr(importlib.import_module(grader._MODULE), "worker_main"))


@pytest.mark.parametrize("old, new", sorted(lelib._moved.MOVED.items()))
def test_old_import_paths_serve_the_same_module(old, new):
    mod = importlib.import_module(f"lelib.{old}")
    assert mod is importlib.import_module(f"lelib.{new}")
    assert getattr(lelib, old) is mod


def test_released_notebook_imports_work_in_a_fresh_interpreter():
    """What a notebook released before the sub-packages runs first, and an instructor's
    old nbgrader_config.py imports — in a process that has not imported lelib yet."""
    code = ("from lelib.checker import assert_answer, check\n"
            "from lelib.answers import submit_answer\n"
            "from lelib.exercises import paper_motion, NEWTON_START\n"
            "from lelib.models import PAPER_3DOF_DEFAULTS\n"
            "from lelib.nbgrader_plugins import SafeExecute, VerifyAnswers, RestoreCells, DeduplicateCells\n"
            "import lelib.widgets, lelib.plots\n"
            "assert paper_motion().t[-1] == 0.75 and PAPER_3DOF_DEFAULTS['m3'] == 2.0\n"
            "print('ok')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_model_is_immutable_and_its_cache_is_explicit():
    arm = lelib.load_model("planar-2r").numeric()
    with pytest.raises(AttributeError, match="immutable"):
        arm.name = "other"
    with pytest.raises(AttributeError, match="immutable"):
        arm._lelib_memo = 1
    assert not hasattr(arm, "__dict__")              # nothing can be injected
    lelib.M(arm, [0.1, 0.2])
    assert "memo" in arm.cache and "arrays" in arm.cache
    with pytest.raises(ValueError, match=r"defaults: 'm9' is not a parameter of model 'x'"):
        lelib.Model(lelib.load_model("planar-2r").links, name="x", defaults={"m9": 2.0})


@pytest.mark.parametrize("bad", [False, True, 1.0, "1", None])
def test_indices_must_be_integers(bad):
    arm = lelib.load_model("paper-3dof")
    with pytest.raises((TypeError, ValueError), match="link"):
        lelib.A(arm, bad)


def test_results_compare_by_identity():
    arm = lelib.load_model("paper-3dof").numeric()
    tr = lelib.analysis.trajectory.paper_trajectory(arm, samples=11)
    ks = lelib.kinetostatics(arm, tr.q, tr.qd, tr.qdd)
    r = lelib.analysis.extrema.newton(arm, "m11", [0, 0.0, 3.0], joints=(2, 3))
    for x in (tr, ks, r, lelib.dynamics_terms(arm, tr.q)):
        # identity, not field by field: arrays inside would raise "truth value … ambiguous"
        assert (x == x) is True and (x == copy.copy(x)) is False


def test_one_rule_for_symbolic_and_numeric():
    """Every public function follows lelib._validate.numeric_path: a symbolic model at one
    numeric configuration gives the exact expression at those joint values."""
    import sympy as sp
    from lelib.analysis import extrema
    sym = lelib.load_model("paper-3dof")
    q = [sp.Rational(1, 10), sp.Rational(1, 5), sp.Rational(3, 10)]
    qf = [0.1, 0.2, 0.3]
    m11 = lelib.M(sym)[0, 0].subs(dict(zip(sym.q, q)))
    for got in (lelib.M(sym, qf)[0, 0], extrema.value(sym, "m11", qf), lelib.coefficient(sym, "m11", qf)):
        assert isinstance(got, sp.Expr) and got.free_symbols <= set(sym.parameters)
        assert sp.simplify(sp.nsimplify(got, rational=True) - m11) == 0 or \
            abs(float((got - m11).subs(sym.defaults))) < 1e-12
    num = sym.numeric()
    assert isinstance(extrema.value(num, "m11", qf), float)
    assert abs(extrema.value(num, "m11", qf) - float(m11.subs(sym.defaults))) < 1e-12
    for f in (lambda: lelib.M(sym, [qf, qf]), lambda: extrema.value(sym, "m11", [qf, qf])):
        with pytest.raises(ValueError, match="needs a numeric model"):
            f()


def test_assignments_are_released_with_the_pre_layout_import_paths():
    """tests/test_grading_pipeline.py grades notebooks released from these sources; since they
    import lelib.checker and lelib.answers — the paths of every notebook released before the
    sub-packages — a notebook released before the move is graded there, end to end."""
    import nbformat
    root = PKG.parent / "assignments" / "source"
    for path in sorted(root.glob("*/*.ipynb")):
        code = "\n".join(c.source for c in nbformat.read(path, as_version=4).cells
                         if c.cell_type == "code")
        assert "from lelib.checker import assert_answer" in code, path.name
        assert "from lelib.answers import submit_answer" in code, path.name
