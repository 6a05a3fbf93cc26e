"""Bad input gives a ValueError/TypeError whose message names the field.

Never a deep numpy traceback, never a silent wrong number.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.bodies import Body, point_mass
from lelib.model import Joint, Link, Model
from lelib.models import load_model


@pytest.fixture(scope="module")
def arm():
    return load_model("paper-3dof").numeric()


# ---------------------------------------------------------------------------------------
# bodies
# ---------------------------------------------------------------------------------------
def test_non_symmetric_pseudo_inertia():
    H = np.diag([0.1, 0.1, 0.1, 1.0])
    H[0, 1] = 0.3
    with pytest.raises(ValueError, match=r"pseudo-inertia must be symmetric.*H\[1,2\]"):
        Body.from_pseudo_inertia(H)
    with pytest.raises(ValueError, match="symmetric"):
        Body.from_inertia(1.0, (0, 0, 0), [[1, 0.2, 0], [0, 1, 0], [0, 0, 1]])
    x = sp.Symbol("x")
    Hs = sp.diag(x, x, x, 1)
    Hs[0, 2] = x
    with pytest.raises(ValueError, match="symmetric"):         # checked exactly with symbols too
        Body.from_pseudo_inertia(Hs)


def test_negative_and_zero_mass():
    with pytest.raises(ValueError, match="mass must be > 0, got -1"):
        Body.from_inertia(-1.0, (0, 0, 0), [1, 1, 1, 0, 0, 0])
    with pytest.raises(ValueError, match="mass must be > 0, got -2"):
        point_mass(-2.0, (1, 0, 0))
    H = np.zeros((4, 4))
    H[0, 0] = 0.1                                             # inertia without mass
    with pytest.raises(ValueError, match="mass must be > 0, got 0"):
        Body.from_pseudo_inertia(H)
    # a symbolic mass becomes negative on substitution: the error names the link and body
    m = load_model("paper-3dof")
    with pytest.raises(ValueError, match="link 1: thin-walled tube: mass must be > 0"):
        m.numeric(m1=-1.0)


def test_impossible_inertia_triangle_inequality():
    with pytest.raises(ValueError, match=r"impossible inertia.*triangle inequality I1 \+ I2 >= I3"):
        Body.from_inertia(1.0, (0, 0, 0), [1.0, 1.0, 3.0, 0, 0, 0])
    # rotated: the check is on the principal moments, not the diagonal
    R = np.array([[0.6, -0.8, 0], [0.8, 0.6, 0], [0, 0, 1.0]])
    with pytest.raises(ValueError, match="triangle inequality"):
        Body.from_inertia(1.0, (0.1, 0, 0), R @ np.diag([0.1, 0.1, 0.5]) @ R.T)


def test_non_psd_inertia():
    with pytest.raises(ValueError, match="inertia about the centre of mass must be positive semi-definite"):
        Body.from_inertia(1.0, (0, 0, 0), [1.0, 1.0, -0.5, 0, 0, 0])
    # a pseudo-inertia whose second moments are too small for its first moments:
    # J - m c cᵀ must be PSD (here ∫x² = 0.1 < m x̄² = 0.25)
    H = np.diag([0.1, 0.3, 0.3, 1.0])
    H[0, 3] = H[3, 0] = 0.5
    with pytest.raises(ValueError, match="positive semi-definite|triangle"):
        Body.from_pseudo_inertia(H)


def test_malformed_body_fields():
    with pytest.raises(ValueError, match=r"com: expected 3 components"):
        Body.from_inertia(1.0, (0, 0), [1, 1, 1, 0, 0, 0])
    with pytest.raises(ValueError, match=r"inertia: expected a 3×3 matrix or \[Ixx"):
        Body.from_inertia(1.0, (0, 0, 0), [1, 1, 1, 0, 0])
    with pytest.raises(ValueError, match="pseudo_inertia: expected a 4×4 matrix"):
        Body.from_pseudo_inertia(np.eye(3))
    with pytest.raises(ValueError, match="finite"):
        Body.from_inertia(float("nan"), (0, 0, 0), [1, 1, 1, 0, 0, 0])
    with pytest.raises(ValueError, match="finite"):
        Body.from_inertia(1.0, (0, np.inf, 0), [1, 1, 1, 0, 0, 0])
    with pytest.raises(TypeError, match="body: expected a lelib Body"):
        Link.dh(body="steel")


# ---------------------------------------------------------------------------------------
# joints, links, models
# ---------------------------------------------------------------------------------------
def test_unknown_joint_type():
    with pytest.raises(ValueError, match="joint: unknown joint type 'helical'; use 'revolute' or 'prismatic'"):
        Joint("helical")
    with pytest.raises(ValueError, match="unknown joint type 'spherical'"):
        Link.dh(joint="spherical")
    with pytest.raises(ValueError, match="unknown joint type"):
        Link.explicit("screw", "z")
    with pytest.raises(ValueError, match="unknown joint type"):
        lelib.generator("ball")


def test_zero_and_non_unit_axis():
    with pytest.raises(ValueError, match="joint axis: the axis must not be the zero vector"):
        Joint("revolute", (0, 0, 0))
    with pytest.raises(ValueError, match=r"joint axis: the axis \[0, 0, 2\] is not a unit vector.*normalise"):
        Joint("revolute", (0, 0, 2))
    with pytest.raises(ValueError, match="not a unit vector"):
        Link.explicit("prismatic", (1.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="joint axis: expected 3 components, got 2"):
        Joint("revolute", (0, 1))
    with pytest.raises(ValueError, match="joint axis: unknown axis 'w'"):
        Joint("revolute", "w")
    with pytest.raises(ValueError, match="joint axis: components must be finite"):
        Joint("revolute", (np.nan, 0, 1))


def test_bad_transforms_and_models():
    with pytest.raises(ValueError, match="before: expected a 4×4 homogeneous transform"):
        Link.explicit(before=np.eye(3))
    with pytest.raises(ValueError, match="after: expected a 4×4"):
        Link.explicit(after=np.eye(4)[:3])
    with pytest.raises(ValueError, match="links: a model needs at least one link"):
        Model([])
    with pytest.raises(TypeError, match=r"links\[1\]: expected a lelib Link, got int"):
        Model([Link.dh(body=point_mass(1.0)), 7])
    with pytest.raises(ValueError, match=r"gravity: expected 3 components \[gx, gy, gz\]"):
        Model([Link.dh(body=point_mass(1.0))], gravity=(0, -9.81))
    with pytest.raises(ValueError, match="model: 'p560' is neither a built-in model"):
        load_model("p560")
    with pytest.raises(ValueError, match="set: 'zz' is not a parameter of model 'paper-3dof'"):
        load_model("paper-3dof").subs(zz=1.0)
    with pytest.raises(ValueError, match="set: m1 must be a finite real number"):
        load_model("paper-3dof").numeric(m1=float("nan"))
    bare = Model(load_model("paper-3dof").links, gravity=(0, 0, -9.81), name="bare")  # no defaults
    with pytest.raises(ValueError, match=r"model 'bare': no value for \['R1', 'a2', 'l1'.*numeric\(m1=1.0\)"):
        bare.numeric()
    with pytest.raises(ValueError, match=r"model 'bare' has symbolic parameters"):
        bare.arrays


def test_numeric_refuses_unknown_names_and_non_numbers():
    """A typo in a parameter name used to be dropped silently: the default was used instead."""
    sym = load_model("paper-3dof")
    with pytest.raises(ValueError, match=r"numeric: 'm_3' is not a free parameter of model "
                                         r"'paper-3dof'; its free parameters are \['R1'"):
        sym.numeric(m_3=5.0)
    with pytest.raises(ValueError, match="numeric: 'zz' is not a free parameter"):
        sym.numeric({"zz": 1.0})
    # an already numeric model: overriding a parameter is not possible any more, say so
    with pytest.raises(ValueError, match=r"'m3' is not a free parameter.*already numeric"):
        sym.numeric().numeric(m3=5.0)
    # a parameter fixed by subs is not free any more
    with pytest.raises(ValueError, match="'m3' is not a free parameter"):
        sym.subs(m3=3.0).numeric(m3=4.0)
    for bad in ("heavy", sp.Symbol("x"), True, None):
        with pytest.raises(ValueError, match="numeric: m3 must be a number"):
            sym.numeric(m3=bad)
    # the overrides that are given do reach the model
    assert lelib.coefficient(sym.numeric(m3=5.0), "m333", [0, 0, 0]) == pytest.approx(5.0 * 0.25 ** 2)
    assert lelib.coefficient(sym.numeric({sym.symbol("m3"): np.float64(5.0)}), "m333",
                             [0, 0, 0]) == pytest.approx(5.0 * 0.25 ** 2)


def test_subs_refuses_joint_variables_and_matches_symbols_by_name():
    sym = load_model("paper-3dof")
    # q2 is not stored in the links: substituting it used to be a silent no-op
    with pytest.raises(ValueError, match="set: q2 is a joint variable, not a parameter"):
        sym.subs(q2=0.1)
    # a Symbol without the model's assumptions is still the model's m3 (was silently ignored)
    m = sym.subs({sp.Symbol("m3"): 5})
    assert sp.simplify(lelib.coefficient(m, "m333") - 5 * sym.symbol("l3") ** 2) == 0
    with pytest.raises(ValueError, match="set: m9 is not a parameter"):
        sym.subs({sp.Symbol("m9"): 1})


def test_gravity_string_or_complex_is_refused():
    links = load_model("paper-3dof").numeric().links
    # a string used to become the symbolic gravity (a, b, c), character by character
    with pytest.raises(TypeError, match="gravity: expected a 3-vector .* got the string 'abc'"):
        Model(links, gravity="abc")
    with pytest.raises(ValueError, match="gravity: components must be finite real numbers"):
        Model(links, gravity=(0, 0, 1j))
    with pytest.raises(TypeError, match="gravity: components must be numbers or sympy expressions"):
        Model(links, gravity=(0, 0, object()))


# ---------------------------------------------------------------------------------------
# configurations
# ---------------------------------------------------------------------------------------
def test_q_of_wrong_length(arm):
    with pytest.raises(ValueError, match=r"q: expected 3 values per configuration.*got shape \(2,\)"):
        lelib.M(arm, [0.0, 0.0])
    with pytest.raises(ValueError, match=r"q: expected 3 values per configuration.*\(5, 4\)"):
        lelib.Q_G(arm, np.zeros((5, 4)))
    with pytest.raises(ValueError, match="q: expected 3 joint values"):
        lelib.M(load_model("paper-3dof"), [0, 0])             # symbolic path


def test_q_three_dimensional(arm):
    with pytest.raises(ValueError, match=r"q: expected shape \(3,\) or \(N, 3\), got \(2, 2, 3\)"):
        lelib.M(arm, np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match=r"q: expected shape"):
        lelib.kinematics.frames(arm, np.zeros((1, 1, 3)))


def test_batch_on_symbolic_model_is_refused_with_a_hint():
    with pytest.raises(ValueError, match=r"q: .*batch \(N, n\).*needs a numeric model.*model.numeric"):
        lelib.M(load_model("paper-3dof"), np.zeros((5, 3)))


def test_q_as_a_string_is_refused(arm):
    """A string used to be read character by character as symbols (a, b, c): a silent
    symbolic result instead of an error."""
    with pytest.raises(TypeError, match="q: expected 3 joint values, got the string 'abc'"):
        lelib.M(arm, "abc")
    with pytest.raises(TypeError, match="q: .*string"):
        lelib.A(arm, 2, "xyz")


def test_nan_and_inf_in_q(arm):
    with pytest.raises(ValueError, match=r"q: values must be finite; q\[0, 1\] = nan"):
        lelib.M(arm, [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match=r"q: values must be finite; q\[2, 0\] = inf"):
        lelib.Q_G(arm, np.vstack([np.zeros((2, 3)), [np.inf, 0, 0]]))
    with pytest.raises(ValueError, match="qd: values must be finite"):
        lelib.C(arm, [0.0, 0.0, 0.0], [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="qdd: values must be finite"):
        lelib.Q_D(arm, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [np.inf, 0.0, 0.0])


def test_rates_of_wrong_shape(arm):
    with pytest.raises(ValueError, match=r"qd: expected 3 values per configuration"):
        lelib.C(arm, [0.0, 0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="qd: required for numeric evaluation"):
        lelib.C(arm, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"qd: 3 configurations do not match q's 4; give qd the shape of q"):
        lelib.Q_D(arm, np.zeros((4, 3)), np.zeros((3, 3)), np.zeros((4, 3)))
    with pytest.raises(TypeError, match="q: expected real numbers"):
        lelib.kinematics.frames(arm, object())


def test_joint_and_link_indices(arm):
    with pytest.raises(ValueError, match=r"link: expected 1..3 \(1-based\), got 4"):
        lelib.dA(arm, 4, [1])
    with pytest.raises(ValueError, match=r"wrt: expected 1..3 \(1-based\), got 0"):
        lelib.dA(arm, 2, [0])
    with pytest.raises(TypeError, match="wrt: expected an integer"):
        lelib.dA(arm, 2, [1.0])
    with pytest.raises(ValueError, match=r"joint: expected 1..3"):
        lelib.D(arm, 9)
    with pytest.raises(ValueError, match="coefficient 'm411': link index must be 1..3"):
        lelib.coefficient(arm, "m411")
    with pytest.raises(ValueError, match="unknown coefficient 'x311'"):
        lelib.coefficient(arm, "x311")


# ---------------------------------------------------------------------------------------
# loads
# ---------------------------------------------------------------------------------------
def test_bad_load_link_index(arm):
    q = [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="load link: expected 1..3 for model 'paper-3dof', got 4"):
        lelib.Q_F(arm, q, [lelib.Load(link=4, force=(1, 0, 0))])
    with pytest.raises(ValueError, match="load link: expected 1..3.*got 0"):
        lelib.Q_D(arm, q, q, q, loads=lelib.Load(link=0, force=(1, 0, 0)))
    with pytest.raises(TypeError, match=r"load link: expected an integer \(1-based\), got 1.5"):
        lelib.Load(link=1.5)
    with pytest.raises(TypeError, match="loads: expected lelib.Load objects, got tuple"):
        lelib.Q_D(arm, q, q, q, loads=[(1, 2, 3)])


def test_bad_load_vectors():
    with pytest.raises(ValueError, match="load force: expected 3 components, got 2"):
        lelib.Load(link=1, force=(1, 0))
    with pytest.raises(ValueError, match="load force: values must be finite"):
        lelib.Load(link=1, force=(1, 0, np.nan))
    with pytest.raises(ValueError, match=r"load point: expected a 3-vector, got shape \(2, 3\)"):
        lelib.Load(link=1, point=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="load frame: expected 'world' or 'link', got 'body'"):
        lelib.Load(link=1, frame="body")
    with pytest.raises(TypeError, match="load moment: components must be numbers"):
        lelib.Load(link=1, moment=(1, "a lot", 0))


# ---------------------------------------------------------------------------------------
# forward dynamics and simulation
# ---------------------------------------------------------------------------------------
def test_forward_dynamics_bad_input(arm):
    q = np.zeros(3)
    with pytest.raises(ValueError, match=r"QD: expected shape \(3,\) or \(N, 3\)"):
        lelib.forward_dynamics(arm, q, q, QD=[1.0, 2.0])
    with pytest.raises(ValueError, match="QD: values must be finite"):
        lelib.forward_dynamics(arm, q, q, QD=[1.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="QD: 2 rows do not match the 4 configurations"):
        lelib.forward_dynamics(arm, np.zeros((4, 3)), np.zeros((4, 3)), QD=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"qd: expected 3 values"):
        lelib.forward_dynamics(arm, q, [0.0])
    with pytest.raises(ValueError, match="has symbolic parameters"):
        lelib.forward_dynamics(load_model("paper-3dof"), q, q)


def test_forward_dynamics_singular_M():
    """M singular: said so (with the configuration's index) instead of returning garbage."""
    # a joint that moves no mass
    model = Model([Link.dh(a=1.0, body=point_mass(1.0)), Link.dh(a=0.5)], gravity=(0, 0, -9.81))
    with pytest.raises(ValueError, match=r"M: the inertia matrix is singular at configuration 0.*bodies"):
        lelib.forward_dynamics(model, np.array([[0.1, 0.2], [0.3, 0.4]]), np.zeros((2, 2)))
    # a single point mass at the tip of a planar 2R arm: singular when the arm is stretched
    tip = Model([Link.dh(a=1.0), Link.dh(a=0.5, body=point_mass(1.0))], gravity=(0, 0, 0))
    assert np.all(np.isfinite(lelib.forward_dynamics(tip, [0.1, 0.5], [0.0, 0.0], [1.0, 0.0])))
    with pytest.raises(ValueError, match=r"singular at configuration 1 \(q = \[0.3, 0.0\]"):
        lelib.forward_dynamics(tip, np.array([[0.1, 0.5], [0.3, 0.0]]), np.zeros((2, 2)))


def test_simulate_bad_input(arm):
    q = np.zeros(3)
    for t_end, dt, match in ((1.0, 0.0, "dt: must be a finite number > 0"),
                             (1.0, -1e-3, "dt: must be a finite number > 0"),
                             (0.0, 1e-3, "t_end: must be a finite number > 0"),
                             (np.inf, 1e-3, "t_end: must be a finite number > 0"),
                             (1.0, np.nan, "dt: must be")):
        with pytest.raises(ValueError, match=match):
            lelib.simulate(arm, q, q, t_end, dt)
    with pytest.raises(TypeError, match="dt: expected a number of seconds, got str"):
        lelib.simulate(arm, q, q, 1.0, "1ms")
    with pytest.raises(ValueError, match=r"q0: expected 3 values per configuration"):
        lelib.simulate(arm, [0.0, 0.0], q, 0.1, 0.01)
    with pytest.raises(ValueError, match=r"qd0: shape \(2, 3\) does not match q0's \(3, 3\)"):
        lelib.simulate(arm, np.zeros((3, 3)), np.zeros((2, 3)), 0.1, 0.01)
    with pytest.raises(ValueError, match=r"q0: expected shape \(3,\) or \(N, 3\)"):
        lelib.simulate(arm, np.zeros((2, 2, 3)), q, 0.1, 0.01)
    with pytest.raises(ValueError, match=r"drive: expected shape \(3,\) or \(N, 3\)"):
        lelib.simulate(arm, q, q, 0.1, 0.01, drive=[1.0])
    with pytest.raises(ValueError, match=r"drive\(t, q, qd\): expected shape \(3,\)"):
        lelib.simulate(arm, q, q, 0.1, 0.01, drive=lambda t, q, qd: np.zeros(2))
    with pytest.raises(ValueError, match=r"drive\(t, q, qd\): values must be finite"):
        lelib.simulate(arm, q, q, 0.1, 0.01, drive=lambda t, q, qd: np.full(3, np.nan))


def test_q_entries_must_be_real_numbers_or_expressions(arm):
    sym = lelib.load_model("paper-3dof")
    for model in (arm, sym):
        with pytest.raises(TypeError, match=r"q: entry 1 is 'a'"):
            lelib.M(model, ["a", "b", "c"])
        with pytest.raises(ValueError, match=r"q: entry 1 must be a real number"):
            lelib.M(model, [1j, 0, 0])
        with pytest.raises(TypeError, match=r"q: (entry 1 is True|expected real numbers .* of bool)"):
            lelib.M(model, [True, False, True])
    with pytest.raises(ValueError, match=r"q: an empty batch"):
        lelib.M(arm, np.zeros((0, 3)))
    with pytest.raises(TypeError, match=r"q: expected real numbers .* of <U1"):
        lelib.M(arm, np.array(["1", "2", "3"]))
    with pytest.raises(TypeError, match=r"qd: expected 3 values, got the string"):
        lelib.C(sym, None, "abc")


def test_numeric_index_types_and_scalar_results(arm):
    assert lelib.dA(arm, 2, np.int64(1), [0.1, 0.2, 0.3]).shape == (4, 4)
    v = lelib.coefficient(arm, "m311", [0.0, 0.1, 0.2])
    assert isinstance(v, float) and abs(v - 2.0 * (0.3 + 0.1 + 0.25 * np.cos(0.2)) ** 2) < 1e-12
    assert isinstance(lelib.coefficient(arm, "QG3", [0.0, 0.1, 0.2]), float)


def test_load_values_must_fit_the_batch(arm):
    import sympy as sp
    q = np.zeros((4, 3))
    with pytest.raises(ValueError, match=r"load force: shape \(5, 3\) does not fit 4 configuration"):
        lelib.Q_F(arm, q, lelib.Load(3, force=np.ones((5, 3))))
    with pytest.raises(TypeError, match=r"load force: symbolic values need the symbolic path"):
        lelib.Q_F(arm, q, lelib.Load(3, force=(sp.Symbol("F"), 0, 0)))
    with pytest.raises(ValueError, match=r"load moment: a batch \(N, 3\) needs numeric q"):
        lelib.Q_F(lelib.load_model("paper-3dof"), None, lelib.Load(3, moment=np.ones((4, 3))))
