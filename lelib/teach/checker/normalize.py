"""Normalising an answer: what the student assigned, turned into an expression, a matrix
or a number in the reference's own symbols — or a clear message saying why it is not one."""
from __future__ import annotations

import difflib
import numbers
import re

import numpy as np
import sympy as sp

from .result import type_error
from .timelimit import Timeout, time_limit

__all__ = ["describe", "symbol_list", "natural", "as_scalar_expr", "canonical", "as_matrix",
           "allowed_symbols", "as_float", "suggest"]


def describe(x):
    if x is None:
        return "None"
    if isinstance(x, bool):
        return f"the boolean {x}"
    if isinstance(x, str):
        s = x if len(x) <= 40 else x[:37] + "…"
        return f"the string `{s!r}`" if "`" not in s else f"the string {s!r}"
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
                                               "evaluate it (`.doit()`) before assigning.")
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
        what = ("the undefined function " if len(undef) == 1 else "the undefined functions ") + \
            ", ".join(f"`{u}`" for u in undef)
        r = type_error(name, f"uses {what}; only sympy's functions (`sp.sin`, `sp.cos`, `sp.sqrt` …) "
                             "are known here.", "undefined_function")
        r.details["functions"] = undef
        return None, r
    names = {s.name: s for s in expr.free_symbols if isinstance(s, sp.Symbol)}
    unknown = sorted(set(names) - set(allowed), key=natural)
    if unknown:
        return None, _unknown_symbols(name, unknown, allowed)
    if any(not isinstance(s, sp.Symbol) for s in expr.free_symbols):
        return None, type_error(name, "contains objects that are not plain symbols.", "undefined_symbol")
    return expr.xreplace({s: allowed[n] for n, s in names.items()}), None


# how a symbol's name is mistyped: case, an index written l_3 or l_{3}, a Greek letter for the
# joint coordinate q (θ3, theta3), spaces
_GREEK = {"theta": "q", "θ": "q", "phi": "q", "φ": "q", "varphi": "q", "vartheta": "q",
          "mu": "m", "μ": "m", "ell": "l", "ℓ": "l"}


_SUBSCRIPTS = str.maketrans("₀₁₂₃₄₅₆₇₈₉", "0123456789")


def _plain(name):
    n = re.sub(r"[\s_{}\\^]", "", name.translate(_SUBSCRIPTS)).lower()
    for g, r in sorted(_GREEK.items(), key=lambda kv: -len(kv[0])):
        if n.startswith(g):
            return r + n[len(g):]
    return n


def suggest(unknown, allowed):
    """The allowed names an unknown symbol's name most likely stands for (possibly none)."""
    allowed = sorted(allowed, key=natural)
    plain = _plain(unknown)
    same = [a for a in allowed if _plain(a) == plain]
    if same:
        return same
    if plain.isalpha():                      # a bare letter: its indexed symbols (l → l1 l2 l3)
        indexed = [a for a in allowed if re.fullmatch(re.escape(plain) + r"\d+", a.lower())]
        if indexed:
            return indexed
    by_plain = {_plain(a): a for a in allowed}
    near = difflib.get_close_matches(plain, list(by_plain), n=3, cutoff=0.6)
    return [by_plain[n] for n in near]


def _or_list(names):
    names = [f"`{n}`" for n in names]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


def _unknown_symbols(name, unknown, allowed):
    """The message for symbols of names the exercise does not define, each with a suggestion."""
    hints = {u: suggest(u, allowed) for u in unknown}
    shown = [f"`{u}`" for u in unknown]
    what = ("the symbol " + shown[0] + ", which is" if len(shown) == 1
            else "the symbols " + ", ".join(shown[:-1]) + " and " + shown[-1] + ", which are")
    text = f"uses {what} not defined for this exercise"
    meant = [u for u in unknown if hints[u]]
    if len(unknown) == 1 and meant:
        text += f"; did you mean {_or_list(hints[unknown[0]])}?"
    elif meant:
        text += "; did you mean " + ", ".join(f"{_or_list(hints[u])} for `{u}`" for u in meant) + "?"
    else:
        text += "."
    r = type_error(name, f"{text} The symbols here are {symbol_list(allowed)}.", "undefined_symbol")
    r.details["symbols"] = unknown
    r.details["suggestions"] = {u: h for u, h in hints.items() if h}
    return r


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
