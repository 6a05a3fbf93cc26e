"""The student's kernel: my_arm() finds the student's arm in the release's table, the notebook's
self-checks check against it, and an assessed assignment gives no reference away."""
from __future__ import annotations

import pytest
import sympy as sp

from lelib.teach import checker, exercises
from lelib.teach.variants import CourseVariants, Variant, build_table
from lelib.teach.variants import session

SECRET = "session tests' course secret!"
A = "ps3-coefficients"


@pytest.fixture(autouse=True)
def fresh():
    session.clear()
    yield
    session.clear()


def _release(tmp_path, assignments, self_study=(), students=("alice", "bob")):
    plan = CourseVariants("ME-451", SECRET, assignments, self_study=self_study)
    for a in assignments:
        d = tmp_path / a
        d.mkdir()
        build_table(plan, a, students).write(d)
    return plan


def test_without_a_table_it_is_the_papers_arm_and_self_study(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    arm = session.my_arm(A, show=False)
    assert arm.variant == Variant.paper() and "No lelib-variants.json here" in arm.text()
    m3, l2, l3, q2, q3 = sp.symbols("m3 l2 l3 q2 q3")
    assert checker.check("m311", m3 * (l2 + q2 + l3 * sp.cos(q3)) ** 2).ok
    assert "The right answer is" in checker.check("m311", sp.Integer(0), reveal=True).message


def test_a_students_self_checks_are_against_their_own_arm(tmp_path, monkeypatch):
    plan = _release(tmp_path, {A: True})
    monkeypatch.chdir(tmp_path / A)
    monkeypatch.setenv("LELIB_STUDENT", "alice")
    arm = session.my_arm(A, show=False)
    mine, bobs = plan.variant(A, "alice"), plan.variant(A, "bob")
    assert arm.variant.arm_id == mine.arm_id and mine.arm_id in arm.text()
    for name in ("m111", "m311", "QG3"):
        assert checker.check(name, mine.reference(name)).ok
    assert not checker.check("m311", bobs.reference("m311")).ok or \
        sp.simplify(bobs.reference("m311") - mine.reference("m311")) == 0
    # the paper's symbolic answer: told to use the arm's numbers
    m1, R1 = sp.symbols("m1 R1", positive=True)
    res = checker.check("m111", m1 * R1 ** 2)
    assert not res.ok and "which your arm gives as numbers" in res.message
    # assert_answer (the test cells' self-check) uses the same arm
    checker.assert_answer("m311", mine.reference("m311"))
    with pytest.raises(AssertionError):
        checker.assert_answer("m311", 2 * mine.reference("m311"))


def test_a_hint_asked_on_a_students_own_arm_is_answered(tmp_path, monkeypatch):
    # the course's hints are written for the paper's arm: on another arm there is none, said so
    monkeypatch.setenv("LELIB_DATA_DIR", str(tmp_path / "data"))
    _release(tmp_path, {A: True})
    monkeypatch.chdir(tmp_path / A)
    monkeypatch.setenv("LELIB_STUDENT", "alice")
    session.my_arm(A, show=False)
    res = checker.check("m311", sp.Integer(0), hint=True)
    assert not res.ok and "There is no hint for this exercise" in res.message
    assert res.details["hint"] == 0


def test_an_assessed_assignment_reveals_nothing(tmp_path, monkeypatch):
    plan = _release(tmp_path, {A: True})
    monkeypatch.chdir(tmp_path / A)
    monkeypatch.setenv("LELIB_STUDENT", "bob")
    session.my_arm(A, show=False)
    ref = plan.variant(A, "bob").reference("m311")
    res = checker.check("m311", sp.Integer(0), reveal=True)
    assert not res.ok and "reveal=True is off" in res.message and "is assessed" in res.message
    assert sp.sstr(ref) not in res.message and "reference" not in res.details
    with pytest.raises(session.AssessedError, match="ps3-coefficients is assessed"):
        exercises.reference("m311")
    with pytest.raises(session.AssessedError):
        exercises.get("m311").reference
    # another assignment's exercises are untouched
    assert exercises.get("A01").reference.shape == (4, 4)


def test_variants_off_and_assessed_the_papers_arm_is_still_not_revealed(tmp_path, monkeypatch):
    _release(tmp_path, {A: False})
    monkeypatch.chdir(tmp_path / A)
    monkeypatch.setenv("LELIB_STUDENT", "alice")
    arm = session.my_arm(A, show=False)
    assert arm.variant == Variant.paper() and "Variants are off" in arm.text()
    m1, R1 = sp.symbols("m1 R1", positive=True)
    assert checker.check("m111", m1 * R1 ** 2).ok
    assert "reveal=True is off" in checker.check("m111", m1, reveal=True).message


def test_a_self_study_table_reveals_the_students_own_reference(tmp_path, monkeypatch):
    plan = _release(tmp_path, {A: True}, self_study=(A,))
    monkeypatch.chdir(tmp_path / A)
    monkeypatch.setenv("LELIB_STUDENT", "alice")
    session.my_arm(A, show=False)
    res = checker.check("m311", sp.Integer(0), reveal=True)
    assert sp.sstr(plan.variant(A, "alice").reference("m311")) in res.message
    assert sp.simplify(exercises.reference("m311") - plan.variant(A, "alice").reference("m311")) == 0


def test_a_student_missing_from_the_table_is_told_and_never_checked_against_another_arm(
        tmp_path, monkeypatch):
    _release(tmp_path, {A: True})
    monkeypatch.chdir(tmp_path / A)
    monkeypatch.setenv("LELIB_STUDENT", "zoe")
    arm = session.my_arm(A, show=False)
    assert arm.variant is None and "could not be found" in arm.text() and "zoe" in arm.text()
    res = checker.check("m311", sp.Integer(1))
    assert not res.ok and "not checked" in res.message and "re-release" in res.message


def test_ps2_items_map_onto_the_arms_bodies(tmp_path, monkeypatch):
    a = "ps2-pseudo-inertia"
    plan = _release(tmp_path, {a: True})
    monkeypatch.chdir(tmp_path / a)
    monkeypatch.setenv("LELIB_STUDENT", "alice")
    session.my_arm(a, show=False)
    v = plan.variant(a, "alice")
    assert v.bodies == ("tube", "bar-centred", "point")        # the names H_tube … stay true
    assert checker.check("H_tube", v.reference("H1")).ok
    assert checker.check("Izz_tube", v.reference("H1")[0, 0] + v.reference("H1")[1, 1]).ok
    assert not checker.check("H_point", v.reference("H2")).ok
    # the box with a corner at the origin is no arm's: the registry's, gated
    box = exercises.get("H_box")
    assert isinstance(box, session.GatedExercise)
    with pytest.raises(session.AssessedError):
        box.reference
