"""Input checks shared by every public function, and the one rule for symbolic vs numeric.

The rule (:func:`numeric_path`), the same for every function that takes a model and ``q``:

* ``q`` omitted (None), or holding sympy objects → the **symbolic** path: exact
  ``sympy`` results in ``model.q`` (or in the given expressions);
* ``q`` numbers and the model numeric → the **numeric** path: numpy, ``(n,)`` → one
  configuration, ``(N, n)`` → a batch over the leading axis;
* ``q`` numbers of one configuration and the model still symbolic (parameters m1, l2 …
  without values) → the symbolic path at those joint values: the result is exact, in the
  parameters; a batch ``(N, n)`` on a symbolic model is refused with the fix
  (``model.numeric(...)``), and functions that are numeric by nature (Newton's method,
  trajectories, simulation, drawings) say so through :func:`require_numeric`.

Error messages name the argument and the fix; nothing here returns a silent default.
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from .i18n import gettext as _, ngettext
from .loads import Load
from .transforms import is_symbolic

__all__ = ["numeric_path", "require_numeric", "symbolic_q", "as_q", "as_rate", "sym_rate",
           "check_index", "check_joints", "check_loads"]


# ---------------------------------------------------------------------------------------
# the dispatch rule
# ---------------------------------------------------------------------------------------
def _numeric_like(q):
    try:
        np.asarray(q, dtype=float)
        return True
    except (TypeError, ValueError):
        return False


def numeric_path(model, q) -> bool:
    """True when ``(model, q)`` selects the numeric path (see the module's rule)."""
    if q is None or isinstance(q, (sp.Basic, sp.MatrixBase)) or is_symbolic(q):
        return False
    return model.is_numeric and _numeric_like(q)


def require_numeric(model, what):
    """Refuse a symbolic model where only numbers make sense; the message says how to fix it."""
    if not getattr(model, "is_numeric", False):
        params = [s.name for s in getattr(model, "parameters", [])]
        raise ValueError(_("{what} needs a numeric model: {model} has symbolic parameters {params}; use "
                           "model.numeric() (its documented defaults) or model.numeric({first}=...) first").format(
            what=what, model=repr(getattr(model, "name", model)), params=params,
            first=params[0] if params else "m1"))
    return model


# ---------------------------------------------------------------------------------------
# configurations and rates
# ---------------------------------------------------------------------------------------
def symbolic_q(model, q):
    """``q`` as a tuple of sympy expressions (``model.q`` when ``q`` is None)."""
    if q is None:
        return tuple(model.q)
    if isinstance(q, str):      # would otherwise be read character by character as symbols
        raise TypeError(ngettext("q: expected {n} joint value, got the string {value}",
                                 "q: expected {n} joint values, got the string {value}", model.n).format(
            n=model.n, value=repr(q)))
    vals = list(q.tolist() if isinstance(q, np.ndarray) else q)
    if any(isinstance(v, (list, tuple, np.ndarray)) for v in vals):
        hint = ("; " + _("a batch (N, n) of configurations needs a numeric model: use model.numeric(...)")
                if not model.is_numeric else "")
        raise ValueError(ngettext("q: expected {n} joint value (one configuration), got nested sequences",
                                  "q: expected {n} joint values (one configuration), got nested sequences",
                                  model.n).format(n=model.n) + hint)
    if len(vals) != model.n:
        raise ValueError(ngettext("q: expected {n} joint value for model {model}, got {count}",
                                  "q: expected {n} joint values for model {model}, got {count}", model.n).format(
            n=model.n, model=repr(model.name), count=len(vals)))
    out = []
    for i, v in enumerate(vals, 1):
        if isinstance(v, (str, bool, np.bool_)):
            raise TypeError(_("q: entry {i} is {value}; use numbers or sympy symbols (model.q)").format(
                i=i, value=repr(v)))
        e = sp.sympify(v)
        if not isinstance(e, sp.Expr) or e.is_real is False:
            raise ValueError(_("q: entry {i} must be a real number or a real expression, got {value}").format(
                i=i, value=repr(v)))
        out.append(e)
    return tuple(out)


def _dtype_note(q):
    try:
        kind = np.asarray(q).dtype
    except Exception:
        return ""
    return " " + _("of {dtype}").format(dtype="bool" if kind.kind == "b" else kind) if kind.kind in "bUS" else ""


def as_q(model, q, name="q"):
    """A numeric configuration array, checked: returns ``(array (N, n), was_1d)``."""
    if type(q) is np.ndarray and q.dtype == np.float64 and 0 < q.size:
        # the common case, checked in a few hundred ns (one configuration: a slider)
        n = model.n
        if q.ndim == 1 and q.shape[0] == n:
            if _finite_sum(q.tolist()):
                return q[None, :], True
        elif q.ndim == 2 and q.shape[1] == n:
            if math.isfinite(float(q.sum())):
                return q, False
    if isinstance(q, (sp.Basic, sp.MatrixBase)):
        raise TypeError(_("{name}: got a sympy object; pass a numeric array for numeric evaluation").format(
            name=name))
    try:
        raw = np.asarray(q)
        if raw.dtype.kind in "bUS" or (raw.dtype.kind == "O"
                                       and any(isinstance(v, (str, bool)) for v in raw.ravel())):
            raise TypeError
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(_("{name}: expected real numbers of shape ({n},) or (N, {n}), got {type}").format(
            name=name, n=model.n, type=type(q).__name__) + _dtype_note(q)) from None
    if arr.ndim == 1:
        one = True
        arr = arr[None, :]
    elif arr.ndim == 2:
        one = False
    else:
        raise ValueError(_("{name}: expected shape ({n},) or (N, {n}), got {shape}").format(
            name=name, n=model.n, shape=arr.shape))
    if arr.shape[0] == 0:
        raise ValueError(_("{name}: an empty batch (0 configurations); pass at least one of shape ({n},)").format(
            name=name, n=model.n))
    if arr.shape[1] != model.n:
        raise ValueError(ngettext("{name}: expected {n} value per configuration for model {model}, got shape {shape}",
                                  "{name}: expected {n} values per configuration for model {model}, got shape {shape}",
                                  model.n).format(name=name, n=model.n, model=repr(model.name),
                                                  shape=arr.shape if not one else arr.shape[1:]))
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(_("{name}: values must be finite; {name}[{row}, {column}] = {value}").format(
            name=name, row=bad[0], column=bad[1], value=arr[tuple(bad)]))
    return arr, one


def _finite_sum(values):
    """All finite: a finite sum proves it (an overflow or a NaN makes it not finite, and
    then the full check decides)."""
    return math.isfinite(sum(values))


def as_rate(model, v, qa, name):
    """q̇ or q̈ for the numeric path: the shape of ``qa`` (one row broadcasts over a batch)."""
    if v is None:
        raise ValueError(_("{name}: required for numeric evaluation (shape like q)").format(name=name))
    arr, _one = as_q(model, v, name)
    if arr.shape[0] == 1 and qa.shape[0] > 1:
        arr = np.broadcast_to(arr, qa.shape)
    if arr.shape != qa.shape:
        raise ValueError(ngettext("{name}: {count} configuration does not match q's {q_count}; give {name} the "
                                  "shape of q",
                                  "{name}: {count} configurations do not match q's {q_count}; give {name} the "
                                  "shape of q", arr.shape[0]).format(name=name, count=arr.shape[0],
                                                                     q_count=qa.shape[0]))
    return arr


def sym_rate(model, v, name):
    """q̇ or q̈ for the symbolic path: symbols ``qd1 …`` when omitted."""
    if v is None:
        return tuple(sp.Symbol(f"{name}{i + 1}", real=True) for i in range(model.n))
    if isinstance(v, str):          # would otherwise be read character by character
        raise TypeError(ngettext("{name}: expected {n} value, got the string {value}",
                                 "{name}: expected {n} values, got the string {value}", model.n).format(
            name=name, n=model.n, value=repr(v)))
    vals = list(v)
    if len(vals) != model.n:
        raise ValueError(ngettext("{name}: expected {n} value, got {count}",
                                  "{name}: expected {n} values, got {count}", model.n).format(
            name=name, n=model.n, count=len(vals)))
    for i, x in enumerate(vals, 1):
        if isinstance(x, (str, bool)):
            raise TypeError(_("{name}: entry {i} is {value}; use numbers or sympy expressions").format(
                name=name, i=i, value=repr(x)))
    return tuple(sp.sympify(x) for x in vals)


# ---------------------------------------------------------------------------------------
# 1-based indices, joint lists, loads
# ---------------------------------------------------------------------------------------
def check_index(model, idx, what="index", *, allow_zero=False):
    """A 1-based joint or link number as an int; bools, floats and out-of-range refused."""
    lo = 0 if allow_zero else 1
    if not isinstance(idx, (int, np.integer)) or isinstance(idx, (bool, np.bool_)):
        raise TypeError(_("{what}: expected an integer {lo}..{n}, got {value}").format(
            what=what, lo=lo, n=model.n, value=repr(idx)))
    if not lo <= idx <= model.n:
        raise ValueError(_("{what}: expected {lo}..{n} (1-based), got {value}").format(
            what=what, lo=lo, n=model.n, value=idx))
    return int(idx)


def check_joints(model, joints, what="joints"):
    """A list of distinct 1-based joint numbers (None: all) as 0-based indices."""
    if joints is None:
        return list(range(model.n))
    js = [joints] if isinstance(joints, (int, np.integer)) else list(joints)
    if not js:
        raise ValueError(_("{what}: give at least one joint (1-based), e.g. {what}=(2, 3)").format(what=what))
    for j in js:
        if isinstance(j, (bool, np.bool_)) or not isinstance(j, (int, np.integer)) or not 1 <= j <= model.n:
            raise ValueError(_("{what}: expected joint numbers 1..{n} (1-based), got {value}").format(
                what=what, n=model.n, value=repr(j)))
    if len(set(js)) != len(js):
        raise ValueError(_("{what}: repeated joint in {joints}").format(what=what, joints=js))
    return [int(j) - 1 for j in js]


def check_loads(model, loads, batch=None):
    """None, one :class:`lelib.Load` or a sequence of them → a checked list.

    ``batch`` (the number of configurations of the numeric path): a load's force and
    moment must then be numbers, of shape (3,) or (batch, 3).
    """
    if loads is None:
        return []
    if isinstance(loads, Load):
        loads = [loads]
    loads = list(loads)
    for x in loads:
        if not isinstance(x, Load):
            raise TypeError(_("loads: expected lelib.Load objects, got {type}").format(type=type(x).__name__))
        x.check(model)
        if batch is None:
            continue
        for name in ("force", "moment"):
            try:
                v = np.asarray(getattr(x, name), dtype=float)
            except (TypeError, ValueError):
                raise TypeError(_("load {name}: symbolic values need the symbolic path "
                                  "(q=None or sympy q)").format(name=name)) from None
            if v.shape not in ((3,), (batch, 3)):
                raise ValueError(ngettext("load {name}: shape {shape} does not fit {batch} configuration; use "
                                          "(3,) or ({batch}, 3)",
                                          "load {name}: shape {shape} does not fit {batch} configurations; use "
                                          "(3,) or ({batch}, 3)", batch).format(name=name, shape=v.shape,
                                                                                 batch=batch))
    return loads
