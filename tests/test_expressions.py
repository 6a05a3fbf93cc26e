"""Text from files and the command line is parsed as data (lelib.expressions), never run."""
from __future__ import annotations

import subprocess
import sys

import pytest
import sympy as sp

from lelib.expressions import ExpressionError, parse, parse_number

l2, l3, m1 = sp.symbols("l2 l3 m1", positive=True)
SYMS = {"l2": l2, "l3": l3, "m1": m1}


@pytest.mark.parametrize("text, value", [
    ("l2/2 + l3", l2 / 2 + l3),
    ("0.4318", sp.Rational(4318, 10000)),
    ("-1e-3*m1", -m1 / 1000),
    ("m1*l2**2/12", m1 * l2 ** 2 / 12),
    ("sqrt(2)/2*l3", sp.sqrt(2) / 2 * l3),
    ("cos(pi/4) + sin(0) + tan(0) + exp(0)", sp.sqrt(2) / 2 + 1),
    ("Rational(1, 3)*l2", l2 / 3),
    ("l2**(1/2)", sp.sqrt(l2)),
    ("(l2 + l3)**2", (l2 + l3) ** 2),
    ("+l2 - -l3", l2 + l3),
    (2, sp.Integer(2)),
    (0.1, sp.Rational(1, 10)),
])
def test_what_a_model_file_writes(text, value):
    assert sp.simplify(parse(text, SYMS) - value) == 0
    assert not parse(text, SYMS).atoms(sp.Float)              # decimals are exact


@pytest.mark.parametrize("text, match", [
    ("__import__('os').system('true')", "not allowed here"),
    ("x.subs.__globals__['os']", "not allowed here"),
    ("(lambda: 1)()", "not allowed here"),
    ("[1, 2][0]", "not allowed here"),
    ("l2 if l3 else m1", "not allowed here"),
    ("'abc'", "not allowed here"),
    ("1j", "not allowed here"),
    ("l2 @ l3", "not allowed here"),
    ("sin(l2, l3)", "not allowed here"),
    ("sin(x=1)", "not allowed here"),
    ("Rational(l2, 3)", "Rational"),
    ("Rational(1, 0)", "Rational"),
    ("1/0", "divides by zero"),
    ("L2 + 1", "uses the name 'L2', which is not a symbol of this file"),
    ("l2**l3", "exponent that is not a number"),
    ("9**9**9**9", "exponent larger than"),
    ("2**10**10", "exponent larger than"),
    ("((10**16)**16)**16", "more than"),
    ("1e999", "more than"),
    ("sin(" * 60 + "1" + ")" * 60, "nested"),
    ("-" * 300 + "1", "nested|parts"),
    ("+".join(["l2"] * 500), "parts"),
    ("x" * 3000, "characters"),
    ("", "empty"),
    ("l2 +", "is not an expression"),
])
def test_hostile_or_wrong_text_is_refused_in_one_line(text, match):
    with pytest.raises(ExpressionError, match=match) as e:
        parse(text, SYMS, where="link 2: field 'a'")
    msg = str(e.value)
    assert msg.startswith("link 2: field 'a': ") and "\n" not in msg


def test_a_hostile_expression_never_runs_and_never_hangs(tmp_path):
    """In a fresh process: the attacks of a model file leave no trace and return (the
    subprocess's timeout is the hang guard)."""
    marker = tmp_path / "PWNED"
    attacks = [f"__import__('os').system('touch {marker}')",
               "().__class__.__base__.__subclasses__()", "9**9**9**9", "10**10**10"]
    code = ("import sys\nfrom lelib.expressions import parse, ExpressionError\n"
            f"attacks = {attacks!r}\n"
            "for a in attacks:\n    try:\n        parse(a, {})\n        sys.exit('accepted: ' + a)\n"
            "    except ExpressionError:\n        pass\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr + r.stdout
    assert not marker.exists()


@pytest.mark.parametrize("text, ok", [("2.5", True), ("-0.25", True), ("1e-3", True), ("7", True),
                                      ("nan", False), ("inf", False), ("1+1", False), ("0x10", False),
                                      ("1,5", False), ("", False), ("9" * 500, False)])
def test_numbers_of_the_command_line(text, ok):
    if ok:
        assert parse_number(text) == sp.Rational(text) if "e" not in text else sp.Rational(1, 1000)
    else:
        with pytest.raises(ExpressionError):
            parse_number(text, where="--set m3")


def test_model_subs_reads_text_as_data():
    import lelib
    arm = lelib.load_model("paper-3dof")
    assert lelib.M(arm.subs(m3="5/2"))[2, 2] == sp.Rational(5, 2) * arm.symbol("l3") ** 2
    with pytest.raises(ValueError, match="set: m3: .* is not allowed here"):
        arm.subs(m3="__import__('os').getcwd()")


@pytest.mark.parametrize("payload", [
    "x.subs.__globals__['__builtins__']['__import__']('os').system('touch {marker}')",
    "(lambda: __import__('os').system('touch {marker}'))()",
    "9**9**9**9",
])
def test_a_hostile_model_file_is_refused_by_the_cli(tmp_path, payload):
    """``lelib evaluate FILE`` on a model file whose ``a:`` is code: exit code 2, one line,
    nothing runs (the subprocess's timeout guards against a hang)."""
    marker = tmp_path / "PWNED"
    model = tmp_path / "arm.yaml"
    model.write_text("name: arm\nconvention: dh\nlinks:\n  - joint: revolute\n"
                     f"    a: \"{payload.format(marker=marker)}\"\n    mass: 1.0\n"
                     "    com: [0, 0, 0]\n    inertia: [1, 1, 1, 0, 0, 0]\n")
    r = subprocess.run([sys.executable, "-m", "lelib", "evaluate", str(model), "--q", "0.1"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "link 1: field 'a'" in r.stderr
    assert not marker.exists()


@pytest.mark.parametrize("value", ["nan", "inf", "1e999999", "__import__('os')", "1+1"])
def test_set_values_are_numbers(value):
    r = subprocess.run([sys.executable, "-m", "lelib", "evaluate", "paper-3dof", "--q", "0", "0", "0",
                        "--set", f"m3={value}"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "--set m3" in r.stderr
