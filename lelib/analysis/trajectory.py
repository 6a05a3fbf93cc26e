"""Trajectories: time laws, straight-line point motion with inverse kinematics, joint profiles.

The paper's motion (section 4, Figs. 2–3): a point of interest — the point mass m3 of
``paper-3dof`` — travels a straight line in space, first with constant acceleration,
then with constant deceleration to rest; ``q1(t), q2(t), q3(t)`` follow by inverse
kinematics.  This module builds that motion for any numeric model:

* :func:`time_law` — the scalar path parameter ``s(t) ∈ [0, 1]`` with ``ṡ, s̈`` in closed
  form: ``'accel-decel'`` (the paper's), ``'trapezoid'`` (accelerate, cruise, decelerate),
  ``'quintic'`` (zero velocity and acceleration at both ends);
* :func:`line_trajectory` — ``p(t) = p0 + s(t)(p1 − p0)`` and joint values by closed-form IK
  (:func:`ik_paper_3dof`) or damped least squares (:func:`ik_numeric`);
* :func:`joint_trajectory` — ``q(t) = q0 + s(t)(q1 − q0)``.

Joint rates are exact, never finite differences of q: ``ṗ = J q̇`` and
``p̈ = J q̈ + Σ_ij q̇_i q̇_j ∂²p/∂q_i∂q_j`` with the point Jacobian ``∂p/∂q_i = Δ_i p̃`` and
``∂²p/∂q_i∂q_j = Δ_i Δ_j p̃`` (i ≤ j), the base-frame twists of D-insertion
(:func:`lelib.kinematics.twists`; section 1 of the paper).

Examples
--------
>>> import lelib
>>> from lelib.analysis.trajectory import line_trajectory
>>> arm = lelib.load_model('paper-3dof').numeric()
>>> tr = line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), duration=1.5)
>>> tr.q.shape, tr.phases['acceleration']
((201, 3), (0.0, 0.75))
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .. import _numeric, paper
from .._validate import as_q, check_index, require_numeric
from ..i18n import gettext as _, ngettext
from ..kinematics import angular_columns

__all__ = ["PROFILES", "Trajectory", "time_law", "profile_phases", "line_trajectory", "paper_trajectory",
           "joint_trajectory", "point_position", "point_jacobian", "point_bias",
           "task_rates", "ik_paper_3dof", "ik_numeric", "default_point", "TASK_COMPONENTS"]

PROFILES = ("accel-decel", "trapezoid", "quintic")
TASK_COMPONENTS = ("x", "y", "z", "rx", "ry", "rz")


# =======================================================================================
# time laws
# =======================================================================================
def _check_duration(duration):
    try:
        T = float(duration)
    except (TypeError, ValueError):
        raise TypeError(_("duration: expected a number of seconds, got {value}").format(
            value=repr(duration))) from None
    if not np.isfinite(T) or T <= 0:
        raise ValueError(_("duration: must be a positive finite number of seconds, got {value}").format(
            value=repr(duration)))
    return T


def _fraction(value, name):
    bad = TypeError(_("{name}: expected a number (a fraction of the duration), got {value}").format(
        name=name, value=repr(value)))
    if isinstance(value, (bool, str)):
        raise bad
    try:
        return float(value)
    except (TypeError, ValueError):
        raise bad from None


def _finite_vector(value, n, name, what):
    """A finite n-vector as floats, or a ValueError naming the field (``name``, ``what``: said)."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(_("{name}: expected {what}, got {value}").format(
            name=name, what=what, value=repr(value))) from None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ValueError(_("{name}: expected {what}, got {value}").format(name=name, what=what, value=v.tolist()))
    return v


def _check_profile(profile, accel_fraction, blend):
    if profile not in PROFILES:
        raise ValueError(_("profile: unknown profile {value}; use one of {profiles}").format(
            value=repr(profile), profiles=", ".join(map(repr, PROFILES))))
    f = _fraction(accel_fraction, "accel_fraction")
    if not 0 < f < 1:
        raise ValueError(_("accel_fraction: the acceleration phase is a fraction of the duration "
                           "strictly between 0 and 1, got {value}").format(value=repr(accel_fraction)))
    b = _fraction(blend, "blend")
    if not 0 < b <= 0.5:
        raise ValueError(_("blend: the trapezoid's acceleration (= deceleration) phase is a fraction "
                           "of the duration in (0, 0.5], got {value}").format(value=repr(blend)))
    return f, b


def profile_phases(duration, profile="accel-decel", *, accel_fraction=0.5, blend=0.25):
    """Phase intervals ``{name: (t_start, t_end)}`` of a time law (all closed intervals)."""
    T = _check_duration(duration)
    f, b = _check_profile(profile, accel_fraction, blend)
    if profile == "accel-decel":
        ta = f * T
        return {"acceleration": (0.0, ta), "deceleration": (ta, T)}
    if profile == "trapezoid":
        ta = b * T
        out = {"acceleration": (0.0, ta)}
        if T - 2 * ta > 0:
            out["cruise"] = (ta, T - ta)
        out["deceleration"] = (T - ta, T)
        return out
    return {"acceleration": (0.0, T / 2), "deceleration": (T / 2, T)}


def time_law(t, duration, profile="accel-decel", *, accel_fraction=0.5, blend=0.25):
    """Path parameter ``s(t)`` from 0 (at rest) to 1 (at rest) and its exact ``ṡ``, ``s̈``.

    Parameters
    ----------
    t : array_like, seconds, within ``[0, duration]``
    duration : float > 0, seconds
    profile : ``'accel-decel'`` (the paper's motion: ``s̈ = a1`` on ``[0, t_a]`` with
        ``t_a = accel_fraction · T``, then ``s̈ = −a2`` to rest; peak ``ṡ = 2/T``),
        ``'trapezoid'`` (acceleration and deceleration phases of ``blend · T`` each, cruise
        between) or ``'quintic'`` (``s = 10τ³ − 15τ⁴ + 6τ⁵``, ``τ = t/T``).

    At a switching time the acceleration of the phase that ends there is returned
    (phases are closed on the right).

    Returns
    -------
    s, sd, sdd : arrays shaped like ``t``

    >>> s, sd, sdd = time_law([0, 0.5, 1], 1.0)
    >>> s.tolist(), sd.tolist(), sdd.tolist()
    ([0.0, 0.5, 1.0], [0.0, 2.0, 0.0], [4.0, 4.0, -4.0])
    """
    T = _check_duration(duration)
    f, b = _check_profile(profile, accel_fraction, blend)
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(_("t: expected times in seconds (numbers), got {value}").format(value=repr(t))) from None
    if not np.all(np.isfinite(t)):
        raise ValueError(_("t: times must be finite"))
    eps = 1e-12 * T
    if t.size and (t.min() < -eps or t.max() > T + eps):
        raise ValueError(_("t: times must lie in [0, duration] = [0, {T:g}] s, got [{low:g}, {high:g}]").format(
            T=T, low=t.min(), high=t.max()))
    t = np.clip(t, 0.0, T)
    if profile == "quintic":
        u = t / T
        s = u ** 3 * (10 - 15 * u + 6 * u ** 2)
        sd = 30 * u ** 2 * (1 - u) ** 2 / T
        sdd = 60 * u * (1 - u) * (1 - 2 * u) / T ** 2
        return s, sd, sdd
    if profile == "accel-decel":
        ta, td = f * T, (1 - f) * T
        v = 2.0 / T
    else:
        ta = td = b * T
        v = 1.0 / (T - ta)
    a1, a2 = v / ta, v / td
    acc, dec = t <= ta, t > T - td
    s = np.where(acc, 0.5 * a1 * t ** 2,
                 np.where(dec, 1 - 0.5 * a2 * (T - t) ** 2, v * (t - 0.5 * ta)))
    sd = np.where(acc, a1 * t, np.where(dec, a2 * (T - t), v))
    sdd = np.where(acc, a1, np.where(dec, -a2, 0.0))
    return s, sd, sdd


def _times(duration, samples, phases):
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise ValueError(_("samples: expected an integer >= 2, got {value}").format(value=repr(samples)))
    bounds = np.array([x for ab in phases.values() for x in ab], float)
    t = np.linspace(0.0, duration, int(samples))
    # a sample that sits at a switching time up to rounding is that time, not a second
    # sample a few ulps beside it (which one it is must not depend on the duration)
    k = np.abs(t[:, None] - bounds[None, :]).argmin(axis=0)
    near = np.abs(t[k] - bounds) <= 1e-9 * duration
    t[k[near]] = bounds[near]
    return np.union1d(t, bounds)


# =======================================================================================
# the trajectory object
# =======================================================================================
@dataclass(frozen=True, eq=False)
class Trajectory:
    """Joint motion sampled in time: ``t`` (N,), ``q``, ``qd``, ``qdd`` (N, n).

    For a Cartesian motion ``p``, ``pd``, ``pdd`` (N, 3) hold the point's path in the base
    frame.  ``phases`` maps phase names (``'acceleration'`` …) to ``(t_start, t_end)``;
    ``info`` records how the motion was made (profile, line, point, IK, branch).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    p: np.ndarray | None = None
    pd: np.ndarray | None = None
    pdd: np.ndarray | None = None
    phases: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    @property
    def n(self):
        return self.q.shape[1]

    def __len__(self):
        return self.t.shape[0]

    @property
    def duration(self):
        return float(self.t[-1] - self.t[0])

    def retimed(self, duration):
        """The same path travelled in ``duration`` seconds: with ``r = duration / T`` (T this
        motion's duration) the samples sit at the times ``t·r`` and keep ``q`` and ``p``;
        ``q̇ = q̇/r``, ``q̈ = q̈/r²`` (and ``ṗ``, ``p̈`` alike), the phases scale with the time.

        Every time law of :func:`time_law` is a function of ``t/T`` (the acceleration
        fraction and the blend are fractions of T), so this is exactly the motion
        :func:`line_trajectory` or :func:`joint_trajectory` makes for ``duration`` — without
        its inverse kinematics.

        >>> tr = joint_trajectory(1, [0.0], [1.0], 2.0, samples=5)
        >>> fast = tr.retimed(1.0)
        >>> fast.t.tolist(), float(fast.qd[2, 0] / tr.qd[2, 0]), float(fast.qdd[1, 0] / tr.qdd[1, 0])
        ([0.0, 0.25, 0.5, 0.75, 1.0], 2.0, 4.0)
        >>> fast.phases['acceleration']
        (0.0, 0.5)
        """
        T = _check_duration(duration)
        if self.duration <= 0:
            raise ValueError(_("retimed: this trajectory has no duration (a single instant)"))
        r = T / self.duration
        t0 = self.t[0]
        scale = lambda x, k: None if x is None else x / r ** k
        info = dict(self.info)
        if "duration" in info:                   # the whole motion's (this may be a phase)
            info["duration"] = info["duration"] * r
        return replace(self, t=t0 + (self.t - t0) * r, qd=self.qd / r, qdd=self.qdd / r ** 2,
                       pd=scale(self.pd, 1), pdd=scale(self.pdd, 2),
                       phases={k: (float(t0 + (a - t0) * r), float(t0 + (b - t0) * r))
                               for k, (a, b) in self.phases.items()},
                       info=info)

    def phase(self, name):
        """The samples of one phase (e.g. ``'acceleration'``, the paper's Figs. 9–11)."""
        if name not in self.phases:
            if not self.phases:
                raise ValueError(_("phase: unknown phase {name}; this trajectory has no phases").format(
                    name=repr(name)))
            # the phases quoted: they are the values to pass, not words of the sentence
            raise ValueError(_("phase: unknown phase {name}; this trajectory has {phases}").format(
                name=repr(name), phases=", ".join(map(repr, self.phases))))
        a, b = self.phases[name]
        sel = (self.t >= a - 1e-12) & (self.t <= b + 1e-12)
        cut = lambda x: None if x is None else x[sel]
        return replace(self, t=self.t[sel], q=self.q[sel], qd=self.qd[sel], qdd=self.qdd[sel],
                       p=cut(self.p), pd=cut(self.pd), pdd=cut(self.pdd),
                       phases={name: (a, b)}, info=dict(self.info, phase=name))


# =======================================================================================
# point kinematics (exact, from the twists of D-insertion)
# =======================================================================================
def _require_numeric(model):
    require_numeric(model, _("trajectories"))


def _link_index(model, link):
    return model.n if link is None else check_index(model, link, "link")


def default_point(model, link=None):
    """The point of interest on ``link`` (default: the last): its centre of mass, else its origin.

    For ``paper-3dof`` this is the point mass m3 at ``(l3, 0, 0)`` in link 3's frame.
    """
    _require_numeric(model)
    k = _link_index(model, link)
    H = model.arrays.H[k - 1]
    return H[:3, 3] / H[3, 3] if H[3, 3] > 0 else np.zeros(3)


def _point(model, point, link):
    k = _link_index(model, link)
    if point is None:
        p = default_point(model, k)
    else:
        p = np.asarray(point, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(_("point: expected 3 finite coordinates in link {k}'s frame, got {value}").format(
                k=k, value=repr(point)))
    return k, np.append(p, 1.0)


def _kin(model, q, ph, k):
    """Position (N,3), rotation (N,3,3), twists Δ (N,k,4,4) and Δ_i p̃ (N,k,4) at q (N,n)."""
    ch = _numeric.chain(model, q)
    A, Dl = ch.A[:, k - 1], ch.Delta[:, :k]
    p = A @ ph
    v = Dl @ p[:, None, :, None]
    return p[:, :3], A[:, :3, :3], Dl, v[..., 0]


def point_position(model, q, point=None, link=None):
    """Base-frame position ``A_0,k p̃`` of a point of link k (default: :func:`default_point`)."""
    _require_numeric(model)
    qa, one = as_q(model, q)
    k, ph = _point(model, point, link)
    p = _kin(model, qa, ph, k)[0]
    return p[0] if one else p


def _jac_full(model, Dl, v):
    """6×n task Jacobian rows (x, y, z, rx, ry, rz): ∂p/∂q_i = Δ_i p̃, ω_i."""
    N, k = v.shape[:2]
    J = np.zeros((N, 6, model.n))
    J[:, :3, :k] = np.swapaxes(v[..., :3], 1, 2)
    J[:, 3:, :k] = np.swapaxes(angular_columns(Dl), 1, 2)
    return J


def point_jacobian(model, q, point=None, link=None):
    """Point Jacobian ``∂p/∂q_i = Δ_i A_0,k p̃`` (columns i > k are zero): (…, 3, n).

    >>> import lelib
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> point_jacobian(arm, [0.0, 0.25, 0.0]).round(12).tolist()   # r = 0.8 m, q3 = 0
    [[0.0, 1.0, 0.0], [0.8, 0.0, 0.0], [0.0, 0.0, 0.25]]
    """
    _require_numeric(model)
    qa, one = as_q(model, q)
    k, ph = _point(model, point, link)
    Dl, v = _kin(model, qa, ph, k)[2:]
    J = _jac_full(model, Dl, v)[:, :3]
    return J[0] if one else J


def _bias_full(Dl, v, qd):
    """Σ_ij q̇_i q̇_j ∂²(task)/∂q_i∂q_j for the 6 task rows: (N, 6)."""
    N, k = v.shape[:2]
    w = qd[:, :k]
    # ∂²p/∂q_i∂q_j = Δ_i Δ_j p̃ (i ≤ j): weight 1 on the diagonal, 2 above it
    DD = np.einsum("niab,njb->nija", Dl[..., :3, :], v)          # Δ_i (Δ_j p̃)
    wt = np.triu(np.full((k, k), 2.0), 1) + np.eye(k)
    lin = np.einsum("nija,ij,ni,nj->na", DD, wt, w, w)
    # ω̇ = Σ ω_i q̈_i + Σ_{a<b} q̇_a q̇_b ω_a × ω_b
    om = angular_columns(Dl)
    cr = np.cross(om[:, :, None, :], om[:, None, :, :])           # ω_a × ω_b
    ang = np.einsum("nija,ij,ni,nj->na", cr, np.triu(np.ones((k, k)), 1), w, w)
    return np.concatenate([lin, ang], axis=1)


def point_bias(model, q, qd, point=None, link=None):
    """``J̇ q̇ = Σ_ij q̇_i q̇_j Δ_min(i,j) Δ_max(i,j) A_0,k p̃`` — the velocity part of ``p̈``: (…, 3)."""
    _require_numeric(model)
    qa, one = as_q(model, q)
    qda = as_q(model, qd, "qd")[0]
    if qda.shape != qa.shape:
        raise ValueError(_("qd: shape {shape} does not match q's {q_shape}").format(shape=qda.shape, q_shape=qa.shape))
    k, ph = _point(model, point, link)
    Dl, v = _kin(model, qa, ph, k)[2:]
    b = _bias_full(Dl, v, qda)[:, :3]
    return b[0] if one else b


def _components(model, components):
    if components is None:
        if model.n == 3:
            components = ("x", "y", "z")
        else:
            raise ValueError(ngettext(
                "components: model {model} has {n} joint; choose {n} task component from {components} "
                "(e.g. 'xy' for a planar arm, 'xyz'+'rz' for a SCARA); rotational ones hold that "
                "orientation fixed",
                "components: model {model} has {n} joints; choose {n} task components from {components} "
                "(e.g. 'xy' for a planar arm, 'xyz'+'rz' for a SCARA); rotational ones hold that "
                "orientation fixed", model.n).format(model=repr(model.name), n=model.n, components=TASK_COMPONENTS))
    if isinstance(components, str):
        s, out = components, []
        while s:
            for c in ("rx", "ry", "rz", "x", "y", "z"):
                if s.startswith(c):
                    out.append(c)
                    s = s[len(c):].lstrip(", ")
                    break
            else:
                raise ValueError(_("components: cannot read {value}; use letters from {components}, "
                                   "e.g. 'xyz' or 'xyzrz'").format(value=repr(components),
                                                                    components=TASK_COMPONENTS))
        components = out
    comps = list(components)
    for c in comps:
        if c not in TASK_COMPONENTS:
            raise ValueError(_("components: unknown component {value}; use {components}").format(
                value=repr(c), components=TASK_COMPONENTS))
    if len(set(comps)) != len(comps):
        raise ValueError(_("components: repeated component in {components}").format(components=comps))
    return [TASK_COMPONENTS.index(c) for c in comps], comps


def task_rates(model, q, vel, acc, *, point=None, link=None, components=None, singular_tol=1e-6,
               t=None):
    """Exact joint rates of a square task: ``q̇ = J⁻¹ v``, ``q̈ = J⁻¹ (a − J̇ q̇)``.

    ``vel``, ``acc`` (N, m) are the task-space velocity and acceleration of the selected
    ``components`` (m = n); rotational components ask for zero angular velocity about
    that base axis.  A configuration where ``σ_min(J)/σ_max(J) < singular_tol`` is a
    singular pass: ``ValueError`` naming the time (``t``, if given) and the point.
    """
    qa = as_q(model, q)[0]
    sel, comps = _components(model, components)
    if len(sel) != model.n:
        raise ValueError(ngettext(
            "components: {m} task components {components} for {n} joint; exact joint rates need as "
            "many components as joints",
            "components: {m} task components {components} for {n} joints; exact joint rates need as "
            "many components as joints", model.n).format(m=len(sel), components=comps, n=model.n))
    k, ph = _point(model, point, link)
    p, _R, Dl, v = _kin(model, qa, ph, k)
    J = _jac_full(model, Dl, v)[:, sel]
    sv = np.linalg.svd(J, compute_uv=False)
    ratio = sv[:, -1] / np.maximum(sv[:, 0], 1e-300)
    bad = np.flatnonzero(ratio < singular_tol)
    if bad.size:
        i = int(bad[0])
        when = (_("at t = {t:.6g} s").format(t=t[i]) if t is not None
                else _("at sample {i}").format(i=i))
        raise ValueError(_("trajectory: singular pass {when}, point {point} m, q = {q}: the Jacobian "
                           "loses rank (σ_min/σ_max = {ratio:.2e}); move the line away from this "
                           "configuration").format(when=when, point=_pt(p[i]),
                                                   q=(np.round(qa[i], 6) + 0.0).tolist(), ratio=ratio[i]))
    vel = np.asarray(vel, float)
    acc = np.asarray(acc, float)
    qd = np.linalg.solve(J, vel[..., None])[..., 0]
    b = _bias_full(Dl, v, qd)[:, sel]
    qdd = np.linalg.solve(J, (acc - b)[..., None])[..., 0]
    return qd, qdd


# =======================================================================================
# inverse kinematics
# =======================================================================================
def _paper_geometry(model, point):
    """(l1, l2, d) of a model with paper-3dof's structure, or ValueError."""
    _require_numeric(model)
    a = model.arrays
    ok = (model.n == 3 and tuple(a.revolute) == (True, False, True)
          and np.allclose(a.axes, [[0, 0, 1], [1, 0, 0], [0, -1, 0]])
          and np.allclose(a.after, np.eye(4))
          and np.allclose(a.before[0], np.eye(4))
          and np.allclose(a.before[1][:3, :3], np.eye(3)) and np.allclose(a.before[1][:2, 3], 0)
          and np.allclose(a.before[2][:3, :3], np.eye(3)) and np.allclose(a.before[2][1:3, 3], 0))
    if not ok:
        raise ValueError(_("ik: the closed-form inverse kinematics is for paper-3dof's structure "
                           "(R about z, P along x at height l1, R about −y at l2); model {model} "
                           "differs: use ik='numeric'").format(model=repr(model.name)))
    ph = _point(model, point, 3)[1]
    if abs(ph[1]) > 1e-12 or abs(ph[2]) > 1e-12 or abs(ph[0]) < 1e-12:
        raise ValueError(_("ik: the closed form needs a point (d, 0, 0), d ≠ 0, on link 3's arm axis; "
                           "got {point}: use ik='numeric'").format(point=ph[:3].tolist()))
    return float(a.before[1][2, 3]), float(a.before[2][0, 3]), float(ph[0])


def ik_paper_3dof(model, points, *, wrist="out", reach="front", point=None, t=None):
    """Closed-form inverse kinematics of ``paper-3dof`` for the point mass m3.

    The point at ``(d, 0, 0)`` of link 3 (``d = l3`` by default) sits at
    ``x = r cos q1, y = r sin q1, z = l1 + d sin q3`` with ``r = q2 + l2 + d cos q3``.
    Branches: ``wrist='out'`` takes ``cos q3 ≥ 0`` (``q3 = asin((z − l1)/d)``),
    ``'in'`` takes ``cos q3 ≤ 0``; ``reach='front'`` takes ``r ≥ 0``
    (``q1 = atan2(y, x)``), ``'back'`` takes ``r ≤ 0`` (``q1`` turned by π).  ``q1`` is
    unwrapped along the samples so that it is continuous.

    Parameters
    ----------
    points : array (3,) or (N, 3), metres, base frame
    t : optional times (N,), only to name the time in error messages

    Raises
    ------
    ValueError
        for a point out of reach (``|z − l1| > |d|``), naming the time and the point.

    >>> import lelib
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> ik_paper_3dof(arm, (0.8, 0.0, 0.6)).round(12).tolist()
    [0.0, 0.25, 0.0]
    """
    if wrist not in ("out", "in"):
        raise ValueError(_("wrist: expected 'out' (cos q3 >= 0) or 'in' (cos q3 <= 0), got {value}").format(
            value=repr(wrist)))
    if reach not in ("front", "back"):
        raise ValueError(_("reach: expected 'front' (r >= 0) or 'back' (r <= 0), got {value}").format(
            value=repr(reach)))
    l1, l2, d = _paper_geometry(model, point)
    P, one = _points(points)
    x, y, z = P.T
    u = (z - l1) / d
    bad = np.flatnonzero(np.abs(u) > 1 + 1e-12)
    if bad.size:
        i = int(bad[0])
        raise ValueError(_("line: the point {point} m{at} is out of reach of {model}: its height must "
                           "lie within l1 ± l3 = [{low:.6g}, {high:.6g}] m").format(
            point=_pt(P[i]), at=_at(t, i), model=model.name, low=l1 - abs(d), high=l1 + abs(d)))
    q3 = np.arcsin(np.clip(u, -1, 1))
    if wrist == "in":
        q3 = np.pi - q3
    rho = np.hypot(x, y)
    q1 = np.arctan2(y, x)
    r = rho
    if reach == "back":
        q1, r = q1 + np.pi, -rho
    q1 = np.unwrap(q1)
    q2 = r - l2 - d * np.cos(q3)
    q = np.stack([q1, q2, q3], -1)
    return q[0] if one else q


def _points(points):
    P = np.asarray(points, dtype=float)
    one = P.ndim == 1
    P = np.atleast_2d(P)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(_("points: expected shape (3,) or (N, 3), got {shape}").format(shape=np.shape(points)))
    if not np.all(np.isfinite(P)):
        raise ValueError(_("points: coordinates must be finite"))
    return P, one


def _pt(p):
    """'(x, y, z)' for messages: 6 significant digits, rounding noise shown as 0."""
    return "(" + ", ".join(f"{float(np.round(v, 12)) + 0.0:.6g}" for v in p) + ")"


def _at(t, i):
    """Where on the path a message is about: ' at t = … s', ' (sample i)' or nothing."""
    if t is not None:
        return _(" at t = {t:.6g} s").format(t=t[i])
    return _(" (sample {i})").format(i=i) if i else ""


def _task_error(model, q, targets, R_target, ph, k, sel):
    p, R, Dl, v = _kin(model, q, ph, k)
    e = np.zeros((q.shape[0], 6))
    e[:, :3] = targets - p
    if R_target is not None:
        # small-rotation error ½ Σ_c R_c × R*_c (zero iff R = R*)
        e[:, 3:] = 0.5 * np.cross(R, R_target, axis=1).sum(axis=2)
    J = _jac_full(model, Dl, v)
    return e[:, sel], J[:, sel], p


def ik_numeric(model, points, q_guess=None, *, point=None, link=None, components=None,
               orientation=None, tol=1e-12, max_iter=200, damping=1e-3, t=None):
    """Damped-least-squares inverse kinematics for any numeric model, batched.

    Solves ``task(q) = target`` for all N targets at once with Levenberg–Marquardt steps
    ``Δq = Jᵀ (J Jᵀ + λ² 1)⁻¹ e``; λ shrinks after a successful step and grows after a
    failed one (per target).  Redundant tasks (fewer components than joints) converge
    to a solution near ``q_guess``.

    Parameters
    ----------
    points : (3,) or (N, 3) target positions of the point (base frame, metres)
    q_guess : (n,) or (N, n) start values (default zeros); chooses the branch
    point, link : the point of interest (default :func:`default_point` of the last link)
    components : task components from ``('x', 'y', 'z', 'rx', 'ry', 'rz')`` (default xyz)
    orientation : 3×3 rotation held for rotational components (default: that of q_guess)
    tol : convergence on ``max |error|`` (metres / radians)

    Raises
    ------
    ValueError
        naming the first target (and its time, if ``t`` is given) that does not converge —
        out of reach, or a singular configuration.

    >>> import lelib, numpy as np
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> q = ik_numeric(arm, [(0.8, 0.0, 0.6), (0.5, 0.3, 0.7)], q_guess=[0.1, 0.1, 0.1])
    >>> bool(np.abs(point_position(arm, q) - [(0.8, 0.0, 0.6), (0.5, 0.3, 0.7)]).max() < 1e-12)
    True
    """
    _require_numeric(model)
    P, one = _points(points)
    N = P.shape[0]
    k, ph = _point(model, point, link)
    sel, comps = _components(model, components if components is not None else ("x", "y", "z"))
    if q_guess is None:
        q = np.zeros((N, model.n))
    else:
        q = as_q(model, q_guess, "q_guess")[0]
        q = np.broadcast_to(q, (N, model.n)).copy() if q.shape[0] == 1 else q.copy()
        if q.shape[0] != N:
            raise ValueError(ngettext("q_guess: {k} start value for {N} points",
                                      "q_guess: {k} start values for {N} points", q.shape[0]).format(
                k=q.shape[0], N=N))
    R_t = None
    if any(c >= 3 for c in sel):
        if orientation is None:
            R_t = _kin(model, q, ph, k)[1]
        else:
            R_t = np.broadcast_to(np.asarray(orientation, float), (N, 3, 3))
    lam = np.full(N, float(damping))
    e, J = _task_error(model, q, P, R_t, ph, k, sel)[:2]
    err = np.abs(e).max(axis=1)
    m = len(sel)
    for _step in range(int(max_iter)):
        act = err > tol
        if not act.any():
            break
        JJ = J[act] @ np.swapaxes(J[act], 1, 2) + lam[act, None, None] ** 2 * np.eye(m)
        step = np.einsum("nji,nj->ni", J[act], np.linalg.solve(JJ, e[act][..., None])[..., 0])
        qn = q[act] + step
        en, Jn = _task_error(model, qn, P[act], None if R_t is None else R_t[act], ph, k, sel)[:2]
        errn = np.abs(en).max(axis=1)
        good = errn < err[act]
        idx = np.flatnonzero(act)
        gi = idx[good]
        q[gi], e[gi], J[gi], err[gi] = qn[good], en[good], Jn[good], errn[good]
        lam[gi] = np.maximum(lam[gi] * 0.1, 1e-12)
        lam[idx[~good]] *= 10.0
        if np.all(lam[idx[~good]] > 1e8) and not good.any():
            break
    bad = np.flatnonzero(err > tol)
    if bad.size:
        i = int(bad[0])
        raise ValueError(_("line: the point {point} m{at} is out of reach of {model} (or singular): the "
                           "inverse kinematics stops at error {error:.3g} > tol {tol:g}").format(
            point=_pt(P[i]), at=_at(t, i), model=model.name, error=err[i], tol=tol))
    return q[0] if one else q


def _ik_continuation(model, P, q_start, t, chunk, **kw):
    """IK along a path by continuation: each chunk starts from the previous chunk's last solution."""
    N = P.shape[0]
    out = np.empty((N, model.n))
    out[0] = ik_numeric(model, P[0], q_start, t=t[:1], **kw)
    last = out[0]
    sel = _components(model, kw.get("components"))[0]
    if any(c >= 3 for c in sel) and kw.get("orientation") is None:
        # hold the orientation reached at the start for the whole path
        k, ph = _point(model, kw.get("point"), kw.get("link"))
        kw = dict(kw, orientation=_kin(model, out[:1], ph, k)[1][0])
    for a in range(1, N, chunk):
        b = min(a + chunk, N)
        out[a:b] = ik_numeric(model, P[a:b], np.broadcast_to(last, (b - a, model.n)), t=t[a:b], **kw)
        last = out[b - 1]
    return out


# =======================================================================================
# trajectories
# =======================================================================================
def line_trajectory(model, start, end, duration, *, profile="accel-decel", accel_fraction=0.5,
                    blend=0.25, samples=201, point=None, link=None, components=None, ik="auto",
                    wrist="out", reach="front", q_guess=None, singular_tol=1e-6, tol=1e-12):
    """Straight-line motion of a point of interest, with joint values, rates and accelerations.

    ``p(t) = p0 + s(t) (p1 − p0)`` with the time law :func:`time_law`; the paper's motion
    (section 4, Figs. 2–3) is the default ``profile='accel-decel'``.  Joint values come
    from inverse kinematics — closed form for ``paper-3dof`` (``ik='closed-form'``, branch
    ``wrist``/``reach``, see :func:`ik_paper_3dof`), damped least squares otherwise
    (``ik='numeric'``, branch chosen by ``q_guess``); ``ik='auto'`` takes the closed form
    when the model has paper-3dof's structure.  ``q̇``, ``q̈`` follow exactly from
    ``ṗ = J q̇``, ``p̈ = J q̈ + J̇ q̇`` (:func:`task_rates`).

    Parameters
    ----------
    model : numeric Model
    start, end : 3-vectors, metres, base frame
    duration : seconds, > 0
    samples : number of evenly spaced samples (phase switching times are added)
    components : task components (default ``xyz`` for 3 joints; must number n)

    Returns
    -------
    Trajectory
        with ``p``, ``pd``, ``pdd`` the point's path.

    Raises
    ------
    ValueError
        zero/negative duration, a point out of reach or a singular pass (naming the time
        and the point), an inverse kinematics that jumps between branches.

    >>> import lelib
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> tr = line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5, samples=5)
    >>> bool(abs(tr.qd[0]).max() == 0 and abs(tr.qd[-1]).max() < 1e-12)
    True
    """
    _require_numeric(model)
    T = _check_duration(duration)
    phases = profile_phases(T, profile, accel_fraction=accel_fraction, blend=blend)
    what = _("3 finite coordinates (metres)")
    p0, p1 = (_finite_vector(v, 3, nm, what) for v, nm in ((start, _("line start")), (end, _("line end"))))
    if np.linalg.norm(p1 - p0) == 0:
        raise ValueError(_("line: start and end coincide; a line needs two distinct points"))
    t = _times(T, samples, phases)
    s, sd, sdd = time_law(t, T, profile, accel_fraction=accel_fraction, blend=blend)
    d = p1 - p0
    P = p0 + s[:, None] * d
    Pd, Pdd = sd[:, None] * d, sdd[:, None] * d
    if ik not in ("auto", "closed-form", "numeric"):
        raise ValueError(_("ik: expected 'auto', 'closed-form' or 'numeric', got {value}").format(value=repr(ik)))
    sel, comps = _components(model, components)
    if ik == "auto":
        try:
            _paper_geometry(model, point)
            ik = "closed-form" if comps == ["x", "y", "z"] else "numeric"
        except ValueError:
            ik = "numeric"
    if ik == "closed-form":
        q = ik_paper_3dof(model, P, wrist=wrist, reach=reach, point=point, t=t)
        branch = {"wrist": wrist, "reach": reach}
    else:
        q = _ik_continuation(model, P, q_guess, t, 16, point=point, link=link, components=comps,
                             tol=tol)
        branch = {"q_guess": None if q_guess is None else np.asarray(q_guess, float).tolist()}
    # velocity/acceleration of the task: translation rows from the line, rotation rows zero
    V = np.zeros((len(t), 6)); A = np.zeros((len(t), 6))
    V[:, :3], A[:, :3] = Pd, Pdd
    qd, qdd = task_rates(model, q, V[:, sel], A[:, sel], point=point, link=link, components=comps,
                         singular_tol=singular_tol, t=t)
    _check_continuity(t, q, qd, qdd, P)
    info = dict(kind="line", profile=profile, duration=T, start=p0.tolist(), end=p1.tolist(),
                accel_fraction=accel_fraction if profile == "accel-decel" else None,
                blend=blend if profile == "trapezoid" else None, ik=ik, branch=branch,
                point=_point(model, point, link)[1][:3].tolist(), link=_link_index(model, link),
                components=comps, model=model.name)
    return Trajectory(t, q, qd, qdd, P, Pd, Pdd, phases, info)


def _check_continuity(t, q, qd, qdd, P):
    """A branch switch or a passage through a singularity between samples shows as a jump of q
    that the exact rates do not explain: ``Δq ≈ h (q̇₀ + q̇₁)/2 + h² (q̈₀ − q̈₁)/12`` (the
    corrected trapezoidal rule, exact for quartic q(t), so coarse sampling is not mistaken
    for a jump)."""
    dt = np.diff(t)
    dq = np.diff(q, axis=0)
    pred = 0.5 * (qd[1:] + qd[:-1]) * dt[:, None] + (qdd[:-1] - qdd[1:]) * dt[:, None] ** 2 / 12
    scale = np.abs(dq).max(axis=0) + 1e-9
    rel = np.abs(dq - pred) / scale
    bad = np.argwhere(rel > 0.5)
    if bad.size:
        i = int(bad[0, 0])
        raise ValueError(_("trajectory: q{j} jumps between t = {t0:.6g} s and t = {t1:.6g} s near the point "
                           "{point} m — a singular pass, a change of IK branch or too few samples to follow "
                           "the motion; use more samples or move the line").format(
            j=bad[0, 1] + 1, t0=t[i], t1=t[i + 1], point=_pt(P[i])))


def paper_trajectory(model, *, phase=None, samples=paper.SAMPLES, duration=paper.DURATION):
    """The paper's motion (section 4, Figs. 2–3) of a numeric paper-3dof arm: the point mass
    along :data:`lelib.paper.LINE_START` → :data:`~lelib.paper.LINE_END` in
    :data:`~lelib.paper.DURATION` (or ``duration``) with the paper's time law and IK branch;
    ``phase`` (``'acceleration'``, ``'deceleration'``) selects one part.

    >>> import lelib
    >>> tr = paper_trajectory(lelib.load_model('paper-3dof').numeric(), phase='acceleration')
    >>> float(tr.t[-1])
    0.75
    """
    tr = line_trajectory(model, paper.LINE_START, paper.LINE_END, duration,
                         profile=paper.PROFILE, accel_fraction=paper.ACCEL_FRACTION,
                         samples=samples, wrist=paper.BRANCH["wrist"], reach=paper.BRANCH["reach"])
    return tr if phase is None else tr.phase(phase)


def joint_trajectory(model, q_start, q_end, duration, *, profile="quintic", accel_fraction=0.5,
                     blend=0.25, samples=201):
    """Joint-space motion ``q(t) = q0 + s(t)(q1 − q0)``: ``q̇ = ṡ Δq``, ``q̈ = s̈ Δq`` exactly.

    ``model`` may be a Model (numeric or symbolic) or the number of joints n.

    >>> tr = joint_trajectory(2, [0, 0], [1, 2], 2.0, samples=3)
    >>> tr.q.tolist(), tr.qd[1].tolist()
    ([[0.0, 0.0], [0.5, 1.0], [1.0, 2.0]], [0.9375, 1.875])
    """
    if isinstance(model, (int, np.integer)) and not isinstance(model, (bool, np.bool_)) and model >= 1:
        n = int(model)
    elif hasattr(model, "links") and hasattr(model, "n"):
        n = model.n
    else:
        raise TypeError(_("model: expected a lelib Model or the number of joints (an integer >= 1), "
                          "got {value}").format(value=repr(model)))
    T = _check_duration(duration)
    phases = profile_phases(T, profile, accel_fraction=accel_fraction, blend=blend)
    what = ngettext("{n} finite joint value", "{n} finite joint values", n).format(n=n)
    q0, q1 = (_finite_vector(v, n, nm, what) for v, nm in ((q_start, "q_start"), (q_end, "q_end")))
    t = _times(T, samples, phases)
    s, sd, sdd = time_law(t, T, profile, accel_fraction=accel_fraction, blend=blend)
    dq = q1 - q0
    info = dict(kind="joint", profile=profile, duration=T, q_start=q0.tolist(), q_end=q1.tolist(),
                model=getattr(model, "name", None))
    return Trajectory(t, q0 + s[:, None] * dq, sd[:, None] * dq, sdd[:, None] * dq,
                      phases=phases, info=info)
