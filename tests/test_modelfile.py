"""Model files (YAML/JSON): round trips against the built-ins and clear errors."""
import json

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.modelfile import ModelFileError, model_from_dict

EX = "examples/models/"

import paper_printed


def test_yaml_twin_of_planar_2r_matches_builtin_symbolically():
    a, b = lelib.load_model(EX + "planar-2r.yaml"), lelib.load_model("planar-2r")
    assert sp.simplify(lelib.M(a) - lelib.M(b)) == sp.zeros(2, 2)
    assert sp.simplify(lelib.S(a) - lelib.S(b)) == sp.zeros(2, 2)
    assert sp.simplify(lelib.Q_G(a) - lelib.Q_G(b)) == sp.zeros(2, 1)
    assert a.numeric().is_numeric and a.defaults[a.symbol("g")] == 9.81


def test_mdh_file_reproduces_paper_coefficients_except_the_bar():
    """An independent MDH description of the paper's arm, with the other reading of the bar:
    every printed coefficient that does not involve the bar is reproduced; the bar terms are
    the alternative reading m211 = m2 (l2²/3 + l2 q2 + q2² + a2²/12)."""
    m = lelib.load_model(EX + "paper-3dof-alternative-bar.json")
    # the paper's printed values (tests/paper_printed.py) in the file's own symbols
    to_file = {v: (m.symbol(k) if k[0] != "q" else m.q[int(k[1]) - 1])
               for k, v in paper_printed.SYMBOLS.items() if k != "l1"}
    printed = {k: v.xreplace(to_file) for k, v in paper_printed.PRINTED.items()
               if k not in ("m332", "s221", "k211")}          # the bar's terms differ
    m2, l2, a2, q2 = (to_file[paper_printed.SYMBOLS[k]] for k in ("m2", "l2", "a2", "q2"))
    printed["m211"] = m2 * (l2 ** 2 / 3 + l2 * q2 + q2 ** 2 + a2 ** 2 / 12)
    got = lelib.coefficients(m, totals=False)
    for name, expr in printed.items():
        assert sp.simplify(got[name] - expr) == 0, name
    assert set(got) == set(printed) | {"s221", "k211"}


def test_stanford_file_has_a_prismatic_joint_and_valid_dynamics():
    m = lelib.load_model(EX + "stanford.yaml")
    assert m.kinds[2] == "prismatic" and m.is_numeric
    q = np.random.default_rng(0).uniform(-1, 1, (20, 6))
    Mq = lelib.M(m, q)
    assert np.allclose(Mq, np.swapaxes(Mq, 1, 2))
    assert np.linalg.eigvalsh(Mq).min() > 0


def _base(**link):
    spec = {"joint": "revolute", "a": 1, "mass": 1.0, "com": [0, 0, 0], "inertia": [1, 1, 1, 0, 0, 0]}
    if "primitive" in link:
        for k in ("mass", "com", "inertia"):
            del spec[k]
    spec.update(link)
    return {"name": "t", "convention": "dh", "gravity": [0, 0, -9.81], "links": [spec]}


@pytest.mark.parametrize("change, match", [
    (dict(joint="spherical"), r"link 1: field 'joint': unknown joint type 'spherical'"),
    (dict(mass=-1.0), r"link 1: .*mass must be > 0"),
    (dict(inertia=[1, 1, 5, 0, 0, 0]), r"link 1: .*triangle inequality"),
    (dict(inertia=[1, 1]), r"link 1: field 'inertia'"),
    (dict(com=[0, 0]), r"link 1: field 'com': expected 3 values"),
    (dict(a="2*+*"), r"link 1: field 'a': '2\*\+\*' is not an expression"),
    (dict(colour="red"), r"link 1: unknown field\(s\) \['colour'\]"),
    (dict(primitive={"type": "cone", "mass": 1}), r"link 1: .*unknown primitive 'cone'"),
    (dict(pseudo_inertia=[[1, 0], [0, 1]]), r"link 1: give the body as one of"),
    # bool("no") is True: a silent hollow sphere
    (dict(primitive={"type": "sphere", "mass": 1, "radius": 0.1, "hollow": "no"}),
     r"link 1: field 'primitive.hollow': expected true or false, got 'no'"),
    # not Python's "slender_rod() missing 1 required positional argument"
    (dict(primitive={"type": "slender_rod", "mass": 1}),
     r"link 1: field 'primitive': slender_rod needs 'length' \(missing\)"),
    (dict(primitive={"type": "thin_tube", "length": 1}),
     r"link 1: field 'primitive': thin_tube needs 'mass', 'radius' \(missing\)"),
    # finite for sympy, infinite as a float: not a deep eigenvalue failure
    (dict(mass="1e400"), r"link 1: .*pseudo-inertia entries must be finite floating-point"),
])
def test_bad_link_fields_name_the_file_link_and_field(change, match):
    data = _base(**change)
    with pytest.raises(ModelFileError, match=match):
        model_from_dict(data, source="arm.yaml")


def test_bad_pseudo_inertia_and_top_level_errors(tmp_path):
    data = _base()
    del data["links"][0]["mass"], data["links"][0]["com"], data["links"][0]["inertia"]
    data["links"][0]["pseudo_inertia"] = [[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    with pytest.raises(ModelFileError, match=r"arm.yaml: link 1: .*symmetric"):
        model_from_dict(data, source="arm.yaml")
    with pytest.raises(ModelFileError, match="field 'convention'"):
        model_from_dict(dict(_base(), convention="euler"), source="arm.yaml")
    with pytest.raises(ModelFileError, match="field 'links'"):
        model_from_dict(dict(_base(), links=[]), source="arm.yaml")
    with pytest.raises(ModelFileError, match="field 'gravity'"):
        model_from_dict(dict(_base(), gravity=[0, 0]), source="arm.yaml")
    with pytest.raises(ModelFileError, match="'parameters'.*'zz' is not a symbol"):
        model_from_dict(dict(_base(), parameters={"zz": 1.0}), source="arm.yaml")
    bad = tmp_path / "broken.yaml"
    bad.write_text("links: [\n  - joint: revolute\n   a: :\n")
    with pytest.raises(ModelFileError, match=r"broken.yaml: not valid YAML"):
        lelib.load_model(str(bad))
    badj = tmp_path / "broken.json"
    badj.write_text("{\"links\": [}")
    with pytest.raises(ModelFileError, match=r"broken.json: not valid JSON"):
        lelib.load_model(str(badj))
    with pytest.raises(ValueError, match="neither a built-in model"):
        lelib.load_model("no-such-model")


def test_json_and_yaml_give_the_same_model(tmp_path):
    import yaml
    data = yaml.safe_load(open(EX + "stanford.yaml"))
    p = tmp_path / "s.json"
    p.write_text(json.dumps(data))
    a, b = lelib.load_model(EX + "stanford.yaml"), lelib.load_model(str(p))
    q = np.linspace(-1, 1, 6)
    np.testing.assert_allclose(lelib.M(a, q), lelib.M(b, q), rtol=1e-14)


def test_string_values_are_symbols_and_numeric_needs_values():
    data = _base(a="L", mass="m")
    m = model_from_dict(data, source="arm.yaml")
    assert {s.name for s in m.parameters} == {"L", "m"}
    with pytest.raises(ValueError, match=r"no value for \['L', 'm'\]"):
        m.numeric()
    mn = m.numeric(L=2.0, m=3.0)
    assert mn.is_numeric


def test_hollow_flag_is_read_as_given():
    for hollow, k in ((True, 2 / 3), (False, 2 / 5)):
        data = _base(a=0, primitive={"type": "sphere", "mass": 2.0, "radius": 0.5, "hollow": hollow})
        mn = model_from_dict(data, source="arm.yaml")
        # the sphere sits on the joint axis: m111 is its moment k m r²
        assert float(lelib.coefficient(mn, "m111")) == pytest.approx(k * 2.0 * 0.25)


def test_unreadable_model_files_are_one_clear_error(tmp_path):
    with pytest.raises(ModelFileError, match="is a directory; give a model file"):
        lelib.load_model(str(tmp_path))
    b = tmp_path / "arm.yaml"
    b.write_bytes(b"\xff\xfe\x00links")
    with pytest.raises(ModelFileError, match=r"arm.yaml: cannot read the model file"):
        lelib.load_model(str(b))
