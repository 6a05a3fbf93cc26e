"""Import paths of modules that moved into sub-packages, kept working.

A released student notebook is a permanent contract: it says ``from lelib.checker import
assert_answer`` and ``from lelib.answers import submit_answer`` (and, in the problem sets,
``lelib.exercises``), and an instructor's ``nbgrader_config.py`` may name
``lelib.nbgrader_plugins``.  This finder serves each old name with the module that now holds
it — the very same module object, so there is one implementation and no copy — and
``lelib.<old name>`` works as an attribute too (:func:`lelib.__getattr__`).
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

#: old module → where it lives now (both relative to ``lelib``)
MOVED = {
    "checker": "teach.checker",
    "exercises": "teach.exercises",
    "widgets": "teach.widgets",
    "answers": "grading.answers",
    "nbgrader_plugins": "grading.preprocessors",
    "grading_kernel": "grading.kernel",
    "solutions": "grading.solutions",
    "plots": "viz.plots",
    "armview": "viz.armview",
    "trajectory": "analysis.trajectory",
    "ablation": "analysis.ablation",
    "extrema": "analysis.extrema",
    "simulation": "analysis.simulation",
}


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``lelib.<old>`` and loads it as the module at its new path."""

    def find_spec(self, fullname, path=None, target=None):
        pkg, _, leaf = fullname.partition(".")
        if pkg == "lelib" and leaf in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return importlib.import_module("lelib." + MOVED[spec.name.partition(".")[2]])

    def exec_module(self, module):
        """Nothing to run: the module was imported at its new path."""


def install():
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.append(_MovedFinder())


def moved_attribute(name):
    """The moved module ``lelib.<name>`` (for the package's ``__getattr__``)."""
    if name in MOVED:
        return importlib.import_module("lelib." + MOVED[name])
    raise AttributeError(f"module 'lelib' has no attribute {name!r}")
