"""lelib — the Lagrange–Euler method with 4×4 homogeneous matrices (Krakhmalev, 2012)."""
from .transforms import rot, rotx, roty, rotz, trans, transl, generator, inverse
from .bodies import (Body, pseudo_inertia, inertia_from_pseudo, point_mass, slender_rod, thin_tube,
                     solid_cylinder, box, sphere, massless)
from .model import Joint, Link, Model
from .loads import Load
from .kinematics import A, dA, D, link_transform, frames, twists
from .dynamics import (M, S, K, M_links, S_links, K_links, Q_G, Q_G_links, Q_F, Q_F_links, Q_D, C,
                       christoffel_symbols, velocity_terms, kinetostatics, Kinetostatics,
                       coefficient, coefficients, kinetic_energy, potential_energy, tidy)
from .models import load_model, builtin_models
from .simulation import forward_dynamics, simulate, Simulation
from .notation import pairs
from . import trajectory, ablation, extrema          # section 4 analysis (plots: import lelib.plots)
from .trajectory import line_trajectory, joint_trajectory
from .ablation import coefficient_history, ablate, paper_ablations, influence
from .extrema import find_extrema

__version__ = "0.1.0"
