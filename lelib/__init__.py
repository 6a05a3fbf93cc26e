"""lelib — the Lagrange–Euler method with 4×4 homogeneous matrices (Krakhmalev, 2012).

The top level is the method, in the order of the paper: :mod:`~lelib.transforms`
(homogeneous matrices, D), :mod:`~lelib.bodies` (pseudo-inertia H), :mod:`~lelib.model`
(links = joint + body), :mod:`~lelib.kinematics` (A_0,k (5), D-insertion),
:mod:`~lelib.dynamics` (M, S, K (2)–(4), Q_G, Q_F, Q_D, kinetostatics (7)),
:mod:`~lelib.loads`, :mod:`~lelib.models` and :mod:`~lelib.modelfile` (arms),
:mod:`~lelib.notation` (the paper's names) and :mod:`~lelib.paper` (the worked example as
data).  Sub-packages: :mod:`lelib.analysis` (trajectories, ablation, extrema, simulation),
:mod:`lelib.viz` (figures, arm views), :mod:`lelib.compiled` (generated code),
:mod:`lelib.teach` (widgets, exercises, the checker, the course's progress record:
``lelib.progress()``, per-student variants of the arm and :func:`lelib.practice` drills),
:mod:`lelib.grading` (nbgrader).
"""
from . import _moved
from .transforms import rot, rotx, roty, rotz, trans, transl, generator, inverse
from .bodies import (Body, pseudo_inertia, inertia_from_pseudo, point_mass, slender_rod, thin_tube,
                     solid_cylinder, box, sphere, massless)
from .model import Joint, Link, Model
from .loads import Load
from .kinematics import A, dA, D, link_transform, frames, twists
from .dynamics import (M, S, K, M_links, S_links, K_links, Q_G, Q_G_links, Q_F, Q_F_links, Q_D, C,
                       christoffel_symbols, velocity_terms, kinetostatics, Kinetostatics,
                       coefficient, coefficients, kinetic_energy, potential_energy, tidy,
                       dynamics_terms, DynamicsTerms)
from .models import load_model, builtin_models
from .notation import pairs
from . import paper
from .analysis.simulation import forward_dynamics, simulate, Simulation
from .analysis.trajectory import line_trajectory, joint_trajectory
from .analysis.ablation import coefficient_history, ablate, paper_ablations, influence
from .analysis.extrema import find_extrema
from .teach.progress import progress

__version__ = "0.1.0"

__all__ = [
    "rot", "rotx", "roty", "rotz", "trans", "transl", "generator", "inverse",
    "Body", "pseudo_inertia", "inertia_from_pseudo", "point_mass", "slender_rod", "thin_tube",
    "solid_cylinder", "box", "sphere", "massless", "Joint", "Link", "Model", "Load",
    "A", "dA", "D", "link_transform", "frames", "twists",
    "M", "S", "K", "M_links", "S_links", "K_links", "Q_G", "Q_G_links", "Q_F", "Q_F_links", "Q_D",
    "C", "christoffel_symbols", "velocity_terms", "kinetostatics", "Kinetostatics", "coefficient",
    "coefficients", "kinetic_energy", "potential_energy", "tidy", "dynamics_terms", "DynamicsTerms",
    "load_model", "builtin_models", "pairs", "paper", "forward_dynamics", "simulate", "Simulation",
    "line_trajectory", "joint_trajectory", "coefficient_history", "ablate", "paper_ablations",
    "influence", "find_extrema", "progress", "practice",
]

_moved.install()


def __getattr__(name):
    if name == "practice":
        # self-study drills (lelib.teach.practice): imported on first use, so that
        # ``import lelib`` does not load the checker and matplotlib
        from .teach.practice import practice
        return practice
    # lelib.plots, lelib.extrema … — modules that moved into sub-packages (see lelib._moved)
    return _moved.moved_attribute(name)
