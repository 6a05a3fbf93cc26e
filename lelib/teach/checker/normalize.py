"""Normalising an answer: what the student assigned, turned into an expression, a matrix
or a number in the reference's own symbols — or a clear message saying why it is not one."""
from __future__ import annotations

import numbers
import re

import numpy as np
import sympy as sp

from .result import type_error
from .timelimit import Timeout, time_limit

__all__ = ["describe", "symbol_list", "natural", "as_scalar_expr", "canonical", "as_matrix",
           "allowed_symbols", "as_float"]


def describe(x):
    if x is None:
        return "None"
    if isinstance(x, bool):
        return f"the boolean {x}"
    if isinstance(x, str):
        s = x if len(x) <= 40 else x[:37] + "..."
        return f"the string {s!r}"
    if isinstance(x, numbers.Number) or isinstance(x, np.number):
        t = type(x).__name__
        return f"the number {x!r} ({'an' if t[0] in 'aeiou' else 'a'} {t})"
    if isinstance(x, (list, tuple)):
        return f"a {type(x).__name__} of {len(x)} item(s)"
    if isinstance(x, np.ndarray):
        return f"a numpy array of shape {x.shape}"
    if isinstance(x, sp.MatrixBase):
        return f"a {x.rows}×{x.cols} Matrix"
    if callable(x) and not isinstance(x, sp.Basic):
        return f"a function ({getattr(x, '__name__', type(x).__name__)})"
    return f"an object of type {type(x).__name__}"


def symbol_list(names):
    return " ".join(sorted(names, key=natural))


def natural(s):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)]


def as_scalar_expr(answer, name, ref_is_constant):
    """(expr, None) or (None, CheckResult explaining why ``answer`` is not usable)."""
    if answer is None:
        return None, type_error(name, "got None — assign an expression to the variable (a function "
                                       "that prints instead of returning gives None).")
    if isinstance(answer, bool) or isinstance(answer, np.bool_):
        return None, type_error(name, f"got {describe(answer)}; expected a sympy expression.")
    if isinstance(answer, str):
        return None, type_error(name, f"got {describe(answer)}; expected a sympy expression — "
                                       "write it without quotes, in the symbols defined at the top.")
    if isinstance(answer, sp.MatrixBase) or isinstance(answer, (list, tuple, np.ndarray, dict, set)):
        return None, type_error(name, f"got {describe(answer)}; expected a single expression.")
    if isinstance(answer, (numbers.Number, np.number)) and not isinstance(answer, sp.Basic):
        if isinstance(answer, (complex, np.complexfloating)) and answer.imag != 0:
            return None, type_error(name, f"got {describe(answer)}; expected a real expression.")
        if isinstance(answer, (numbers.Integral, np.integer)):
            return sp.Integer(int(answer)), None      # 0 or 1 is an expression; diagnosed below
        if not ref_is_constant:
            return None, type_error(name, f"got {describe(answer)}; expected an expression in the "
                                           "problem's symbols, not a plain number.")
        return sp.sympify(float(answer.real if isinstance(answer, complex) else answer)), None
    if isinstance(answer, sp.Basic):
        if isinstance(answer, sp.Equality) or isinstance(answer, sp.core.relational.Relational):
            return None, type_error(name, "got an equation or inequality; assign only the expression "
                                           "(the right-hand side).")
        if isinstance(answer, (sp.Tuple,)):
            return None, type_error(name, f"got a tuple of {len(answer)} items; expected a single "
                                           "expression.")
        if not isinstance(answer, sp.Expr):
            return None, type_error(name, f"got a sympy {type(answer).__name__}, which is not an "
                                           "algebraic expression.")
        if answer.has(sp.Integral, sp.Derivative, sp.Sum):
            try:
                with time_limit(5):
                    answer = answer.doit()
            except (Timeout, Exception):
                pass
            if answer.has(sp.Integral, sp.Derivative, sp.Sum):
                return None, type_error(name, "contains an unevaluated integral, derivative or sum; "
                                               "evaluate it (.doit()) before assigning.")
        return answer, None
    if callable(answer):
        return None, type_error(name, f"got {describe(answer)}; call it, or assign the expression "
                                       "itself.")
    return None, type_error(name, f"got {describe(answer)}; expected a sympy expression.")


def canonical(expr, allowed, name):
    """Map the answer's symbols to the reference's by name; report undefined symbols/functions."""
    undef = sorted({type(f).__name__ if not hasattr(f, "func") else str(f.func)
                    for f in expr.atoms(sp.core.function.AppliedUndef)})
    if undef:
        return None, type_error(name, f"uses undefined function(s) {', '.join(undef)}; only sympy's "
                                       "functions (sin, cos, sqrt …) are known here.",
                                 "undefined_function")
    names = {s.name: s for s in expr.free_symbols if isinstance(s, sp.Symbol)}
    unknown = sorted(set(names) - set(allowed), key=natural)
    if unknown:
        r = type_error(name, f"uses undefined symbol(s) {' '.join(unknown)}; use only "
                              f"{symbol_list(allowed)}.", "undefined_symbol")
        r.details["symbols"] = unknown
        return None, r
    if any(not isinstance(s, sp.Symbol) for s in expr.free_symbols):
        return None, type_error(name, "contains objects that are not plain symbols.", "undefined_symbol")
    return expr.xreplace({s: allowed[n] for n, s in names.items()}), None


def as_matrix(answer, shape, name):
    if isinstance(answer, sp.MatrixBase):
        M = answer
    elif isinstance(answer, (list, tuple, np.ndarray)):
        try:
            M = sp.Matrix(answer)
        except Exception:
            return None, type_error(name, f"got {describe(answer)} that is not a rectangular matrix; "
                                           f"expected a {shape[0]}×{shape[1]} sympy Matrix.")
    else:
        return None, type_error(name, f"got {describe(answer)}; expected a {shape[0]}×{shape[1]} "
                                       "sympy Matrix.")
    if M.shape != shape:
        if M.shape == (shape[1], shape[0]) and shape[0] != shape[1]:
            hint = " (transposed?)"
        else:
            hint = ""
        return None, type_error(name, f"got a {M.rows}×{M.cols} matrix{hint}; expected "
                                       f"{shape[0]}×{shape[1]}.", "shape")
    return M, None


def allowed_symbols(reference, symbols):
    allowed = {}
    if symbols is not None:
        if isinstance(symbols, (str, sp.Symbol)):
            symbols = [symbols]
        for s in symbols:
            if isinstance(s, str):
                for part in s.replace(",", " ").split():
                    allowed[part] = sp.Symbol(part)
            elif isinstance(s, sp.Symbol):
                allowed[s.name] = s
            else:
                raise TypeError(f"symbols: expected sympy Symbols or names, got {type(s).__name__}")
    for s in reference.free_symbols:
        allowed[s.name] = s                    # the reference's own objects win
    return allowed


def as_float(x, name):
    """(float, None) or (None, CheckResult)."""
    if x is None or isinstance(x, (bool, np.bool_, str)):
        return None, type_error(name, f"got {describe(x)}; expected a number.")
    if isinstance(x, sp.Basic):
        if getattr(x, "free_symbols", None):
            return None, type_error(name, f"got an expression in {symbol_list(s.name for s in x.free_symbols)}; "
                                           "substitute the numerical values and convert it with float().")
        try:
            c = complex(x)
        except Exception:
            return None, type_error(name, f"got {describe(x)}; expected a number.")
        x = c
    if isinstance(x, np.ndarray):
        if x.size != 1:
            return None, type_error(name, f"got {describe(x)}; expected one number.")
        x = x.reshape(()).item()
    if isinstance(x, (list, tuple, dict, set)):
        return None, type_error(name, f"got {describe(x)}; expected one number.")
    if isinstance(x, (complex, np.complexfloating)):
        if x.imag != 0:
            return None, type_error(name, f"got the complex number {x}; expected a real number.")
        x = x.real
    try:
        v = float(x)
    except Exception:
        return None, type_error(name, f"got {describe(x)}; expected a number.")
    return v, None
