"""Normalising an answer: what the student assigned, turned into an expression, a matrix
or a number in the reference's own symbols — or a clear message saying why it is not one."""
from __future__ import annotations

import difflib
import numbers
import re

import numpy as np
import sympy as sp

from ...i18n import gettext as _, ngettext
from .result import type_error
from .timelimit import Timeout, time_limit

__all__ = ["describe", "symbol_list", "natural", "as_scalar_expr", "canonical", "as_matrix",
           "allowed_symbols", "as_float", "suggest"]


def describe(x):
    """What the student gave, said in a few words (in the current language)."""
    if x is None:
        return "None"
    if isinstance(x, bool):
        return _("the boolean {value}").format(value=x)
    if isinstance(x, str):
        s = x if len(x) <= 40 else x[:37] + "…"
        return _("the string {text}").format(text=f"`{s!r}`" if "`" not in s else repr(s))
    if isinstance(x, numbers.Number) or isinstance(x, np.number):
        t = type(x).__name__
        return (_("the number {value} (an {type})") if t[0] in "aeiou"
                else _("the number {value} (a {type})")).format(value=repr(x), type=t)
    if isinstance(x, (list, tuple)):
        return _("a {type} of {count} item(s)").format(type=type(x).__name__, count=len(x))
    if isinstance(x, np.ndarray):
        return _("a numpy array of shape {shape}").format(shape=x.shape)
    if isinstance(x, sp.MatrixBase):
        return _("a {rows}×{cols} Matrix").format(rows=x.rows, cols=x.cols)
    if callable(x) and not isinstance(x, sp.Basic):
        return _("a function ({name})").format(name=getattr(x, '__name__', type(x).__name__))
    return _("an object of type {type}").format(type=type(x).__name__)


def symbol_list(names):
    return " ".join(sorted(names, key=natural))


def natural(s):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)]


def as_scalar_expr(answer, name, ref_is_constant):
    """(expr, None) or (None, CheckResult explaining why ``answer`` is not usable)."""
    if answer is None:
        return None, type_error(name, _("got None — assign an expression to the variable (a function "
                                         "that prints instead of returning gives None)."))
    if isinstance(answer, bool) or isinstance(answer, np.bool_):
        return None, type_error(name, _("got {what}; expected a sympy expression.").format(what=describe(answer)))
    if isinstance(answer, str):
        return None, type_error(name, _("got {what}; expected a sympy expression — write it without quotes, "
                                         "in the symbols defined at the top.").format(what=describe(answer)))
    if isinstance(answer, sp.MatrixBase) or isinstance(answer, (list, tuple, np.ndarray, dict, set)):
        return None, type_error(name, _("got {what}; expected a single expression.").format(what=describe(answer)))
    if isinstance(answer, (numbers.Number, np.number)) and not isinstance(answer, sp.Basic):
        if isinstance(answer, (complex, np.complexfloating)) and answer.imag != 0:
            return None, type_error(name, _("got {what}; expected a real expression.").format(what=describe(answer)))
        if isinstance(answer, (numbers.Integral, np.integer)):
            return sp.Integer(int(answer)), None      # 0 or 1 is an expression; diagnosed below
        if not ref_is_constant:
            return None, type_error(name, _("got {what}; expected an expression in the problem's "
                                             "symbols, not a plain number.").format(what=describe(answer)))
        return sp.sympify(float(answer.real if isinstance(answer, complex) else answer)), None
    if isinstance(answer, sp.Basic):
        if isinstance(answer, sp.Equality) or isinstance(answer, sp.core.relational.Relational):
            return None, type_error(name, _("got an equation or inequality; assign only the expression "
                                             "(the right-hand side)."))
        if isinstance(answer, (sp.Tuple,)):
            return None, type_error(name, _("got a tuple of {count} items; expected a single "
                                             "expression.").format(count=len(answer)))
        if not isinstance(answer, sp.Expr):
            return None, type_error(name, _("got a sympy {type}, which is not an algebraic "
                                             "expression.").format(type=type(answer).__name__))
        if answer.has(sp.Integral, sp.Derivative, sp.Sum):
            try:
                with time_limit(5):
                    answer = answer.doit()
            except (Timeout, Exception):
                pass
            if answer.has(sp.Integral, sp.Derivative, sp.Sum):
                return None, type_error(name, _("contains an unevaluated integral, derivative or sum; "
                                                 "evaluate it (`.doit()`) before assigning."))
        return answer, None
    if callable(answer):
        return None, type_error(name, _("got {what}; call it, or assign the expression "
                                         "itself.").format(what=describe(answer)))
    return None, type_error(name, _("got {what}; expected a sympy expression.").format(what=describe(answer)))


def canonical(expr, allowed, name):
    """Map the answer's symbols to the reference's by name; report undefined symbols/functions."""
    undef = sorted({type(f).__name__ if not hasattr(f, "func") else str(f.func)
                    for f in expr.atoms(sp.core.function.AppliedUndef)})
    if undef:
        listed = ", ".join(f"`{u}`" for u in undef)
        r = type_error(name, ngettext("uses the undefined function {functions}; only sympy's functions "
                                      "(`sp.sin`, `sp.cos`, `sp.sqrt` …) are known here.",
                                      "uses the undefined functions {functions}; only sympy's functions "
                                      "(`sp.sin`, `sp.cos`, `sp.sqrt` …) are known here.",
                                      len(undef)).format(functions=listed), "undefined_function")
        r.details["functions"] = undef
        return None, r
    names = {s.name: s for s in expr.free_symbols if isinstance(s, sp.Symbol)}
    unknown = sorted(set(names) - set(allowed), key=natural)
    if unknown:
        return None, _unknown_symbols(name, unknown, allowed)
    if any(not isinstance(s, sp.Symbol) for s in expr.free_symbols):
        return None, type_error(name, _("contains objects that are not plain symbols."), "undefined_symbol")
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
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + _(" or ") + names[-1]


def _unknown_symbols(name, unknown, allowed):
    """The message for symbols of names the exercise does not define, each with a suggestion."""
    hints = {u: suggest(u, allowed) for u in unknown}
    shown = [f"`{u}`" for u in unknown]
    if len(shown) == 1:
        text = _("uses the symbol {symbols}, which is not defined for this exercise").format(symbols=shown[0])
    else:
        text = _("uses the symbols {symbols}, which are not defined for this exercise").format(
            symbols=", ".join(shown[:-1]) + _(" and ") + shown[-1])
    meant = [u for u in unknown if hints[u]]
    if len(unknown) == 1 and meant:
        text += _("; did you mean {names}?").format(names=_or_list(hints[unknown[0]]))
    elif meant:
        text += _("; did you mean {names}?").format(names=", ".join(
            _("{names} for {symbol}").format(names=_or_list(hints[u]), symbol=f"`{u}`") for u in meant))
    else:
        text += "."
    r = type_error(name, text + " " + _("The symbols here are {symbols}.").format(symbols=symbol_list(allowed)),
                   "undefined_symbol")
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
            return None, type_error(name, _("got {what} that is not a rectangular matrix; expected a "
                                             "{rows}×{cols} sympy Matrix.").format(
                what=describe(answer), rows=shape[0], cols=shape[1]))
    else:
        return None, type_error(name, _("got {what}; expected a {rows}×{cols} sympy Matrix.").format(
            what=describe(answer), rows=shape[0], cols=shape[1]))
    if M.shape != shape:
        if M.shape == (shape[1], shape[0]) and shape[0] != shape[1]:
            hint = " " + _("(transposed?)")
        else:
            hint = ""
        return None, type_error(name, _("got a {rows}×{cols} matrix{hint}; expected {shape}.").format(
            rows=M.rows, cols=M.cols, hint=hint, shape=f"{shape[0]}×{shape[1]}"), "shape")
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
        return None, type_error(name, _("got {what}; expected a number.").format(what=describe(x)))
    if isinstance(x, sp.Basic):
        if getattr(x, "free_symbols", None):
            return None, type_error(name, _("got an expression in {symbols}; substitute the numerical "
                                             "values and convert it with float().").format(
                symbols=symbol_list(s.name for s in x.free_symbols)))
        try:
            c = complex(x)
        except Exception:
            return None, type_error(name, _("got {what}; expected a number.").format(what=describe(x)))
        x = c
    if isinstance(x, np.ndarray):
        if x.size != 1:
            return None, type_error(name, _("got {what}; expected one number.").format(what=describe(x)))
        x = x.reshape(()).item()
    if isinstance(x, (list, tuple, dict, set)):
        return None, type_error(name, _("got {what}; expected one number.").format(what=describe(x)))
    if isinstance(x, (complex, np.complexfloating)):
        if x.imag != 0:
            return None, type_error(name, _("got the complex number {value}; expected a real number.").format(
                value=x))
        x = x.real
    try:
        v = float(x)
    except Exception:
        return None, type_error(name, _("got {what}; expected a number.").format(what=describe(x)))
    return v, None
