"""Answer checking — the ONE implementation behind the course's self-checks and the graders.

An answer is right when it equals the reference *up to algebra*.  It is first compared by
expansion (a proof, cheap); otherwise by seeded random probing over each symbol's whole
domain — joint coordinates of either sign (prismatic ones too), masses and lengths positive
over four decades — with extra points on both sides of every ``Abs``, ``sign``,
``Piecewise``, ``Max``/``Min`` switch, and an equality found numerically is confirmed
symbolically under a time limit (or, when sympy cannot prove it, at fresh points and to 40
digits).  Any equivalent form passes (expanded, factored, ``cos²`` written as ``1 − sin²``,
``sin 2x`` as ``2 sin x cos x`` …); ``Abs(ρ)`` for ρ, one branch of a ``Piecewise`` or a
value right only on a typical range does not.

A wrong answer gets *specific* feedback in the student's own terms, without showing the
reference unless ``reveal=True``: a sign error, a constant factor, sin and cos swapped, a
wrong angle (q2 for q3, q1 + q2 for q1), a wrong length (l2 for 2·l2) or parameter, a wrong
power (a missing square, an extra factor), a rounded decimal (0.333 for 1/3), a missing,
extra or mis-signed term, a missing or extra dependence; for a matrix, the wrong entries by
(1-based) position, never saying where the reference has its zeros.  The last resort names
one sample pose, the answer's value there and how the right value compares.  Anything that
is not an expression (a string, a list, ``None``, a float where an expression is expected,
an equation, a function), symbols of names the exercise does not define (with the likely
intended name: ``L3`` → ``l3``, ``theta3`` → ``q3``) and undefined functions get a clear
message, never a traceback.  Expressions in messages are code between backticks; in a
notebook a :class:`CheckResult` shows a word badge (*RIGHT* / *NOT RIGHT*) and the
message with its code intact.

Numbers are accepted within a tolerance the feedback states (``digits=3``: a value rounded
by hand to 3 significant digits); whatever a reveal prints is accepted back.

Public API
----------
``check_expression(answer, reference, symbols=None, *, ranges=None, name, reveal, ...)``
    symbolic answers (scalars or matrices) → :class:`CheckResult`
``check_number(answer, reference, *, rtol, atol, name, unit, reveal, digits)``
``check_array(answer, reference, *, rtol, atol, name, unit, reveal, digits)``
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
