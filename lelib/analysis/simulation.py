"""Forward dynamics and a fixed-step RK4 simulation under given drive forces.

Forward dynamics solves the equation of motion (1) for the accelerations::

    M(q) q̈ = Q_D + Q_G + Q_F − (S {q̇²} + 2 K {q̇_l q̇_t})

with ``S {q̇²} + 2 K {q̇_l q̇_t} = C(q, q̇) q̇``; the right-hand side's velocity, gravity and
load terms are the inverse dynamics at zero acceleration, so both are taken from
:func:`lelib.dynamics.Q_D`.  Everything is batched over a leading axis.

>>> import numpy as np
>>> from lelib.models import load_model
>>> arm = load_model('planar-2r', numeric=True)
>>> res = simulate(arm, q0=[0.5, 0.0], qd0=[0.0, 0.0], t_end=0.01, dt=1e-3)
>>> res.q.shape, float(res.t[-1])
((11, 2), 0.01)
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .. import _numeric
from .._validate import as_q, as_rate, check_loads, require_numeric
from ..i18n import gettext as _, ngettext

__all__ = ["forward_dynamics", "simulate", "Simulation"]

def _drive_array(model, value, shape, name):
    """Drive forces as a float array broadcast to ``shape`` (N, n), with a clear error."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(_("{name}: expected numbers of shape ({n},) or (N, {n}), got {type}").format(
            name=name, n=model.n, type=type(value).__name__)) from None
    if arr.ndim not in (1, 2) or arr.shape[-1] != model.n:
        raise ValueError(_("{name}: expected shape ({n},) or (N, {n}) for model {model}, got {shape}").format(
            name=name, n=model.n, model=repr(model.name), shape=arr.shape))
    if arr.ndim == 2 and arr.shape[0] not in (1, shape[0]):
        raise ValueError(ngettext("{name}: {rows} rows do not match the {N} configuration of q",
                                  "{name}: {rows} rows do not match the {N} configurations of q",
                                  shape[0]).format(name=name, rows=arr.shape[0], N=shape[0]))
    if not np.all(np.isfinite(arr)):
        raise ValueError(_("{name}: values must be finite").format(name=name))
    return np.broadcast_to(arr, shape)


def forward_dynamics(model, q, qd, QD=None, loads=None):
    """Accelerations ``q̈ = M⁻¹ (Q_D + Q_G + Q_F − C q̇)`` — eq. (1) solved for q̈.

    Parameters
    ----------
    model : Model
        A numeric model.
    q, qd : array (n,) or (N, n)
        Configuration and joint rates.
    QD : array (n,) or (N, n), optional
        Drive forces (torques for revolute, forces for prismatic joints); zero if omitted.
    loads : Load or sequence of Load, optional
        External loads (the Q_F of eq. (6)).

    Returns
    -------
    ndarray (n,) or (N, n)

    Raises
    ------
    ValueError
        For badly shaped or non-finite input, and when M is singular at some
        configuration (a joint that moves no mass).
    """
    require_numeric(model, _("forward dynamics"))
    qa, one = as_q(model, q, "q")
    qda = as_rate(model, qd, qa, "qd")
    tau = np.zeros(qa.shape) if QD is None else _drive_array(model, QD, qa.shape, "QD")
    loads = check_loads(model, loads, batch=qa.shape[0])
    n = model.n

    def solve(t, rows):
        # the bias the drives must overcome — inverse dynamics at q̈ = 0: S q̇² + 2K q̇_lq̇_t
        # − Q_G − Q_F — and M, from one evaluation of the terms
        bias = np.einsum("nip,np->ni", t.h, _numeric.pair_weights(n, qda[rows])) - t.QG
        if loads:
            bias = bias - _numeric.load_forces(n, t.chain, loads, rows).sum(axis=1)
        return _numeric.solve_inertia(t.M, tau[rows] - bias, qa[rows], rows.start)

    qdd = _numeric.map_chunks(model, qa, solve)
    return qdd[0] if one else qdd


class Simulation(NamedTuple):
    """Result of :func:`simulate`: time ``t`` (T,) and states ``q``, ``qd``, ``qdd``
    of shape (T, n), or (T, B, n) for a batch of B initial states."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def simulate(model, q0, qd0, t_end, dt, drive=None, loads=None):
    """Fixed-step fourth-order Runge–Kutta integration of the equation of motion (1).

    Parameters
    ----------
    model : Model or CompiledModel
        A numeric model, or one compiled with ``outputs`` including ``'FD'``
        (:func:`lelib.compiled.compile_model`): its generated code then evaluates every
        stage, and with the C backend, a zero or constant drive and no loads, the whole
        integration runs in the generated library.
    q0, qd0 : array (n,) or (B, n)
        Initial configuration(s) and rates; a batch of B initial states is integrated at once.
    t_end : float
        Final time (> 0).  The last step is shortened if ``t_end`` is not a multiple of ``dt``.
    dt : float
        Step (> 0).
    drive : None, array (n,) / (B, n), or callable ``drive(t, q, qd) -> (n,) or (B, n)``
        Drive forces Q_D: zero, constant, or a function of time and state.
    loads : Load or sequence of Load, optional
        Constant external loads.

    Returns
    -------
    Simulation
        ``t`` (T,), ``q``, ``qd``, ``qdd`` of shape (T, n) or (T, B, n).
    """
    for name, val in (("t_end", t_end), ("dt", dt)):
        if isinstance(val, bool) or not isinstance(val, (int, float, np.integer, np.floating)):
            raise TypeError(_("{name}: expected a number of seconds, got {type}").format(
                name=name, type=type(val).__name__))
        if not np.isfinite(val) or val <= 0:
            raise ValueError(_("{name}: must be a finite number > 0, got {value}").format(name=name, value=val))
    t_end, dt = float(t_end), float(dt)
    compiled = model if hasattr(model, "accelerations") else None
    if compiled is not None:
        model = compiled.model
        if "FD" not in compiled.outputs:
            raise ValueError(_("model: this compiled model has no forward dynamics; compile it "
                               "with compile_model(model, outputs=(..., 'FD'))"))
    require_numeric(model, _("simulation"))
    q, one = as_q(model, q0, "q0")
    qd, one_d = as_q(model, qd0, "qd0")
    if qd.shape[0] == 1 and q.shape[0] > 1:
        qd = np.broadcast_to(qd, q.shape)
    elif q.shape[0] == 1 and qd.shape[0] > 1:
        q, one = np.broadcast_to(q, qd.shape), False
    if qd.shape != q.shape:
        raise ValueError(_("qd0: shape {shape} does not match q0's {q_shape}").format(shape=qd.shape, q_shape=q.shape))
    one = one and one_d
    q, qd = q.copy(), qd.copy()

    if drive is None:
        force = lambda t, q, qd: None
    elif callable(drive):
        def force(t, q, qd):
            arg_q, arg_qd = (q[0], qd[0]) if one else (q, qd)
            return _drive_array(model, drive(t, arg_q, arg_qd), q.shape, "drive(t, q, qd)")
    else:
        const = _drive_array(model, drive, q.shape, "drive")
        force = lambda t, q, qd: const

    if compiled is None:
        def f(t, q, qd):
            return forward_dynamics(model, q, qd, force(t, q, qd), loads)
    elif loads:
        def f(t, q, qd):
            return compiled.forward_dynamics(q, qd, force(t, q, qd), loads)
    else:
        # the states are checked above and the drive by force(): each RK4 stage goes
        # straight to the generated code
        zero = np.zeros(q.shape)

        def f(t, q, qd):
            tau = force(t, q, qd)
            qdd = compiled.accelerations(q, qd, zero if tau is None else tau)
            if not math.isfinite(float(qdd.sum())):
                raise ValueError(_("simulate: the state is not finite any more at t = {t:.6g} s (the motion "
                                   "diverges); take a smaller dt or check the drive").format(t=t))
            return qdd

    steps = int(np.ceil(t_end / dt - 1e-9))
    t = np.minimum(np.arange(steps + 1) * dt, t_end)
    t[-1] = t_end
    if compiled is not None and not callable(drive) and not check_loads(model, loads):
        # constant drive: the whole integration in the generated code, when it can (C)
        tau = np.zeros(q.shape) if drive is None else force(0.0, q, qd)
        run = compiled.integrate(q, qd, np.ascontiguousarray(tau), np.diff(t))
        if run is not None:
            Q, QDt, QDD = run
            if one:
                Q, QDt, QDD = Q[:, 0], QDt[:, 0], QDD[:, 0]
            return Simulation(t, Q, QDt, QDD)
    Q = np.empty((steps + 1,) + q.shape)
    QDt = np.empty_like(Q)
    QDD = np.empty_like(Q)
    for s in range(steps):
        h = t[s + 1] - t[s]
        Q[s], QDt[s] = q, qd
        k1v, k1a = qd, f(t[s], q, qd)
        QDD[s] = k1a
        k2v, k2a = qd + h / 2 * k1a, f(t[s] + h / 2, q + h / 2 * k1v, qd + h / 2 * k1a)
        k3v, k3a = qd + h / 2 * k2a, f(t[s] + h / 2, q + h / 2 * k2v, qd + h / 2 * k2a)
        k4v, k4a = qd + h * k3a, f(t[s] + h, q + h * k3v, qd + h * k3a)
        q = q + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        qd = qd + h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a)
    Q[-1], QDt[-1], QDD[-1] = q, qd, f(t[-1], q, qd)
    if one:
        Q, QDt, QDD = Q[:, 0], QDt[:, 0], QDD[:, 0]
    return Simulation(t, Q, QDt, QDD)
