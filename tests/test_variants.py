"""Per-student variants of the arm: every variant's references against an independent
derivation, the draws, the seed of a student, the check, the text and the figure.

The independent derivation is ``sympy.physics.mechanics`` (LagrangesMethod), one body at a
time, built here from the arm's *description* (structure, bodies, values — what the problem
text tells the student) with textbook geometry and inertia formulas, without any lelib
function: link k's Lagrange equations alone give its mass matrix ``[m_kij]`` and its forcing
``Q_G,k − [s_kij] q̇² − 2 [k_kih] q̇_lq̇_t``, so every per-link coefficient is compared.
"""
from __future__ import annotations

import hashlib
import hmac
import json
import os
import subprocess
import sys
from fractions import Fraction

import pytest
import sympy as sp
from sympy.physics import mechanics as me

import lelib
from lelib.teach import variants as V
from lelib.teach.variants import Variant, draw, student_seed, student_variant
from lelib.teach.variants.arms import parameter_kind
from lelib.teach.variants.draw import VALUE_POOLS

R = sp.Rational


# ---------------------------------------------------------------------------------------
# the independent derivation
# ---------------------------------------------------------------------------------------
def _frames(key, p, q):
    """(N, O, [(frame_k, origin_k)]) of the structure ``key``, as its problem text reads."""
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    if key == "rpr":        # column about z0; slide along x1 at height l1; wrist about -y2 at l2
        F1 = N.orientnew("F1", "Axis", [q[0], N.z])
        O2 = O.locatenew("O2", p["l1"] * N.z + q[1] * F1.x)
        F3 = F1.orientnew("F3", "Axis", [q[2], -F1.y])
        return N, O, [(F1, O), (F1, O2), (F3, O2.locatenew("O3", p["l2"] * F1.x))]
    if key == "rrp":        # column about z0; shoulder about -y1 at height l1; boom along x2
        F1 = N.orientnew("F1", "Axis", [q[0], N.z])
        F2 = F1.orientnew("F2", "Axis", [q[1], -F1.y])
        O2 = O.locatenew("O2", p["l1"] * N.z)
        return N, O, [(F1, O), (F2, O2), (F2, O2.locatenew("O3", q[2] * F2.x))]
    if key == "rrr":        # every axis -y; links l1, l2 along the x axes
        F1 = N.orientnew("F1", "Axis", [q[0], -N.y])
        F2 = F1.orientnew("F2", "Axis", [q[1], -F1.y])
        F3 = F2.orientnew("F3", "Axis", [q[2], -F2.y])
        O2 = O.locatenew("O2", p["l1"] * F1.x)
        return N, O, [(F1, O), (F2, O2), (F3, O2.locatenew("O3", p["l2"] * F2.x))]
    if key == "rrpr":       # z, z at l1, quill down along -z2 at l2, tool about z3
        F1 = N.orientnew("F1", "Axis", [q[0], N.z])
        F2 = F1.orientnew("F2", "Axis", [q[1], F1.z])
        F4 = F2.orientnew("F4", "Axis", [q[3], F2.z])
        O2 = O.locatenew("O2", p["l1"] * F1.x)
        O3 = O2.locatenew("O3", p["l2"] * F2.x - q[2] * F2.z)
        return N, O, [(F1, O), (F2, O2), (F2, O3), (F4, O3)]
    raise AssertionError(key)


def _body(key, structure, k, p):
    """(mass, centre (x, y, z) in frame k, inertia about the centre (Ixx, Iyy, Izz) in frame k)."""
    m = p[f"m{k}"]
    l = p[f"l{k}"]
    if key in ("tube", "cylinder"):
        Rk = p[f"R{k}"] if f"R{k}" in p else p[f"r{k}"]      # a column's R1, the quill's r3
        axial = m * Rk ** 2 if key == "tube" else m * Rk ** 2 / 2
        trans_ = m * (Rk ** 2 / 2 + l ** 2 / 12) if key == "tube" else m * (3 * Rk ** 2 + l ** 2) / 12
        return m, (0, 0, l / 2), (trans_, trans_, axial)
    if key == "bar-centred":
        a, L = p[f"a{k}"], 2 * l
        return m, (0, 0, 0), (m * a ** 2 / 6, m * (L ** 2 + a ** 2) / 12, m * (L ** 2 + a ** 2) / 12)
    if key == "bar-end":
        a = p[f"a{k}"]
        return m, (l / 2, 0, 0), (m * a ** 2 / 6, m * (l ** 2 + a ** 2) / 12, m * (l ** 2 + a ** 2) / 12)
    if key == "point":
        return m, (l, 0, 0), (0, 0, 0)
    if key == "sphere":
        I = R(2, 5) * m * p[f"r{k}"] ** 2
        return m, (l, 0, 0), (I, I, I)
    if key == "rod":
        I = m * l ** 2 / 12
        if structure == "rrpr" and k == 3:          # the quill: along z3, frame at its lower end
            return m, (0, 0, l / 2), (I, I, 0)
        return m, (l / 2, 0, 0), (0, I, I)
    raise AssertionError(key)


def mechanics_links(desc, qs, qds):
    """Per link: (mass matrix, forcing) from LagrangesMethod on that link's body alone."""
    key = desc["structure"]
    p = {n: (R(Fraction(v).numerator, Fraction(v).denominator) if v is not None else sp.Symbol(n, positive=True))
         for n, v in desc["values"].items()}
    g = sp.Symbol("g", positive=True)
    n = len(desc["bodies"])
    q = me.dynamicsymbols(f"q1:{n + 1}")
    qd = [x.diff(me.dynamicsymbols._t) for x in q]
    N, O, frames = _frames(key, p, q)
    out = []
    for k, ((F, Ok), body) in enumerate(zip(frames, desc["bodies"]), start=1):
        m, c, I = _body(body, key, k, p)
        C = Ok.locatenew(f"C{k}", c[0] * F.x + c[1] * F.y + c[2] * F.z)
        C.set_vel(N, C.pos_from(O).dt(N))
        if any(I):
            b = me.RigidBody(f"b{k}", C, F, m, (me.inertia(F, *I), C))
        else:
            b = me.Particle(f"b{k}", C, m)
        b.potential_energy = m * g * C.pos_from(O).dot(N.z)
        lm = me.LagrangesMethod(me.Lagrangian(N, b), q, frame=N)
        lm.form_lagranges_equations()
        rep = {**dict(zip(qd, qds)), **dict(zip(q, qs))}
        out.append((lm.mass_matrix.subs(rep), lm.forcing.subs(rep)))
    return out


def _zero(e):
    """Exact zero test of a trigonometric polynomial: angle sums expanded, sin² = 1 − cos²."""
    e = sp.expand(sp.expand_trig(sp.expand(e)))
    e = e.replace(lambda x: x.is_Pow and isinstance(x.base, sp.sin) and x.exp.is_Integer and x.exp >= 2,
                  lambda x: x.base ** (x.exp % 2) * (1 - sp.cos(x.base.args[0]) ** 2) ** (x.exp // 2))
    return sp.expand(e) == 0


def _sample():
    """Seeds whose arms cover every body of every link of every structure (at least two arms
    a structure)."""
    picked = []
    for key in V.STRUCTURES:
        st = V.structure(key)
        need = {(i, o.key): 1 for i, spec in enumerate(st.links) for o in spec.options}
        seed, start = 0, len(picked)
        while any(c > 0 for c in need.values()) or len(picked) - start < 2:
            v = draw(seed, key)
            hits = [(i, b) for i, b in enumerate(v.bodies) if need[(i, b)] > 0]
            if hits or len(picked) - start < 2:
                picked.append((key, seed))
                for h in set(hits):
                    need[h] -= 1
            seed += 1
    return picked


SAMPLE = _sample()


def test_the_sample_covers_every_structure_and_body():
    seen = {(k, i, b) for k, s in SAMPLE for i, b in enumerate(draw(s, k).bodies)}
    for key, st in V.STRUCTURES.items():
        for i, spec in enumerate(st.links):
            for o in spec.options:
                assert (key, i, o.key) in seen


@pytest.mark.slow
@pytest.mark.parametrize("key, seed", SAMPLE, ids=[f"{k}-{s}" for k, s in SAMPLE])
def test_per_link_coefficients_against_lagranges_method(key, seed):
    v = draw(seed, key)
    model = v.model
    qs = model.q
    qds = sp.symbols(f"qd1:{v.n + 1}", real=True)
    mech = mechanics_links(v.to_dict(), qs, qds)
    Ml, Sl, Kl, Gl = (lelib.M_links(model), lelib.S_links(model), lelib.K_links(model),
                      lelib.Q_G_links(model))
    sq = sp.Matrix([x ** 2 for x in qds])
    pp = sp.Matrix([qds[l - 1] * qds[t - 1] for l, t in lelib.pairs(v.n)])
    for k, (Mm, fm) in enumerate(mech):
        for i in range(v.n):
            for j in range(v.n):
                assert _zero(Ml[k][i, j] - Mm[i, j]), (v, f"m{k + 1}{i + 1}{j + 1}")
            # the forcing is a polynomial in q̇: equal as polynomials means every s_kij, k_kih
            lhs = Gl[k][i] - (Sl[k] * sq)[i] - 2 * (Kl[k] * pp)[i]
            assert _zero(lhs - fm[i]), (v, f"forcing of link {k + 1}, equation {i + 1}")
    # and what the variant hands out is lelib's coefficient of the same model
    for name in v.items(3):
        assert v.reference(name) == lelib.coefficient(model, name)


@pytest.mark.slow
@pytest.mark.parametrize("key", list(V.STRUCTURES))
def test_symbolic_structures_against_lagranges_method(key):
    """Each structure with symbolic parameters (the first and the last body of each link):
    an identity in the parameters, not only at the drawn values."""
    st = V.structure(key)
    for bodies in (tuple(s.options[0].key for s in st.links), tuple(s.options[-1].key for s in st.links)):
        model = st.model(bodies)
        desc = {"structure": key, "bodies": list(bodies),
                "values": {n: None for n in st.parameters(bodies)}}
        qds = sp.symbols(f"qd1:{st.n + 1}", real=True)
        mech = mechanics_links(desc, model.q, qds)
        Ml, Gl = lelib.M_links(model), lelib.Q_G_links(model)
        for k, (Mm, fm) in enumerate(mech):
            assert all(_zero(Ml[k][i, j] - Mm[i, j]) for i in range(st.n) for j in range(st.n)), \
                (key, bodies, k)
            # gravity: the forcing at rest
            rest = {x: 0 for x in qds}
            assert all(_zero(Gl[k][i] - fm[i].subs(rest)) for i in range(st.n)), (key, bodies, k)


def test_the_paper_variant_is_the_paper_arm():
    v = Variant.paper()
    assert v.is_paper and v.structure == "rpr" and v.bodies == ("tube", "bar-centred", "point")
    paper = lelib.load_model("paper-3dof")
    a, b = lelib.coefficients(v.model), lelib.coefficients(paper)
    assert a.keys() == b.keys()
    assert all(sp.simplify(a[k] - b[k]) == 0 for k in a)
    from lelib.teach import exercises
    for name in ("m311", "k312", "QG3", "s331"):
        assert sp.simplify(v.reference(name) - exercises.reference(name)) == 0


# ---------------------------------------------------------------------------------------
# transforms, derivatives, pseudo-inertias: against hand-written matrices and sympy.diff
# ---------------------------------------------------------------------------------------
def _Rz(t):
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def _Rmy(t):   # about -y: x → x cos t + z sin t (q > 0 lifts x)
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[c, 0, -s, 0], [0, 1, 0, 0], [s, 0, c, 0], [0, 0, 0, 1]])


def _T(x=0, y=0, z=0):
    return sp.Matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def _hand_links(key, p, q):
    if key == "rpr":
        return [_Rz(q[0]), _T(z=p["l1"]) * _T(x=q[1]), _T(x=p["l2"]) * _Rmy(q[2])]
    if key == "rrp":
        return [_Rz(q[0]), _T(z=p["l1"]) * _Rmy(q[1]), _T(x=q[2])]
    if key == "rrr":
        return [_Rmy(q[0]), _T(x=p["l1"]) * _Rmy(q[1]), _T(x=p["l2"]) * _Rmy(q[2])]
    return [_Rz(q[0]), _T(x=p["l1"]) * _Rz(q[1]), _T(x=p["l2"]) * _T(z=-q[2]), _Rz(q[3])]


def _hand_H(body, structure, k, p):
    """H = ∫ r rᵀ dm from the body's mass distribution (second moments ∫x², … directly)."""
    m, c, I = _body(body, structure, k, p)
    # second moments about the centre from the principal moments: ∫x'² = (Iyy + Izz − Ixx)/2 …
    Ixx, Iyy, Izz = I
    sec = [sp.S(Iyy + Izz - Ixx) / 2, sp.S(Ixx + Izz - Iyy) / 2, sp.S(Ixx + Iyy - Izz) / 2]
    H = sp.zeros(4, 4)
    for a in range(3):
        for b in range(3):
            H[a, b] = m * c[a] * c[b] + (sec[a] if a == b else 0)
        H[a, 3] = H[3, a] = m * c[a]
    H[3, 3] = m
    return H


@pytest.mark.parametrize("key", list(V.STRUCTURES))
def test_transforms_derivatives_and_pseudo_inertias(key):
    v = draw(11, key)
    p = {n: R(f.numerator, f.denominator) for n, f in v.values}
    q = v.model.q
    links = _hand_links(key, p, q)
    A0 = sp.eye(4)
    for i, L in enumerate(links, start=1):
        assert sp.simplify(v.reference(f"A{i - 1}{i}") - L) == sp.zeros(4, 4)
        A0 = A0 * L
        assert sp.simplify(v.reference(f"A0{i}") - A0) == sp.zeros(4, 4)
        assert v.reference(f"H{i}") == _hand_H(v.bodies[i - 1], key, i, p)
        for j in range(1, i + 1):                     # D-insertion against sympy.diff
            assert sp.simplify(v.reference(f"dA0{i}_q{j}") - A0.diff(q[j - 1])) == sp.zeros(4, 4)
        # the special matrix D_i: ∂A_(i-1),i/∂q_i = A_(i-1),i D_i
        assert sp.simplify(L * v.reference(f"D{i}") - L.diff(q[i - 1])) == sp.zeros(4, 4)
    n = v.n
    assert sp.simplify(v.reference(f"d2A0{n}_q1q{n}") - A0.diff(q[0], q[n - 1])) == sp.zeros(4, 4)
    assert v.reference(f"d2A0{n}_q2") == v.reference(f"d2A0{n}_q2q2")


# ---------------------------------------------------------------------------------------
# draws
# ---------------------------------------------------------------------------------------
def test_values_are_nice_and_bodies_fit():
    for fam in ("any", "three-dof"):
        for d in (1, 2, 3):
            pools = VALUE_POOLS[d]
            for seed in range(60):
                v = draw(seed, fam, d)
                st = v.spec
                for name, f in v.values:
                    kind = parameter_kind(name)
                    assert str(f) in pools[kind], (v, name)
                    assert f.denominator in (1, 2, 4, 5, 8, 10, 20)
                    bound = st.bound(v.bodies, name)
                    if bound is not None:
                        assert f <= v.value_map[bound] / 2, (v, name)
                if d == 1:
                    assert all(f.denominator == 1 for n, f in v.values if n.startswith("m"))
                    assert v.bodies == tuple(s.options[0].key for s in st.links)


def test_same_seed_same_arm_and_seeds_differ():
    assert draw(5, "any") == draw(5, "any")
    assert draw(5, "any").to_json() == draw(5, "any").to_json()
    arms = {draw(s, "any").arm_id for s in range(200)}
    assert len(arms) == 200
    # every structure of the family is drawn
    assert {draw(s, "any").structure for s in range(200)} == set(V.STRUCTURES)


def test_golden_draws():
    """Pinned arms: a released assignment's variants depend on them, so they must never change
    (with another NumPy, on another machine)."""
    v = draw(0, "paper")
    assert v.bodies == ("cylinder", "bar-centred", "sphere")
    assert v.to_dict()["values"] == {"l1": "2/5", "l2": "4/5", "l3": "1/5", "m1": "2", "R1": "1/5",
                                     "m2": "3", "a2": "1/20", "m3": "5/2", "r3": "1/20"}
    assert draw(123456789, "any").label() == \
        "RPR [cylinder/bar-end/point] l1=1, l2=3/5, l3=4/5, m1=4, R1=1/8, m2=4, a2=1/5, m3=5/2"


@pytest.mark.parametrize("seed", [0, 1, 2 ** 100 + 7])
def test_draws_follow_the_documented_rule(seed):
    """The documented rule, re-implemented on PCG64's raw 64-bit outputs: an index below n is
    ``x % n`` for the first raw ``x`` under the largest multiple of n; the structure first,
    then each link's body, then the values in parameter order (a radius or section from the
    pool's values at most half its length)."""
    import numpy as np
    bits = np.random.PCG64(seed)

    def index(n):
        limit = 2 ** 64 - 2 ** 64 % n
        while True:
            x = int(bits.random_raw())
            if x < limit:
                return x % n

    fam = V.FAMILIES["any"]
    key = fam.structures[index(len(fam.structures))]
    st = V.structure(key)
    bodies = tuple(spec.options[index(len(spec.options))].key for spec in st.links)
    values = {}
    for name in st.parameters(bodies):
        pool = [Fraction(x) for x in VALUE_POOLS[2][parameter_kind(name)]]
        bound = st.bound(bodies, name)
        if bound is not None:
            pool = [x for x in pool if x <= values[bound] / 2]
        values[name] = pool[index(len(pool))]
    v = draw(seed, "any")
    assert (v.structure, v.bodies, v.value_map) == (key, bodies, values)


def test_round_trip_through_json():
    for seed in range(10):
        v = draw(seed, "any", 3)
        w = Variant.from_dict(json.loads(v.to_json()))
        assert w == v and w.arm_id == v.arm_id and w.seed == seed


# ---------------------------------------------------------------------------------------
# the seed of a student
# ---------------------------------------------------------------------------------------
SECRET = "a course secret of enough length"


def test_student_seed_is_the_hmac_of_the_documented_encoding():
    def enc(*fields):
        out = b"lelib-variant-v1"
        for f in fields:
            b = f.encode("utf-8")
            out += len(b).to_bytes(4, "big") + b
        return out
    msg = enc("ME-451", "ps3-coefficients", "alice")
    want = int.from_bytes(hmac.new(SECRET.encode(), msg, hashlib.sha256).digest()[:16], "big")
    assert student_seed("ME-451", "ps3-coefficients", "alice", SECRET) == want
    # fields cannot run into each other: ("ab", "c") and ("a", "bc") differ
    assert student_seed("ab", "c", "x", SECRET) != student_seed("a", "bc", "x", SECRET)
    # NFC and surrounding blanks do not matter; case does
    assert student_seed("ME-451", "ps3", "Ren\u00e9", SECRET) == \
        student_seed("ME-451", "ps3", " Rene\u0301 ", SECRET)
    assert student_seed("ME-451", "ps3", "alice", SECRET) != student_seed("ME-451", "ps3", "Alice", SECRET)
    # the secret matters
    assert student_seed("ME-451", "ps3", "alice", SECRET) != \
        student_seed("ME-451", "ps3", "alice", SECRET + "!")


STUDENTS = ["alice", "bob", "carol", "dave", "erin", "frank", "Ģirts", "李雷"]


def _table():
    return [student_variant("ME-451", "ps3-coefficients", s, SECRET).to_json() for s in STUDENTS]


def test_student_variants_are_reproducible_across_processes():
    here = _table()
    code = ("import json, sys\n"
            "sys.path.insert(0, %r)\n"
            "from test_variants import _table\n"
            "print(json.dumps(_table()))\n") % os.path.dirname(__file__)
    for hashseed in ("0", "1", "4242"):
        env = dict(os.environ, PYTHONHASHSEED=hashseed)
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                           timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        assert json.loads(r.stdout.strip().splitlines()[-1]) == here


def test_no_two_students_share_a_problem():
    arms = [student_variant("ME-451", "ps3-coefficients", f"s{i:04d}", SECRET).arm_id
            for i in range(300)]
    assert len(set(arms)) == 300
    assert V.FAMILIES["ps3-coefficients"].size() > 10 ** 8


def test_variants_switched_off_give_everyone_the_paper_arm():
    plan = V.CourseVariants("ME-451", SECRET, {"ps3-coefficients": False, "ps1-transforms": True})
    assert not plan.enabled("ps3-coefficients") and plan.enabled("ps1-transforms")
    assert not plan.enabled("ps5-extrema")                   # not listed: off
    for s in STUDENTS:
        assert plan.variant("ps3-coefficients", s) == Variant.paper()
        assert plan.variant("ps5-extrema", s) == Variant.paper()
    on = [plan.variant("ps1-transforms", s) for s in STUDENTS]
    assert len({v.arm_id for v in on}) == len(STUDENTS)
    assert all(v.structure in ("rpr", "rrp", "rrr") for v in on)
    assert on[0] == student_variant("ME-451", "ps1-transforms", STUDENTS[0], SECRET)
    # the same student has another arm in another assignment
    assert plan.variant("ps1-transforms", "alice") != \
        V.CourseVariants("ME-451", SECRET, {"ps2-pseudo-inertia": True}).variant("ps2-pseudo-inertia", "alice")


@pytest.mark.parametrize("call, match", [
    (lambda: student_seed("ME-451", "ps3", "", SECRET), "student: must not be empty"),
    (lambda: student_seed("ME-451", "ps3", 17, SECRET), "student: expected a string"),
    (lambda: student_seed("", "ps3", "alice", SECRET), "course: must not be empty"),
    (lambda: student_seed("ME-451", "ps3", "alice", "short"), "secret: the course secret must be"),
    (lambda: student_seed("ME-451", "ps3", "alice", None), "secret: expected a string or bytes"),
    (lambda: student_variant("ME-451", "ps9", "alice", SECRET), "assignment 'ps9' has no variant family"),
    (lambda: draw(1, "hexapod"), "family: 'hexapod' is not a family"),
    (lambda: draw(1, "paper", 4), "difficulty: expected one of"),
    (lambda: draw(-1, "paper"), "seed: expected a non-negative integer"),
    (lambda: Variant("rpr", ("tube", "bar-centred")), "bodies: the rpr arm needs 3"),
    (lambda: Variant("rpr", ("tube", "box", "point")), "'box' is not a body of the slide"),
    (lambda: Variant("rpr", V.PAPER_BODIES, {"l1": "1/2"}), "values: the rpr arm .* missing"),
    (lambda: Variant("rpr", V.PAPER_BODIES, dict(draw(0, "paper", 1).values, l1="-1")),
     "values: l1 must be positive"),
    (lambda: Variant.from_dict({"schema": 1, "structure": "rpr"}), "the field 'bodies' is missing"),
    (lambda: draw(0, "paper").reference("m511"), "item 'm511': not an item of this arm"),
    (lambda: draw(0, "paper").reference("A13"), "use A<i-1><i>"),
    (lambda: V.CourseVariants("ME-451", SECRET, {"ps1": "nonsense"}), "family: 'nonsense'"),
])
def test_bad_input_is_named(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call()


# ---------------------------------------------------------------------------------------
# the check, the text, the figure
# ---------------------------------------------------------------------------------------
def test_check_against_the_students_own_arm():
    mine = student_variant("ME-451", "ps3-coefficients", "alice", SECRET)
    other = next(v for s in STUDENTS[1:] for v in [student_variant("ME-451", "ps3-coefficients", s, SECRET)]
                 if sp.simplify(v.reference("m111") - mine.reference("m111")) != 0)
    for name in mine.items(3)[:4]:
        assert mine.check(name, mine.reference(name)).ok
    res = mine.check("m111", other.reference("m111"))
    assert not res.ok and "m111 is not right" in res.message
    # written in the parameters' symbols: refused, with what is right or wrong about it
    sym = Variant("rpr", mine.bodies) if mine.structure == "rpr" else Variant(mine.structure, mine.bodies)
    res = mine.check("m111", sym.reference("m111"))
    assert not res.ok and res.details["kind"] == "parameters"
    assert "with them put in, it is right" in res.message
    res = mine.check("m111", 2 * sym.reference("m111"))
    assert not res.ok and "still not right: it is off by a constant factor" in res.message
    # the reference never shows unless asked
    assert str(mine.reference("m111")) not in mine.check("m111", sp.Integer(0)).message


def test_the_paper_answer_on_a_variant_with_other_bodies_gets_the_diagnosis():
    v = Variant("rpr", ("cylinder", "bar-centred", "point"), dict(draw(0, "paper", 1).values))
    m1, R1 = sp.symbols("m1 R1", positive=True)
    res = v.check("m111", m1 * R1 ** 2)          # the paper's tube, not this arm's cylinder
    assert not res.ok and "still not right: it is off by a constant factor" in res.message


def test_problem_text_says_what_is_asked_in_which_symbols():
    v = draw(3, "scara", 3)
    t = v.text()
    assert "SCARA-like" in t and v.arm_id in t
    for name, f in v.values:
        num = str(f.numerator) if f.denominator == 1 else rf"\tfrac{{{f.numerator}}}{{{f.denominator}}}"
        assert f"{name[0]}_{{{name[1:]}}} = {num}$" in t
    assert "q1, q2, q3, q4 and g only" in t
    for name in v.items():
        assert f"`{name}`" in t
    assert "A_{2,3} = T_x(l_2)\\,T_{-z}(q_{3})" in t
    paper = Variant.paper().text()
    assert "parameters l1, l2, l3, m1, R1, m2, a2, m3" in paper and "Your values" not in paper


@pytest.mark.parametrize("key", list(V.STRUCTURES))
def test_figure_draws_the_arm_with_its_dimensions(key):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    v = draw(2, key)
    fig = v.figure()
    try:
        texts = [t.get_text() for ax in fig.axes for t in ax.texts]
        for name in v.spec.lengths:
            assert any(t.startswith(f"{name} = {v.value_map[name]} m") for t in texts), (name, texts)
        side = "\n".join(texts)
        assert v.arm_id in side and all(f"{n} = {f}" in side for n, f in v.values)
        # the dimension lines measure what they say: |p1 − p0| is the value
        from lelib.teach.variants.figure import dimension_lines
        import numpy as np
        for name, p0, p1 in dimension_lines(v, v.spec.pose(v.value_map)):
            assert abs(np.linalg.norm(p1 - p0) - float(v.value_map[name])) < 1e-12, name
    finally:
        plt.close(fig)


def test_docstring_examples():
    import doctest
    import lelib.teach.variants as mod
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert res.attempted > 0 and res.failed == 0


# ---------------------------------------------------------------------------------------
# the released table: each kernel finds its own arm without the secret
# ---------------------------------------------------------------------------------------
def test_the_released_table_gives_each_student_their_arm(tmp_path):
    plan = V.CourseVariants("ME-451", SECRET, {"ps3-coefficients": True})
    table = V.build_table(plan, "ps3-coefficients", STUDENTS)
    path = table.write(tmp_path)
    assert path.name == "lelib-variants.json"
    text = path.read_text()
    # no student id, no seed, no secret in the file; one arm per student
    for s in STUDENTS:
        assert s not in text
    assert SECRET not in text and '"seed"' not in text
    assert len(json.loads(text)["arms"]) == len(STUDENTS)
    for s in STUDENTS:
        mine = V.my_variant("ps3-coefficients", table=path, student=s)
        want = plan.variant("ps3-coefficients", s)
        assert (mine.structure, mine.bodies, mine.values) == (want.structure, want.bodies, want.values)
        assert mine.arm_id == want.arm_id
    # a student enrolled after the release is told so, not given a wrong arm
    with pytest.raises(V.VariantNotFound, match="no arm for student 'zoe'.*re-release"):
        V.my_variant("ps3-coefficients", table=path, student="zoe")
    with pytest.raises(ValueError, match="is the table of 'ps3-coefficients', not 'ps1-transforms'"):
        V.my_variant("ps1-transforms", table=path, student="alice")


def test_both_editions_are_one_assignment(tmp_path):
    """The Russian edition (``<a>-ru``) of an assignment gives every student the arm of the
    English one — the same seed, the same release table — and the plan names the assignment once."""
    a, ru = "ps3-coefficients", "ps3-coefficients-ru"
    plan = V.CourseVariants("ME-451", SECRET, {a: True}, self_study=[a])
    for s in STUDENTS:
        assert plan.variant(ru, s) == plan.variant(a, s)
        assert plan.variant(ru, s).seed == student_seed("ME-451", a, s, SECRET)
    assert plan.variant(ru, "alice") != plan.variant(ru, "bob")
    assert plan.enabled(ru) and plan.family_of(ru) == a and not plan.assessed(ru)
    assert V.CourseVariants("ME-451", SECRET, {ru: True}).variant(a, "alice") == plan.variant(a, "alice")
    with pytest.raises(ValueError, match="'ps3-coefficients' and its edition 'ps3-coefficients-ru' are one"):
        V.CourseVariants("ME-451", SECRET, {a: True, ru: False})
    # the Russian release's table: the notebook of either edition calls my_arm('ps3-coefficients')
    en_table, ru_table = tmp_path / "en", tmp_path / "ru"
    en_path = V.build_table(plan, a, STUDENTS).write(en_table.mkdir() or en_table)
    ru_path = V.build_table(plan, ru, STUDENTS).write(ru_table.mkdir() or ru_table)
    assert json.loads(ru_path.read_text()) == json.loads(en_path.read_text())
    for s in STUDENTS:
        for name in (a, ru):
            assert V.my_variant(name, table=ru_path, student=s).arm_id == plan.variant(a, s).arm_id
    assert V.released.table_key("ME-451", ru, "alice") == V.released.table_key("ME-451", a, "alice")
    from lelib.i18n import without_edition
    assert [without_edition(x) for x in (ru, a, "ru", "ps1-transforms-ru", "x-en")] == \
        [a, a, "ru", "ps1-transforms", "x-en"]


def test_a_table_with_variants_off_gives_the_paper_arm(tmp_path):
    plan = V.CourseVariants("ME-451", SECRET, {"ps3-coefficients": False})
    path = V.build_table(plan, "ps3-coefficients", STUDENTS).write(tmp_path)
    assert json.loads(path.read_text())["arms"] == {}
    assert V.my_variant("ps3-coefficients", table=path, student="anyone") == Variant.paper()


def test_the_kernel_finds_its_table_and_its_student(tmp_path, monkeypatch):
    plan = V.CourseVariants("ME-451", SECRET, {"ps3-coefficients": True})
    V.build_table(plan, "ps3-coefficients", STUDENTS).write(tmp_path)
    nb_dir = tmp_path / "sub"
    nb_dir.mkdir()
    monkeypatch.chdir(nb_dir)
    assert V.released.find_table() == tmp_path / "lelib-variants.json"
    for var in ("LELIB_STUDENT", "JUPYTERHUB_USER"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("JUPYTERHUB_USER", "carol")
    assert V.student_id() == "carol"
    assert V.my_variant("ps3-coefficients").arm_id == plan.variant("ps3-coefficients", "carol").arm_id
    monkeypatch.setenv("LELIB_STUDENT", "dave")               # the grader's (or an explicit) id wins
    assert V.student_id() == "dave"
    # in a submission's directory (the grader's kernels), the directory names the student
    assert V.student_id({}, cwd=tmp_path / "submitted" / "erin" / "ps3-coefficients") == "erin"
    assert V.student_id({"JUPYTERHUB_USER": "x"}, cwd=tmp_path / "autograded" / "bob" / "ps3") == "bob"
    import getpass
    assert V.student_id({}, cwd=tmp_path) == (getpass.getuser() if getpass.getuser() != "jovyan" else None)


def test_a_missing_or_broken_table_is_named(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(V.VariantNotFound, match="lelib-variants.json is not next to this notebook"):
        V.my_variant("ps3-coefficients")
    bad = tmp_path / "lelib-variants.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not a readable variants table"):
        V.my_variant("ps3-coefficients", table=bad, student="alice")
    bad.write_text(json.dumps({"schema": 1, "course": "x"}))
    with pytest.raises(ValueError, match="the field 'assignment' is missing"):
        V.my_variant("ps3-coefficients", table=bad, student="alice")
