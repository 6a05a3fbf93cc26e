"""Peer implementations measured beside lelib in the same run.

* Pinocchio: the twin of a numeric lelib chain is built by ``lelib.peers.to_pinocchio``,
  which uses only the chain's parameters, never a quantity lelib computed — one converter
  for the tests, the benchmarks and the course.
* roboticstoolbox-python: its own PUMA 560 (``rtb.models.DH.Puma560``, Corke's
  parameters *with* motor inertia, so its numbers differ; only its speed is compared).
"""
from __future__ import annotations

import importlib.metadata
import importlib.util
import sys
from pathlib import Path

_TESTS = Path(__file__).resolve().parent.parent / "tests"


def available(name):
    """Whether a package is importable (without importing it)."""
    return importlib.util.find_spec(name) is not None


def version(dist):
    """Installed version of a distribution, or None."""
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def _conftest():
    if str(_TESTS) not in sys.path:
        sys.path.insert(0, str(_TESTS))
    import conftest  # the reference tests' fixtures module
    return conftest


def pinocchio_model(model):
    """A ``pinocchio.Model`` with the kinematics, inertias and gravity of a numeric ``model``."""
    from lelib.peers import to_pinocchio
    return to_pinocchio(model)


def random_chain(rng, n):
    """A random physically valid n-joint chain (revolute and prismatic, mixed conventions)."""
    return _conftest().random_chain(rng, n, "mixed")[0]


def rtb_puma560():
    """roboticstoolbox-python's PUMA 560, or None when the package is not installed."""
    if not available("roboticstoolbox"):
        return None
    import roboticstoolbox as rtb
    return rtb.models.DH.Puma560()
