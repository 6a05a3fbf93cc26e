"""Compiled evaluation: a model turned into generated code — C built by the system's
compiler (:mod:`lelib.compiled.native`), numpy code when there is none — cached on disk.

:func:`compile_model` builds the paper's traces symbolically — the per-link traces of
eqs. (2)–(4) from the body twists and the composite (W̄) totals, both from
:mod:`lelib.dynamics`' unexpanded symbolic path, so there is one formula and no second
implementation — runs :func:`sympy.cse` on them and prints straight-line numpy code: one
vector operation per common subexpression, evaluated for a whole chunk of configurations
at once.  The generated module is stored in a cache directory (``$LELIB_CACHE_DIR``,
default ``~/.cache/lelib``) under a hash of the model (links, bodies, gravity), the lelib
version and the requested outputs; a second compilation of the same model loads it.

Parameters can be substituted (``params='substitute'``: the model's numeric values are
constants of the code) or kept as arguments (``params='arguments'``: every free symbol
of the model is an argument, defaulting to ``model.defaults``, scalar or one value per
configuration).

The C program and the numpy code are printed from the same common-subexpression program;
a chain of more joints than :data:`lelib.compiled.model.MAX_GENERATED_JOINTS` is evaluated
by the direct engine instead (straight-line code would be slower there).

Examples
--------
>>> import numpy as np, lelib
>>> arm = lelib.load_model('paper-3dof')
>>> cm = compile_model(arm, params='arguments', cache=False)
>>> q = np.array([0.1, 0.2, 0.3])
>>> bool(np.allclose(cm.M(q, m3=3.0), lelib.M(arm.numeric(m3=3.0), q)))
True
"""
from __future__ import annotations

from .cache import cache_directory, model_key
from .codegen import LINKS, OUTPUTS, TOTALS
from .model import CompiledModel, compile_model

__all__ = ["compile_model", "CompiledModel", "cache_directory", "model_key", "TOTALS", "LINKS",
           "OUTPUTS"]
