"""URDF in and out (lelib.urdf), checked against Pinocchio's own URDF parser.

Pinocchio reads every file itself (``pinocchio.buildModelFromUrdf``): lelib's converter
(lelib.peers) is not involved in the reading tests.  Movable joints off lelib's chain are
locked in Pinocchio's model with ``buildReducedModel`` (or their bodies zeroed, for
``branches='drop'``); continuous joints are (cos, sin) pairs in Pinocchio's q.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.modelfile import model_from_dict
from lelib.urdf import URDFError, read_urdf, to_urdf

pin = pytest.importorskip("pinocchio")   # the field's URDF reader; installed by the test extra

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples" / "models"
UR5, PANDA = str(EX / "ur5.urdf"), str(EX / "panda.urdf")


def _read(*args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_urdf(*args, **kw)


# ---------------------------------------------------------------------------------------
# Pinocchio's reading of the same file
# ---------------------------------------------------------------------------------------
def _pin_model(path, model, drop=False):
    """Pinocchio's model of ``path``, reduced to lelib's chain (the other joints locked at 0)."""
    pm = pin.buildModelFromUrdf(str(path))
    chain = [pm.frames[pm.getFrameId(L.name)].parentJoint for L in model.links]
    assert len(set(chain)) == model.n and 0 not in chain
    lock = [j for j in range(1, pm.njoints) if j not in chain]
    if drop:
        for j in lock:
            for k in pm.subtrees[j]:
                pm.inertias[k] = pin.Inertia.Zero()
    if lock:
        pm = pin.buildReducedModel(pm, lock, pin.neutral(pm))
    pm.gravity = pin.Motion(np.array([float(g) for g in model.gravity]), np.zeros(3))
    return pm


def _pin_q(pm, q):
    """Pinocchio's configuration vector of joint angles q (continuous joints: cos, sin)."""
    out = np.zeros(pm.nq)
    for jm in list(pm.joints)[1:]:
        if jm.nq == 2:
            out[jm.idx_q:jm.idx_q + 2] = np.cos(q[jm.idx_v]), np.sin(q[jm.idx_v])
        else:
            out[jm.idx_q] = q[jm.idx_v]
    return out


def _agrees_with_pinocchio(model, pm, rng, rel, N=4):
    n = model.n
    assert pm.nv == n
    q, v, a = rng.uniform(-2, 2, (N, n)), rng.uniform(-2, 2, (N, n)), rng.uniform(-3, 3, (N, n))
    M, C = lelib.M(model, q), lelib.C(model, q, v)
    QG, QD = lelib.Q_G(model, q), lelib.Q_D(model, q, v, a)
    pd = pm.createData()
    for k in range(N):
        qp = _pin_q(pm, q[k])
        Mp = pin.crba(pm, pd, qp)
        rel(M[k], np.triu(Mp) + np.triu(Mp, 1).T)                # CRBA fills the upper half
        rel(C[k], pin.computeCoriolisMatrix(pm, pd, qp, v[k]))
        rel(QG[k], -pin.computeGeneralizedGravity(pm, pd, qp))   # Q_G = −g(q)
        rel(QD[k], pin.rnea(pm, pd, qp, v[k], a[k]))
    return M


def test_ur5_agrees_with_pinocchio_reading_the_file(rng, rel):
    m = read_urdf(UR5)
    assert m.n == 6 and m.kinds == ("revolute",) * 6
    assert [L.name for L in m.links][-1] == "wrist_3_link"       # the default tip
    assert "shoulder_pan_joint" in m.description
    _agrees_with_pinocchio(m, _pin_model(UR5, m), rng, rel)


def test_panda_arm_agrees_with_pinocchio_fingers_locked_or_dropped(rng, rel):
    with pytest.warns(UserWarning, match="panda_finger_joint1, panda_finger_joint2 are not on the "
                                         "chain panda_link0 → panda_hand: locked at q = 0"):
        locked = read_urdf(PANDA, tip="panda_hand")
    assert locked.n == 7
    M_locked = _agrees_with_pinocchio(locked, _pin_model(PANDA, locked), rng, rel)
    with pytest.warns(UserWarning, match="left out"):
        dropped = read_urdf(PANDA, tip="panda_hand", branches="drop")
    M_dropped = _agrees_with_pinocchio(dropped, _pin_model(PANDA, dropped, drop=True), rng, rel)
    # the fingers' 30 g are there or not: the two readings differ, the difference is that mass
    assert dropped.links[-1].body.mass == locked.links[-1].body.mass - sp.Rational("0.03")
    assert np.abs(M_locked - M_dropped).max() > 1e-6


def test_panda_to_a_finger_includes_the_prismatic_joint(rng, rel):
    m = _read(PANDA, tip="panda_leftfinger")
    assert m.kinds == ("revolute",) * 7 + ("prismatic",)
    _agrees_with_pinocchio(m, _pin_model(PANDA, m), rng, rel)


def _inertial(m, xyz="0 0 0", rpy="0 0 0", I=("0.02", "0.03", "0.04", "0.001", "-0.002", "0.0015")):
    ixx, iyy, izz, ixy, ixz, iyz = I
    return (f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{m}"/>'
            f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>'
            '</inertial>')


def _joint(name, kind, parent, child, xyz="0 0 0", rpy="0 0 0", axis=None, extra=""):
    ax = f'<axis xyz="{axis}"/>' if axis else ""
    lim = '<limit lower="-1" upper="1" effort="10" velocity="1"/>' if kind in ("revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>{ax}{lim}{extra}</joint>')


def _mixed(mount_rpy="0.1 0.2 -0.3", l1_rpy="0.3 -0.1 0.2"):
    """Every feature at once: a rotated fixed mount, continuous/revolute/prismatic joints about
    unaligned (and unnormalised) axes, rpy origins (one at pitch −π/2), inertials with rpy, a
    fixed joint on the chain, a massive fixed child off it, a movable branch off it."""
    return f"""<?xml version="1.0"?>
<robot name="mixed">
  <link name="world"/>
  {_joint("mount", "fixed", "world", "base", "0.1 -0.2 0.3", mount_rpy)}
  <link name="base">{_inertial(5)}</link>
  {_joint("j1", "continuous", "base", "l1", "0 0 0.25", "0 0 0.4", "0 0 1")}
  <link name="l1">{_inertial("2.5", "0.01 0.02 0.1", l1_rpy)}</link>
  {_joint("j2", "revolute", "l1", "l2", "0.05 0.1 0.2", "1.5707963267948966 0 0.3", "1 1 0")}
  <link name="l2">{_inertial("1.5", "0.2 0 0.01")}</link>
  {_joint("sensor_mount", "fixed", "l2", "sensor", "0.2 0 0", "0 0.5 0")}
  <link name="sensor">{_inertial("0.4", "0 0 0", "0.1 0 0", ("0.001", "0.001", "0.001", "0", "0", "0"))}</link>
  {_joint("elbow_fixed", "fixed", "l2", "l2b", "0.3 0 0")}
  <link name="l2b">{_inertial("0.1", "0.05 0 0")}</link>
  {_joint("j3", "prismatic", "l2b", "l3", "0.3 0 0", "-0.2 0.1 0", "0.6 0 0.8")}
  <link name="l3">{_inertial("0.8", "0 0 -0.1")}</link>
  {_joint("j4", "continuous", "l3", "l4", "0 0.1 0.05", "0 -1.5707963267948966 0", "0 -1 0")}
  <link name="l4">{_inertial("0.3", "0.02 0.01 0")}</link>
  {_joint("side", "revolute", "l2", "arm_b", "0 0.1 0", "0 0 0", "0 0 1")}
  <link name="arm_b">{_inertial("0.5", "0.1 0 0")}</link>
</robot>
"""


def test_mixed_features_agree_with_pinocchio(tmp_path, rng, rel):
    path = tmp_path / "mixed.urdf"
    path.write_text(_mixed())
    with pytest.warns(UserWarning, match=r"joint\(s\) side are not on the chain world → l4"):
        m = read_urdf(path)
    assert m.kinds == ("revolute", "revolute", "prismatic", "revolute")
    assert [L.name for L in m.links] == ["l1", "l2", "l3", "l4"]
    # the unnormalised axis is normalised exactly, as urdfdom normalises it
    assert m.links[1].joint.axis == (sp.sqrt(2) / 2, sp.sqrt(2) / 2, 0)
    assert m.links[2].joint.axis == (sp.Rational(3, 5), 0, sp.Rational(4, 5))
    # body 2 = l2 + sensor + l2b + (locked) arm_b: 1.5 + 0.4 + 0.1 + 0.5
    assert m.links[1].body.mass == sp.Rational("2.5")
    _agrees_with_pinocchio(m, _pin_model(path, m), rng, rel)


def test_string_and_path_read_the_same(tmp_path):
    path = tmp_path / "ur5.urdf"
    path.write_text(Path(UR5).read_text())
    a, b = read_urdf(UR5), read_urdf(Path(UR5).read_text())
    assert all(La.before == Lb.before and La.body.H == Lb.body.H for La, Lb in zip(a.links, b.links))


# ---------------------------------------------------------------------------------------
# exact numbers
# ---------------------------------------------------------------------------------------
def test_decimals_are_exact_rationals_and_right_angles_are_exact():
    m = read_urdf(UR5)
    L2 = m.links[1]                 # origin rpy="0.0 1.57079632679 0.0" xyz="0.0 0.13585 0.0"
    assert L2.before == sp.Matrix([[0, 0, 1, 0], [0, 1, 0, sp.Rational(13585, 100000)],
                                   [-1, 0, 0, 0], [0, 0, 0, 1]])
    assert L2.body.mass == sp.Rational("8.393")
    assert L2.body.H[2, 3] == sp.Rational("8.393") * sp.Rational("0.28")
    assert m.gravity == sp.Matrix([0, 0, sp.Rational(-981, 100)])
    # an angle that is not a multiple of π/12 to 1e-9 stays the exact rational it is
    near = read_urdf('<robot name="t"><link name="a"/><link name="b"/>'
                     + _joint("j", "continuous", "a", "b", rpy="1.5708 0 0") + "</robot>")
    assert near.links[0].before[1, 1] == sp.cos(sp.Rational(15708, 10000))


def test_ur5_symbolic_M_has_no_float_and_agrees_with_numeric():
    m = read_urdf(UR5)
    M_raw = lelib.M(m, simplify=False)          # every trace, as built: no float anywhere
    assert not M_raw.atoms(sp.Float)
    m4 = _read(UR5, tip="wrist_1_link")         # first four joints, simplified
    M4 = lelib.M(m4)
    assert not M4.atoms(sp.Float)
    assert M4[3, 3] == sp.Rational(4823306187503, 20000000000000)   # exact, no residue
    q = np.array([0.3, -0.7, 1.1, 0.4])
    num = np.array(M4.subs(dict(zip(m4.q, q))).evalf(), float)
    assert np.allclose(num, lelib.M(m4, q), rtol=1e-13, atol=1e-15)


_RESIDUE_FILE = {"convention": "dh", "links": [
    {"joint": "revolute", "d": 0.412, "alpha": "-pi/2", "mass": 9.0, "com": [0, 0.1, 0.03],
     "inertia": [0.3, 0.2, 0.1, 0, 0, 0]},
    {"joint": "revolute", "a": 0.4318, "alpha": "pi/2", "mass": 5.0, "com": [-0.2, 0.01, 0.02],
     "inertia": [0.13, 0.524, 0.539, 0, 0, 0]}]}


def test_model_file_decimals_leave_no_float_residue():
    """With the decimals read as floats, M of this file had terms 1.7e-18·(…) that are zero
    (binary rounding of terms that cancel); read as rationals they cancel exactly."""
    m = model_from_dict(_RESIDUE_FILE)
    M = lelib.M(m)
    assert not M.atoms(sp.Float)
    # every coefficient of the trigonometric polynomial is a real term, none a residue
    for e in M:
        for c in sp.Poly(sp.expand(e), *sorted(e.atoms(sp.sin, sp.cos), key=str)).coeffs() \
                if e.free_symbols else [e]:
            assert c == 0 or abs(c) > 1e-6, (e, c)
    # the same arm typed in as exact rationals, without the model file: the same M, exactly
    R = sp.Rational
    exact = lelib.Model([
        lelib.Link.dh(d=R("0.412"), alpha=-sp.pi / 2, body=lelib.Body.from_inertia(
            9, (0, R("0.1"), R("0.03")), [R("0.3"), R("0.2"), R("0.1"), 0, 0, 0])),
        lelib.Link.dh(a=R("0.4318"), alpha=sp.pi / 2, body=lelib.Body.from_inertia(
            5, (R("-0.2"), R("0.01"), R("0.02")), [R("0.13"), R("0.524"), R("0.539"), 0, 0, 0]))],
        gravity=(0, 0, R("-9.81")))
    assert all(sp.simplify(e) == 0 for e in M - lelib.M(exact))
    q = np.array([0.4, -1.2])
    assert np.allclose(np.array(M.subs(dict(zip(m.q, q))), float), lelib.M(m, q), rtol=1e-13)


# ---------------------------------------------------------------------------------------
# URDF out
# ---------------------------------------------------------------------------------------
_EXPORTED = lelib.builtin_models() + sorted(str(p) for p in EX.iterdir()
                                            if p.suffix in (".yaml", ".json"))


@pytest.mark.parametrize("spec", _EXPORTED, ids=os.path.basename)
def test_export_loads_in_pinocchio_and_agrees(spec, tmp_path, rng, rel):
    m = lelib.load_model(spec)
    if not m.is_numeric:
        m = m.numeric()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # planar-2r's gravity is not along −z
        text = to_urdf(m)
    path = tmp_path / "out.urdf"
    path.write_text(text)
    pm = pin.buildModelFromUrdf(str(path))
    pm.gravity = pin.Motion(np.array([float(g) for g in m.gravity]), np.zeros(3))
    assert pm.nv == m.n
    _agrees_with_pinocchio(m, pm, rng, rel)


@pytest.mark.parametrize("source", ["ur5", "panda-arm", "mixed"])
def test_export_of_a_read_urdf_agrees_with_pinocchio(source, tmp_path, rng, rel):
    text = {"ur5": Path(UR5).read_text(), "panda-arm": Path(PANDA).read_text(), "mixed": _mixed()}[source]
    m = _read(text, tip="panda_hand" if source == "panda-arm" else None)
    path = tmp_path / "out.urdf"
    path.write_text(to_urdf(m))
    _agrees_with_pinocchio(m, pin.buildModelFromUrdf(str(path)), rng, rel)


def _same(a, b):
    """Same links exactly: names, kinds, axes, and every entry of the transforms and of H."""
    assert [L.name for L in a.links] == [L.name for L in b.links]
    assert a.kinds == b.kinds and a.gravity == b.gravity
    for La, Lb in zip(a.links, b.links):
        assert La.joint.axis == Lb.joint.axis
        for X, Y in ((La.before, Lb.before), (La.after, Lb.after), (La.body.H, Lb.body.H)):
            assert all(sp.simplify(e) == 0 for e in X - Y), (La.name, (X - Y).evalf(3))


@pytest.mark.parametrize("source", ["ur5", "decimal"])
def test_round_trip_urdf_lelib_urdf_lelib_changes_nothing(source):
    """Every number a decimal (angles k·π/12 or decimals, axes parallel to rational vectors,
    centres of mass and inertias about them decimals): the round trip is exact."""
    text = (Path(UR5).read_text() if source == "ur5"
            else _mixed(mount_rpy="0 0 0", l1_rpy="0 0 1.5707963267948966"))
    a = _read(text)
    b = _read(to_urdf(a))
    _same(a, b)


def test_round_trip_with_merged_bodies_is_exact_after_the_first_export():
    """The Panda's hand (rotated by −π/4) merged into link 7 puts √2 in its centre of mass:
    the first export rounds it at the 30th digit; from then on the file is a fixed point."""
    a = _read(PANDA, tip="panda_hand")
    u2 = to_urdf(a)
    b = _read(u2)
    Ha, Hb = (np.array(x.links[-1].body.H.evalf(40).tolist(), dtype=float) for x in (a, b))
    assert np.abs(Ha - Hb).max() <= 1e-25 * np.abs(Ha).max()
    u3 = to_urdf(b)
    assert u3 == u2
    _same(b, _read(u3))


def test_export_of_a_symbolic_model_needs_values():
    with pytest.raises(ValueError, match=r"parameters \['R1', 'a2', .*substitute them first"):
        to_urdf(lelib.load_model("paper-3dof"))
    with pytest.warns(UserWarning, match=r"gravity \(0, -9.81, 0\) is not URDF's usual"):
        text = to_urdf(lelib.load_model("planar-2r").numeric())
    assert "(0, -9.81, 0)" in text and 'type="continuous"' in text


# ---------------------------------------------------------------------------------------
# bad input: one line, naming the joint/link, the attribute and the fix
# ---------------------------------------------------------------------------------------
def _robot(*parts):
    return '<robot name="bad">' + "".join(parts) + "</robot>"


_L = lambda n, body="": f'<link name="{n}">{body}</link>'

BAD = {
    "branch-only path": (_robot(_L("a"), _L("cam"), _L("b"), _joint("cam_mount", "fixed", "a", "cam"),
                                _joint("j1", "revolute", "a", "b")), dict(tip="cam"),
                         r"path from 'a' to tip 'cam' has no movable joint"),
    "loop": (_robot(_L("a"), _L("b"), _L("c"), _joint("j1", "revolute", "a", "b"),
                    _joint("j2", "revolute", "b", "c"), _joint("j3", "revolute", "a", "c")), {},
             r"link 'c' is the child of joints 'j2' and 'j3' \(a closed loop\)"),
    "cycle without root": (_robot(_L("a"), _L("b"), _joint("j1", "revolute", "a", "b"),
                                  _joint("j2", "revolute", "b", "a")), {},
                           r"closed loop \(through joint 'j[12]'\)"),
    "missing parent": (_robot(_L("a"), _L("b"), _joint("j1", "revolute", "nowhere", "b")), {},
                       r"joint 'j1': parent link 'nowhere' is not a <link> of the robot"),
    "non-numeric origin": (_robot(_L("a"), _L("b"), _joint("j1", "revolute", "a", "b", xyz="0 0 abc")),
                           {}, r"joint 'j1' <origin>: attribute xyz: 'abc' is not a number; write a "
                               r"decimal"),
    "expression in origin": (_robot(_L("a"), _L("b"), _joint("j1", "revolute", "a", "b", rpy="0 0 pi/2")),
                             {}, r"attribute rpy: 'pi/2' is not a number"),
    "unknown joint type": (_robot(_L("a"), _L("b"), _joint("j1", "ball", "a", "b")), {},
                           r"joint 'j1': type 'ball' is not a URDF joint type"),
    "tie": (_robot(_L("a"), _L("b"), _L("c"), _joint("j1", "revolute", "a", "b"),
                   _joint("j2", "revolute", "a", "c")), {},
            r"2 chains of 1 movable joint end at 'b', 'c'; choose one with tip= \(--tip\)"),
    "mimic on chain": (_robot(_L("a"), _L("b"), _L("c"), _joint("j1", "revolute", "a", "b"),
                              _joint("j2", "revolute", "b", "c", extra='<mimic joint="j1"/>')), {},
                       r"joint 'j2' on the chain to 'c' is a <mimic> joint"),
    "floating on chain": (_robot(_L("a"), _L("b"), _joint("j1", "floating", "a", "b")), {},
                          r"joint 'j1' on the chain to 'b' is 'floating'"),
    "two roots": (_robot(_L("a"), _L("b"), _L("c"), _joint("j1", "revolute", "a", "b")), {},
                  r"links 'a', 'c' have no parent joint"),
    "unknown tip": (_robot(_L("a"), _L("b"), _joint("j1", "revolute", "a", "b")), dict(tip="hand"),
                    r"tip 'hand' is not a link of the robot; its links are a, b"),
    "duplicate link": (_robot(_L("a"), _L("a")), {}, r"two links are named 'a'"),
    "missing mass": (_robot(_L("a"), _L("b", '<inertial><inertia ixx="1" iyy="1" izz="1" ixy="0" '
                                            'ixz="0" iyz="0"/></inertial>'),
                            _joint("j1", "revolute", "a", "b")), {},
                     r"link 'b' <inertial>: <mass value=\"...\"/> is missing"),
    "nan mass": (_robot(_L("a"), _L("b", _inertial("nan")), _joint("j1", "revolute", "a", "b")), {},
                 r"link 'b' <inertial> <mass>: attribute value: 'nan' is not a number"),
    "impossible inertia": (_robot(_L("a"), _L("b", _inertial(1, I=("1", "1", "3", "0", "0", "0"))),
                                  _joint("j1", "revolute", "a", "b")), {},
                           r"link 'b' <inertial>: impossible inertia.*\(pass check=False"),
    "zero axis": (_robot(_L("a"), _L("b"), _joint("j1", "revolute", "a", "b", axis="0 0 0")), {},
                  r"joint 'j1' <axis>: attribute xyz: the axis must not be zero"),
    "two numbers": (_robot(_L("a"), _L("b"), _joint("j1", "revolute", "a", "b", xyz="0 0")), {},
                    r"attribute xyz='0 0': expected 3 numbers separated by spaces, got 2"),
    "xacro": ('<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:property name="l" '
              'value="1"/></robot>', {}, r"contains xacro element <xacro:property>; expand it first"),
    "not xml": ("<robot><link name='a'></robot>", {}, r"not well-formed XML"),
    "not a robot": ("<sdf/>", {}, r"the root element is <sdf>"),
    "no joint": (_robot(_L("a")), {}, r"has no revolute, continuous or prismatic joint"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_urdf_is_one_clear_error(case):
    text, kw, match = BAD[case]
    with pytest.raises(URDFError, match=match) as err:
        read_urdf(text, **kw)
    assert "\n" not in str(err.value)
    assert str(err.value).startswith("<urdf string>: ")


def test_bad_input_checked_after_reading_is_a_value_error():
    with pytest.raises(ValueError, match="branches: expected 'lock' or 'drop'"):
        read_urdf(UR5, branches="keep")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_urdf("no-such-robot.urdf")


def test_published_numbers_that_are_not_a_body_read_with_check_false():
    text = BAD["impossible inertia"][0]
    m = read_urdf(text, check=False)
    assert m.links[0].body.H[:3, :3].trace() == sp.Rational(5, 2)     # J = tr(I)/2·1 − I


# ---------------------------------------------------------------------------------------
# load_model and the command line
# ---------------------------------------------------------------------------------------
def test_load_model_reads_urdf_files_and_strings():
    a = lelib.load_model(UR5)
    b = lelib.load_model(Path(UR5).read_text())
    assert a.n == b.n == 6 and a.links[2].body.H == b.links[2].body.H
    with pytest.warns(UserWarning, match="panda_finger_joint1"):
        p = lelib.load_model(PANDA, tip="panda_hand")
    assert p.n == 7
    with pytest.raises(ValueError, match="tip: only a URDF model has a tip"):
        lelib.load_model("puma560", tip="link 6")


def run(*args):
    p = subprocess.run([sys.executable, "-m", "lelib", *args], capture_output=True, text=True,
                       cwd=ROOT)
    return p.returncode, p.stdout, p.stderr


def test_cli_evaluate_and_coefficients_take_a_urdf(rel):
    q = [0.1, -0.5, 0.9, 0.3, -0.2, 0.7]
    rc, out, err = run("evaluate", UR5, "--q", *map(str, q), "--json")
    assert rc == 0, err
    rel(json.loads(out)["QG"], lelib.Q_G(read_urdf(UR5), np.array(q)))
    rc, out, err = run("coefficients", UR5, "--tip", "upper_arm_link", "--json")
    assert rc == 0, err
    d = json.loads(out)
    # two joints: m_kij of link 2 about the shoulder lift, exact rationals
    H2 = _read(UR5, tip="upper_arm_link").links[1].body.H      # about y: J_xx + J_zz
    assert sp.Rational(d["m222"]) == H2[0, 0] + H2[2, 2]
    # one warning line (the locked branch), then one progress line per link
    lines = err.splitlines()
    assert "warning: " in lines[0] and "wrist_1_joint" in lines[0]
    assert lines[1:] == [l for l in lines[1:] if l.startswith("ur5: link ")] and len(lines) == 3


def test_cli_export_writes_a_urdf_that_reads_back(tmp_path):
    out = tmp_path / "ur5-out.urdf"
    rc, _, err = run("export", UR5, "--urdf", "-o", str(out))
    assert rc == 0, err
    _same(read_urdf(UR5), read_urdf(out))
    rc, text, err = run("export", "paper-3dof", "--urdf", "--set", "m3=2.5")
    assert rc == 0, err
    m = read_urdf(text)
    assert m.kinds == ("revolute", "prismatic", "revolute") and m.links[2].body.mass == sp.Rational(5, 2)


@pytest.mark.parametrize("args, match", [
    (("coefficients", "LOOP"), r"link 'c' is the child of joints"),
    (("evaluate", UR5, "--tip", "hand", "--q", "0"), r"tip 'hand' is not a link"),
    (("export", "puma560"), r"choose a format: --urdf"),
    (("export", "paper-3dof", "--urdf", "--set", "m9=1"), r"'m9' is not a parameter"),
    (("coefficients", "scara", "--tip", "x"), r"tip: only a URDF model has a tip"),
])
def test_cli_bad_urdf_input_exits_2_with_one_line(args, match, tmp_path):
    loop = tmp_path / "loop.urdf"
    loop.write_text(BAD["loop"][0])
    args = [str(loop) if a == "LOOP" else a for a in args]
    rc, out, err = run(*args)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"lelib {args[0]}: error: "), err
    assert re.search(match, err), err


@pytest.mark.parametrize("module", ["urdf", "decimals"])
def test_docstring_examples(module):
    import doctest
    import importlib
    res = doctest.testmod(importlib.import_module(f"lelib.{module}"), optionflags=doctest.ELLIPSIS)
    assert res.attempted > 0 and res.failed == 0, res
