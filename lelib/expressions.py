"""Expressions in text that lelib did not write — model files, ``--set``, ``--params``, URDF
attributes — parsed as data, never run.

A model file says ``a: l2 + l3*cos(pi/4)`` or ``inertia: [m1*l1**2/12, ...]``.  Reading such
text with ``eval`` or ``sympy.parse_expr`` (which evaluates Python) would run whatever a file
holds; here the text is parsed by Python's own grammar (:mod:`ast`, no evaluation) and only a
whitelist of nodes is turned into sympy objects:

* numbers — integers and decimals (decimals as the exact rationals they denote,
  ``0.4318`` → ``2159/5000``), no complex numbers;
* the file's symbols (names given by the caller; a name that is not one of them is an
  error naming it) and the constant ``pi``;
* ``+ − * / **``, unary ``+``/``−`` and parentheses;
* the functions ``sin cos tan sqrt exp`` of one argument and ``Rational(p, q)`` of two
  integers.

Hostile text is refused quickly and with one line: the text, its nesting depth and its
number of nodes are bounded, an exponent must be a number no larger than
:data:`MAX_EXPONENT` in size (``9**9**9**9`` is refused before anything is computed), and a
number that grows past :data:`MAX_DIGITS` digits stops the parse.

>>> l2 = sp.Symbol('l2', positive=True)
>>> parse('l2/2 + 0.25*cos(pi)', {'l2': l2})
l2/2 - 1/4
>>> parse('__import__("os")', {})          # doctest: +ELLIPSIS
Traceback (most recent call last):
...
lelib.expressions.ExpressionError: expression: '__import__("os")' is not allowed here: only numbers, ...
"""
from __future__ import annotations

import ast
import re

import sympy as sp

from .decimals import MAX_DIGITS, parse_decimal
from .i18n import gettext as _

__all__ = ["parse", "parse_number", "ExpressionError", "MAX_LENGTH", "MAX_DEPTH", "MAX_NODES",
           "MAX_EXPONENT"]

MAX_LENGTH = 2000        # characters of one expression
MAX_DEPTH = 40           # nesting of the syntax tree
MAX_NODES = 400          # nodes of the syntax tree
MAX_EXPONENT = 16        # |exponent| of a power (physics needs **2, **3, **(1/2))

_FUNCTIONS = {"sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "sqrt": sp.sqrt, "exp": sp.exp}
_CONSTANTS = {"pi": sp.pi}
_OPS = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
        ast.Div: lambda a, b: a / b}
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


class ExpressionError(ValueError):
    """Text that is not an expression of the allowed form (a ValueError: one line)."""


def _fail(where, text, why):
    shown = text if len(text) <= 60 else text[:57] + "..."
    raise ExpressionError(f"{where}: {shown!r} {why}")     # why: a translated predicate


def parse(text, symbols, *, where="expression", declare=None):
    """The sympy expression written by ``text``, built from the whitelist above.

    Parameters
    ----------
    text : str, int or float
        A number is returned exact (floats by their shortest decimal form).
    symbols : mapping of name → sympy Symbol
        The names the text may use.
    where : str
        Named in every error (e.g. ``"link 2: field 'a'"``).
    declare : callable name → Symbol, optional
        Called for a name that is not in ``symbols`` (a model file declares its symbols by
        using them); without it such a name is an error naming it.
    """
    if isinstance(text, bool):
        raise ExpressionError(_("{where}: expected a number or an expression, got {value}").format(
            where=where, value=repr(text)))
    if isinstance(text, int):
        return sp.Integer(text)
    if isinstance(text, float):
        return parse_number(repr(text), where=where)
    if not isinstance(text, str):
        raise ExpressionError(_("{where}: expected a number or an expression, got {value}").format(
            where=where, value=type(text).__name__))
    s = text.strip()
    if not s:
        raise ExpressionError(_("{where}: empty expression").format(where=where))
    if len(s) > MAX_LENGTH:
        raise ExpressionError(_("{where}: expression of {count} characters; at most {most}").format(
            where=where, count=len(s), most=MAX_LENGTH))
    allowed = ", ".join(sorted(symbols)) or _("(none)")
    not_allowed = _("is not allowed here: only numbers, the symbols {allowed}, + - * / **, parentheses, "
                    "sin cos tan sqrt exp, pi and Rational(p, q)").format(allowed=allowed)
    try:
        tree = ast.parse(s, mode="eval")
    except SyntaxError:
        _fail(where, s, _("is not an expression (check its parentheses and operators)"))
    except (ValueError, RecursionError, MemoryError):
        _fail(where, s, _("is too deeply nested"))
    nodes = sum(1 for _ in ast.walk(tree))
    if nodes > MAX_NODES:
        raise ExpressionError(_("{where}: expression of {count} parts; at most {most}").format(
            where=where, count=nodes, most=MAX_NODES))
    return _Builder(symbols, where, s, not_allowed, declare).build(tree.body, 0)


def parse_number(text, *, where="value"):
    """A real number written as a decimal literal (``0.25``, ``-1e-3``), exact; nothing else
    (:func:`lelib.decimals.parse_decimal`)."""
    try:
        return parse_decimal(text, where)
    except ValueError as e:
        raise ExpressionError(str(e)) from None


class _Builder:
    def __init__(self, symbols, where, text, not_allowed, declare=None):
        self.symbols, self.where, self.text, self.not_allowed = symbols, where, text, not_allowed
        self.declare = declare

    def fail(self, why=None):
        _fail(self.where, self.text, why or self.not_allowed)

    def check_size(self, e):
        # a number (or a number inside a product) must stay of a readable size
        for a in (e.atoms(sp.Rational) if isinstance(e, sp.Basic) else ()):
            if max(abs(int(a.p)), int(a.q)).bit_length() > MAX_DIGITS * 3.33:
                self.fail(_("makes a number of more than {digits} digits").format(digits=MAX_DIGITS))
        return e

    def build(self, node, depth):
        if depth > MAX_DEPTH:
            self.fail(_("is nested more than {depth} levels deep").format(depth=MAX_DEPTH))
        d = depth + 1
        if isinstance(node, ast.Constant):
            v = node.value
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                self.fail()
            if isinstance(v, int):
                if v.bit_length() > MAX_DIGITS * 3.33:
                    self.fail(_("has a number of more than {digits} digits").format(digits=MAX_DIGITS))
                return sp.Integer(v)
            segment = ast.get_source_segment(self.text, node) or repr(v)
            return parse_number(segment, where=self.where)
        if isinstance(node, ast.Name):
            if node.id in self.symbols:
                return self.symbols[node.id]
            if node.id in _CONSTANTS:
                return _CONSTANTS[node.id]
            if _NAME.match(node.id) and node.id not in _FUNCTIONS and node.id != "Rational":
                if self.declare is not None:
                    return self.declare(node.id)
                allowed = ", ".join(sorted(self.symbols)) or _("none")
                self.fail(_("uses the name {name}, which is not a symbol of this file (its symbols: {allowed}; "
                            "declare it under 'parameters')").format(name=repr(node.id), allowed=allowed))
            self.fail()
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
            v = self.build(node.operand, d)
            return v if isinstance(node.op, ast.UAdd) else -v
        if isinstance(node, ast.BinOp):
            if isinstance(node.op, ast.Pow):
                base = self.build(node.left, d)
                exp = self.build(node.right, d)
                if not (isinstance(exp, sp.Expr) and exp.is_number and exp.is_real):
                    self.fail(_("has an exponent that is not a number; write powers such as x**2"))
                if abs(exp) > MAX_EXPONENT:
                    self.fail(_("has an exponent larger than {most}").format(most=MAX_EXPONENT))
                if base.is_number and base == 0 and exp.is_negative:
                    self.fail(_("divides by zero"))
                return self.check_size(base ** exp)
            op = _OPS.get(type(node.op))
            if op is None:
                self.fail()
            a, b = self.build(node.left, d), self.build(node.right, d)
            if isinstance(node.op, ast.Div) and b.is_number and b == 0:
                self.fail(_("divides by zero"))
            return self.check_size(op(a, b))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            name = node.func.id
            if name in _FUNCTIONS and len(node.args) == 1:
                return _FUNCTIONS[name](self.build(node.args[0], d))
            if name == "Rational" and len(node.args) == 2:
                p, q = (self.build(x, d) for x in node.args)
                if not (isinstance(p, sp.Integer) and isinstance(q, sp.Integer)) or q == 0:
                    self.fail(_("has Rational(p, q) whose p, q are not integers with q ≠ 0"))
                return sp.Rational(p, q)
        self.fail()
