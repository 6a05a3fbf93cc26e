"""The command line: coefficients and evaluate, against the paper and Pinocchio-free identities."""
import json
import re
import subprocess
import sys
import warnings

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
    for k, v in paper_printed.PRINTED.items():         # m332 = m323 among them, as in (19)
        assert sp.simplify(p(k) - v) == 0, k
    per_link = {k for k in d if len(k) == 4 and k[0] in "msk"}
    assert per_link == set(paper_printed.PRINTED) - {"QG3"}      # zero entries omitted
    assert {"m11", "m22", "m23", "m32", "m33", "s21", "s23", "s31", "k11", "k12"} <= set(d)
    for k, v in paper_printed.TOTALS.items():           # m32 too: eq. (23) uses it
        assert sp.simplify(p(k) - v) == 0, k
    assert d["m332"] == d["m323"] and d["m32"] == d["m23"]
    assert list(d) == list(lelib.coefficients(lelib.load_model("paper-3dof"), lower=True))


def _pattern_blocks(out):
    """The printed zero patterns of ``lelib coefficients``: {link: {kind: [rows of × and ·]}}."""
    blocks, link, kinds = {}, None, None
    for ln in out.splitlines():
        m = re.match(r"^# link (\d+)", ln)
        if m:
            link, kinds = int(m.group(1)), None
            continue
        if link is None or not ln.startswith("#   "):
            continue
        body = ln[4:]
        if body.startswith("["):
            kinds = re.findall(r"\[([msk])_", body)
            blocks[link] = {k: [] for k in kinds}
        elif kinds and set(body) <= set("×· "):
            for kind, rows in zip(kinds, re.split(r" {3,}", body.strip())):
                blocks[link][kind].append(rows.split())
    return blocks


def _expected_patterns(n, names, ncols):
    """Non-zero masks (link, kind) -> bool array from a list of non-zero per-link names."""
    out = {}
    for name in names:
        c = lelib.notation.parse_name(name, n)
        key = (c.link, c.kind)
        out.setdefault(key, np.zeros((n, ncols[c.kind]), bool))[c.i - 1, c.j - 1] = True
    return out


def test_coefficients_text_groups_by_link_with_zero_patterns_and_symmetry():
    rc, out, err = run("coefficients", "paper-3dof")
    assert rc == 0, err
    lines = out.splitlines()
    # M's lower half and the totals m32 …, marked as equal by symmetry (the paper's (19), (23))
    assert "m332 = m323 (symmetry)" in lines
    assert re.search(r"^m32 += m23 \(symmetry\)$", out, re.M)
    assert lines.index("m332 = m323 (symmetry)") == lines.index(next(l for l in lines if l.startswith("m323"))) + 1
    # grouped by link: each link's names come after its heading, before the next one
    heads = [i for i, l in enumerate(lines) if l.startswith("# link ")]
    assert len(heads) == 3 and lines[heads[2]] == "# link 3 (wrist)"
    for name, link in (("m111", 1), ("k211", 2), ("s331", 3), ("m332", 3)):
        at = next(i for i, l in enumerate(lines) if l.startswith(name + " "))
        assert heads[link - 1] < at and (link == 3 or at < heads[link]), name
    # the printed patterns are the paper's: × exactly where it prints a coefficient (19)–(21)
    blocks = _pattern_blocks(out)
    printed = [k for k in paper_printed.PRINTED if k != "QG3"]
    want = _expected_patterns(3, printed, {"m": 3, "s": 3, "k": 3})
    for link in (1, 2, 3):
        assert set(blocks[link]) == {"m", "s", "k"}
        for kind in "msk":
            got = np.array([[x == "×" for x in row] for row in blocks[link][kind]])
            assert got.shape == (3, 3)
            assert (got == want.get((link, kind), np.zeros((3, 3), bool))).all(), (link, kind, got)
    # section 2: [m_1ij] has one entry, [k_1ih] none
    assert "zeros: 25 by section 2" in lines[heads[0] + 5]


@pytest.mark.slow
def test_coefficients_of_a_real_arm_show_the_pattern_pinocchio_finds():
    """UR5 to its second link (exact symbolic coefficients): the printed patterns agree with
    the per-link parts of Pinocchio's reading of the URDF, sampled at random configurations."""
    pytest.importorskip("pinocchio")
    import pinocchio_links as pl
    rc, out, err = run("coefficients", "ur5", "--tip", "upper_arm_link")
    assert rc == 0 and "locked at q = 0" in err, err
    blocks = _pattern_blocks(out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = lelib.load_model("ur5", tip="upper_arm_link")
    pm = pl.pin_model(lelib.models.URDF_MODELS["ur5"], m)
    rng = np.random.default_rng(5)
    parts = [pl.link_parts(pm, q) for q in rng.uniform(-np.pi, np.pi, (12, 2))]
    for kind, arr in zip("msk", zip(*parts)):
        arr = np.abs(np.array(arr)).max(axis=0)                   # (links, i, j) over the samples
        for link in (1, 2):
            got = np.array([[x == "×" for x in row] for row in blocks[link][kind]])
            assert (got == (arr[link - 1] > 1e-7)).all(), (kind, link, got, arr[link - 1])
    assert re.search(r"^m221 += m212 \(symmetry\)$", out, re.M)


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
    (["evaluate", "paper-3dof", "--q", "-0.5,,0.1"], "an empty value between commas"),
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


# ---------------------------------------------------------------------------------------
# vectors that begin with a minus sign
# ---------------------------------------------------------------------------------------
def test_evaluate_takes_vectors_that_begin_with_a_minus():
    q, qd = [-0.5, 0.2, 0.1], [-1.0, 0.5, -2.0]
    forms = [["--q", "-0.5,0.2,0.1", "--qd", "-1,0.5,-2"],
             ["--q", "-0.5", "0.2", "0.1", "--qd", "-1", "0.5", "-2"],
             ["--q=-0.5,0.2,0.1", "--qd=-1,0.5,-2"],
             ["--q", "-0.5,", "0.2", "0.1", "--qd", "-1,0.5", "-2"]]
    outs = []
    for f in forms:
        rc, out, err = run("evaluate", "paper-3dof", *f, "--json")
        assert rc == 0, (f, err)
        outs.append(json.loads(out))
    assert all(o == outs[0] for o in outs)
    P = lelib.paper.PARAMETERS
    # QG3 = −m3 g l3 cos q3 and m311 + m211 + m111 (the printed m11) at q
    d = outs[0]
    assert d["QG"][2] == pytest.approx(-P["m3"] * P["g"] * P["l3"] * np.cos(q[2]), rel=1e-12)
    m11 = float(paper_printed.TOTALS["m11"].subs({paper_printed.SYMBOLS[k]: v for k, v in P.items()})
                .subs({paper_printed.SYMBOLS["q2"]: q[1], paper_printed.SYMBOLS["q3"]: q[2]}))
    assert d["M"][0][0] == pytest.approx(m11, rel=1e-12)
    # s21 q̇1² + s23 q̇3² is drive 2's centrifugal force
    c = paper_printed.values(np.array([q]), P)
    assert d["QS"][1] == pytest.approx(c["s21"][0] * qd[0] ** 2 + c["s23"][0] * qd[2] ** 2, rel=1e-12)


@pytest.mark.parametrize("args", [["--q", "--json"], ["--q", "1", "2", "3", "--qd"]])
def test_a_vector_option_without_values_says_how_to_write_it(args):
    rc, out, err = run("evaluate", "paper-3dof", *args)
    lines = [l for l in err.strip().splitlines() if l.strip()]
    assert rc == 2 and len(lines) == 1, err
    opt = "--qd" if args[-1] == "--qd" else "--q"
    assert f"argument {opt}: expected at least one argument; write n numbers after it, e.g. {opt} -0.5,0.2,0.1" in err


# ---------------------------------------------------------------------------------------
# help texts
# ---------------------------------------------------------------------------------------
def _subcommands():
    from lelib.cli import build_parser
    p = build_parser()
    sub = next(a for a in p._actions if a.__class__.__name__ == "_SubParsersAction")
    return sub.choices


def _entries(help_text):
    """[option or positional, its help text] of every entry under 'positional arguments:' and
    'options:' of an argparse help page: an entry starts two spaces in, its text follows after
    two spaces or on the lines below, indented further."""
    out, in_section = [], False
    for ln in help_text.splitlines():
        if ln and not ln.startswith(" "):
            in_section = ln.rstrip(":") in ("positional arguments", "options", "optional arguments")
            continue
        if not in_section or not ln.strip():
            continue
        if len(ln) - len(ln.lstrip()) == 2:
            name, _, text = ln.strip().partition("  ")
            out.append([name, text.strip()])
        elif out:
            out[-1][1] = (out[-1][1] + " " + ln.strip()).strip()
    return out


@pytest.mark.parametrize("command", sorted(_subcommands()))
def test_every_option_has_a_help_text(command):
    rc, out, err = run(command, "--help")
    assert rc == 0, err
    entries = _entries(out)
    parser = _subcommands()[command]
    wanted = [a for a in parser._actions if a.help != "==SUPPRESS=="]
    assert len(entries) == len(wanted), (entries, [a.option_strings or a.dest for a in wanted])
    for name, text in entries:
        assert len(text.strip()) >= 8, f"lelib {command}: {name!r} has no help text"
    for a in wanted:
        assert a.help and len(a.help) >= 8, f"lelib {command}: {a.option_strings or a.dest} has no help"


def test_a_core_command_does_not_load_the_grading_plugins():
    """``lelib coefficients``/``evaluate``/``export``/``models`` start without importing
    nbgrader and Jupyter (the plugins' modules: seconds of start-up and tens of MB read),
    and the full command list is still what ``lelib --help`` shows."""
    code = ("import sys, io, contextlib; from lelib.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    rc = main(['models'])\n"
            "print(rc, 'nbgrader' in sys.modules, 'lelib.grading.grader' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.stdout.split() == ["0", "False", "False"], r.stdout + r.stderr
    assert {"coefficients", "grade", "reproduce", "release-feedback", "solutions",
            "variants"} <= set(_subcommands())


def test_evaluate_prints_no_signed_zero():
    """A rounding residue (−1e−17) prints as 0., not −0.; the JSON keeps the computed numbers."""
    rc, out, err = run("evaluate", "paper-3dof", "--q", "0,0,0", "--qd", "1,1,1")
    assert rc == 0, err
    assert "-0." not in out.replace("-0.5", "")
    assert "-1.1" in out and "-0.5" in out          # real negative values keep their sign
