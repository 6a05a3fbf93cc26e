"""The answer wire format between a student's kernel and the grader.

A grading test cell hands the student's answer to the grader with a hidden line
``submit_answer("m311", m311)``: it prints one marker line on the kernel's stdout,
``@@lelib-answer@@ {json}``, holding the answer *serialized* — sympy objects by their
``srepr``, numbers, arrays, strings.  The grader reads it back **outside the
student's kernel** with :func:`decode`, which rebuilds sympy objects from a whitelist
of constructors by walking the syntax tree — never ``eval`` — so nothing a kernel
prints can run code in the grader, and the verdict is computed by code the
submission never touched.

>>> import sympy as sp
>>> x = sp.Symbol('x', positive=True)
>>> decode(encode(sp.cos(x)**2 / 3)) == sp.cos(x)**2 / 3
True
>>> parse_srepr("__import__('os').system('true')")  # doctest: +IGNORE_EXCEPTION_DETAIL
Traceback (most recent call last):
...
lelib.grading.answers.AnswerFormatError: answer: only sympy constructors may be called
"""
from __future__ import annotations

import ast
import json
import math
import numbers
import re
import sys

__all__ = ["MARKER", "submit_answer", "encode", "decode", "parse_srepr", "find_answers",
           "AnswerFormatError"]

MARKER = "@@lelib-answer@@"
MAX_CHARS = 200_000          # a serialized answer longer than this is refused
_MAX_NODES = 40_000
_MAX_ITEMS = 10_000
_MAX_EXPONENT = 1000         # x**e with |e| > this: refused (cannot be checked in time)
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,39}\Z")   # no dunders: names reach printers


class AnswerFormatError(ValueError):
    """A serialized answer that is malformed, too large or not made of sympy objects."""


# =======================================================================================
# kernel side
# =======================================================================================
def encode(value, _depth=0):
    """A JSON-able description of ``value`` (sympy via ``srepr``; others by type)."""
    import sympy as sp
    if _depth > 20:
        return {"type": "other", "typename": "deeply nested container"}
    if isinstance(value, sp.MatrixBase):
        return {"type": "sympy", "srepr": sp.srepr(sp.ImmutableMatrix(value))}
    if isinstance(value, sp.Basic):
        return {"type": "sympy", "srepr": sp.srepr(value)}
    if value is None:
        return {"type": "none"}
    if isinstance(value, bool):
        return {"type": "bool", "value": value}
    np = sys.modules.get("numpy")
    if np is not None and isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return {"type": "bool", "value": value}
    if isinstance(value, numbers.Integral):
        s = str(int(value))
        return {"type": "int", "value": s} if len(s) <= 400 else {"type": "other", "typename": "huge int"}
    if isinstance(value, numbers.Real):
        return {"type": "float", "value": repr(float(value))}
    if isinstance(value, numbers.Complex):
        return {"type": "complex", "re": repr(float(value.real)), "im": repr(float(value.imag))}
    if isinstance(value, str):
        return {"type": "str", "value": value[:_MAX_ITEMS]}
    if np is not None and isinstance(value, np.ndarray):
        if value.dtype.kind in "biuf" and value.size <= _MAX_ITEMS:
            return {"type": "array", "shape": list(value.shape),
                    "data": [repr(float(v)) for v in value.ravel().tolist()]}
        if value.dtype == object and value.size <= _MAX_ITEMS:
            return {"type": "list", "items": [encode(v, _depth + 1) for v in value.tolist()]}
        return {"type": "other", "typename": f"numpy array of dtype {value.dtype}"}
    if isinstance(value, (list, tuple)):
        if len(value) > _MAX_ITEMS:
            return {"type": "other", "typename": f"{type(value).__name__} of {len(value)} items"}
        return {"type": "list" if isinstance(value, list) else "tuple",
                "items": [encode(v, _depth + 1) for v in value]}
    return {"type": "other", "typename": type(value).__name__, "callable": callable(value)}


def submit_answer(name, value):
    """Hand ``value`` to the grader as the answer called ``name`` (used in hidden tests).

    Prints one marker line; the grader checks it outside this kernel.  Prints
    nothing else and never raises for a strange value (the grader explains it).
    """
    try:
        payload = encode(value)
    except Exception as e:                          # a broken object is still an answer
        payload = {"type": "other", "typename": f"unserializable ({type(e).__name__})"}
    text = json.dumps({"name": str(name), **payload}, separators=(",", ":"))
    if len(text) > MAX_CHARS:
        text = json.dumps({"name": str(name), "type": "too_large", "chars": len(text)})
    sys.stdout.write(f"{MARKER} {text}\n")
    sys.stdout.flush()


# =======================================================================================
# grader side
# =======================================================================================
def find_answers(text):
    """``{name: payload}`` from marker lines in ``text`` (the last one of a name wins)."""
    out = {}
    for line in str(text).splitlines():
        line = line.strip()
        if not line.startswith(MARKER):
            continue
        raw = line[len(MARKER):].strip()
        if len(raw) > MAX_CHARS + 1000:
            continue
        try:
            payload = json.loads(raw)
        except ValueError:
            continue
        if isinstance(payload, dict) and isinstance(payload.get("name"), str):
            out[payload["name"]] = payload
    return out


def _float(s):
    if not isinstance(s, str) or len(s) > 40:
        raise AnswerFormatError("answer: malformed number")
    try:
        return float(s)
    except ValueError:
        raise AnswerFormatError("answer: malformed number") from None


class _Opaque:
    """Stands for an object the kernel could not serialize (the checker names its type)."""

    def __init__(self, typename):
        self.typename = typename

    def __repr__(self):
        return f"<{self.typename}>"


def _opaque(typename, is_callable):
    typename = re.sub(r"[^A-Za-z0-9_ .]", "", str(typename))[:60] or "object"
    if is_callable:
        def f(*a, **k):  # noqa: ARG001 - a stand-in, never called by the checker
            return None
        f.__name__ = typename.replace(" ", "_") or "function"
        return f
    cls = type(typename.replace(" ", "_").replace(".", "_") or "object", (_Opaque,), {})
    return cls(typename)


def decode(payload, _depth=0):
    """Rebuild the answer described by ``payload`` (see :func:`encode`) safely."""
    if not isinstance(payload, dict) or _depth > 20:
        raise AnswerFormatError("answer: malformed payload")
    t = payload.get("type")
    if t == "sympy":
        return parse_srepr(payload.get("srepr", ""))
    if t == "none":
        return None
    if t == "bool":
        return bool(payload.get("value"))
    if t == "int":
        s = payload.get("value", "")
        if not isinstance(s, str) or not re.fullmatch(r"-?\d{1,400}", s):
            raise AnswerFormatError("answer: malformed integer")
        return int(s)
    if t == "float":
        return _float(payload.get("value"))
    if t == "complex":
        return complex(_float(payload.get("re")), _float(payload.get("im")))
    if t == "str":
        s = payload.get("value", "")
        return s if isinstance(s, str) else ""
    if t == "array":
        import numpy as np
        shape = payload.get("shape")
        data = payload.get("data")
        if (not isinstance(shape, list) or not all(isinstance(n, int) and 0 <= n <= _MAX_ITEMS for n in shape)
                or not isinstance(data, list) or len(data) > _MAX_ITEMS
                or math.prod(shape) != len(data)):
            raise AnswerFormatError("answer: malformed array")
        return np.array([_float(v) for v in data], dtype=float).reshape(shape)
    if t in ("list", "tuple"):
        items = payload.get("items")
        if not isinstance(items, list) or len(items) > _MAX_ITEMS:
            raise AnswerFormatError("answer: malformed list")
        vals = [decode(v, _depth + 1) for v in items]
        return vals if t == "list" else tuple(vals)
    if t == "too_large":
        raise AnswerFormatError("answer: too large to be checked")
    if t == "other":
        return _opaque(payload.get("typename", "object"), bool(payload.get("callable")))
    raise AnswerFormatError("answer: unknown payload type")


# ---------------------------------------------------------------------------------------
# srepr → sympy, by whitelist
# ---------------------------------------------------------------------------------------
_CONSTRUCTORS = (
    "Symbol Integer Rational Float Add Mul Pow "
    "sin cos tan cot sec csc asin acos atan acot atan2 sinh cosh tanh asinh acosh atanh "
    "exp log Abs sign re im conjugate Max Min "
    "Derivative Integral Sum Tuple Equality Unequality StrictLessThan LessThan "
    "StrictGreaterThan GreaterThan ImmutableDenseMatrix MutableDenseMatrix ImmutableMatrix Matrix"
).split()
_ATOMS = "pi E I oo nan zoo true false EulerGamma".split()
_KEYWORDS = {"precision", "evaluate", "real", "positive", "negative", "nonnegative", "nonpositive",
             "integer", "rational", "commutative", "finite", "complex", "zero", "nonzero",
             "extended_real", "imaginary", "odd", "even", "prime"}


def parse_srepr(text):
    """A sympy object from ``srepr`` text, built only from whitelisted constructors.

    Raises :class:`AnswerFormatError` for anything else (names, attributes, lambdas,
    comprehensions …), for oversized input and for powers too large to check.
    """
    import sympy as sp
    if not isinstance(text, str):
        raise AnswerFormatError("answer: expected srepr text")
    if len(text) > MAX_CHARS:
        raise AnswerFormatError("answer: too large to be checked")
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        raise AnswerFormatError("answer: not a valid sympy expression") from None
    count = sum(1 for _ in ast.walk(tree))
    if count > _MAX_NODES:
        raise AnswerFormatError("answer: too large to be checked")
    ctor = {n: getattr(sp, n) for n in _CONSTRUCTORS}
    atoms = {"pi": sp.pi, "E": sp.E, "I": sp.I, "oo": sp.oo, "nan": sp.nan, "zoo": sp.zoo,
             "true": sp.true, "false": sp.false, "EulerGamma": sp.EulerGamma}

    def lit(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (str, int, float, bool, type(None))):
            if isinstance(node.value, int) and not isinstance(node.value, bool) and abs(node.value) > 10 ** 400:
                raise AnswerFormatError("answer: a number is too large to be checked")
            if isinstance(node.value, str) and len(node.value) > 1000:
                raise AnswerFormatError("answer: a string is too long")
            return node.value
        if (isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub)
                and isinstance(node.operand, ast.Constant) and isinstance(node.operand.value, (int, float))
                and not isinstance(node.operand.value, bool)):
            return -lit(node.operand)
        raise _Reject

    class _Reject(Exception):
        pass

    def build(node, depth=0):
        if depth > 400:
            raise AnswerFormatError("answer: nested too deeply")
        if isinstance(node, ast.Expression):
            return build(node.body, depth + 1)
        if isinstance(node, ast.Name):
            if node.id in atoms:
                return atoms[node.id]
            raise AnswerFormatError(f"answer: {node.id!r} is not a sympy constructor")
        if isinstance(node, (ast.List, ast.Tuple)):
            if len(node.elts) > _MAX_ITEMS:
                raise AnswerFormatError("answer: too large to be checked")
            return [build(e, depth + 1) for e in node.elts]
        if isinstance(node, ast.Call):
            func = node.func
            # Function('f')(x): an undefined function, kept so the checker can name it
            if isinstance(func, ast.Call) and isinstance(func.func, ast.Name) and func.func.id == "Function":
                fname = lit(func.args[0]) if len(func.args) == 1 and not func.keywords else None
                if not isinstance(fname, str) or not _NAME.match(fname):
                    raise AnswerFormatError("answer: malformed function name")
                args = [build(a, depth + 1) for a in node.args]
                return sp.Function(fname)(*args)
            if not isinstance(func, ast.Name):
                raise AnswerFormatError("answer: only sympy constructors may be called")
            if func.id not in ctor:
                raise AnswerFormatError(f"answer: {func.id!r} is not a sympy constructor")
            kw = {}
            for k in node.keywords:
                if k.arg not in _KEYWORDS:
                    raise AnswerFormatError(f"answer: unexpected keyword {k.arg!r}")
                try:
                    kw[k.arg] = lit(k.value)
                except _Reject:
                    raise AnswerFormatError("answer: keyword values must be literals") from None
            if func.id in ("Symbol",):
                if len(node.args) != 1:
                    raise AnswerFormatError("answer: malformed Symbol")
                try:
                    nm = lit(node.args[0])
                except _Reject:
                    raise AnswerFormatError("answer: malformed Symbol") from None
                if not isinstance(nm, str) or not _NAME.match(nm):
                    raise AnswerFormatError("answer: symbol names must be identifiers")
                if not all(isinstance(v, bool) for v in kw.values()):
                    raise AnswerFormatError("answer: malformed Symbol assumptions")
                return sp.Symbol(nm, **kw)
            if func.id in ("Integer", "Rational", "Float"):
                try:
                    args = [lit(a) for a in node.args]
                except _Reject:
                    raise AnswerFormatError(f"answer: malformed {func.id}") from None
                if "precision" in kw and (not isinstance(kw["precision"], int) or not 1 <= kw["precision"] <= 1000):
                    raise AnswerFormatError("answer: malformed Float precision")
                if any(isinstance(a, str) and len(a) > 420 for a in args):
                    raise AnswerFormatError("answer: a number is too large to be checked")
                try:
                    return ctor[func.id](*args, **kw)
                except (TypeError, ValueError):
                    raise AnswerFormatError(f"answer: malformed {func.id}") from None
            args = [build(a, depth + 1) for a in node.args]
            if func.id == "Pow" and len(args) == 2:
                e = args[1]
                if e.is_Number and e.is_finite and abs(e) > _MAX_EXPONENT:
                    raise AnswerFormatError("answer: a power is too large to be checked")
            kw.pop("evaluate", None)
            try:
                return ctor[func.id](*args, **kw)
            except AnswerFormatError:
                raise
            except Exception:
                raise AnswerFormatError(f"answer: malformed {func.id}(...)") from None
        if isinstance(node, ast.Constant) or isinstance(node, ast.UnaryOp):
            try:
                v = lit(node)
            except _Reject:
                raise AnswerFormatError("answer: unexpected syntax") from None
            return v
        raise AnswerFormatError(f"answer: unexpected syntax ({type(node).__name__})")

    try:
        return build(tree)
    except RecursionError:
        raise AnswerFormatError("answer: nested too deeply") from None
