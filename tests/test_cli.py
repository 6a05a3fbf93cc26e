"""The command line: coefficients and evaluate, against the paper and Pinocchio-free identities."""
import json
import re
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.cli import main

import paper_printed


def run(*args):
    p = subprocess.run([sys.executable, "-m", "lelib", *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def test_coefficients_json_matches_the_printed_paper_values():
    rc, out, err = run("coefficients", "paper-3dof", "--json")
    assert rc == 0, err
    d = json.loads(out)
    p = lambda k: sp.sympify(d[k], locals=paper_printed.SYMBOLS)
    printed = {k: v for k, v in paper_printed.PRINTED.items() if k != "m332"}   # upper half
    for k, v in printed.items():
        assert sp.simplify(p(k) - v) == 0, k
    per_link = {k for k in d if len(k) == 4 and k[0] in "msk"}
    assert per_link == set(printed) - {"QG3"}      # zero entries omitted, M's lower half too
    assert {"m11", "m22", "m23", "m33", "s21", "s23", "s31", "k11", "k12"} <= set(d)
    for k, v in paper_printed.TOTALS.items():
        if k != "m32":
            assert sp.simplify(p(k) - v) == 0, k


def test_coefficients_text_output_lists_names():
    rc, out, _ = run("coefficients", "planar-2r")
    assert rc == 0
    assert re.search(r"^m111 +=", out, re.M) and re.search(r"^QG1 +=", out, re.M)


def test_evaluate_json_has_exactly_the_keys_and_balances():
    q, qd, qdd = [0.3, 0.1, -0.4], [0.5, -0.2, 0.9], [1.0, 0.3, -2.0]
    rc, out, err = run("evaluate", "paper-3dof", "--q", *map(str, q), "--qd", *map(str, qd),
                       "--qdd", *map(str, qdd), "--set", "m3=3.5", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert set(d) == {"M", "S", "K", "C", "QG", "QD", "QM", "QS", "QK"}
    Mq, Sq, Kq, C = (np.array(d[k]) for k in ("M", "S", "K", "C"))
    assert Mq.shape == (3, 3) and Kq.shape == (3, 3) and C.shape == (3, 3)
    qd, qdd = np.array(qd), np.array(qdd)
    pp = np.array([qd[0] * qd[1], qd[0] * qd[2], qd[1] * qd[2]])
    np.testing.assert_allclose(d["QM"], Mq @ qdd, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d["QS"], Sq @ qd**2, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d["QK"], 2 * Kq @ pp, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(C @ qd, Sq @ qd**2 + 2 * Kq @ pp, atol=1e-12)
    np.testing.assert_allclose(np.array(d["QD"]), Mq @ qdd + Sq @ qd**2 + 2 * Kq @ pp - np.array(d["QG"]),
                               atol=1e-12)
    # the --set value reached the model: m333 = m3 l3²
    assert abs(Mq[2, 2] - 3.5 * 0.25**2) < 1e-12
    # QG3 = −m3 g l3 cos q3
    assert abs(d["QG"][2] + 3.5 * 9.81 * 0.25 * np.cos(-0.4)) < 1e-12


@pytest.mark.parametrize("args, match", [
    (["evaluate", "paper-3dof", "--q", "1", "2"], "--q: expected 3 values"),
    (["evaluate", "paper-3dof", "--q", "1", "x", "2"], "'x' is not a number"),
    (["evaluate", "paper-3dof", "--q", "1", "2", "3", "--set", "m9=1"], "not a parameter"),
    (["evaluate", "paper-3dof", "--q", "1", "2", "3", "--set", "m3"], "expected NAME=VALUE"),
    (["evaluate", "no-such-model", "--q", "1"], "neither a built-in model"),
    (["coefficients", "/nonexistent/arm.yaml"], "neither a built-in model"),
    (["evaluate", "paper-3dof"], "required: --q"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_exit_2_one_line(args, match):
    rc, out, err = run(*args)
    assert rc == 2
    lines = [l for l in err.strip().splitlines() if l.strip()]
    assert len(lines) <= 2 and match in err, err      # argparse prints usage + one error line
    assert "Traceback" not in err


def test_bad_model_file_exit_2(tmp_path):
    f = tmp_path / "arm.yaml"
    f.write_text("links:\n  - joint: revolute\n    mass: -2\n")
    rc, out, err = run("coefficients", str(f))
    assert rc == 2 and "link 1" in err and "mass must be > 0" in err and len(err.strip().splitlines()) == 1


def test_main_in_process_and_models_listing(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for name in lelib.builtin_models():
        assert name in out


def test_output_into_a_closed_pipe_is_not_a_traceback():
    """`lelib coefficients paper-3dof | head -1`: the reader stops early."""
    p = subprocess.Popen([sys.executable, "-m", "lelib", "coefficients", "paper-3dof", "--json"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()                  # the reader is gone before lelib writes (imports take time)
    err = p.stderr.read().decode()
    assert p.wait() == 0 and "Traceback" not in err and "BrokenPipe" not in err, err
