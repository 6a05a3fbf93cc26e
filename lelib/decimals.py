"""Decimal numbers as exact rationals, and back.

A robot description writes its numbers as decimals (``0.089159``, ``2.7518e-02``).
Read as binary floats they carry a representation error of ~1e-17, and in a symbolic
coefficient (section 2, eqs. (2)–(4)) the errors of terms that cancel survive as residues
such as ``1.7e-18*cos(q2)``.  Read as the rationals they denote (``89159/1000000``),
every cancellation is exact.

* :func:`parse_decimal` — a strict reader of one decimal literal (no ``eval``);
* :func:`exact` — a Python float, or every sympy ``Float`` in an expression, as the
  rational of its shortest decimal form (the digits the user wrote);
* :func:`decimal_string` — the inverse for writing files: an exact decimal where one
  exists, else 30 significant digits.

>>> parse_decimal('2.7518e-02')
13759/500000
>>> exact(0.1) + exact(0.2) == exact(0.3)
True
>>> decimal_string(sp.Rational(1, 8)), decimal_string(sp.Rational(1, 3))
('0.125', '0.333333333333333333333333333333')
"""
from __future__ import annotations

import re
from decimal import Decimal, localcontext
from fractions import Fraction

import sympy as sp

from .i18n import gettext as _

__all__ = ["parse_decimal", "exact", "decimal_string"]

# what C's strtod and the URDF readers accept, minus hex, inf and nan
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")

#: significant digits of a number that has no exact decimal form (well past double precision)
DIGITS = 30
#: digits (and decimal exponent) a number read from text may have: hostile text like
#: ``1e999999`` is refused instead of building a million-digit integer
MAX_DIGITS = 400


def parse_decimal(text, where="value"):
    """The exact rational written by the decimal literal ``text``.

    Raises ``ValueError`` naming ``where`` for anything else (an expression, ``nan``,
    ``inf``, a comma decimal, an empty string).
    """
    s = str(text).strip()
    if not _DECIMAL.fullmatch(s):
        shown = s if len(s) <= 40 else s[:37] + "..."
        raise ValueError(_("{where}: {value} is not a number; write a decimal such as 0.25 or 1e-3").format(
            where=where, value=repr(shown)))
    mantissa, _e, exponent = s.lower().partition("e")
    if len(mantissa) > MAX_DIGITS or len(exponent) > 6 or abs(int(exponent or 0)) > MAX_DIGITS:
        raise ValueError(_("{where}: {value} has more than {digits} digits").format(
            where=where, value=repr(s[:40]), digits=MAX_DIGITS))
    f = Fraction(s)
    return sp.Rational(f.numerator, f.denominator)


def exact(value):
    """``value`` with floats replaced by the rationals of their shortest decimal form.

    A Python ``float`` becomes a ``Rational`` (``0.1`` → ``1/10``); in a sympy
    expression every ``Float`` atom does (``0.5*l1`` → ``l1/2``).  Integers, exact
    numbers and symbols are returned unchanged.
    """
    if isinstance(value, bool):
        return value
    if isinstance(value, float):
        return parse_decimal(repr(value))
    if isinstance(value, sp.Float):
        return _float_atom(value)
    if isinstance(value, sp.Basic):
        floats = value.atoms(sp.Float)
        return value.xreplace({f: _float_atom(f) for f in floats}) if floats else value
    return value


def _float_atom(f):
    # a double-precision Float: its shortest repr; a wider one: its own decimal digits
    return parse_decimal(repr(float(f)) if f._prec <= 53 else str(f))


def decimal_string(x) -> str:
    """``x`` (a real number) as a decimal string that :func:`parse_decimal` reads back.

    Rationals with a terminating decimal expansion are written exactly, a double-precision
    ``Float`` as its shortest repr, anything else (``1/3``, ``sqrt(2)/2``, ``pi/2``) with
    30 significant digits.
    """
    x = sp.sympify(x)
    if x == 0:
        return "0"
    if isinstance(x, sp.Rational):
        p, q = int(x.p), int(x.q)
        k = 0
        while q % 2 == 0 or q % 5 == 0:
            q //= 2 if q % 2 == 0 else 5
            k += 1
        if q == 1:      # p / (2^a 5^b) = p · 10^-k · (10^k / 2^a 5^b): a terminating decimal
            digits = Decimal(p * (10 ** k // int(x.q)))
            with localcontext() as ctx:
                ctx.prec = len(digits.as_tuple().digits) + 2        # scaleb() rounds to prec
                return _plain(digits.scaleb(-k))
    if isinstance(x, sp.Float) and x._prec <= 53:
        return repr(float(x))
    v = sp.N(x, DIGITS + 10)
    if not (v.is_Number and v.is_finite):
        raise ValueError(f"number: {x} is not a finite real number")
    return _plain(Decimal(str(sp.Float(v, DIGITS))))


def _plain(d: Decimal) -> str:
    """Decimal without trailing zeros, positional for moderate exponents."""
    if d == 0:
        return "0"
    with localcontext() as ctx:
        ctx.prec = max(len(d.as_tuple().digits), DIGITS) + 2    # normalize() rounds to prec
        d = d.normalize()
    return format(d, "f") if -7 <= d.adjusted() < 21 else format(d, "e")
