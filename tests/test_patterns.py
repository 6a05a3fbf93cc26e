"""Zero patterns (lelib.patterns): the paper's printed pattern, the zeros every arm has, and a
real arm's pattern against the per-link parts of Pinocchio's own reading of its URDF."""
from __future__ import annotations

import numpy as np
import pytest

import lelib
from lelib.patterns import REASONS, known_zeros, pattern_text, zero_patterns

import paper_printed


def _known_hold(zp, kinds):
    """No entry that every arm has zero is found non-zero."""
    known = known_zeros(kinds)
    for p in zp:
        for why, mask in known[p.kind].items():
            assert not (p.nonzero & mask).any(), (p.kind, why, np.argwhere(p.nonzero & mask)[:3])
            assert (p.reason[mask] == why).all()


def test_the_paper_pattern_is_the_printed_one():
    """Exactly the coefficients printed in (19)–(21) and after them are non-zero."""
    zp = zero_patterns(lelib.load_model("paper-3dof"))
    assert zp.m.exact and zp.s.exact
    names = set(zp.m.names() + zp.s.names() + zp.k.names())
    assert names == set(paper_printed.PRINTED) - {"QG3"}
    _known_hold(zp, ("revolute", "prismatic", "revolute"))
    # the reasons the course tells: s313 (arm), s312 (prismatic q2), s311 (identity), m112 (index)
    r = {nm: why for p in zp for why in REASONS for nm in p.names(reason=why)}
    assert (r["s313"], r["s312"], r["s311"], r["m112"], r["k313"], r["k322"]) == \
           ("arm", "prismatic", "identity", "index", "prismatic", "arm")
    # sampled numerically, the numeric arm has the same pattern
    num = zero_patterns(lelib.load_model("paper-3dof").numeric())
    assert not num.m.exact and num.m.samples == 64
    for a, b in zip(zp, num):
        assert (a.nonzero == b.nonzero).all() and (a.reason == b.reason).all()


@pytest.mark.parametrize("name", ["ur5", "puma560", "scara"])
def test_zeros_of_every_arm_hold_for_real_arms(name):
    m = lelib.load_model(name)
    _known_hold(zero_patterns(m), m.kinds)


def test_a_generic_arm_has_no_other_zeros(chain):
    """Random geometry (random fixed transforms and unit axes: no two axes coaxial, parallel or
    perpendicular) and bodies, revolute and prismatic joints: the zeros are exactly those of
    section 2, the identities and the prismatic joints — the list is complete."""
    rng = np.random.default_rng(11)
    kinds = set()
    for n in (3, 4, 5):
        m, _ = chain(rng, n, convention="explicit")
        kinds |= set(m.kinds)
        zp = zero_patterns(m, samples=40, seed=n)
        _known_hold(zp, m.kinds)
        for p in zp:
            assert p.counts()["arm"] == 0, (m.kinds, p.kind, p.names(reason="arm"))
    assert kinds == {"revolute", "prismatic"}


def test_the_ur5_pattern_is_pinocchios():
    """Each per-link coefficient of the UR5 vanishes at every sampled configuration exactly when
    Pinocchio's per-link parts (J_kᵀ I_k J_k and their Christoffel symbols) do."""
    pytest.importorskip("pinocchio")
    import pinocchio_links as pl
    m = lelib.load_model("ur5")
    pm = pl.pin_model(lelib.models.URDF_MODELS["ur5"])
    Q = np.random.default_rng(2).uniform(-np.pi, np.pi, (10, 6))
    zp = zero_patterns(m, Q)
    parts = [np.abs(np.array(a)).max(axis=0) for a in zip(*(pl.link_parts(pm, q) for q in Q))]
    scale = max(p.max() for p in parts)
    for p, ref in zip(zp, parts):
        assert (p.nonzero == (ref > 1e-7 * scale)).all(), (p.kind, np.argwhere(p.nonzero != (ref > 1e-7 * scale)))
    # the UR5's own zeros: the wrist links' centres of mass lie on the wrist axes, and the last
    # link's axis is a principal axis through its centre of mass: q̇6² loads no joint
    assert zp.m.counts()["arm"] == 12 and "m414" in zp.m.names(reason="arm")
    assert zp.s.names(6, reason="arm") == ["s616", "s626", "s636", "s646", "s656"]
    assert zp.s.counts(1) == {"nonzero": 0, "index": 35, "identity": 1, "prismatic": 0, "arm": 0}


def test_text_table_and_counts():
    zp = zero_patterns(lelib.load_model("paper-3dof"))
    assert zp.m.text(2) == "× · ·\n· × ·\n· · ·"
    assert zp.table(2).splitlines()[0] == "[m_2ij]   [s_2ij]   [k_2ih]"
    assert zp.k.counts(1) == {"nonzero": 0, "index": 9, "identity": 0, "prismatic": 0, "arm": 0}
    c = zp.s.counts()
    assert sum(c.values()) == 27
    assert pattern_text(np.eye(2, dtype=bool)) == "× ·\n· ×"
    assert zp.m.names(3, lower=False) == ["m311", "m322", "m323", "m333"]


def test_bad_input():
    with pytest.raises(ValueError, match=r"link: expected 1..3 \(1-based\), got 4"):
        zero_patterns(lelib.load_model("paper-3dof")).m.text(4)
    with pytest.raises(ValueError, match="sampled zero pattern needs numbers"):
        zero_patterns(lelib.load_model("paper-3dof"), exact=False)
    with pytest.raises(ValueError, match="samples: expected an integer >= 1"):
        zero_patterns(lelib.load_model("scara"), samples=0)
    with pytest.raises(ValueError, match="exact zero pattern is symbolic in q"):
        zero_patterns(lelib.load_model("paper-3dof"), np.zeros((2, 3)), exact=True)


def test_the_built_in_ur5_is_the_examples_file():
    """lelib/data/ur5.urdf (the built-in ``ur5``) is the one copy of the file:
    examples/models/ur5.urdf and the collection's licence there are links to the packaged ones,
    which ship with the package; both paths read to the same model."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    packaged = Path(lelib.models.URDF_MODELS["ur5"])
    lic = packaged.parent / "licenses" / "example-robot-data-BSD-2-Clause.txt"
    for link, target in ((root / "examples/models/ur5.urdf", packaged),
                         (root / "examples/models/licenses" / lic.name, lic)):
        assert link.is_symlink() and link.resolve() == target.resolve() and not target.is_symlink()
    assert packaged.read_bytes().startswith(b'<?xml') and lic.read_text().startswith("BSD 2-Clause License")
    a, b = lelib.load_model("ur5"), lelib.load_model(str(root / "examples/models/ur5.urdf"))
    assert [L.name for L in a.links] == [L.name for L in b.links]
    assert all((La.body.H - Lb.body.H).is_zero_matrix and (La.before - Lb.before).is_zero_matrix
               for La, Lb in zip(a.links, b.links))
    assert "ur5" in lelib.builtin_models()
    with pytest.warns(UserWarning, match="locked at q = 0"):
        assert lelib.load_model("ur5", tip="forearm_link").n == 3


def test_the_ur5_study_moves_within_the_urdf_limits():
    """The pick-and-place of lelib.ur5 stays inside the joint limits and speed limits the URDF
    states (read here from the file; lelib ignores limits)."""
    import xml.etree.ElementTree as ET
    from lelib.analysis.trajectory import joint_trajectory
    from lelib import ur5
    root = ET.parse(lelib.models.URDF_MODELS["ur5"]).getroot()
    arm = lelib.load_model("ur5")
    names = arm.description.split("joints ")[1].split(", ")
    lim = {j.get("name"): j.find("limit") for j in root.iter("joint") if j.find("limit") is not None}
    tr = joint_trajectory(arm, ur5.PICK, ur5.PLACE, ur5.DURATION, profile=ur5.PROFILE,
                          accel_fraction=ur5.ACCEL_FRACTION, samples=ur5.SAMPLES)
    for i, nm in enumerate(names):
        L = lim[nm]
        assert float(L.get("lower")) <= tr.q[:, i].min() and tr.q[:, i].max() <= float(L.get("upper"))
        assert np.abs(tr.qd[:, i]).max() <= float(L.get("velocity")), nm
