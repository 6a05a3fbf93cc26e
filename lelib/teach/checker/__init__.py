"""Answer checking — the ONE implementation behind the course's self-checks and the graders.

An answer is right when it equals the reference *up to algebra*: it is first compared
with the reference by seeded random numeric probing over the parameters' physical
ranges (masses and lengths > 0, angles any real, prismatic coordinates lengths), then
an equality found numerically is confirmed symbolically under a time limit.  Any
equivalent form passes (expanded, factored, ``cos²`` written as ``1 − sin²`` …).  A
wrong answer gets *specific* feedback — a sign error, a constant factor, a missing or
extra dependence on a variable, a missing, extra or mis-signed term — without showing
the reference unless ``reveal=True``.  Anything that is not an expression (a string, a
list, ``None``, a float where an expression is expected, an equation, a function),
undefined symbols and undefined functions get a clear message, never a traceback.

Public API
----------
``check_expression(answer, reference, symbols=None, *, ranges=None, name, reveal, ...)``
    symbolic answers (scalars or matrices) → :class:`CheckResult`
``check_number(answer, reference, *, rtol, atol, name, unit, reveal)``
``check_array(answer, reference, *, rtol, atol, name, unit, reveal)``
``check_choice(answer, reference, choices, *, name, reveal)``
    numeric answers (tolerances are stated in the feedback) and one-of-several answers
``check(name, answer, *, reveal=False)``
    a named exercise: the paper-3dof coefficient names (``m111`` … ``k312``, ``QG3``,
    totals ``m11`` …) with the reference computed by :func:`lelib.coefficient`, or any
    exercise of :mod:`lelib.teach.exercises`
``assert_answer(name, answer, *, reveal=False)``
    :func:`check`, raising ``AssertionError(feedback)`` unless right (test cells)

>>> import sympy as sp
>>> q3 = sp.Symbol('q3', real=True)
>>> m2, m3, l2, l3, q2 = sp.symbols('m2 m3 l2 l3 q2', positive=True)
>>> check('m311', m3*(l2 + q2)**2 + 2*m3*l3*(l2 + q2)*sp.cos(q3) + m3*l3**2*(1 - sp.sin(q3)**2)).ok
True
>>> check('s221', m2*q2).message
's221 is not right: the sign is wrong.'
"""
from __future__ import annotations

from .checks import assert_answer, check, check_array, check_choice, check_expression, check_number
from .probe import RANGES
from .result import CheckResult

__all__ = ["CheckResult", "check_expression", "check_number", "check_array", "check_choice",
           "check", "assert_answer", "RANGES"]
