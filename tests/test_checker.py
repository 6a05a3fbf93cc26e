"""lelib.teach.checker: equivalent forms pass, each kind of mistake gets its own message, bad
types get a clear one, the reference never leaks unless asked (issue 5)."""
import math
import time

import numpy as np
import pytest
import sympy as sp

from lelib.teach import checker, exercises
from lelib.teach.checker.timelimit import Timeout, time_limit
from lelib.teach.checker import (assert_answer, check, check_array, check_choice, check_expression,
                           check_number)

q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)
m1, m2, m3, R1, l1, l2, l3, a2, g = sp.symbols("m1 m2 m3 R1 l1 l2 l3 a2 g", positive=True)
S, C = sp.sin, sp.cos


# ---------------------------------------------------------------------------------------
# equivalent forms
# ---------------------------------------------------------------------------------------
EQUIVALENT = [
    ("m311", m3 * (l2 + q2 + l3 * C(q3)) ** 2),
    ("m311", sp.expand(m3 * (l2 + q2 + l3 * C(q3)) ** 2)),
    ("m311", m3 * (l2 + q2) ** 2 + 2 * m3 * l3 * (l2 + q2) * C(q3) + m3 * l3 ** 2 * (1 - S(q3) ** 2)),
    ("m211", m2 * l2 ** 2 / 3 + m2 * a2 ** 2 / 12 + m2 * q2 ** 2),
    ("m211", m2 * (4 * l2 ** 2 + a2 ** 2 + 12 * q2 ** 2) / 12),
    ("k312", -m3 * l3 * S(q3) * (l2 + q2) - m3 * l3 ** 2 * S(2 * q3) / 2),
    ("s331", m3 * l3 * (q2 + l2) * S(q3) + m3 * l3 ** 2 * S(2 * q3) / 2),
    ("QG3", -g * l3 * m3 * S(q3 + sp.pi / 2)),
    ("QG3", g * l3 * m3 * C(q3 + sp.pi)),
    ("m323", -m3 * l3 * sp.sqrt(1 - C(q3) ** 2) * sp.sign(S(q3))),
    ("s221", -(m2 * q2)),
    ("m111", m1 * R1 ** 2 * (S(q1) ** 2 + C(q1) ** 2)),     # a term that cancels a variable
]


@pytest.mark.parametrize("name,answer", EQUIVALENT)
def test_equivalent_forms_pass(name, answer):
    r = check(name, answer)
    assert r.ok, r.message
    assert r.details["kind"] == "ok"
    assert r.message == f"{name} is right."


def test_symbols_are_matched_by_name_not_assumptions():
    l2_, q2_, m2_ = sp.symbols("l2 q2 m2")            # no assumptions at all
    a2_ = sp.Symbol("a2", real=True)
    assert check("m211", m2_ * (l2_ ** 2 / 3 + a2_ ** 2 / 12 + q2_ ** 2)).ok


def test_float_coefficients_pass_with_a_note():
    r = check("m211", 1 / 3 * m2 * l2 ** 2 + m2 * a2 ** 2 / 12 + m2 * q2 ** 2)
    assert r.ok
    assert "decimal numbers" in r.message and "Rational" in r.message


def test_symbolic_confirmation_rejects_a_tiny_difference():
    r = check("m211", m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q2 ** 2) + sp.Rational(1, 10 ** 14) * q2)
    assert not r.ok
    assert "very close" in r.message


def test_matrices_pass_in_any_form():
    A01 = sp.Matrix([[C(q1), -S(q1), 0, 0], [S(q1), C(q1), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    assert check("A01", A01).ok
    assert check("A01", A01.tolist()).ok                  # a nested list is a matrix too
    Rz = sp.Matrix([[C(q1), -S(q1), 0, 0], [S(q1), C(q1), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    Tz = sp.eye(4)
    Tz[2, 3] = l1
    Tx = sp.eye(4)
    Tx[0, 3] = q2
    assert check("A03", Rz * Tz * Tx * exercises.reference("A23")).ok


# ---------------------------------------------------------------------------------------
# specific feedback
# ---------------------------------------------------------------------------------------
WRONG = [
    ("s221", m2 * q2, "sign", "the sign is wrong"),
    ("s221", -2 * m2 * q2, "factor", "constant factor"),
    ("m211", m2 * (l2 ** 2 / 3 + l2 * q2 + q2 ** 2 + a2 ** 2 / 12), "extra_term",
     "extra term l2*m2*q2"),
    ("m211", m2 * (l2 ** 2 / 3 + q2 ** 2), "missing_term", "a term is missing (involving a2 and m2)"),
    ("m211", m2 * (l2 ** 2 / 12 + a2 ** 2 / 12 + q2 ** 2), "term_factor",
     "your term l2**2*m2/12 has the wrong numerical factor"),
    ("m211", m2 * (l2 ** 2 / 3 - a2 ** 2 / 12 + q2 ** 2), "term_sign",
     "your term -a2**2*m2/12 has the wrong sign"),
    ("m311", m3 * (l2 + q2 - l3 * C(q3)) ** 2, "term_sign", "have the wrong sign"),
    ("m311", m3 * (q2 + l3 * C(q3)) ** 2, "missing_dependence", "does not depend on l2"),
    ("s221", -m2, "missing_dependence", "does not depend on q2"),
    ("s221", -m2 * q2 * l1, "extra_dependence", "depends on l1, but it should not"),
    ("k312", -m3 * l3 * (l2 + q2 + l3 * C(q3)) * C(q3), "wrong", "not equal"),
    ("m111", 0, "wrong", "your answer is 0"),
    ("m222", 2, "missing_dependence", "does not depend on m2"),
]


@pytest.mark.parametrize("name,answer,kind,text", WRONG)
def test_wrong_answers_get_specific_feedback(name, answer, kind, text):
    r = check(name, answer)
    assert not r.ok
    assert r.details["kind"] == kind, r.message
    assert text in r.message
    assert r.message.startswith(f"{name} is not right: ")


def test_matrix_feedback_names_the_entries():
    A = exercises.reference("A23").as_mutable()
    A[0, 2] = -A[0, 2]
    A[0, 3] = 2 * l2
    r = check("A23", A)
    assert not r.ok and r.details["kind"] == "entries"
    assert "2 entries are wrong" in r.message
    assert "entry (row 1, column 3): the sign is wrong" in r.message
    assert "entry (row 1, column 4): it is off by a constant factor" in r.message


# ---------------------------------------------------------------------------------------
# bad types: a clear message, never an exception
# ---------------------------------------------------------------------------------------
BAD = [
    ("m311", "m3*(l2 + q2 + l3*cos(q3))**2", "string", "type"),
    ("m311", None, "got None", "type"),
    ("m311", [m3, l2], "a list of 2 item(s)", "type"),
    ("m311", 2.0, "the number 2.0 (a float)", "type"),
    ("m311", True, "boolean", "type"),
    ("m311", sp.Eq(sp.Symbol("m311"), m3), "equation", "type"),
    ("m311", m3 * sp.Symbol("x") ** 2, "undefined symbol(s) x", "undefined_symbol"),
    ("m311", sp.Function("f")(q3), "undefined function(s) f", "undefined_function"),
    ("m311", lambda q: q, "a function", "type"),
    ("m311", sp.Matrix([m3]), "1×1 Matrix", "type"),
    ("m311", object(), "type object", "type"),
    ("m311", m3 / (q2 - q2), "", None),                    # zoo: not finite
    ("A01", m3, "expected a 4×4 sympy Matrix", "type"),
    ("A01", sp.eye(3), "got a 3×3 matrix; expected 4×4", "shape"),
    ("A01", [[1, 2], [3]], "not a rectangular matrix", "type"),
]


@pytest.mark.parametrize("name,answer,text,kind", BAD)
def test_bad_types_get_a_clear_message(name, answer, text, kind):
    r = check(name, answer)
    assert not r.ok
    assert text in r.message
    if kind:
        assert r.details["kind"] == kind
    assert "Traceback" not in r.message


def test_undefined_symbol_lists_the_allowed_ones():
    r = check("s221", -sp.Symbol("M2") * q2)
    assert "use only R1 a2 g l1 l2 l3 m1 m2 m3 q1 q2 q3" in r.message
    assert r.details["symbols"] == ["M2"]


def test_unknown_exercise_name_is_a_value_error():
    with pytest.raises(ValueError, match="unknown exercise 'x99'"):
        check("x99", m3)
    with pytest.raises(TypeError, match="exercise name"):
        check(311, m3)


# ---------------------------------------------------------------------------------------
# the reference never leaks unless asked
# ---------------------------------------------------------------------------------------
def _leaks(message, ref):
    """Forms of the reference found in a message (variable names alone are fair game)."""
    forms = {sp.sstr(ref), sp.sstr(sp.expand(ref)), sp.sstr(sp.factor(ref))}
    forms |= {sp.sstr(t) for t in sp.Add.make_args(sp.expand(ref))}
    return [f for f in forms if f in message and not isinstance(sp.sympify(f), sp.Symbol)]


@pytest.mark.parametrize("name,answer,kind,text", WRONG)
def test_feedback_does_not_reveal_the_reference(name, answer, kind, text):
    ref = exercises.reference(name)
    r = check(name, answer)
    # the student's own terms may be quoted ("your term -a2**2*m2/12 has the wrong sign");
    # nothing of the reference may appear otherwise
    own = [sp.sstr(t) for t in sp.Add.make_args(sp.expand(answer))]
    assert [f for f in _leaks(r.message, ref) if not any(f in o for o in own)] == []
    assert "reference" not in r.details
    shown = check(name, answer, reveal=True)
    assert sp.sstr(ref) in shown.message and shown.details["reference"] == sp.sstr(ref)


def test_reveal_on_bad_type_and_numbers():
    assert sp.sstr(exercises.reference("m311")) in check("m311", None, reveal=True).message
    assert "1.5" not in check_number(2.0, 1.5, name="x").message
    assert "The right answer is 1.5" in check_number(2.0, 1.5, name="x", reveal=True).message


def test_assert_answer_raises_with_the_feedback_only(monkeypatch):
    monkeypatch.delenv("LELIB_GRADING", raising=False)
    with pytest.raises(AssertionError) as e:
        assert_answer("s221", m2 * q2)
    assert str(e.value) == "s221 is not right: the sign is wrong."
    assert assert_answer("s221", -m2 * q2).ok


def test_assert_answer_is_a_no_op_in_a_grading_kernel(monkeypatch):
    monkeypatch.setenv("LELIB_GRADING", "1")
    assert assert_answer("s221", m2 * q2) is None      # the verdict is computed outside


# ---------------------------------------------------------------------------------------
# numbers, arrays, choices
# ---------------------------------------------------------------------------------------
def test_check_number_states_the_tolerance():
    r = check_number(1.2345, 1.2346, rtol=1e-3, name="QD1", unit="N")
    assert r.ok and r.message == "QD1 is right (tolerance 0.1 % relative)."
    r = check_number(1.25, 1.2346, rtol=1e-3, name="QD1", unit="N")
    assert not r.ok and "outside the tolerance 0.1 % relative" in r.message
    r = check_number(1.0, 1.0 + 1e-12, rtol=0, atol=1e-9, name="x", unit="N")
    assert r.ok and "1e-09 N absolute" in r.message


@pytest.mark.parametrize("answer,kind,text", [
    (-1.2345, "sign", "the sign is wrong"),
    (12.345, "factor", "factor of 10^1 (units?)"),
    (0.0012345, "factor", "factor of 10^-3"),
    (float("nan"), "not_finite", "finite number"),
    ("1.2", "type", "got the string '1.2'; expected a number"),
    (None, "type", "got None"),
    ([1.2], "type", "expected one number"),
    (1 + 2j, "type", "complex"),
    (q2 * 2, "type", "substitute the numerical values"),
])
def test_check_number_mistakes(answer, kind, text):
    r = check_number(answer, 1.2345, rtol=1e-4, name="QD1")
    assert not r.ok and r.details["kind"] == kind and text in r.message


def test_check_number_accepts_numpy_and_sympy_numbers():
    assert check_number(np.float64(2.0), 2.0).ok
    assert check_number(np.array([2.0]), 2.0).ok
    assert check_number(sp.Rational(1, 2), 0.5).ok
    assert check_number(sp.pi, math.pi).ok


def test_check_array():
    ref = np.array([1.0, 2.0, 3.0])
    assert check_array([1, 2, 3 + 1e-9], ref, rtol=1e-6).ok
    r = check_array([1, 2, 3.1], ref, rtol=1e-3, name="QD")
    assert not r.ok and "1 of 3 values is outside the tolerance 0.1 % relative" in r.message
    assert r.details["worst"] == [2]
    assert check_array(-ref, ref).details["kind"] == "sign"
    assert check_array(ref[::-1], ref).details["kind"] == "order"
    assert "got shape (2,); expected (3,)" in check_array([1, 2], ref).message
    assert "reshape" in check_array(ref.reshape(3, 1), ref).message
    assert "not all numbers" in check_array(["a", 1, 2], ref).message
    assert "non-finite" in check_array([1, np.inf, 3], ref).message
    assert check_array(sp.Matrix([1, 2, 3]), ref.reshape(3, 1)).ok
    assert "got None" in check_array(None, ref).message


def test_check_choice():
    assert check_choice(" Minimum ", "minimum", ("minimum", "maximum", "saddle")).ok
    r = check_choice("maximum", "minimum", ("minimum", "maximum", "saddle"), name="kind")
    assert not r.ok and "not the right choice" in r.message and "minimum" not in r.message
    assert "is not one of" in check_choice("min", "minimum", ("minimum", "maximum")).message
    assert "expected one of the strings" in check_choice(1, "minimum", ("minimum",)).message


# ---------------------------------------------------------------------------------------
# every exercise explains None (that each accepts an independent value of its reference is
# tests/test_exercise_references.py)
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", exercises.names() + ["m111", "m211", "m311", "m222", "m322", "m323",
                                                      "m333", "s221", "s321", "s323", "s331",
                                                      "k211", "k311", "k312", "QG3", "m11", "k12"])
def test_every_exercise_explains_none(name):
    ex = exercises.get(name)
    r = ex.check(None)
    assert not r.ok and "None" in r.message


def test_paper_coefficients_are_the_printed_ones():
    """The references are lelib's; the printed forms of the paper (METHOD.md) pass them."""
    printed = {
        "m111": m1 * R1 ** 2, "m211": m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q2 ** 2),
        "m311": m3 * (l2 + q2 + l3 * C(q3)) ** 2, "m222": m2, "m322": m3, "m323": -m3 * l3 * S(q3),
        "m333": m3 * l3 ** 2, "s221": -m2 * q2, "s321": -m3 * (q2 + l2 + l3 * C(q3)),
        "s323": -m3 * l3 * C(q3), "s331": m3 * l3 * (q2 + l2 + l3 * C(q3)) * S(q3),
        "k211": m2 * q2, "k311": m3 * (l2 + q2 + l3 * C(q3)),
        "k312": -m3 * l3 * (l2 + q2 + l3 * C(q3)) * S(q3), "QG3": -m3 * g * l3 * C(q3),
    }
    for name, expr in printed.items():
        assert check(name, expr).ok, name


# ---------------------------------------------------------------------------------------
# the time limit
# ---------------------------------------------------------------------------------------
def test_time_limit_interrupts_and_nests():
    t0 = time.monotonic()
    with pytest.raises(Timeout):
        with time_limit(0.3):
            with time_limit(5):             # the outer limit still fires
                while True:
                    pass
    assert time.monotonic() - t0 < 2


def test_symbolic_confirmation_out_of_time_accepts_on_numeric_evidence(monkeypatch):
    monkeypatch.setattr(checker.checks, "proved_zero", lambda d, t: None)
    r = check_expression(m3 * (l2 + q2) ** 2, sp.expand(m3 * (l2 + q2) ** 2), name="x")
    assert r.ok and r.details["confirmed"] == "numeric"


def test_probing_is_reproducible_and_respects_ranges():
    # sqrt(l2 - 1) is only real for l2 > 1: a reference undefined on the default range
    with pytest.raises(ValueError, match="not finite on the probe ranges"):
        check_expression(sp.sqrt(l2 - 3), sp.sqrt(l2 - 3), name="x")
    assert check_expression(sp.sqrt(l2 - 3), sp.sqrt(l2 - 3), ranges={"l2": (3.5, 5)}, name="x").ok
    with pytest.raises(ValueError, match="unknown kind"):
        check_expression(l2, l2, ranges={"l2": "weird"})


@pytest.mark.parametrize("module", ["checker", "exercises", "answers"])
def test_docstring_examples(module):
    import doctest
    import importlib
    mod = importlib.import_module(f"lelib.{module}")
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.IGNORE_EXCEPTION_DETAIL)
    assert res.attempted > 0 and res.failed == 0, res
