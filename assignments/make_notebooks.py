"""Write the assignment sources ``source/<assignment>/<assignment>.ipynb`` (run from anywhere).

    python assignments/make_notebooks.py            # (re)write every source notebook
    python assignments/make_notebooks.py ps3-coefficients

The committed ``.ipynb`` files are nbgrader's source of truth; this script only keeps
their nbgrader metadata consistent (every cell carries full ``metadata.nbgrader``:
grade, grade_id, locked, solution, task, schema_version 3, points on graded cells) and
writes them without outputs.  Edit the content here, re-run, commit both.

Conventions (they matter to the grader, :mod:`lelib.nbgrader_plugins`):

* an answer cell ``answer_<name>`` (solution region ``### BEGIN SOLUTION`` …) assigns
  the variable ``<name>``;
* its test cell ``test_<name>`` (locked, points) holds, in a hidden region, the line
  ``submit_answer("<name>", <name>)`` that hands the answer to the grader — the verdict
  is computed outside the student's kernel by :func:`lelib.checker.check` — and,
  visible, the self-check ``assert_answer("<name>", <name>)``;
* the reference of every ``<name>`` is defined by lelib (:mod:`lelib.exercises`), never
  written in a notebook.
"""
from __future__ import annotations

import os
import sys

import nbformat

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "source")

KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}


# =======================================================================================
# cells
# =======================================================================================
def _meta(grade_id, *, grade=False, solution=False, locked=False, points=None):
    nbg = {"grade": grade, "grade_id": grade_id, "locked": locked, "schema_version": 3,
           "solution": solution, "task": False}
    if grade:
        nbg["points"] = points
    meta = {"nbgrader": nbg}
    if locked:
        meta.update(deletable=False, editable=False)
    return meta


class Notebook:
    """A source notebook under construction; ids are checked for uniqueness."""

    def __init__(self, name):
        self.name = name
        self.cells = []
        self.ids = set()
        self._n = 0

    def _id(self, grade_id):
        if grade_id is None:
            self._n += 1
            grade_id = f"{self.name}-text-{self._n:02d}"
        if grade_id in self.ids:
            raise ValueError(f"{self.name}: duplicate grade_id {grade_id}")
        self.ids.add(grade_id)
        self._last = grade_id
        return grade_id

    def _add(self, cell):
        cell.id = self._last              # stable cell ids: rebuilding changes nothing
        self.cells.append(cell)

    def md(self, text, grade_id=None):
        """Read-only instructions."""
        self._add(nbformat.v4.new_markdown_cell(
            text.strip(), metadata=_meta(self._id(grade_id), locked=True)))

    def setup(self, code, grade_id="setup"):
        """Locked code every student runs first (symbols, imports, data)."""
        self._add(nbformat.v4.new_code_cell(
            code.strip(), metadata=_meta(self._id(grade_id), locked=True)))

    def answer(self, name, solution):
        """Answer cell ``answer_<name>`` with its solution region, then its test cell."""
        src = "### BEGIN SOLUTION\n" + solution.strip() + "\n### END SOLUTION"
        self._add(nbformat.v4.new_code_cell(
            src, metadata=_meta(self._id(f"answer_{name}"), solution=True)))

    def test(self, names, points=1, grade_id=None):
        """Test cell: hidden hand-over to the grader, visible self-check."""
        names = [names] if isinstance(names, str) else list(names)
        gid = grade_id or f"test_{names[0]}"
        hidden = "\n".join(f'submit_answer("{n}", {n})' for n in names)
        visible = "\n".join(f'assert_answer("{n}", {n})' for n in names)
        src = f"### BEGIN HIDDEN TESTS\n{hidden}\n### END HIDDEN TESTS\n{visible}"
        self._add(nbformat.v4.new_code_cell(
            src, metadata=_meta(self._id(gid), grade=True, locked=True, points=points)))

    def item(self, name, solution, points=1, prompt=None):
        if prompt:
            self.md(prompt)
        self.answer(name, solution)
        self.test(name, points)

    def written(self, grade_id, prompt, solution, points):
        """A manually graded written answer (markdown)."""
        self.md(prompt)
        src = solution.strip()
        self._add(nbformat.v4.new_markdown_cell(
            src, metadata=_meta(self._id(grade_id), grade=True, solution=True, points=points)))

    def notebook(self):
        nb = nbformat.v4.new_notebook(cells=self.cells)
        nb.metadata["kernelspec"] = dict(KERNELSPEC)
        nb.metadata["language_info"] = {"name": "python"}
        return nb


SETUP_PAPER = '''
# Run this cell first (it is locked).
import warnings
warnings.filterwarnings("ignore")
import sympy as sp
from sympy import Matrix, Rational, cos, sin, eye, zeros, pi, simplify
from lelib.checker import assert_answer
from lelib.answers import submit_answer

# the paper's 3-DOF arm: joint coordinates and parameters
q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)
m1, m2, m3, R1, l1, l2, l3, a2, g = sp.symbols("m1 m2 m3 R1 l1 l2 l3 a2 g", positive=True)
'''

ARM = r'''
**The arm** (Krakhmalev 2012, section 4).  Link 1 — a thin-walled tube (mass $m_1$,
radius $R_1$, length $l_1$) — turns by $q_1$ about the vertical axis $z_0$.  Link 2 — a
bar of square section $a_2 \times a_2$ and total length $2 l_2$, centred on its own
frame — slides by $q_2$ along the horizontal axis $x_1$ at height $l_1$: its centre is
at distance $q_2$ from the vertical axis.  Joint 3 sits $l_2$ beyond the bar's centre;
it turns by $q_3$ about the horizontal axis $-y_2$ (perpendicular to the arm), and link
3 is a point mass $m_3$ at distance $l_3$: $q_3 = 0$ points it horizontally outward,
$q_3 > 0$ lifts it.  Gravity is $g$ along $-z_0$.

So $A_{0,1} = R_z(q_1)$, $A_{1,2} = T_z(l_1)\,T_x(q_2)$, $A_{2,3} = T_x(l_2)\,R_{-y}(q_3)$,
and the joint's own motion is always the **last** factor: $\partial A_{i-1,i}/\partial q_i = A_{i-1,i} D_i$.
'''


# =======================================================================================
# ps1 — transforms and D-derivatives
# =======================================================================================
def ps1():
    nb = Notebook("ps1-transforms")
    nb.md(r"""
# Problem set 1 — homogeneous transforms and the special matrices $D$

Write every answer as a `sympy.Matrix` in the symbols of the setup cell.  The cell under
each answer checks it (it says *what* is wrong, not the answer).  Autograding checks the
same answers again, outside your notebook.
""" + ARM)
    nb.setup(SETUP_PAPER)
    nb.item("A01", r"""
A01 = Matrix([[cos(q1), -sin(q1), 0, 0],
              [sin(q1),  cos(q1), 0, 0],
              [0,        0,       1, 0],
              [0,        0,       0, 1]])
""", prompt=r"**1.** $A_{0,1}(q_1)$: the rotation of the column about $z_0$.")
    nb.item("A12", r"""
A12 = Matrix([[1, 0, 0, q2],
              [0, 1, 0, 0],
              [0, 0, 1, l1],
              [0, 0, 0, 1]])
""", prompt=r"**2.** $A_{1,2}(q_2) = T_z(l_1)\,T_x(q_2)$: the slide of the arm.")
    nb.item("A23", r"""
A23 = Matrix([[cos(q3), 0, -sin(q3), l2],
              [0,       1,  0,       0],
              [sin(q3), 0,  cos(q3), 0],
              [0,       0,  0,       1]])
""", prompt=r"**3.** $A_{2,3}(q_3) = T_x(l_2)\,R_{-y}(q_3)$ — a rotation about $-y$ lifts $x$ towards $+z$.")
    nb.item("A03", "A03 = A01 * A12 * A23",
            prompt=r"**4.** $A_{0,3} = A_{0,1} A_{1,2} A_{2,3}$, eq. (5).")
    nb.item("D1", r"""
D1 = Matrix([[0, -1, 0, 0],
             [1,  0, 0, 0],
             [0,  0, 0, 0],
             [0,  0, 0, 0]])
""", prompt=r"**5.** $D_1$ with $\partial A_{0,1}/\partial q_1 = A_{0,1} D_1$ (revolute about $z$).")
    nb.item("D2", r"""
D2 = zeros(4, 4)
D2[0, 3] = 1
""", prompt=r"**6.** $D_2$ (prismatic along $x$).")
    nb.item("D3", r"""
D3 = Matrix([[0, 0, -1, 0],
             [0, 0,  0, 0],
             [1, 0,  0, 0],
             [0, 0,  0, 0]])
""", prompt=r"**7.** $D_3$ (revolute about $-y$): the skew matrix of the axis $(0, -1, 0)$.")
    nb.item("dA03_q1", "dA03_q1 = A01 * D1 * A12 * A23",
            prompt=r"**8.** $\partial A_{0,3}/\partial q_1$ by D-insertion.")
    nb.item("dA03_q2", "dA03_q2 = A01 * A12 * D2 * A23",
            prompt=r"**9.** $\partial A_{0,3}/\partial q_2$.")
    nb.item("d2A03_q1q3", "d2A03_q1q3 = A01 * D1 * A12 * A23 * D3",
            prompt=r"**10.** $\partial^2 A_{0,3}/\partial q_1 \partial q_3$: one $D$ per differentiation.")
    nb.item("d2A03_q3q3", "d2A03_q3q3 = A01 * A12 * A23 * D3 * D3",
            prompt=r"**11.** $\partial^2 A_{0,3}/\partial q_3^2$.")
    nb.item("dA02_q3", "dA02_q3 = zeros(4, 4)   # A_0,2 does not depend on q3",
            prompt=r"**12.** $\partial A_{0,2}/\partial q_3$ (think before you compute).")
    return nb


# =======================================================================================
# ps2 — pseudo-inertia matrices
# =======================================================================================
def ps2():
    nb = Notebook("ps2-pseudo-inertia")
    nb.md(r"""
# Problem set 2 — pseudo-inertia matrices $H = \int r\,r^T\,dm$, $r = (x, y, z, 1)^T$

$H$ holds the second moments $\int x^2\,dm,\ \int xy\,dm, \dots$ in its upper $3\times 3$
block, the first moments $m\bar x, m\bar y, m\bar z$ in the last column and row, and the
mass at $(4, 4)$.  Integrate in each body's own frame, as described.  Answers are
`sympy.Matrix` objects.
""" + ARM)
    nb.setup(SETUP_PAPER + '\n# a box for the last question\nm, a, b, c = sp.symbols("m a b c", positive=True)')
    nb.item("H_tube", r"""
H_tube = Matrix([[m1*R1**2/2, 0,          0,            0],
                 [0,          m1*R1**2/2, 0,            0],
                 [0,          0,          m1*l1**2/3,   m1*l1/2],
                 [0,          0,          m1*l1/2,      m1]])
""", prompt=r"""**1.** The column: a thin-walled tube of radius $R_1$ and length $l_1$ along $z_1$,
its frame at the **lower end** (the tube occupies $0 \le z \le l_1$).""")
    nb.item("H_bar", r"""
H_bar = sp.diag(m2*l2**2/3, m2*a2**2/12, m2*a2**2/12, m2)
""", prompt=r"""**2.** The arm: a bar of square section $a_2 \times a_2$ and total length $2 l_2$ along
$x_2$, **centred** on its frame.""")
    nb.item("H_point", r"""
r = Matrix([l3, 0, 0, 1])
H_point = m3 * r * r.T
""", prompt=r"**3.** The load: a point mass $m_3$ at $(l_3, 0, 0)$ in frame 3.")
    nb.item("H_box", r"""
H_box = Matrix([[m*a**2/3, m*a*b/4,  m*a*c/4,  m*a/2],
                [m*a*b/4,  m*b**2/3, m*b*c/4,  m*b/2],
                [m*a*c/4,  m*b*c/4,  m*c**2/3, m*c/2],
                [m*a/2,    m*b/2,    m*c/2,    m]])
""", prompt=r"""**4.** A homogeneous box of mass $m$ with edges $a, b, c$ along $x, y, z$, one corner at
the frame origin (it fills $0 \le x \le a$, $0 \le y \le b$, $0 \le z \le c$).  Use the
symbols `m a b c`.""")
    nb.item("Izz_tube", "Izz_tube = H_tube[0, 0] + H_tube[1, 1]", prompt=r"""
**5.** The tube's moment of inertia about its own axis, $I_{zz} = \int (x^2 + y^2)\,dm$,
read off $H$.""")
    return nb


# =======================================================================================
# ps3 — the coefficients of the 3-DOF example
# =======================================================================================
PS3 = [
    ("m111", "m111 = m1*R1**2", r"$m_{111} = \mathrm{tr}(\partial A_{0,1}/\partial q_1\, H_1\, \partial A_{0,1}^T/\partial q_1)$"),
    ("m211", "m211 = m2*(l2**2/3 + a2**2/12 + q2**2)", r"$m_{211}$: link 2's share of $M_{11}$"),
    ("m311", "m311 = m3*(l2 + q2 + l3*cos(q3))**2", r"$m_{311}$"),
    ("m222", "m222 = m2", r"$m_{222}$"),
    ("m322", "m322 = m3", r"$m_{322}$"),
    ("m323", "m323 = -m3*l3*sin(q3)", r"$m_{323} = m_{332}$"),
    ("m333", "m333 = m3*l3**2", r"$m_{333}$"),
    ("s221", "s221 = -m2*q2", r"$s_{221} = \mathrm{tr}(\partial A_{0,2}/\partial q_2\, H_2\, \partial^2 A_{0,2}^T/\partial q_1^2)$"),
    ("s321", "s321 = -m3*(q2 + l2 + l3*cos(q3))", r"$s_{321}$"),
    ("s323", "s323 = -m3*l3*cos(q3)", r"$s_{323}$"),
    ("s331", "s331 = m3*l3*(q2 + l2 + l3*cos(q3))*sin(q3)", r"$s_{331}$"),
    ("k211", "k211 = m2*q2", r"$k_{211} = \mathrm{tr}(\partial A_{0,2}/\partial q_1\, H_2\, \partial^2 A_{0,2}^T/\partial q_1 \partial q_2)$ — column $h = 1$ is the pair $(1, 2)$"),
    ("k311", "k311 = m3*(l2 + q2 + l3*cos(q3))", r"$k_{311}$"),
    ("k312", "k312 = -m3*l3*(l2 + q2 + l3*cos(q3))*sin(q3)", r"$k_{312}$ — column $h = 2$ is the pair $(1, 3)$"),
    ("QG3", "QG3 = -m3*g*l3*cos(q3)", r"$Q_{G3} = \sum_k \tilde g^T\,\partial A_{0,k}/\partial q_3\, H_k e_4$, $\tilde g = (0, 0, -g, 0)$"),
]


def ps3():
    nb = Notebook("ps3-coefficients")
    nb.md(r"""
# Problem set 3 — the coefficients of the 3-DOF example

Derive the coefficients of the equations of motion of the paper's arm (eqs. (2)–(4),
(19)–(23)) with the matrices of problem sets 1 and 2, and assign each one, as a sympy
expression in the symbols of the setup cell, to the variable of its name.  Any
equivalent form is accepted (factored, expanded, $\cos^2$ written as $1 - \sin^2$ …).
Each test cell is worth 1 point; the written question at the end 2 points.
""" + ARM + r"""
Reminder: $m_{kij} = \mathrm{tr}\big(\tfrac{\partial A_{0,k}}{\partial q_i} H_k \tfrac{\partial A_{0,k}^T}{\partial q_j}\big)$,
$s_{kij} = \mathrm{tr}\big(\tfrac{\partial A_{0,k}}{\partial q_i} H_k \tfrac{\partial^2 A_{0,k}^T}{\partial q_j^2}\big)$,
$k_{kih} = \mathrm{tr}\big(\tfrac{\partial A_{0,k}}{\partial q_i} H_k \tfrac{\partial^2 A_{0,k}^T}{\partial q_l \partial q_t}\big)$
with $(l, t)$ the $h$-th pair of $(1,2), (1,3), (2,3)$.
""")
    nb.setup(SETUP_PAPER)
    for name, sol, prompt in PS3:
        nb.item(name, sol, prompt=f"**{name}** — {prompt}")
    nb.written("explain_m211", r"""
**Written (2 points).** A bar "of length $l_2$ starting at $q_2$" would give
$m_{211} = m_2(l_2^2/3 + l_2 q_2 + q_2^2 + a_2^2/12)$.  Which geometry reproduces the
paper's printed $m_{211}$, and why does the term $l_2 q_2$ disappear?
""", r"""
The paper's $m_{211} = m_2(l_2^2/3 + a_2^2/12 + q_2^2)$ is that of a bar of total length
$2 l_2$ **centred** on the point at distance $q_2$ from the vertical axis: its first
moment along the slide about its own centre is zero, so the cross term
$2 q_2 \int x\,dm$ vanishes and only $q_2^2 m_2$ (parallel axes) and the second moments
$m_2 l_2^2/3$, $m_2 a_2^2/12$ remain.  A bar starting at $q_2$ has its centre at
$q_2 + l_2/2$, which brings back a term linear in $q_2$.
""", points=2)
    return nb


# =======================================================================================
# ps4 — drive forces along the paper's motion, ablations
# =======================================================================================
SETUP_MOTION = SETUP_PAPER + r"""
import numpy as np
from lelib.exercises import paper_motion
from lelib.models import PAPER_3DOF_DEFAULTS

# the arm's numbers (kg, m, m/s²) as a substitution {symbol: value}
values = {sp.Symbol(k, positive=True): v for k, v in PAPER_3DOF_DEFAULTS.items()}

# the acceleration phase of the paper's motion: t (N,), q, qd, qdd (N, 3)
motion = paper_motion()
t, q, qd, qdd = motion.t, motion.q, motion.qd, motion.qdd
"""

PS4_QD = r"""
# the coefficients of problem set 3, evaluated along the motion
coef = dict(
    m111=m1*R1**2, m211=m2*(l2**2/3 + a2**2/12 + q2**2), m311=m3*(l2 + q2 + l3*cos(q3))**2,
    m222=m2, m322=m3, m323=-m3*l3*sin(q3), m333=m3*l3**2,
    s221=-m2*q2, s321=-m3*(q2 + l2 + l3*cos(q3)), s323=-m3*l3*cos(q3),
    s331=m3*l3*(q2 + l2 + l3*cos(q3))*sin(q3),
    k211=m2*q2, k311=m3*(l2 + q2 + l3*cos(q3)), k312=-m3*l3*(l2 + q2 + l3*cos(q3))*sin(q3),
    QG3=-m3*g*l3*cos(q3))
C = {k: np.broadcast_to(sp.lambdify((q1, q2, q3), e.subs(values), "numpy")(*q.T), t.shape)
     for k, e in coef.items()}
qd1, qd2, qd3 = qd.T
qdd1, qdd2, qdd3 = qdd.T
m11 = C["m111"] + C["m211"] + C["m311"]

# the equations of motion (23), solved for the drive forces
QD = np.column_stack([
    m11 * qdd1 + 2 * (C["k211"] + C["k311"]) * qd1 * qd2 + 2 * C["k312"] * qd1 * qd3,
    (C["m222"] + C["m322"]) * qdd2 + C["m323"] * qdd3 + (C["s221"] + C["s321"]) * qd1**2
    + C["s323"] * qd3**2,
    C["m323"] * qdd2 + C["m333"] * qdd3 + C["s331"] * qd1**2 - C["QG3"],
])
"""


def _peak_ratio(expr):
    return f"np.abs(QD[:, {expr[0]}] - ({expr[1]})).max() / np.abs(QD[:, {expr[0]}]).max()"


def ps4():
    nb = Notebook("ps4-drive-forces")
    nb.md(r"""
# Problem set 4 — drive forces along the paper's motion, and what neglecting an effect costs

The point mass $m_3$ travels a straight line, first with constant acceleration, then
with constant deceleration to rest (Figs. 2–3); the setup cell gives the **acceleration
phase** of that motion — `t`, and the joint values, rates and accelerations `q`, `qd`,
`qdd` (arrays $N \times 3$, obtained by inverse kinematics) — and the arm's numbers
`values`.  Numeric answers are accepted within the tolerance the check states.

The equations of motion (23):

$(m_{111} + m_{211} + m_{311})\ddot q_1 + 2(k_{211} + k_{311})\dot q_1 \dot q_2 + 2k_{312}\dot q_1 \dot q_3 = Q_{D1}$

$(m_{222} + m_{322})\ddot q_2 + m_{323}\ddot q_3 + (s_{221} + s_{321})\dot q_1^2 + s_{323}\dot q_3^2 = Q_{D2}$

$m_{332}\ddot q_2 + m_{333}\ddot q_3 + s_{331}\dot q_1^2 = Q_{D3} + Q_{G3}$
""")
    nb.setup(SETUP_MOTION)
    nb.item("QD", PS4_QD, prompt=r"""
**1.** The drive forces `QD` ($N \times 3$: N·m, N, N·m) along the motion, from (23) and
your coefficients of problem set 3.""")
    nb.item("QD_peak", "QD_peak = np.abs(QD).max(axis=0)",
            prompt=r"**2.** `QD_peak`: the peak $\max_t |Q_{Di}(t)|$ of each drive (array of 3).")
    nb.item("D1_k0_error", "D1_k0 = m11 * qdd1\nD1_k0_error = " + _peak_ratio((0, "D1_k0")), prompt=r"""
**3.** The paper's ablation $D_1^*(k = 0)$: drive 1 with the Coriolis coefficients
$k_{11} = k_{12} = 0$.  Give its error relative to the drive's peak,
$\max_t |Q_{D1} - D_1^*| / \max_t |Q_{D1}|$.""")
    nb.item("D2_s0_error", 'D2_s0 = (C["m222"] + C["m322"]) * qdd2 + C["m323"] * qdd3\n'
            "D2_s0_error = " + _peak_ratio((1, "D2_s0")), prompt=r"""
**4.** The same for $D_2^*(s = 0)$: drive 2 with $s_{21} = s_{23} = 0$.""")
    nb.item("D3_m0_error", 'D3_m0 = C["s331"] * qd1**2 - C["QG3"]\n'
            "D3_m0_error = " + _peak_ratio((2, "D3_m0")), prompt=r"""
**5.** And for $D_3^{**}(m = 0)$: drive 3 with $m_{32} = m_{33} = 0$.""")
    nb.item("share_m_D1", r"""
QM1 = np.abs(m11 * qdd1).max()
QK1 = np.abs(2 * (C["k211"] + C["k311"]) * qd1 * qd2 + 2 * C["k312"] * qd1 * qd3).max()
share_m_D1 = QM1 / (QM1 + QK1)      # Q_S1 = Q_G1 = 0 for this arm
""", prompt=r"""
**6.** The share of the tangential inertial force in drive 1's peaks,
$\max|Q_{M1}| \,/\, (\max|Q_{M1}| + \max|Q_{S1}| + \max|Q_{K1}| + \max|Q_{G1}|)$ with
$Q_{M1} = m_{11}\ddot q_1$, $Q_{K1} = 2(k_{11}\dot q_1\dot q_2 + k_{12}\dot q_1\dot q_3)$
(here $Q_{S1} = Q_{G1} = 0$).""")
    nb.item("dominant_D3", r"""
peaks = {"tangential": np.abs(C["m323"] * qdd2 + C["m333"] * qdd3).max(),
         "centrifugal": np.abs(C["s331"] * qd1**2).max(),
         "Coriolis": 0.0,
         "gravity": np.abs(C["QG3"]).max()}
dominant_D3 = max(peaks, key=peaks.get)
""", prompt=r"""
**7.** Which effect has the largest peak on drive 3: `"tangential"`, `"centrifugal"`,
`"Coriolis"` or `"gravity"`?""")
    return nb


# =======================================================================================
# ps5 — extrema of the coefficients
# =======================================================================================
SETUP_EXTREMA = SETUP_PAPER + r"""
import numpy as np
from lelib.exercises import NEWTON_START
from lelib.models import PAPER_3DOF_DEFAULTS

values = {sp.Symbol(k, positive=True): v for k, v in PAPER_3DOF_DEFAULTS.items()}

# the total coefficient M_11 of the arm (problem set 3)
m11 = m1*R1**2 + m2*(l2**2/3 + a2**2/12 + q2**2) + m3*(l2 + q2 + l3*cos(q3))**2
"""

KIND = r"""
def kind(H):
    # sufficient condition (15)-(17): the sign of the second differential
    lam = np.linalg.eigvalsh(np.array(H.evalf(), dtype=float))
    return "minimum" if (lam > 0).all() else "maximum" if (lam < 0).all() else "saddle"
"""


def ps5():
    nb = Notebook("ps5-extrema")
    nb.md(r"""
# Problem set 5 — where the inertial coefficients peak (section 3)

A coefficient $c(q)$ has a critical point where $\partial c/\partial q_s = 0$ for all $s$
(eq. (11)); it is a minimum (maximum) where its second differential
$\sum_{pq} \partial^2 c/\partial q_p \partial q_q\, dq_p\, dq_q$ is positive (negative)
definite, a saddle where it takes both signs.  Newton's method solves $\nabla c = 0$ by
$\nabla^2 c(x^{(k)})\, \Delta x^{(k)} = -\nabla c(x^{(k)})$, $x^{(k+1)} = x^{(k)} + \Delta x^{(k)}$.

Work with $m_{11}(q_2, q_3)$ (given in the setup cell) and $s_{31}$; the variables are
$x = (q_2, q_3)$.  Symbolic answers are `sympy` objects, numeric ones numbers/arrays.
""")
    nb.setup(SETUP_EXTREMA)
    nb.item("grad_m11", "grad_m11 = Matrix([sp.diff(m11, q2), sp.diff(m11, q3)])", prompt=r"""
**1.** The gradient $\nabla m_{11} = (\partial m_{11}/\partial q_2,\ \partial m_{11}/\partial q_3)^T$ as a $2\times 1$ Matrix.""")
    nb.item("hess_m11", "hess_m11 = sp.hessian(m11, (q2, q3))",
            prompt=r"**2.** The Hessian $\nabla^2 m_{11}$ in $(q_2, q_3)$, a $2\times 2$ Matrix.")
    nb.item("q2_star", "q2_star = sp.solve(grad_m11[0].subs(q3, pi), q2)[0]", prompt=r"""
**3.** At $q_3 = \pi$ (the load folded back) $\partial m_{11}/\partial q_3 = 0$; find the
$q_2^*$ where $\partial m_{11}/\partial q_2 = 0$ too (an expression in the parameters).""")
    nb.item("kind_m11", KIND.strip() + "\n\nkind_m11 = kind(hess_m11.subs({q2: q2_star, q3: pi}).subs(values))",
            prompt=r"""
**4.** What kind of critical point is $(q_2^*, \pi)$ for the arm's numbers `values`:
`"minimum"`, `"maximum"` or `"saddle"`?""")
    nb.item("newton_step", r"""
at = {q2: NEWTON_START[0], q3: NEWTON_START[1], **values}
dx = -hess_m11.subs(at).inv() * grad_m11.subs(at)
newton_step = np.array(NEWTON_START) + np.array(dx.evalf(), dtype=float).ravel()
""", prompt=r"""
**5.** One Newton step for $\nabla m_{11} = 0$ from $x^{(0)} = $ `NEWTON_START`
$= (q_2, q_3)$, with the arm's numbers: give $x^{(1)}$ as an array of 2 numbers.""")
    nb.item("kind_s31", r"""
s31 = m3*l3*(q2 + l2 + l3*cos(q3))*sin(q3)
kind_s31 = kind(sp.hessian(s31, (q2, q3)).subs({q2: l3 - l2, q3: pi}).subs(values))
""", prompt=r"""
**6.** $s_{31} = m_3 l_3 (q_2 + l_2 + l_3\cos q_3)\sin q_3$ is stationary at
$(q_2, q_3) = (l_3 - l_2, \pi)$.  What kind of critical point is it?""")
    return nb


BUILDERS = {"ps1-transforms": ps1, "ps2-pseudo-inertia": ps2, "ps3-coefficients": ps3,
            "ps4-drive-forces": ps4, "ps5-extrema": ps5}


def build(name):
    """The source notebook of assignment ``name`` (an nbformat NotebookNode)."""
    if name not in BUILDERS:
        raise ValueError(f"unknown assignment {name!r}; known: {', '.join(BUILDERS)}")
    nb = BUILDERS[name]().notebook()
    nbformat.validate(nb)
    return nb


def write(name):
    path = os.path.join(SOURCE, name, f"{name}.ipynb")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    nbformat.write(build(name), path)
    return path


def main(argv=None):
    names = (sys.argv[1:] if argv is None else argv) or list(BUILDERS)
    for n in names:
        print(write(n))


if __name__ == "__main__":
    main()
