"""Inertial effects along a trajectory: coefficient histories, drive forces, ablations.

Section 4 of the paper evaluates, along the motion of Figs. 2–3,

* coefficient histories (Figs. 4–8): ``m11(t) = m111 + m211 + m311``, ``s21(t)``, ``k12(t)`` …
  — :func:`coefficient_history`;
* the drive forces ``Q_D`` (Figs. 9–11) from the kinetostatic balance (7)
  ``Q_D = Q_M + Q_S + Q_K − Q_G − Q_F`` — :func:`drive_forces` (lelib.kinetostatics);
* ablations: the same equation with some coefficients set to zero (dashed curves
  ``D1*(k = 0)`` …) — :func:`ablate`, :func:`paper_ablations`;
* how much each effect weighs on each drive — :func:`influence`.

Ablation is per equation: zeroing ``'m23'`` removes the term ``m23 q̈3`` from drive 2's
equation only (drive 3's ``m32 q̈2`` stays; that is ``'m32'``), exactly as the paper
writes ``D2**(m = 0)`` with ``m22 = m23 = 0`` and ``D3**(m = 0)`` with ``m32 = m33 = 0``.
A class (``'m'``, ``'s'``, ``'k'``, ``'g'``, ``'f'``) zeroes that whole effect in every
equation; a per-link name (``'m311'``) zeroes one link's share of a term.

Examples
--------
>>> import lelib
>>> from lelib.analysis.trajectory import line_trajectory
>>> arm = lelib.load_model('paper-3dof').numeric()
>>> tr = line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5, samples=51)
>>> h = coefficient_history(arm, tr, ['m11', 'm111+m211+m311'])
>>> bool(abs(h['m11'] - h['m111+m211+m311']).max() < 1e-12)
True
"""
from __future__ import annotations

import numpy as np

from .._numeric import chain, load_forces
from .._validate import as_q, as_rate, check_loads
from ..i18n import N_, gettext as _
from ..dynamics import dynamics_terms, kinetostatics
from ..paper import ABLATIONS
from ..notation import Coefficient, pairs, parse_name, parse_sum

__all__ = ["EFFECTS", "EFFECT_NAMES", "coefficient_history", "drive_forces", "pick",
           "ablate", "ablate_many", "ablations", "paper_ablations", "influence", "force_unit", "parse_zero",
           "link_shares"]

EFFECTS = ("QM", "QS", "QK", "QG", "QF")
#: what a legend calls each effect (translated where they are shown: ``gettext(EFFECT_NAMES[c])``)
EFFECT_NAMES = {"QM": N_("tangential (M q̈)"), "QS": N_("centrifugal (S q̇²)"),
                "QK": N_("Coriolis (2K q̇_l q̇_t)"), "QG": N_("gravity"), "QF": N_("external loads")}
_CLASS = {"m": "QM", "M": "QM", "QM": "QM", "tangential": "QM",
          "s": "QS", "S": "QS", "QS": "QS", "centrifugal": "QS",
          "k": "QK", "K": "QK", "QK": "QK", "coriolis": "QK", "Coriolis": "QK",
          "g": "QG", "G": "QG", "QG": "QG", "gravity": "QG",
          "f": "QF", "F": "QF", "QF": "QF", "loads": "QF"}

def _qqdqdd(model, traj):
    """(q, qd, qdd) from a Trajectory or a tuple; q alone is allowed for coefficient histories."""
    if hasattr(traj, "q") and hasattr(traj, "qd"):
        return traj.q, traj.qd, traj.qdd
    if isinstance(traj, tuple) and len(traj) == 3:
        return traj
    return traj, None, None


def force_unit(model, i):
    """Unit of the generalized force of joint i (1-based): N·m (revolute) or N (prismatic)."""
    return "N" if model.kinds[i - 1] == "prismatic" else "N·m"


# =======================================================================================
# coefficient histories (Figs. 4–8)
# =======================================================================================
def pick(r, c: Coefficient):
    """The values of coefficient ``c`` (a parsed name, :func:`lelib.notation.parse_name`) in
    the terms ``r`` (a :class:`lelib.DynamicsTerms` with a batch axis, per-link parts for a
    per-link name): (N,)."""
    i = c.i - 1
    if c.kind == "QG":
        return r.QG[:, i]
    key = {"m": "M", "s": "S", "k": "K"}[c.kind]
    if c.link is None:
        return getattr(r, key)[:, i, c.j - 1]
    return getattr(r, key + "_links")[:, c.link - 1, i, c.j - 1]


def coefficient_history(model, traj, names):
    """Coefficients along a trajectory: ``{name: array (N,)}`` (Figs. 4–8).

    ``names``: paper names — per link (``'m311'``), totals (``'m11'`` = Σ_k m_k11, eq. (2)),
    ``'QG3'``, or explicit sums (``'m211+m311'``); a single string returns one array.
    ``traj`` is a :class:`lelib.analysis.trajectory.Trajectory` or joint values (N, n).
    All names are evaluated from one batched pass of :func:`lelib.dynamics.dynamics_terms`.

    >>> import lelib, numpy as np
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> round(float(coefficient_history(arm, np.array([[0., 0.1, 0.]]), 'm311')[0]), 12)  # m3 (l2+q2+l3)²
    0.845
    """
    one = isinstance(names, str)
    lst = [names] if one else list(names)
    if not lst:
        raise ValueError(_("names: give at least one coefficient name, e.g. ['m11', 'm211']"))
    q = _qqdqdd(model, traj)[0]
    qa = as_q(model, q)[0]
    parsed = {nm: parse_sum(nm, model.n) for nm in lst}
    per_link = any(c.link is not None for cs in parsed.values() for c in cs)
    r = dynamics_terms(model, qa, per_link=per_link)
    out = {nm: sum(pick(r, c) for c in cs) for nm, cs in parsed.items()}
    return out[names] if one else out


# =======================================================================================
# drive forces and ablation (eq. (7), Figs. 9–11)
# =======================================================================================
def drive_forces(model, traj, loads=None):
    """The kinetostatic decomposition (7) along a trajectory: a :class:`lelib.Kinetostatics`.

    ``QD = QM + QS + QK − QG − QF`` per joint (N, n); ``.links`` the same per link
    (N, n_links, n).  A thin wrapper of :func:`lelib.kinetostatics` on ``traj.q, .qd, .qdd``.

    >>> import lelib
    >>> from lelib.analysis.trajectory import line_trajectory
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> ks = drive_forces(arm, line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5))
    >>> ks.QD.shape, ks.links['QM'].shape, bool(abs(ks.balance()).max() < 1e-12)
    ((201, 3), (201, 3, 3), True)
    """
    q, qd, qdd = _qqdqdd(model, traj)
    if qd is None:
        raise ValueError(_("traj: drive forces need q, q̇ and q̈ — pass a Trajectory or (q, qd, qdd)"))
    return kinetostatics(model, q, qd, qdd, loads)


def parse_zero(model, zero):
    """Masks of the terms kept, per link: ``{'QM': (k, i, j), 'QS': (k, i, j), 'QK': (k, i, h),
    'QG': (k, i), 'QF': (k, i)}`` (True = kept), for classes and coefficient names in ``zero``."""
    n = model.n
    npair = len(pairs(n))
    keep = {"QM": np.ones((n, n, n), bool), "QS": np.ones((n, n, n), bool),
            "QK": np.ones((n, n, npair), bool), "QG": np.ones((n, n), bool),
            "QF": np.ones((n, n), bool)}
    if zero is None:
        return keep
    if isinstance(zero, str):
        items = [zero]
    elif isinstance(zero, (list, tuple, set, frozenset)):
        items = list(zero)
    else:
        raise TypeError(_("zero: expected a class or coefficient name, or a list of them "
                          "(e.g. 'k' or ['m22', 'm23']), got {value}").format(value=repr(zero)))
    for it in items:
        if not isinstance(it, str):
            raise TypeError(_("zero: expected class or coefficient names (strings), got {value}").format(
                value=repr(it)))
        if it in _CLASS:
            keep[_CLASS[it]][...] = False
            continue
        try:
            c = parse_name(it, n)
        except ValueError as e:
            raise ValueError(_("zero: {error}; classes are m, s, k, g, f (or QM, QS, QK, QG, QF)").format(
                error=e)) from None
        key = {"m": "QM", "s": "QS", "k": "QK", "QG": "QG"}[c.kind]
        links = slice(None) if c.link is None else c.link - 1
        if c.kind == "QG":
            keep[key][:, c.i - 1] = False
        else:
            keep[key][links, c.i - 1, c.j - 1] = False
    return keep


def _terms(model, q, qd, qdd, loads, r=None):
    """Every term of (7) per link and coefficient: the products that build Q_M, Q_S, Q_K
    (from the per-link terms ``r`` when given, e.g. a compiled model's)."""
    if r is None:
        r = dynamics_terms(model, q, per_link=True)
    elif getattr(r, "M_links", None) is None:
        raise ValueError(_("terms: expected DynamicsTerms with per-link parts (per_link=True)"))
    pr = pairs(model.n)
    L = np.array([l - 1 for l, _t in pr], int)
    T = np.array([t - 1 for _l, t in pr], int)
    out = {"QM": r.M_links * qdd[:, None, None, :],
           "QS": r.S_links * (qd ** 2)[:, None, None, :],
           "QK": 2 * r.K_links * (qd[:, L] * qd[:, T])[:, None, None, :],
           "QG": r.QG_links}
    loads = check_loads(model, loads, batch=q.shape[0])
    if loads:                                     # the chain, for the loads' lever arms
        ch = r.chain if r.chain is not None else chain(model, q)
        out["QF"] = load_forces(model.n, ch, loads)
    else:
        out["QF"] = np.zeros_like(out["QG"])
    return out


def ablate(model, traj, zero, *, loads=None):
    """Drive forces of eq. (7) — ``Q_D = Q_M + Q_S + Q_K − Q_G − Q_F``, term by term as in
    eq. (23) — with some inertial effects or coefficients set to zero: (N, n).

    ``zero`` — a class (``'m'``/``'QM'`` tangential, ``'s'`` centrifugal, ``'k'``
    Coriolis, ``'g'`` gravity, ``'f'`` loads), a coefficient name (total ``'m11'``,
    per link ``'m311'``, ``'QG3'``), or a list of them.  Each name removes its term from
    its own equation (row i); see the module notes.  ``ablate(model, traj, [])`` is the
    full ``Q_D``.

    >>> import lelib, numpy as np
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> q, qd, qdd = np.array([[0., .1, 0.]]), np.array([[1., 0, 0]]), np.zeros((1, 3))
    >>> full, nok = ablate(arm, (q, qd, qdd), []), ablate(arm, (q, qd, qdd), 'k')
    >>> bool(np.allclose(full, nok))          # q̇2 = q̇3 = 0: no Coriolis force at all
    True
    """
    return ablate_many(model, traj, [zero], loads=loads)[0]


def ablate_many(model, traj, zeros, *, loads=None, terms=None):
    """:func:`ablate` for several choices of ``zero`` at once: the dynamics along ``traj``
    are evaluated once and each choice only re-sums the terms of (7).  A list of (N, n).

    ``terms``: the per-link :class:`lelib.DynamicsTerms` along ``traj`` when they are at
    hand (e.g. :meth:`lelib.compiled.CompiledModel.terms` with ``per_link=True``)."""
    keeps = [parse_zero(model, z) for z in zeros]
    t, one = _trajectory_terms(model, traj, loads, terms)
    return [(lambda r: r[0] if one else r)(_kept_sum(t, keep)) for keep in keeps]


def _trajectory_terms(model, traj, loads, terms=None):
    """The terms of (7) along ``traj`` (see :func:`_terms`) and whether it was one configuration."""
    q, qd, qdd = _qqdqdd(model, traj)
    if qd is None:
        raise ValueError(_("traj: ablation needs q, q̇ and q̈ — pass a Trajectory or (q, qd, qdd)"))
    qa, one = as_q(model, q)
    qda, qdda = as_rate(model, qd, qa, "qd"), as_rate(model, qdd, qa, "qdd")
    return _terms(model, qa, qda, qdda, loads, terms), one


def _kept_sum(t, keep):
    """``Q_D`` of (7) from the terms that ``keep`` (see :func:`parse_zero`) retains: (N, n)."""
    return (np.einsum("nkij,kij->ni", t["QM"], keep["QM"])
            + np.einsum("nkij,kij->ni", t["QS"], keep["QS"])
            + np.einsum("nkih,kih->ni", t["QK"], keep["QK"])
            - np.einsum("nki,ki->ni", t["QG"], keep["QG"])
            - np.einsum("nki,ki->ni", t["QF"], keep["QF"]))


def ablations(model, traj, specs, *, loads=None, terms=None):
    """Drive forces with chosen coefficients or effects set to zero — the dashed curves of
    Figs. 9–11 for any arm: ``{key: {...}}``, one entry per ``specs[key]``.

    ``specs`` maps a key to ``dict(drive=i, zero=[...], label=...)`` (1-based drive; ``zero``
    as in :func:`ablate`).  Each entry returns the spec with ``QD`` (the ablated force of
    drive i, (N,)), ``full`` (the drive force ``D_i``) and the ablation's error relative to the
    drive force's peak and RMS (``error_peak = max|D − D*| / max|D|``,
    ``error_rms = rms(D − D*) / rms(D)``; None when the drive carries no force).  The
    dynamics are evaluated once for all specs (:func:`ablate_many`).

    >>> import lelib
    >>> from lelib.analysis.trajectory import paper_trajectory
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> ab = ablations(arm, paper_trajectory(arm), {'no gravity': dict(drive=3, zero=['g'], label='D3(g = 0)')})
    >>> round(ab['no gravity']['error_peak'], 3)         # the wrist mostly holds m3 up
    0.956
    """
    if not isinstance(specs, dict) or not specs:
        raise TypeError(_("specs: expected a dict {key: dict(drive=i, zero=[...], label=...)}"))
    for k, spec in specs.items():
        d = spec.get("drive") if isinstance(spec, dict) else None
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or not 1 <= d <= model.n:
            raise ValueError(_("specs[{key}]: 'drive' must be a joint number 1..{n}, got {value}").format(
                key=repr(k), n=model.n, value=repr(d)))
    keys = list(specs)
    full, *ablated = (np.atleast_2d(x) for x in
                      ablate_many(model, traj, [[]] + [specs[k]["zero"] for k in keys],
                                  loads=loads, terms=terms))
    out = {}
    for k, abl in zip(keys, ablated):
        spec = specs[k]
        i = spec["drive"] - 1
        abl = abl[:, i]
        d = full[:, i] - abl
        zero = [spec["zero"]] if isinstance(spec["zero"], str) else list(spec["zero"])
        out[k] = dict(spec, zero=zero, QD=abl, full=full[:, i],
                      error_peak=_ratio(np.abs(d).max(), np.abs(full[:, i]).max()),
                      error_rms=_ratio(_rms(d), _rms(full[:, i])))
    return out


def paper_ablations(model, traj, *, loads=None, which=None, terms=None):
    """The paper's dashed curves of Figs. 9–11 — eq. (23) with the printed coefficients zeroed:
    ``{key: {...}}`` for D1*, D1**, D2*, D2**, D3*, D3** (:func:`ablations` of
    :data:`lelib.paper.ABLATIONS`).

    Each entry holds ``drive`` (1-based), ``zero`` (the coefficients set to zero, as
    printed), ``label``, ``QD`` (the ablated drive force, (N,)), ``full`` (the drive force
    ``D_i``), and the error of the ablation relative to the drive force's peak and RMS
    (``error_peak = max|D − D*| / max|D|``, ``error_rms = rms(D − D*) / rms(D)``).
    ``which``: one key or a list of keys (default all six); ``terms`` as in :func:`ablate_many`.

    >>> import lelib
    >>> from lelib.analysis.trajectory import line_trajectory
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> tr = line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5).phase('acceleration')
    >>> ab = paper_ablations(arm, tr)
    >>> ab['D1*']['zero'], round(ab['D1*']['error_peak'], 3)   # neglecting Coriolis on drive 1
    (['k11', 'k12'], 0.306)
    """
    keys = list(ABLATIONS) if which is None else [which] if isinstance(which, str) else list(which)
    for k in keys:
        if k not in ABLATIONS:
            raise ValueError(_("which: unknown ablation {value}; the paper's are {ablations}").format(
                value=repr(k), ablations=", ".join(ABLATIONS)))
    if model.n != 3:
        # D1* zeroes k11, k12 — "no Coriolis" only when n = 3 (K has C(3,2) = 3 columns)
        raise ValueError(_("paper ablations: defined for the paper's 3-joint arm; model {model} has {n} "
                           "joints — use ablate() with your own names").format(model=repr(model.name), n=model.n))
    return ablations(model, traj, {k: ABLATIONS[k] for k in keys}, loads=loads, terms=terms)


# =======================================================================================
# influence figures
# =======================================================================================
def _rms(x, axis=0):
    return np.sqrt(np.mean(np.square(x), axis=axis))


def _ratio(a, b):
    return float(a / b) if b > 0 else None


def influence(model, traj, *, loads=None, terms=None):
    """How much each effect weighs on each drive along a trajectory: a list, one dict per drive.

    For drive i (``'drive'``, 1-based, with its ``'unit'``):

    * ``peak[c] = max_t |Q_c,i(t)|`` and ``rms[c]`` for c in QD, QM, QS, QK, QG, QF;
    * ``share_peak[c] = peak[c] / Σ_c' peak[c']`` and ``share_rms`` likewise, over the five
      terms of (7) (they sum to 1; None when drive i carries no force);
    * ``neglect_error_peak[c] = max_t |Q_D,i − Q_D,i(c = 0)| / max_t |Q_D,i|`` — the error
      made by neglecting effect c, relative to the drive's peak — and ``neglect_error_rms``.

    Use ``traj.phase('acceleration')`` for the paper's acceleration phase; ``terms`` as in
    :func:`ablate_many`.

    >>> import lelib
    >>> from lelib.analysis.trajectory import line_trajectory
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> tr = line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5)
    >>> round(influence(arm, tr)[2]['share_peak']['QG'], 3)      # the wrist mostly holds m3 up
    0.889
    """
    t = _trajectory_terms(model, traj, loads, terms)[0]
    # the effects of (7) per joint: each link's and coefficient's products summed
    parts = {"QM": t["QM"].sum(axis=(1, 3)), "QS": t["QS"].sum(axis=(1, 3)),
             "QK": t["QK"].sum(axis=(1, 3)), "QG": t["QG"].sum(axis=1), "QF": t["QF"].sum(axis=1)}
    parts["QD"] = parts["QM"] + parts["QS"] + parts["QK"] - parts["QG"] - parts["QF"]
    out = []
    for i in range(model.n):
        peak = {c: float(np.abs(v[:, i]).max()) for c, v in parts.items()}
        rms = {c: float(_rms(v[:, i])) for c, v in parts.items()}
        sp_, sr_ = sum(peak[c] for c in EFFECTS), sum(rms[c] for c in EFFECTS)
        out.append(dict(
            drive=i + 1, unit=force_unit(model, i + 1), peak=peak, rms=rms,
            share_peak={c: _ratio(peak[c], sp_) for c in EFFECTS},
            share_rms={c: _ratio(rms[c], sr_) for c in EFFECTS},
            neglect_error_peak={c: _ratio(peak[c], peak["QD"]) for c in EFFECTS},
            neglect_error_rms={c: _ratio(rms[c], rms["QD"]) for c in EFFECTS},
        ))
    return out



def link_shares(model, traj, *, loads=None, ks=None):
    """Which links load each drive along a trajectory — the per-link kinetostatic balance (7)
    (:attr:`lelib.Kinetostatics.links`): a list, one dict per drive.

    For drive i (``'drive'``, 1-based, with its ``'unit'``), over the links k = 1…n
    (link k loads drive i only if k ≥ i: section 2):

    * ``peak``, ``t_peak`` — ``max_t |Q_D,i|`` and when it occurs;
    * ``at_peak[k]`` — link k's part of Q_D,i at that instant, as a signed fraction of it
      (the fractions sum to 1; a negative one is a link that relieves the drive);
    * ``share_peak[k] = max_t |Q_D,i^k| / Σ_k' max_t |Q_D,i^k'|`` — the share of link k's own
      peak (None when drive i carries no force).

    ``ks``: the decomposition :func:`drive_forces` already made of ``traj`` (with ``loads``),
    so that it is not made twice.

    >>> import lelib
    >>> from lelib.analysis.trajectory import paper_trajectory
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> s = link_shares(arm, paper_trajectory(arm))
    >>> [round(x, 3) for x in s[1]['at_peak']], s[2]['share_peak']   # the slide; the wrist
    ([0.0, 0.978, 0.022], [0.0, 0.0, 1.0])
    """
    q, qd, qdd = _qqdqdd(model, traj)
    if qd is None:
        raise ValueError(_("traj: link shares need q, q̇ and q̈ — pass a Trajectory or (q, qd, qdd)"))
    if ks is None:
        ks = kinetostatics(model, q, qd, qdd, loads)
    QD, L = np.atleast_2d(ks.QD), ks.links["QD"]
    L = L[None] if L.ndim == 2 else L                     # (N, links, n)
    t = getattr(traj, "t", None)
    out = []
    for i in range(model.n):
        a = int(np.argmax(np.abs(QD[:, i])))
        peak = float(abs(QD[a, i]))
        pk = np.abs(L[:, :, i]).max(axis=0)
        out.append(dict(
            drive=i + 1, unit=force_unit(model, i + 1), peak=peak,
            t_peak=None if t is None else float(t[a]),
            at_peak=[float(x) / float(QD[a, i]) if peak > 0 else None for x in L[a, :, i]],
            share_peak=[_ratio(x, pk.sum()) for x in pk],
        ))
    return out
