"""lelib.teach.checker: equivalent forms pass, near misses fail, each kind of mistake gets its
own message in the student's terms, bad types and mistyped symbols get a clear one, the
reference never leaks unless asked — and what a reveal prints is accepted back.

Every message a test here produces is scanned for punctuation defects (see
``_messages_are_clean``)."""
import ast
import html
import math
import re
import time

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from lelib.teach import checker, exercises
from lelib.teach.checker import (assert_answer, check, check_array, check_choice, check_expression,
                                 check_number)
from lelib.teach.checker.result import KINDS, CheckResult
from lelib.teach.checker.timelimit import Timeout, time_limit

q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)
m1, m2, m3, R1, l1, l2, l3, a2, g = sp.symbols("m1 m2 m3 R1 l1 l2 l3 a2 g", positive=True)
S, C = sp.sin, sp.cos
RHO = l2 + q2 + l3 * C(q3)          # negative inside notebook 08's own box


# ---------------------------------------------------------------------------------------
# every message produced by a test is clean
# ---------------------------------------------------------------------------------------
_DEFECTS = [(r"\.;", "'.;'"), (r"(?<!\.)\.\.(?!\.)", "a double period"), (r"\. \.", "'. .'"),
            (r" [,.;:](?!\d)", "a space before punctuation"), (r"[,;:]\.", "',.' or ';.'"),
            (r",,|;;", "doubled punctuation"), (r"  ", "a double space"), (r"\.,", "'.,'")]


def message_defects(msg):
    """What is wrong with the punctuation of a message (empty when it is clean)."""
    found = [what for pat, what in _DEFECTS if re.search(pat, msg)]
    if msg.count("`") % 2:
        found.append("unbalanced backticks")
    if not re.search(r"[.?]\)?$", msg):
        found.append("no final period")
    if msg != msg.strip():
        found.append("leading or trailing blanks")
    return found


@pytest.fixture(autouse=True)
def _messages_are_clean(monkeypatch):
    made = []
    init = CheckResult.__init__

    def recording(self, *a, **k):
        init(self, *a, **k)
        made.append(self)

    monkeypatch.setattr(CheckResult, "__init__", recording)
    yield made
    bad = {r.message: message_defects(r.message) for r in made if message_defects(r.message)}
    assert not bad, bad


def test_the_message_scanner_finds_defects():
    assert message_defects("x is not right: the sign is wrong.") == []
    assert message_defects("1 entry is wrong — entry (row 1, column 1): the sign is wrong.") == []
    assert "'.;'" in message_defects("a: it is wrong.; b")
    assert "a double period" in message_defects("it is wrong..")
    assert message_defects("sqrt … (It contains decimal numbers.)") == []
    assert "unbalanced backticks" in message_defects("your term `x has the wrong sign.")
    assert "no final period" in message_defects("it is wrong")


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
    # the forms of item 3 of the course's checker brief
    ("m311", sp.factor(sp.expand(m3 * RHO ** 2))),             # factored back
    ("m311", m3 * sp.Abs(RHO) ** 2),                         # |ρ|² = ρ² for real ρ
    ("m311", m3 * RHO * (l2 + q2 + l3 * sp.sqrt(1 - S(q3) ** 2) * sp.sign(C(q3)))),
    ("s331", m3 * l3 * RHO * 2 * S(q3 / 2) * C(q3 / 2)),     # sin(2x) = 2 sin x cos x
    ("k312", -m3 * l3 * (l2 + q2) * S(q3) - m3 * l3 ** 2 * S(q3) * C(q3)),
    ("m323", -m3 * l3 * C(q3 - sp.pi / 2)),                  # cos(q3 − π/2) = sin q3
    ("m211", m2 * (sp.Rational(1, 3) * l2 ** 2 + sp.Rational(1, 12) * a2 ** 2 + q2 ** 2)),
    ("m211", m2 * l2 ** 2 * sp.Rational(4, 12) + m2 * a2 ** 2 / 12 + m2 * q2 ** 2),
    ("QG3", -m3 * g * l3 * (1 - 2 * S(q3 / 2) ** 2)),
    ("s321", -m3 * (q2 + l2 + l3 * C(-q3))),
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
    # positive=True on a joint coordinate, plain symbols in a trigonometric answer
    Q2, Q3, L2, L3, M3 = sp.symbols("q2 q3 l2 l3 m3", positive=True)
    assert check("s331", M3 * L3 * (L2 + Q2 + L3 * sp.cos(Q3)) * sp.sin(Q3)).ok
    P2, P3, K2, K3, N3 = sp.symbols("q2 q3 l2 l3 m3")
    assert check("k312", -N3 * K3 * (K2 + P2 + K3 * sp.cos(P3)) * sp.sin(P3)).ok
    # and a matrix built from symbols of other assumptions
    assert check("A23", exercises.reference("A23").subs({q3: P3, l2: K2})).ok


def test_float_coefficients_pass_with_a_note():
    # Python's 1/3 is the float nearest 1/3: the student wrote 1/3, and is told it is a float
    r = check("m211", 1 / 3 * m2 * l2 ** 2 + m2 * a2 ** 2 / 12 + m2 * q2 ** 2)
    assert r.ok
    assert "decimal numbers" in r.message and "`sp.Rational(1, 3)`" in r.message


@pytest.mark.parametrize("coefficient", [0.333, 0.3333, 0.33])
def test_a_rounded_decimal_is_not_the_fraction(coefficient):
    """The coefficients are exact: 0.333 for 1/3 is named, not accepted (no exercise of the
    course says decimals are fine for a symbolic answer)."""
    r = check("m211", coefficient * m2 * l2 ** 2 + m2 * a2 ** 2 / 12 + m2 * q2 ** 2)
    assert not r.ok and r.details["kind"] == "decimal", r.message
    assert f"rounded decimal number(s) `{coefficient:g}`" in r.message and "exact" in r.message
    assert check_expression(coefficient, sp.Rational(1, 3), name="c").details["kind"] == "decimal"


def test_symbolic_confirmation_rejects_a_tiny_difference():
    r = check("m211", m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q2 ** 2) + sp.Rational(1, 10 ** 14) * q2)
    assert not r.ok
    assert "very close" in r.message


# ---------------------------------------------------------------------------------------
# no false positives: near misses fail over the whole domain of each symbol
# ---------------------------------------------------------------------------------------
x_real = sp.Symbol("x", real=True)
NEAR_MISSES = [
    # Abs / sqrt of a square for a quantity of either sign (ρ < 0 inside notebook 08's box)
    ("s331", m3 * l3 * sp.Abs(RHO) * S(q3), "branch"),
    ("s331", m3 * l3 * sp.sqrt(RHO ** 2) * S(q3), "branch"),
    ("k311", m3 * sp.Abs(RHO), "branch"),
    ("k211", m2 * sp.sqrt(q2 ** 2), "branch"),               # a prismatic coordinate < 0
    ("k211", m2 * sp.sign(q2) * q2, "branch"),
    ("s221", -m2 * sp.Abs(q2), "branch"),
    # a branch of a Piecewise
    ("s221", sp.Piecewise((-m2 * q2, q2 > 0), (m2 * q2, True)), "branch"),
    ("QG3", sp.Piecewise((-m3 * g * l3 * C(q3), q3 < sp.pi), (0, True)), "branch"),
    ("m311", sp.Piecewise((m3 * RHO ** 2, RHO > 0), (0, True)), "branch"),
    # right only inside the old probe ranges (lengths in (0.5, 2), angles in (−π, π),
    # prismatic coordinates in (0.5, 2))
    ("m333", m3 * sp.Min(l3, 2) ** 2, "branch"),
    ("m333", sp.Piecewise((m3 * l3 ** 2, l3 < 2.5), (m3, True)), "branch"),
    ("k211", m2 * sp.Max(q2, 0), "branch"),
    ("m222", m2 * sp.Heaviside(q2 + 1), "branch"),
    ("s221", -m2 * q2 * sp.Heaviside(l2 - sp.Rational(2, 5)), "branch"),
    # a decimal where an exact fraction is needed
    ("m211", 0.333 * m2 * l2 ** 2 + m2 * a2 ** 2 / 12 + m2 * q2 ** 2, "decimal"),
    ("m211", m2 * (0.3333 * l2 ** 2 + 0.0833 * a2 ** 2 + q2 ** 2), "decimal"),
]


@pytest.mark.parametrize("name,answer,kind", NEAR_MISSES)
def test_near_misses_are_rejected(name, answer, kind):
    r = check(name, answer)
    assert not r.ok, f"{name} = {answer} accepted"
    assert r.details["kind"] == kind, r.message


def test_abs_rho_names_the_quantity_that_changes_sign():
    r = check("s331", m3 * l3 * sp.Abs(RHO) * S(q3))
    assert r.message == ("s331 is not right: it agrees with the right answer only where "
                         "`l2 + l3*cos(q3) + q2` is positive: check `Abs(l2 + l3*cos(q3) + q2)` "
                         "(joint coordinates and angles take either sign).")


def test_near_misses_of_a_bare_variable():
    x = x_real
    for answer in (sp.Abs(x), sp.sqrt(x ** 2), sp.sign(x) * x, sp.Max(x, 0),
                   sp.Piecewise((x, x > 0), (-x, True)), sp.atan2(sp.sin(x), sp.cos(x))):
        r = check_expression(answer, x, name="x")
        assert not r.ok, answer
    assert check_expression(sp.atan2(sp.sin(x), sp.cos(x)), x, ranges={"x": (-3, 3)}, name="x").ok
    xp = sp.Symbol("x", positive=True)             # positive: sqrt(x²) is x
    assert check_expression(sp.sqrt(xp ** 2), xp, name="x").ok


def test_a_prismatic_coordinate_is_probed_on_both_signs():
    from lelib.teach.checker.probe import Probe
    ex = exercises.get("s331")
    assert ex.ranges["q2"] == "coordinate" and ex.ranges["q3"] == "angle"
    syms = sorted(ex.reference.free_symbols, key=lambda s: s.name)
    p = Probe(syms, ex.ranges, 16, 0)
    rho = p.eval([RHO])[0]
    assert (rho < 0).sum() >= 3 and (rho > 0).sum() >= 3


def test_a_symbolic_proof_is_tried_before_probing(monkeypatch):
    calls = []
    real = checker.probe.Probe.eval
    monkeypatch.setattr(checker.probe.Probe, "eval",
                        lambda self, *a, **k: calls.append(1) or real(self, *a, **k))
    r = check("m311", sp.expand(m3 * RHO ** 2))
    assert r.ok and r.details["confirmed"] == "symbolic" and calls == []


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
    ("s221", m2 * q2, "sign", "the sign is wrong."),
    ("s221", -2 * m2 * q2, "factor", "it is off by a constant factor."),
    # sin ↔ cos
    ("QG3", -m3 * g * l3 * S(q3), "sin_cos", "sin and cos are swapped: `sin(q3)` where `cos(q3)` belongs."),
    ("s331", m3 * l3 * RHO * C(q3), "sin_cos",
     "sin and cos are swapped: one of your `cos(q3)` where `sin(q3)` belongs."),
    ("s321", -m3 * (q2 + l2 + l3 * S(q3)), "sin_cos",
     "sin and cos are swapped: `sin(q3)` where `cos(q3)` belongs."),
    ("k312", -m3 * l3 * (l2 + q2) * S(q3) - m3 * l3 ** 2 * S(q3) * S(q3), "sin_cos",
     "sin and cos are swapped in one factor: your term `-l3**2*m3*sin(q3)**2` has `sin(q3)**2` where "
     "`sin(q3)*cos(q3)` belongs."),
    ("k312", -m3 * l3 * (l2 + q2) * S(q3) - m3 * l3 ** 2 * C(2 * q3) / 2, "sin_cos",
     "sin and cos are swapped: `cos(2*q3)` where `sin(2*q3)` belongs."),
    # a wrong power: a missing square, an extra factor of the variable
    ("m311", m3 * RHO, "power", "your answer has `l2 + l3*cos(q3) + q2` where "
                                "`(l2 + l3*cos(q3) + q2)**2` belongs (a missing square?)."),
    ("m211", m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q2), "power",
     "your term `m2*q2` has `q2` where `q2**2` belongs (a missing square?)."),
    ("m211", m2 * l2 ** 2 / 3 + m2 * a2 ** 2 / 12 + m2 * q2 ** 3, "power",
     "your term `m2*q2**3` has `q2**3` where `q2**2` belongs (a factor `q2` too many)."),
    ("s221", -m2 * q2 ** 2, "power", "your answer has `q2**2` where `q2` belongs (a factor `q2` too many)."),
    ("s221", -m2, "power", "your answer lacks a factor `q2`."),
    ("s221", -m2 * q2 * l1, "power", "your answer has a factor `l1` too many."),
    ("k312", -m3 * l3 * RHO * S(q3) ** 2, "power",
     "your answer has `sin(q3)**2` where `sin(q3)` belongs (a factor `sin(q3)` too many)."),
    # a wrong angle argument
    ("m323", -m3 * l3 * S(q2), "argument", "a joint coordinate is wrong: `q2` where `q3` belongs."),
    ("m311", m3 * (l2 + q2 + l3 * C(q2 + q3)) ** 2, "argument",
     "the angle is wrong: `q2 + q3` where `q3` belongs (in `cos(q2 + q3)`)."),
    ("s331", m3 * l3 * RHO * S(q1 + q3), "argument",
     "the angle is wrong: `q1 + q3` where `q3` belongs (in `sin(q1 + q3)`)."),
    # a wrong length
    ("m211", m2 * (l2 ** 2 / 12 + a2 ** 2 / 12 + q2 ** 2), "length",
     "a length is wrong: `l2` where `2*l2` belongs."),         # the bar is 2·l2 long
    ("m333", m3 * l2 ** 2, "length", "a length is wrong: `l2` where `l3` belongs."),
    ("QG3", -m3 * g * l3 * C(q3) / 2, "factor", "it is off by a constant factor."),
    ("k311", m3 * (l2 + q2 + 2 * l3 * C(q3)), "length",
     "a length is wrong: `l3` where `l3/2` belongs."),
    ("s221", -m3 * q2, "parameter", "a parameter is wrong: `m3` where `m2` belongs."),
    # missing, extra, mis-signed, mis-scaled terms
    ("m211", m2 * (l2 ** 2 / 3 + l2 * q2 + q2 ** 2 + a2 ** 2 / 12), "extra_term",
     "it has an extra term `l2*m2*q2` that should not be there."),
    ("k312", -m3 * l3 * RHO * S(q3) + m2, "extra_term",
     "it has an extra term `m2` that should not be there."),
    ("m211", m2 * (l2 ** 2 / 3 + q2 ** 2), "missing_term", "a term is missing (involving a2 and m2)."),
    ("m211", m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q2 ** 2 / 2), "term_factor",
     "your term `m2*q2**2/2` has the wrong numerical factor."),
    ("m211", m2 * (l2 ** 2 / 3 - a2 ** 2 / 12 + q2 ** 2), "term_sign",
     "your term `-a2**2*m2/12` has the wrong sign."),
    ("m311", m3 * (l2 + q2 - l3 * C(q3)) ** 2, "term_sign",
     "your terms `-2*l3*m3*q2*cos(q3)`, `-2*l2*l3*m3*cos(q3)` have the wrong sign."),
    # dependence
    ("m311", m3 * (q2 + l3 * C(q3)) ** 2, "missing_dependence", "it does not depend on l2, but it should."),
    ("m222", 2, "missing_dependence", "it does not depend on m2, but it should."),
    ("m111", 0, "wrong", "your answer is 0, but this quantity does not vanish."),
]


@pytest.mark.parametrize("name,answer,kind,text", WRONG)
def test_wrong_answers_get_specific_feedback(name, answer, kind, text):
    r = check(name, answer)
    assert not r.ok
    assert r.details["kind"] == kind, r.message
    assert kind in KINDS
    assert r.message == f"{name} is not right: {text}"


PLANAR = [   # the tip's x of a planar 2R arm, as notebook 01 asks for it
    (l1 * C(q1 + q2) + l2 * C(q1 + q2), "argument",
     "in your term `l1*cos(q1 + q2)`, the angle is wrong: `q1 + q2` where `q1` belongs (in "
     "`cos(q1 + q2)`)."),
    (l1 * C(q1) + l2 * C(q2), "argument", "the angle is wrong: `q2` where `q1 + q2` belongs (in `cos(q2)`)."),
    (l1 * C(q1) + l2 * C(q1 - q2), "argument",
     "the angle is wrong: `q1 - q2` where `q1 + q2` belongs (in `cos(q1 - q2)`)."),
    (l1 * S(q1) + l2 * C(q1 + q2), "sin_cos", "sin and cos are swapped: `sin(q1)` where `cos(q1)` belongs."),
    (l1 * C(q1) + l1 * C(q1 + q2), "length",
     "in your term `l1*cos(q1 + q2)`, a length is wrong: `l1` where `l2` belongs."),
    (2 * l1 * C(q1) + l2 * C(q1 + q2), "term_factor", "your term `2*l1*cos(q1)` has the wrong numerical factor."),
    (l1 * C(q1) ** 2 + l2 * C(q1 + q2), "power",
     "your term `l1*cos(q1)**2` has `cos(q1)**2` where `cos(q1)` belongs (a factor `cos(q1)` too many)."),
]


@pytest.mark.parametrize("answer,kind,text", PLANAR)
def test_wrong_angles_and_lengths_of_a_planar_arm(answer, kind, text):
    r = check_expression(answer, l1 * C(q1) + l2 * C(q1 + q2), name="x of the tip")
    assert (r.details["kind"], r.message) == (kind, f"x of the tip is not right: {text}")


def test_the_last_resort_names_a_pose_and_how_the_right_value_compares():
    r = check("k312", -m3 * l3 * RHO * C(q3))
    assert r.details["kind"] == "sin_cos"           # not the last resort: swapped sin/cos
    answer = m3 * l3 * S(q3) * q3
    r = check("s323", answer)
    assert r.details["kind"] == "wrong"
    m = re.fullmatch(r"s323 is not right: it is not equal to the right answer: at q3 = (-?[\d.]+) "
                     r"\(with l3 = ([\d.]+), m3 = ([\d.]+)\) your expression is "
                     r"(-?[\d.]+); the right value is (also )?(positive|negative) and about ([\d.]+) "
                     r"times (as large|smaller)\.", r.message)
    assert m, r.message
    pose = {q3: float(m[1]), l3: float(m[2]), m3: float(m[3])}
    assert r.details["pose"] == {"q3": pose[q3], "l3": pose[l3], "m3": pose[m3]}
    # the numbers said are the numbers there: the student can reproduce them
    mine = float(answer.subs(pose))
    right = float(exercises.reference("s323").subs(pose))
    assert float(m[4]) == pytest.approx(mine, rel=5e-3)
    assert (m[6] == "negative") == (right < 0) and (m[5] is not None) == (mine * right > 0)
    said = float(m[7]) if m[8] == "as large" else 1 / float(m[7])
    assert said == pytest.approx(abs(right / mine), rel=0.05)
    assert sp.sstr(exercises.reference("s323")) not in r.message


def test_matrix_feedback_names_the_entries():
    A = exercises.reference("A23").as_mutable()
    A[0, 2] = -A[0, 2]
    A[0, 3] = 2 * l2
    r = check("A23", A)
    assert not r.ok and r.details["kind"] == "entries"
    assert r.message == ("A23 is not right: 2 entries are wrong — entry (row 1, column 3): the sign "
                         "is wrong; entry (row 1, column 4): it is off by a constant factor.")
    assert r.details["positions"] == [(1, 3), (1, 4)]


def test_matrix_feedback_does_not_reveal_where_the_zeros_are():
    """An entry that should be 0 is only said to be wrong — never that it should vanish, have
    no terms, or what value it has at a pose."""
    ref = exercises.reference("A23")
    A = ref.as_mutable()
    A[1, 0] = S(q3)            # the reference has 0 here
    A[2, 3] = l2               # and here
    A[0, 0] = S(q3)            # a nonzero entry with sin for cos
    r = check("A23", A)
    assert r.message == ("A23 is not right: 3 entries are wrong — entry (row 1, column 1): sin and "
                         "cos are swapped: `sin(q3)` where `cos(q3)` belongs; entry (row 2, column 1): "
                         "it is not equal to the right answer; entry (row 3, column 4): it is not equal "
                         "to the right answer.")
    for said in ("vanish", "should not contain", "terms it has", "your expression is", "is 0"):
        assert said not in r.message
    # a whole wrong H: which entries, and how — only for the nonzero ones
    H = exercises.reference("H_bar").as_mutable()
    H[0, 1] = H[1, 0] = m2 * l2 * a2
    r = check("H_bar", H)
    assert r.details["positions"] == [(1, 2), (2, 1)]
    assert "entry (row 1, column 2): it is not equal to the right answer;" in r.message


def test_a_transposed_matrix_is_named():
    r = check("A23", exercises.reference("A23").T)
    assert r.details["kind"] == "transposed"
    assert r.message == ("A23 is not right: it is the transpose of the right matrix (rows and columns "
                         "exchanged).")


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
    ("m311", m3 * sp.Symbol("x") ** 2, "uses the symbol `x`, which is not defined for this exercise.",
     "undefined_symbol"),
    ("m311", sp.Function("f")(q3), "uses the undefined function `f`", "undefined_function"),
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


ALL = "R1 a2 g l1 l2 l3 m1 m2 m3 q1 q2 q3"
MISNAMED = [
    ("m333", sp.Symbol("M3") * l3 ** 2, "M3", ["m3"]),
    ("m333", m3 * sp.Symbol("L3") ** 2, "L3", ["l3"]),
    ("m333", m3 * sp.Symbol("l_3") ** 2, "l_3", ["l3"]),
    ("m333", m3 * sp.Symbol("l_{3}") ** 2, "l_{3}", ["l3"]),
    ("QG3", -m3 * g * l3 * C(sp.Symbol("theta3")), "theta3", ["q3"]),
    ("QG3", -m3 * g * l3 * C(sp.Symbol("θ₃")), "θ₃", ["q3"]),
    ("QG3", -m3 * g * l3 * C(sp.Symbol("theta_3", real=True)), "theta_3", ["q3"]),
    ("s221", -sp.Symbol("M2") * q2, "M2", ["m2"]),
    ("m333", m3 * sp.Symbol("l") ** 2, "l", ["l1", "l2", "l3"]),
]


@pytest.mark.parametrize("name,answer,wrong,meant", MISNAMED)
def test_a_symbol_of_the_wrong_name_is_told_so(name, answer, wrong, meant):
    r = check(name, answer)
    assert not r.ok and r.details["kind"] == "undefined_symbol"
    did = " or ".join([", ".join(f"`{m}`" for m in meant[:-1]), f"`{meant[-1]}`"] if len(meant) > 1
                      else [f"`{meant[0]}`"])
    assert r.message == (f"{name}: uses the symbol `{wrong}`, which is not defined for this exercise; "
                         f"did you mean {did}? The symbols here are {ALL}.")
    assert r.details["symbols"] == [wrong] and r.details["suggestions"] == {wrong: meant}


def test_several_wrong_names_and_one_without_a_suggestion():
    r = check("m333", sp.Symbol("M3") * sp.Symbol("L3") ** 2 * sp.Symbol("zeta"))
    assert r.message == ("m333: uses the symbols `L3`, `M3` and `zeta`, which are not defined for this "
                         "exercise; did you mean `l3` for `L3`, `m3` for `M3`? The symbols here are "
                         f"{ALL}.")
    assert r.details["suggestions"] == {"L3": ["l3"], "M3": ["m3"]}


def test_undefined_function_is_named():
    r = check("m311", sp.Function("f")(q3))
    assert r.message == ("m311: uses the undefined function `f`; only sympy's functions (`sp.sin`, "
                         "`sp.cos`, `sp.sqrt` …) are known here.")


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
    assert f"`{sp.sstr(exercises.reference('m311'))}`" in check("m311", None, reveal=True).message
    assert "1.5" not in check_number(2.0, 1.5, name="x").message
    assert "The right answer is `1.5`." in check_number(2.0, 1.5, name="x", reveal=True).message
    assert "The right answer is `1.5`." in check_number(None, 1.5, name="x", reveal=True).message
    assert "The right answer is `[1.5, 2]`." in check_array(None, [1.5, 2.0], name="x", reveal=True).message
    assert "The right answer is `minimum`." in check_choice(None, "minimum", ("minimum", "maximum"),
                                                          name="x", reveal=True).message


# ---------------------------------------------------------------------------------------
# readable in a notebook: code stays code, the cue is words, not an emoji
# ---------------------------------------------------------------------------------------
def _code_spans_rendered(markdown):
    from markdown_it import MarkdownIt              # CommonMark, as JupyterLab renders Markdown
    return re.findall(r"<code>(.*?)</code>", MarkdownIt().render(markdown), re.S)


def _no_emoji(text):
    return not any(ord(c) >= 0x1F000 or 0x2600 <= ord(c) <= 0x27BF or 0x2B00 <= ord(c) <= 0x2BFF
                   for c in text)


@pytest.mark.parametrize("name,answer", [("m211", None), ("m211", m2 * q2), ("m311", m3 * RHO),
                                         ("A23", exercises.reference("A23").T), ("m211", 0.333 * m2)])
def test_markdown_and_html_keep_expressions_intact(name, answer):
    r = check(name, answer, reveal=True)
    ref = r.details["reference"]
    spans = re.findall(r"`([^`]*)`", r.message)
    assert ref in spans
    md = r._repr_markdown_()
    assert md.startswith("**NOT RIGHT** ") and _no_emoji(md)
    rendered = [html.unescape(c) for c in _code_spans_rendered(md)]
    assert rendered == spans                        # every expression renders as itself
    # outside code nothing is emphasis: the text reads as the message does
    from markdown_it import MarkdownIt
    out = MarkdownIt().render(md)
    assert "<em>" not in out and out.count("<strong>") == 1
    h = r._repr_html_()
    assert _no_emoji(h) and ">NOT RIGHT</span>" in h
    assert [html.unescape(c) for c in re.findall(r"<code>(.*?)</code>", h, re.S)] == spans


def test_a_right_answer_shows_a_word_badge():
    r = check("m211", m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q2 ** 2))
    assert r._repr_markdown_() == "**RIGHT** m211 is right."
    h = r._repr_html_()
    assert ">RIGHT</span> m211 is right.</div>" in h and "background:#1a7f37" in h and _no_emoji(h)
    r = check_number(1.0, 1.0, rtol=1e-3, name="Q_D3 at t = 0", unit="N·m")
    assert "<em>" not in __import__("markdown_it").MarkdownIt().render(r._repr_markdown_())


def test_every_kind_is_documented():
    doc = CheckResult.__doc__
    for kind in KINDS:
        assert f"``'{kind}'``" in doc, kind
    for _, answer, kind, _ in WRONG:
        assert kind in KINDS
    for _, _, kind in NEAR_MISSES:
        assert kind in KINDS


def test_assert_answer_raises_with_the_feedback_only(monkeypatch, capsys):
    monkeypatch.delenv("LELIB_GRADING", raising=False)
    with pytest.raises(AssertionError) as e:
        assert_answer("s221", m2 * q2)
    assert str(e.value) == "s221 is not right: the sign is wrong."
    # a right answer prints the verdict and returns nothing: nbgrader's Validate scores a test
    # cell's value when it has one ("Cell output is CheckResult(...) ... float")
    assert assert_answer("s221", -m2 * q2) is None
    assert capsys.readouterr().out.strip() == check("s221", -m2 * q2).message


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
    ("1.2", "type", "got the string `'1.2'`; expected a number"),
    (None, "type", "got None"),
    ([1.2], "type", "expected one number"),
    (1 + 2j, "type", "complex"),
    (q2 * 2, "type", "substitute the numerical values"),
])
def test_check_number_mistakes(answer, kind, text):
    r = check_number(answer, 1.2345, rtol=1e-4, name="QD1")
    assert not r.ok and r.details["kind"] == kind and text in r.message


def test_hand_rounded_values_pass_where_the_exercise_says_so():
    ref = 0.28570396123696734                        # exercise 7.3's value
    r = check_number(0.286, ref, rtol=1e-9, digits=3, name="error of D2*")
    assert r.ok and r.message == ("error of D2* is right (tolerance 1e-09 relative or 3 significant "
                                  "digits (±0.0005)).")
    r = check_number(0.287, ref, rtol=1e-9, digits=3, name="error of D2*")
    assert not r.ok and r.details["kind"] == "tolerance"
    assert "outside the tolerance 1e-09 relative or 3 significant digits (±0.0005)" in r.message
    assert check_number(-0.286, ref, digits=3, name="e").details["kind"] == "sign"
    assert check_number(2.86, ref, digits=3, name="e").details["kind"] == "factor"
    # without digits, a rounded value is told how close it is and why it is not enough
    r = check_number(0.286, ref, rtol=1e-9, name="error of D2*")
    assert not r.ok and r.message == (
        "error of D2* is not right: it is outside the tolerance 1e-09 relative — it agrees with the "
        "right value to 3 significant digits: compute it rather than round it.")
    # an exercise of the registry with digits
    ex = exercises.Exercise("by_hand", "number", lambda: ref, digits=3)
    assert ex.check(0.286).ok and not ex.check(0.284).ok
    # negative values and values near a power of ten round alike
    assert check_number(-1.00, -0.99996, digits=3).ok and check_number(1.00, 0.9996, digits=3).ok
    assert check_array([0.286, -12.3], [ref, -12.34], rtol=0, digits=3).ok


def test_the_revealed_value_of_exercise_7_3_is_accepted():
    ref = 0.28570396123696734
    r = check_number(None, ref, rtol=1e-9, name="error of D2*", reveal=True)
    shown = re.search(r"The right answer is `([^`]*)`", r.message)[1]
    assert check_number(float(shown), ref, rtol=1e-9, name="error of D2*").ok


def _revealed(result):
    return re.search(r"The right answer is `([^`]*)`\.$", result.message)[1]


@settings(max_examples=300, deadline=None)
@given(ref=st.floats(allow_nan=False, allow_infinity=False, width=64),
       rtol=st.sampled_from([0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-5, 1e-3]),
       atol=st.sampled_from([0.0, 1e-300, 1e-12, 1e-6, 1.0]),
       digits=st.sampled_from([None, 1, 3, 6]), unit=st.sampled_from(["", "N·m"]))
def test_any_revealed_number_round_trips(ref, rtol, atol, digits, unit):
    shown = _revealed(check_number(None, ref, rtol=rtol, atol=atol, digits=digits, unit=unit,
                                   reveal=True))
    value = float(shown.removesuffix(" " + unit) if unit else shown)
    assert check_number(value, ref, rtol=rtol, atol=atol, digits=digits, unit=unit).ok, shown


@settings(max_examples=100, deadline=None)
@given(ref=st.lists(st.floats(min_value=-1e9, max_value=1e9, allow_nan=False), min_size=1, max_size=6),
       rtol=st.sampled_from([0.0, 1e-12, 1e-9, 1e-6]), atol=st.sampled_from([0.0, 1e-12, 1e-6]),
       digits=st.sampled_from([None, 3]), rows=st.sampled_from([1, 2]))
def test_any_revealed_array_round_trips(ref, rtol, atol, digits, rows):
    ref = np.array(ref * rows).reshape(rows, -1) if rows > 1 else np.array(ref)
    shown = _revealed(check_array(None, ref, rtol=rtol, atol=atol, digits=digits, reveal=True))
    pasted = ast.literal_eval(shown)                    # a nested list, as a student pastes it
    assert check_array(pasted, ref, rtol=rtol, atol=atol, digits=digits).ok, shown


REVEALABLE = exercises.names() + ["m111", "m211", "m311", "m222", "m322", "m323", "m333", "s221", "s321",
                                  "s323", "s331", "k211", "k311", "k312", "QG3", "m11", "k12"]


@pytest.mark.parametrize("name", REVEALABLE)
def test_what_reveal_prints_is_accepted_back(name):
    """For every exercise of the registry: the text after "The right answer is", typed back in
    the notebook's own symbols (sympy names, the numbers as printed), passes."""
    ex = exercises.get(name)
    r = ex.check(None, reveal=True)
    shown = _revealed(r)
    if ex.kind == "expression":
        ns = {s.name: s for s in sp.symbols("q1 q2 q3", real=True)}
        ns.update({s.name: s for s in sp.symbols(ex.symbols, positive=True) if s.name not in ns})
        ns.update(Matrix=sp.Matrix, sin=sp.sin, cos=sp.cos, sqrt=sp.sqrt, pi=sp.pi)
        typed = eval(shown, {"__builtins__": {}}, ns)
    elif ex.kind == "number":
        typed = float(shown.split()[0])
    elif ex.kind == "array":
        typed = ast.literal_eval(shown)
    else:
        typed = shown
    back = ex.check(typed)
    assert back.ok, (shown[:200], back.message[:300])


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
    r = check_expression(m3 * l3 ** 2 * (S(q3) ** 2 + C(q3) ** 2), m3 * l3 ** 2, [q3], name="x")
    assert r.ok and r.details["confirmed"] == "numeric"


def test_probing_is_reproducible_and_respects_ranges():
    # sqrt(l2 - 1) is only real for l2 > 1: a reference undefined on the default range
    with pytest.raises(ValueError, match="not finite on the probe ranges"):
        check_expression(sp.sqrt(l2 - 3) * (S(q1) ** 2 + C(q1) ** 2), sp.sqrt(l2 - 3), [q1], name="x")
    assert check_expression(sp.sqrt(l2 - 3), sp.sqrt(l2 - 3), ranges={"l2": (3.5, 5)}, name="x").ok
    with pytest.raises(ValueError, match="unknown kind"):
        check_expression(l2, l2, ranges={"l2": "weird"})


def test_the_checker_benchmark_runs():
    import json
    import subprocess
    import sys
    from pathlib import Path
    script = Path(__file__).resolve().parent.parent / "benchmarks" / "checker.py"
    out = subprocess.run([sys.executable, str(script), "--repeat", "1", "--json", "--names", "s221", "m311"],
                         capture_output=True, text=True, check=True).stdout
    rows = json.loads(out)
    assert [r["name"] for r in rows] == ["m311", "s221"]
    assert all(r[k] > 0 for r in rows for k in ("right_s", "expanded_s", "sign_s", "swapped_s", "simplify_s"))


@pytest.mark.parametrize("module", ["checker", "exercises", "answers"])
def test_docstring_examples(module):
    import doctest
    import importlib
    mod = importlib.import_module(f"lelib.{module}")
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.IGNORE_EXCEPTION_DETAIL)
    assert res.attempted > 0 and res.failed == 0, res
