"""The words the course notebooks' code cells print and draw, in the reader's language.

A notebook's code cells are the same in both editions (``course/`` and ``course/ru/``,
tests/test_editions.py), so what a cell prints — a line of a table, a check's label, a figure's
title, axis or legend — cannot be written in one language in the cell: the cell says
``caption("M symmetric:")`` and lelib says it in the language of the notebook's edition
(:mod:`lelib.i18n`).  The words of the paper's notation (drives, links, joints, the parts of
eq. (7), the time axis) come from :mod:`lelib.notation`, units from :func:`lelib.i18n.unit`;
this module holds only the captions no result of lelib says by itself.

>>> from lelib.i18n import use
>>> with use("ru"):
...     caption("{drive}: largest difference to lelib.Q_D over 200 random states = {e:.2e}",
...             drive="привод 1", e=3e-15)
'привод 1: наибольшее отличие от lelib.Q_D в 200 случайных состояниях = 3.00e-15'
>>> caption("M symmetric:")
'M symmetric:'
"""
from __future__ import annotations

from ..i18n import N_, gettext as _
from ..analysis.extrema import KIND_LABEL

__all__ = ["CAPTIONS", "caption"]

#: the captions of the course's code cells (1-based names, the paper's terms); the words lelib
#: already has are said through it: the kinds of a joint and of a critical point
CAPTIONS = frozenset((
    N_("— built-in models:"),
    N_("pairs h -> (l, t) for n = 3:"),
    N_("parameters:"),
    N_("M at 1000 poses at once:"),
    N_("m11 [kg·m²] at three poses:"),
    N_("a point at (1, 0, 0) in the moved frame is at"),
    N_("inverse · T = 1:"),
    N_("{joint}: {kind} about/along {axis} — link '{name}'"),
    N_("symbolic = numeric:"),
    N_("D_{i}: {kind} about/along {axis}"),
    N_("{agree} of {total} derivatives agree with sympy.diff"),
    N_("zero?"),
    N_("why"),
    N_("yes"),
    N_("no"),
    N_("index > k"),
    N_("D_2 D_2 = 0 (prismatic)"),
    N_("geometry"),
    N_("largest difference to central finite differences: {worst:.1e}"),
    N_("lelib thin_tube agrees:"),
    N_("lelib box agrees:"),
    N_("M symmetric:"),
    N_("diagonal of S is zero:"),
    N_("Q_D by traces = Q_D by hand:"),
    N_("(7): max |Q_D + Q_G + Q_F − Q_M − Q_S − Q_K| ="),
    N_("Mdot - 2C skew-symmetric:"),
    N_("C qd = S qd² + 2K qd_l qd_t:"),
    N_("[m_kij], rows i = 1..3 (19)"),
    N_("[k_kih], columns h = (1,2), (1,3), (2,3) (21)"),
    N_("reading {tag}: m211 equals the printed one:"),
    N_("difference B - A in m211:"),
    N_("reading A (centred, length 2·l2)"),
    N_("reading B (length l2 from q2)"),
    N_("printed m211 (paper)"),
    N_("Link 2's moment of inertia about axis 1"),
    N_("not answered yet, lelib's value used for:"),
    N_("{drive}: largest difference to lelib.Q_D over 200 random states = {e:.2e}"),
    N_("{n} samples over {T} s; phases: {phases}"),
    N_("inverse kinematics:"),
    N_("largest distance from the line: {d:.1e} m"),
    N_("q̇ vs a central difference of the IK (h = 1e-6 s): {e:.1e}"),
    N_("inverse kinematics round trip:"),
    N_("path of m3"),
    N_("Fig. 2. The point mass on a straight line (the arm at 6 instants)"),
    N_("end of acceleration"),
    N_("joint value [rad or m]"),
    N_("Fig. 3. The joint motions q1(t), q2(t), q3(t)"),
    N_("speed of m3 [m/s]"),
    N_("speed along the line"),
    N_("joint acceleration"),
    N_("joint accelerations (exact, from the Jacobian)"),
    N_("m11 = m111 + m211 + m311 along the motion:"),
    N_("{key:5s} {drive}: zero {zero:10s} (Fig. {figure})"),
    N_("{c}: peak(T/2) / peak(T), drives 1–3:"),
    N_("— (no such part)"),
    N_("peak |Q_D|"),
    N_("share of each effect in the peak, acceleration phase"),
    N_("the same over the whole motion"),
    N_("error of each ablation, relative to the drive's peak and RMS (acceleration phase):"),
    N_("  {label:14s} zero {zero:10s}  peak {peak:6.1f} %   RMS {rms:6.1f} %"),
    N_("without m311 (the point mass's inertia about axis 1)"),
    N_("without m111 + m211 (column and bar)"),
    N_("neglecting m311 changes the peak of drive 1 by {p:.1f} %"),
    N_("{name}: gradient = sympy.diff: {ok};  Hessian = sympy.diff twice: {okH}"),
    N_("{name}: |∇ − finite differences| = {g:.1e},  |∇² − finite differences of ∇| = {H:.1e}"),
    N_("x* = {x}  kind: {kind}  eigenvalues of the Hessian: {eigenvalues}"),
    N_("closed form q2* ="),
    N_("{name}: {kinds}; grid max {v:.4g} at q = {q}"),
    N_("     {kind:10s} q2 = {q2: .4f} m, q3 = {q3: .4f} rad, value {v: .4g}"),
    N_("baseline (paper's law, T = 1.5 s)"),
    N_("slower: T = 2 s"),
    N_("quintic time law"),
    N_("trapezoid time law"),
    N_("shorter acceleration (t_a = 0.35 T)"),
    N_("line 0.1 m further out (+x)"),
    N_("line 0.1 m closer to the column (−x)"),
    N_("lighter bar: m2 = 3 kg"),
    N_("shorter bar: l2 = 0.2 m"),
    N_("shorter wrist: l3 = 0.2 m"),
    N_("lighter payload: m3 = 1.5 kg"),
    N_("alternative"),
    N_("peak |Q_D1| N·m"),
    N_("peak |Q_D2| N"),
    N_("peak |Q_D3| N·m"),
    N_("change of the peak drive force against the baseline [%]"),
    N_("Peak drive forces of each alternative (negative = better)"),
    N_("{link}: {kind}, DH {dh}, mass {mass:.3g} kg"),
    N_("eigenvalues of M (all positive: positive definite) [kg·m²]:"),
    N_("[m_{k}ij]: non-zero only in the leading {k}×{k} block:"),
    N_("PUMA 560: drive torques and their parts along a 0.8 s motion"),
    N_("Pinocchio is not available here ({error}); pip install pin to run this comparison."),
    N_("Q_D: largest |lelib − RNEA| = {e:.1e} N·m (torques up to {top:.0f} N·m)"),
    N_("M:   largest |lelib − CRBA| = {e:.1e}"),
    N_("C:   largest |lelib − Pinocchio| = {e:.1e}"),
    N_("n = {n:2d}: {a:6d} traces as written in (8)–(10), {b:5d} after the zero patterns ({p:4.1f} %)"),
    N_("lelib: M, S, K, Q_G (batched)"),
    N_("Pinocchio RNEA: Q_D only"),
    N_("Pinocchio CRBA: M only"),
    N_("∝ n³ (reference slope)"),
    N_("number of joints n"),
    N_("time per configuration [µs]"),
    N_("Cost per configuration as the chain grows (this machine, this run)"),
    N_("  {link} {name:15s} {kind}, mass {mass:6.4g} kg, centre of mass {com} m"),
    N_("first three joints: exact and sampled patterns agree:"),
    N_("{link} ({name}): × non-zero, · zero"),
    N_("non-zero"),
    N_("section 2"),
    N_("identities"),
    N_("this arm"),
    N_("the UR5's own zeros of [m_kij]:"),
    N_("of [s_6ij]:"),
    N_("max |Q_G| over 200 random poses, drives 1–6 [N·m]:"),
    N_("tool from {start} m to {end} m; peak joint speeds {speeds} rad/s"),
    N_("box:"),
    N_("other joints:"),
    N_("largest entry of M along the transfer:"),
    N_("Q_D along the transfer: largest |lelib − RNEA| = {e:.1e} N·m (drive forces up to {top:.0f} N·m)"),
    N_("{kind:8s} at q2 = {q2:+.4f}, q3 = {q3:+.4f} rad   eigenvalues {eigenvalues}"),
    N_("m11(q2, q3) of the UR5, wrist tool-down"),
    N_("revolute"),
    N_("prismatic"),
) + tuple(KIND_LABEL.values()))


def caption(text, **fields):
    """``text`` in the current language, its ``{placeholders}`` filled from ``fields``
    (``str.format``, after the lookup: a translation may reorder them).

    Parameters
    ----------
    text : str
        One of :data:`CAPTIONS` (the English words, as the English edition prints them), or
        a kind of joint (``'revolute'``) or of critical point (``'saddle'``).
    **fields
        The values of the placeholders.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        ``text`` is not a caption: a new one is added to :data:`CAPTIONS`, then ``make messages``
        and its Russian translation in ``lelib/locale/ru/LC_MESSAGES/lelib.po``.
    """
    if not isinstance(text, str) or text not in CAPTIONS:
        raise ValueError(f"caption: {text!r} is not one of the course's captions; add it to "
                         f"lelib.teach.captions.CAPTIONS and translate it (make messages)")
    return _(text).format(**fields)
