"""Every exercise's reference against a value lelib did not compute.

The course and the assignments check students against lelib's references
(lelib.teach.exercises); here each of them is checked against an independent value — the
paper's printed coefficients and eq. (23) (tests/paper_printed.py), transforms and bodies
written out by hand from the arm's geometry (section 4), derivatives by ``sympy.diff``,
and the extremum results derived by hand from the printed m11 and s31 — through the
exercise's own check, the way a student's answer is checked.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import lelib
from lelib.teach import exercises

import paper_printed as pp

S = pp.SYMBOLS
q1, q2, q3, m1, m2, m3, R1, l1, l2, l3, a2, g = (S[n] for n in pp.NAMES.split())
c1, s1, c3, s3 = sp.cos(q1), sp.sin(q1), sp.cos(q3), sp.sin(q3)
P = lelib.paper.PARAMETERS

# the arm of section 4 written out by hand: column about z (q1); the arm slides along x at
# height l1 (q2); the wrist l2 further turns about −y (q3 > 0 lifts the load)
A01 = sp.Matrix([[c1, -s1, 0, 0], [s1, c1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
A12 = sp.Matrix([[1, 0, 0, q2], [0, 1, 0, 0], [0, 0, 1, l1], [0, 0, 0, 1]])
A23 = sp.Matrix([[c3, 0, -s3, l2], [0, 1, 0, 0], [s3, 0, c3, 0], [0, 0, 0, 1]])
A03 = A01 * A12 * A23
D1 = sp.Matrix([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
D2 = sp.Matrix([[0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
D3 = sp.Matrix([[0, 0, -1, 0], [0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0]])

# bodies: H = ∫ r rᵀ dm, r = (x, y, z, 1), by the textbook integrals
m, a, b, c = sp.symbols("m a b c", positive=True)
H = {
    "H_tube": sp.Matrix([[m1 * R1 ** 2 / 2, 0, 0, 0], [0, m1 * R1 ** 2 / 2, 0, 0],
                         [0, 0, m1 * l1 ** 2 / 3, m1 * l1 / 2], [0, 0, m1 * l1 / 2, m1]]),
    "H_bar": sp.diag(m2 * (2 * l2) ** 2 / 12, m2 * a2 ** 2 / 12, m2 * a2 ** 2 / 12, m2),
    "H_point": m3 * sp.Matrix([l3, 0, 0, 1]) * sp.Matrix([[l3, 0, 0, 1]]),
    "Izz_tube": m1 * R1 ** 2,
    "H_box": sp.Matrix([[m * a ** 2 / 3, m * a * b / 4, m * a * c / 4, m * a / 2],
                        [m * a * b / 4, m * b ** 2 / 3, m * b * c / 4, m * b / 2],
                        [m * a * c / 4, m * b * c / 4, m * c ** 2 / 3, m * c / 2],
                        [m * a / 2, m * b / 2, m * c / 2, m]]),
}

KINEMATICS = {
    "A01": A01, "A12": A12, "A23": A23, "A03": A03, "D1": D1, "D2": D2, "D3": D3,
    "dA03_q1": A03.diff(q1), "dA03_q2": A03.diff(q2), "d2A03_q1q3": A03.diff(q1, q3),
    "d2A03_q3q3": A03.diff(q3, 2), "dA02_q3": (A01 * A12).diff(q3),
}

# the extremum analysis of the printed m11 (section 3, by hand)
m11 = pp.TOTALS["m11"]
GRAD_M11 = sp.Matrix([m11.diff(q2), m11.diff(q3)])
HESS_M11 = sp.hessian(m11, (q2, q3))
Q2_STAR = -m3 * (l2 - l3) / (m2 + m3)        # ∂m11/∂q2 = 2 m2 q2 + 2 m3 (l2 + q2 − l3) = 0 at q3 = π


def _num(e):
    return e.subs({S[k]: v for k, v in P.items()})


def _kind(hess):
    ev = np.linalg.eigvalsh(np.array(hess, float))
    return "minimum" if ev.min() > 0 else "maximum" if ev.max() < 0 else "saddle"


def _motion_values():
    """Eq. (23) along the paper's acceleration phase (the trajectory is lelib's input here)."""
    tr = exercises.paper_motion()
    D, abl = pp.eq23(tr.q, tr.qd, tr.qdd, P)
    c = pp.values(tr.q, P)
    w1 = tr.qd[:, 0]
    a1, a2_, a3 = tr.qdd.T
    terms = {  # (7) per drive: QM, QS, QK, QG (no external loads)
        1: dict(QM=c["m11"] * a1, QS=0 * a1, QK=abl["D1**"], QG=0 * a1),
        3: dict(QM=c["m32"] * a2_ + c["m33"] * a3, QS=c["s31"] * w1 ** 2, QK=0 * a1, QG=c["QG3"]),
    }
    peak = {d: {k: np.abs(v).max() for k, v in t.items()} for d, t in terms.items()}
    err = lambda i, key: np.abs(D[:, i] - abl[key]).max() / np.abs(D[:, i]).max()
    names = dict(zip(("QM", "QS", "QK", "QG"), exercises.EFFECT_CHOICES))
    return {
        "QD": D, "QD_peak": np.abs(D).max(axis=0),
        "D1_k0_error": err(0, "D1*"), "D2_s0_error": err(1, "D2*"), "D3_m0_error": err(2, "D3**"),
        "share_m_D1": peak[1]["QM"] / sum(peak[1].values()),
        "dominant_D3": names[max(peak[3], key=peak[3].get)],
    }


def _extremum_values():
    q2s = float(_num(Q2_STAR))
    at = {q2: q2s, q3: sp.pi}
    grad = sp.lambdify((q2, q3), _num(GRAD_M11), "numpy")
    hess = sp.lambdify((q2, q3), _num(HESS_M11), "numpy")
    x0 = np.array(lelib.paper.NEWTON_START)
    step = x0 - np.linalg.solve(np.array(hess(*x0), float), np.array(grad(*x0), float).ravel())
    s31 = pp.TOTALS["s31"]
    H31 = _num(sp.hessian(s31, (q2, q3))).subs({q2: P["l3"] - P["l2"], q3: sp.pi})
    return {"grad_m11": GRAD_M11, "hess_m11": HESS_M11, "q2_star": Q2_STAR,
            "kind_m11": _kind(_num(HESS_M11).subs(at)), "newton_step": step, "kind_s31": _kind(H31)}


def _course_values():
    """The course notebooks' own exercises (lelib.teach.course), each worked out by hand."""
    from lelib.analysis.trajectory import paper_trajectory
    r = {}
    # 00: the point mass's horizontal distance from the vertical axis (section 4's geometry)
    r["ex0.1"] = l2 + q2 + l3 * c3
    # 01: the planar 2R arm, standard DH  A_(i-1),i = R_z(q_i) T_x(l_i), written out
    p1, p2 = sp.symbols("q1 q2", real=True)
    L1, L2, M1, M2, G = sp.symbols("l1 l2 m1 m2 g", positive=True)

    def rz_tx(q, length):
        c, s_ = sp.cos(q), sp.sin(q)
        return sp.Matrix([[c, -s_, 0, length * c], [s_, c, 0, length * s_], [0, 0, 1, 0], [0, 0, 0, 1]])
    r["ex1.1"] = rz_tx(p1, L1)
    r["ex1.2"] = sp.Matrix([[sp.cos(p1 + p2), -sp.sin(p1 + p2), 0, L1 * sp.cos(p1) + L2 * sp.cos(p1 + p2)],
                            [sp.sin(p1 + p2), sp.cos(p1 + p2), 0, L1 * sp.sin(p1) + L2 * sp.sin(p1 + p2)],
                            [0, 0, 1, 0], [0, 0, 0, 1]])
    r["ex1.3"] = L1 * sp.sin(p1) + L2 * sp.sin(p1 + p2)
    # 03: reading (B) of the bar — length l2, its centre l2/2 beyond q2 (parallel-axis theorem)
    r["ex3.4"] = m2 * (l2 ** 2 / 12 + a2 ** 2 / 12 + (q2 + l2 / 2) ** 2)
    # 04: point masses at the ends of the 2R arm, m_ij = Σ m ∂p/∂q_i · ∂p/∂q_j …
    pa = sp.Matrix([L1 * sp.cos(p1), L1 * sp.sin(p1)])
    pb = pa + sp.Matrix([L2 * sp.cos(p1 + p2), L2 * sp.sin(p1 + p2)])
    dot = lambda u, v: (u.T * v)[0]
    r["ex4.1"] = sp.expand(M1 * dot(pa.diff(p1), pa.diff(p1)) + M2 * dot(pb.diff(p1), pb.diff(p1)))
    r["ex4.2"] = M2 * dot(pb.diff(p1), pb.diff(p2))
    r["ex4.3"] = M2 * dot(pb.diff(p1), pb.diff(p2, 2))
    r["ex4.4"] = M2 * dot(pb.diff(p1), pb.diff(p1, p2))
    r["ex4.5"] = -(G * (M1 * pa[1] + M2 * pb[1])).diff(p1)
    # 06: the paper's line — peak speed 2/T·|p1 − p0|; eq. (23) with the printed coefficients
    # (the trajectory is lelib's input)
    length = float(np.linalg.norm(np.subtract(lelib.paper.LINE_END, lelib.paper.LINE_START)))
    r["ex6.1"] = 2 / lelib.paper.DURATION * length
    acc = exercises.paper_motion()
    D, _ = pp.eq23(acc.q, acc.qd, acc.qdd, P)
    r["ex6.2"] = D[0, 2]
    r["ex6.3"] = np.abs(D[:, 1]).max()
    # 07: the same path in T/2 — rates ×2, accelerations ×4, Q_K = 2K q̇_l q̇_t ×4
    r["ex7.1"] = 4.0
    # 08: ∂m311/∂q3 of the printed m311; q2* = −m3 (l2 − l3)/(m2 + m3) for the given numbers;
    # s31's Hessian at q2 = −l2 − l3, q3 = 0
    r["ex8.1"] = pp.PRINTED["m311"].diff(q3)
    r["ex8.2"] = -2.0 * (0.3 - 0.25) / (4.0 + 2.0)
    H31 = _num(sp.hessian(pp.TOTALS["s31"], (q2, q3))).subs({q2: -P["l2"] - P["l3"], q3: 0})
    r["ex8.3"] = _kind(H31)
    # 09: drive 2 has no gravity: its peak scales as 1/T², half at T0·√2; the quasi-static
    # limit of drive 3 is the largest |Q_G3| = m3 g l3 |cos q3| along the path
    r["ex9.1"] = lelib.paper.DURATION * np.sqrt(2)
    full = paper_trajectory(lelib.load_model("paper-3dof").numeric())
    r["ex9.2"] = np.abs(pp.values(full.q, P)["QG3"]).max()
    # 10: the zero patterns and symmetry keep m_kij with i ≤ j ≤ k; T = ½ q̇ᵀ M q̇ by Pinocchio
    r["ex10.1"] = sum(k * (k + 1) // 2 for k in range(1, 7))
    pin = pytest.importorskip("pinocchio")
    from lelib.peers import to_pinocchio
    pm = to_pinocchio(lelib.load_model("puma560"))
    q0 = np.array([0.3, -0.6, 0.5, 0.0, 0.6, 0.0])
    qd0 = np.array([1.0, -0.5, 0.8, 0.0, 0.3, -1.0])
    r["ex10.2"] = float(pin.computeKineticEnergy(pm, pm.createData(), q0, qd0))
    return r


@pytest.fixture(scope="module")
def independent():
    out = {**KINEMATICS, **H, **pp.PRINTED, **pp.TOTALS}
    out.update(_motion_values())
    out.update(_extremum_values())
    out.update(_course_values())
    return out


def _ur5_values():
    """The UR5 exercises (course notebook 11) from Pinocchio reading the URDF itself: the
    per-link inertia J_kᵀ I_k J_k, the split (7) from CRBA, the Coriolis matrix and the
    generalized gravity along the same joint motion (lelib's input here), and m11 = CRBA's
    M[0, 0] maximised over the box by scipy."""
    pytest.importorskip("pinocchio")
    from scipy.optimize import minimize
    import pinocchio_links as pl
    ur5 = lelib.ur5
    pm = pl.pin_model(lelib.models.URDF_MODELS["ur5"])
    Q = np.random.default_rng(7).uniform(-np.pi, np.pi, (8, 6))
    Mk = np.abs(np.array([pl.link_inertias(pm, q) for q in Q])).max(axis=0)
    pattern = (Mk[4] > 1e-9 * Mk.max()).astype(float)
    tr = exercises.ur5_motion()
    ef = pl.effects(pm, tr.q, tr.qd, tr.qdd)
    peaks = lambda i: {c: np.abs(ef[c][:, i]).max() for c in ("QM", "QS", "QK", "QG")}
    p2, p1 = peaks(1), peaks(0)
    names = dict(zip(("QM", "QS", "QK", "QG"), exercises.EFFECT_CHOICES))
    fixed = np.zeros(6)
    for k, v in ur5.SURFACE_FIXED.items():
        fixed[int(k[1:]) - 1] = v

    def minus_m11(x):
        q = fixed.copy()
        q[1:3] = x
        return -pl.M(pm, q)[0, 0]

    box = [ur5.SURFACE_BOX["q2"], ur5.SURFACE_BOX["q3"]]
    grid = [(a, b) for a in np.linspace(*box[0], 13) for b in np.linspace(*box[1], 21)]
    start = min(grid, key=minus_m11)
    best = minimize(minus_m11, start, bounds=box, method="L-BFGS-B", options=dict(ftol=1e-15, gtol=1e-12))
    return {"ur5_m5_pattern": pattern, "ur5_share_g_D2": p2["QG"] / sum(p2.values()),
            "ur5_dominant_D1": names[max(p1, key=p1.get)], "ur5_m11_max": -best.fun}


@pytest.fixture(scope="module")
def independent_ur5():
    return _ur5_values()


def _all_names():
    return sorted(set(exercises.names()) | set(pp.PRINTED) | set(pp.TOTALS))


def test_every_exercise_has_an_independent_value(independent, independent_ur5):
    missing = [n for n in exercises.names() if n not in independent and n not in independent_ur5]
    assert not missing, f"no independent reference for {missing}: add one here"


@pytest.mark.parametrize("name", _all_names())
def test_the_reference_is_the_independent_value(name, request):
    independent = request.getfixturevalue("independent_ur5" if name.startswith("ur5_") else "independent")
    ex = exercises.get(name)
    r = ex.check(independent[name])
    assert r.ok, f"{name}: {r.message}"
    # and it is not the exercise accepting anything: a perturbed value is refused
    v = independent[name]
    if isinstance(v, str):
        wrong = next(c for c in ex.choices if c != v)
    elif isinstance(v, sp.MatrixBase):
        wrong = v + sp.ones(*v.shape)
    elif isinstance(v, sp.Expr):
        wrong = v + 1
    elif set(np.unique(v)) <= {0.0, 1.0}:            # a zero pattern: one entry flipped
        wrong = np.array(v, float)
        wrong.flat[0] = 1 - wrong.flat[0]
    else:
        wrong = np.asarray(v, float) * 1.01 + 0.01
    assert not ex.check(wrong).ok, name


def test_the_printed_zero_patterns_hold_in_the_exercises():
    """A per-link coefficient the paper does not print (eqs. (19)–(21)) is an exercise whose
    answer is 0."""
    for name in ("m112", "m212", "s211", "s322", "k111", "k212", "k313"):
        assert exercises.get(name).check(sp.Integer(0)).ok, name
