"""External loads: a force and/or a moment applied to a link (the Q_F of eq. (6)).

>>> Load(link=3, force=(0, 0, -10.0), point=(0.2, 0, 0))
Load(link=3, force=(0, 0, -10.0), moment=(0, 0, 0), point=(0.2, 0, 0), frame='world')
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

__all__ = ["Load"]


@dataclass(frozen=True)
class Load:
    """A wrench on link ``link`` (1-based).

    Parameters
    ----------
    link : int
        The loaded link (1-based).
    force : 3-vector, or array (N, 3) varying along a batch of configurations
        Applied at ``point``.
    moment : 3-vector or (N, 3)
        A free moment (couple).
    point : 3-vector
        Point of application in the link's own frame.
    frame : ``'world'`` or ``'link'``
        The frame in which ``force`` and ``moment`` are expressed.

    The generalized force is ``Q_F,i = f̃ᵀ ∂A_0,k/∂q_i p̃ + τ · ω_i`` with
    ``f̃ = (f, 0)``, ``p̃ = (p, 1)`` and ω_i the angular-velocity column of joint i.
    """

    link: int
    force: tuple = (0, 0, 0)
    moment: tuple = (0, 0, 0)
    point: tuple = (0, 0, 0)
    frame: str = "world"

    def __post_init__(self):
        if not isinstance(self.link, (int, np.integer)) or isinstance(self.link, bool):
            raise TypeError(f"load link: expected an integer (1-based), got {self.link!r}")
        object.__setattr__(self, "link", int(self.link))      # np.int64 → int (repr, JSON)
        if self.frame not in ("world", "link"):
            raise ValueError(f"load frame: expected 'world' or 'link', got {self.frame!r}")
        for name in ("force", "moment", "point"):
            v = getattr(self, name)
            if isinstance(v, (sp.MatrixBase,)):
                v = tuple(v)
            if isinstance(v, np.ndarray):
                if v.shape[-1] != 3 or (name == "point" and v.ndim != 1):
                    raise ValueError(f"load {name}: expected a 3-vector"
                                     + (" or an array (N, 3)" if name != "point" else "")
                                     + f", got shape {v.shape}")
                if v.dtype != object and not np.all(np.isfinite(v)):
                    raise ValueError(f"load {name}: values must be finite")
                object.__setattr__(self, name, v)
                continue
            try:
                vals = tuple(v)
            except TypeError:
                raise TypeError(f"load {name}: expected a 3-vector, got {type(v).__name__}") from None
            if len(vals) != 3:
                raise ValueError(f"load {name}: expected 3 components, got {len(vals)}")
            for x in vals:
                if not isinstance(x, sp.Basic):
                    try:
                        fx = float(x)
                    except (TypeError, ValueError):
                        raise TypeError(f"load {name}: components must be numbers or sympy "
                                        f"expressions, got {x!r}") from None
                    if not np.isfinite(fx):
                        raise ValueError(f"load {name}: values must be finite, got {x}")
            object.__setattr__(self, name, vals)

    def check(self, model):
        if not 1 <= self.link <= model.n:
            raise ValueError(f"load link: expected 1..{model.n} for model {model.name!r}, got {self.link}")
