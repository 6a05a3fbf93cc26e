"""The paper's printed results (section 4), typed once, for every test that needs them.

Krakhmalev (2012) prints, for the R–P–R arm of section 4, every non-zero per-link coefficient
(eqs. (19)–(21) and the list after them), the gravity force Q_G and the equations of motion (23).
They are written here by hand from the paper, in its symbols — nothing here is computed by lelib —
so that the tests compare lelib with the paper, not lelib with itself.

``SYMBOLS``: the paper's symbols (joint coordinates real, parameters positive);
``PRINTED``: per-link coefficients and ``QG3``; ``TOTALS``: the sums eq. (23) uses;
:func:`values`: both as numbers at configurations (N, 3); :func:`eq23`: the drive forces of
eq. (23) term by term, and the paper's six ablations (Figs. 9–11).
"""
from __future__ import annotations

import numpy as np
import sympy as sp

NAMES = "q1 q2 q3 m1 m2 m3 R1 l1 l2 l3 a2 g"
SYMBOLS = {n: sp.Symbol(n, real=True) if n[0] == "q" else sp.Symbol(n, positive=True)
           for n in NAMES.split()}
q1, q2, q3, m1, m2, m3, R1, l1, l2, l3, a2, g = (SYMBOLS[n] for n in NAMES.split())
_rho = l2 + q2 + l3 * sp.cos(q3)

#: every non-zero per-link coefficient as printed (m332 = m323 by symmetry) and Q_G3
PRINTED = {
    "m111": m1 * R1 ** 2,
    "m211": m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q2 ** 2),
    "m311": m3 * _rho ** 2,
    "m222": m2,
    "m322": m3,
    "m323": -m3 * l3 * sp.sin(q3),
    "m332": -m3 * l3 * sp.sin(q3),
    "m333": m3 * l3 ** 2,
    "s221": -m2 * q2,
    "s321": -m3 * _rho,
    "s323": -m3 * l3 * sp.cos(q3),
    "s331": m3 * l3 * _rho * sp.sin(q3),
    "k211": m2 * q2,
    "k311": m3 * _rho,
    "k312": -m3 * l3 * _rho * sp.sin(q3),
    "QG3": -m3 * g * l3 * sp.cos(q3),
}

#: the totals of eq. (23): m11 = m111 + m211 + m311, s21 = s221 + s321, k11 = k211 + k311 …
TOTALS = {
    "m11": PRINTED["m111"] + PRINTED["m211"] + PRINTED["m311"],
    "m22": PRINTED["m222"] + PRINTED["m322"],
    "m23": PRINTED["m323"], "m32": PRINTED["m332"], "m33": PRINTED["m333"],
    "s21": PRINTED["s221"] + PRINTED["s321"], "s23": PRINTED["s323"], "s31": PRINTED["s331"],
    "k11": PRINTED["k211"] + PRINTED["k311"], "k12": PRINTED["k312"],
}

#: Q_G as printed: (0, 0, −m3 g l3 cos q3)
QG = (sp.Integer(0), sp.Integer(0), PRINTED["QG3"])


def values(q, params):
    """Every printed coefficient and total as numbers at configurations ``q`` (N, 3) for the
    parameter values ``params`` (a name → number dict): ``{name: (N,)}``."""
    q = np.atleast_2d(np.asarray(q, float))
    sub = {SYMBOLS[k]: v for k, v in params.items() if k in SYMBOLS}
    out = {}
    for name, e in {**PRINTED, **TOTALS}.items():
        f = sp.lambdify((q1, q2, q3), e.subs(sub), "numpy")
        out[name] = np.broadcast_to(np.asarray(f(q[:, 0], q[:, 1], q[:, 2]), float), q.shape[:1]).copy()
    return out


def eq23(q, qd, qdd, params):
    """Eq. (23) term by term: ``(D, ablations)`` — the drive forces (N, 3) and the paper's
    ablated drive forces ``{'D1*': (N,), …}`` (Figs. 9–11: D1*(k = 0), D1**(m = 0),
    D2*(s = 0), D2**(m = 0), D3*(s = 0), D3**(m = 0))."""
    c = values(q, params)
    w1, w2, w3 = np.atleast_2d(qd).T
    a1, a2_, a3 = np.atleast_2d(qdd).T
    inert1, cor1 = c["m11"] * a1, 2 * (c["k11"] * w1 * w2 + c["k12"] * w1 * w3)
    inert2, cen2 = c["m22"] * a2_ + c["m23"] * a3, c["s21"] * w1 ** 2 + c["s23"] * w3 ** 2
    inert3, cen3 = c["m32"] * a2_ + c["m33"] * a3, c["s31"] * w1 ** 2
    D = np.stack([inert1 + cor1, inert2 + cen2, inert3 + cen3 - c["QG3"]], -1)
    ablations = {"D1*": inert1, "D1**": cor1, "D2*": inert2, "D2**": cen2,
                 "D3*": inert3 - c["QG3"], "D3**": cen3 - c["QG3"]}
    return D, ablations
