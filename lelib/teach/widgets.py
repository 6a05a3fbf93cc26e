"""Interactive explorers for the course (ipywidgets + matplotlib on ipympl's canvas).

Every explorer is a small class: its controls are attributes (``sliders``, ``name``, …),
``update()`` recomputes through lelib's batched numeric path, stores what it computed in
``data`` and refreshes the figure ``fig`` on the interactive canvas ``canvas``
(:class:`lelib.viz.live.LiveFigure`: 3-D views turn and zoom with the mouse).  Displaying
the explorer in a notebook shows ``widget``.  Tests set a control's value and read
``data``::

    ex = PoseExplorer('paper-3dof')
    ex.sliders[2].value = 0.5         # q3 — observers call update()
    ex.data['coms'][2]                # where the point mass went

Fast refreshes: the figure is built once (axes, ticks, labels, legends) and a refresh
moves its curves, bodies and markers in place and redraws only them (blitting).  Axes whose
limits follow the data keep their ticks at the same pixels
(:class:`lelib.viz.live.LadderAxis`): new limits change only the tick labels, still a blit.
A motion's joint path is solved once per line, time law and lengths; a new duration retimes
it (:meth:`lelib.analysis.trajectory.Trajectory.retimed`) and rescales the inertial part of
the drive forces, which the same path makes exactly ∝ 1/T².  Models with parameters on sliders are
evaluated by generated code with the parameters as arguments
(:func:`lelib.compiled.compile_model` with ``params='arguments'``), not by a new
``Model.numeric()`` per refresh.  Sliders use ``continuous_update=False``: the figure is
refreshed when a slider is released.

Errors never leave an explorer stale without saying so: whatever a refresh raises is
caught, written in the status line ``status`` (empty when all is well) and the figure is
veiled with "NOT CURRENT" until a refresh succeeds.

=====================  ==============================================================
``PoseExplorer``       pose a model with joint sliders, see it in 3-D (a planar arm in
                       2-D); A_0,k (5) and M, S, K, Q_G at the pose
``BodyExplorer``       a body's pseudo-inertia H and its equivalent box
``CoefficientExplorer``  one coefficient against one joint variable, per-link parts
``SurfaceExplorer``    a coefficient over two joint variables in 3-D, critical points
                       marked (Figs. 12–15)
``TrajectoryExplorer``   the straight-line motion, q(t), Q_D(t) (Figs. 2–3)
``AblationExplorer``   duration, masses, lengths → the share of each inertial effect in
                       each drive and the paper's ablations (Figs. 9–11), live
``DesignExplorer``     an alternative design or motion against a baseline: peak forces
=====================  ==============================================================
"""
from __future__ import annotations

import html
from collections import OrderedDict

import numpy as np
import sympy as sp

from .. import dynamics, paper
from ..i18n import N_, gettext as _, ngettext, unit as unit_text
from ..paper import ABLATIONS
from ..analysis.ablation import EFFECT_NAMES, force_unit, influence, paper_ablations, pick
from ..models import load_model
from ..notation import coefficient_name, coefficient_unit, drive_name, pairs, parse_name, time_label
from ..viz.armview import (ArmArtists, LabelLayer, arm_geometry, frame_view, joint_ranges,
                           plane_of_motion, view_limits)
from ..viz.live import LadderAxis, LiveFigure, nice_limits

__all__ = ["PoseExplorer", "BodyExplorer", "CoefficientExplorer", "SurfaceExplorer",
           "TrajectoryExplorer", "AblationExplorer", "DesignExplorer", "DEFAULT_RANGES",
           "format_number"]

#: slider ranges of the joints per model (others: ±π for revolute joints)
DEFAULT_RANGES = {"paper-3dof": paper.EXPLORER_RANGES}

#: a value this small against the size of its kind (|x| ≤ ZERO · scale) is a rounding residue
ZERO = 1e-10


def _widgets():
    import ipywidgets as w
    return w


def format_number(x, scale=None, digits=4):
    """A number as a student reads it: rounding residues print as 0.

    ``x`` is shown as 0 when ``|x| ≤ ZERO · scale`` (``scale``: the size of the values of its
    kind, e.g. the largest entry of the same matrix; without one, ``|x| ≤ 1e-12``).

    >>> format_number(-1.967e-16, 0.5), format_number(0.123456, 0.5), format_number(2e-16)
    ('0', '0.1235', '0')
    """
    x = float(x)
    if not np.isfinite(x):
        return str(x)
    tol = 1e-12 if scale is None else ZERO * abs(float(scale))
    if abs(x) <= tol:
        return "0"
    return f"{x:.{digits}g}"


def _esc(x):
    return html.escape(str(x))


def _models(model, params):
    """(symbolic-or-numeric model, numeric model) from a name, a Model and overrides."""
    m = load_model(model) if not hasattr(model, "links") else model
    names = {p.name for p in m.parameters}
    unknown = sorted(set(params) - names)
    if unknown:
        raise ValueError(_("parameters: {unknown} are not parameters of model {model}; its parameters "
                           "are {names}").format(unknown=unknown, model=repr(m.name),
                                                 names=sorted(names) or _("none (it is numeric)")))
    return m, (m.numeric(params) if not m.is_numeric or params else m)


def _choice(field, value, options):
    """``value`` if it is one of ``options``, else a ValueError naming the field and the choices."""
    if value not in options:
        raise ValueError(_("{field}: expected one of {options}, got {value}").format(
            field=field, options=list(options), value=repr(value)))
    return value


def _q_label(model, i):
    return f"q{i + 1} [{unit_text('rad' if model.kinds[i] == 'revolute' else 'm')}]"


def _slider(desc, lo, hi, value, step=None):
    w = _widgets()
    value = float(value)
    lo, hi = min(lo, value), max(hi, value)          # widen rather than clip a start value
    step = step or (hi - lo) / 200
    return w.FloatSlider(value=value, min=lo, max=hi, step=step,
                         description=desc, continuous_update=False, readout_format=".3g",
                         style={"description_width": "initial"})


def _param_sliders(model, names, values):
    """Sliders for model parameters (``'m3'``, ``'l3'`` …): 0.1× … 3× the default value."""
    out = {}
    for name in names or ():
        if name not in {p.name for p in model.parameters}:
            raise ValueError(_("params: {name} is not a parameter of model {model}; its parameters are "
                               "{names}").format(name=repr(name), model=repr(model.name),
                                                 names=[p.name for p in model.parameters]))
        s = model.symbol(name)
        v0 = float(values.get(name, model.defaults.get(s, 1.0)))
        unit = {"m": "kg", "l": "m", "R": "m", "a": "m", "g": "m/s²"}.get(name[0], "")
        out[name] = _slider(f"{name} [{unit_text(unit)}]" if unit else name, 0.1 * v0, 3 * v0, v0)
    return out


def _matrix_html(A, rows=None, cols=None, scale=None):
    A = np.atleast_2d(np.asarray(A, float))
    scale = np.abs(A).max() if scale is None else scale
    h = ["<table style='font-family:monospace;border-collapse:collapse'>"]
    if cols:
        h.append("<tr><td></td>" + "".join(f"<th style='padding:0 6px'>{c}</th>" for c in cols) + "</tr>")
    for r, row in enumerate(A):
        head = f"<th style='padding:0 6px'>{rows[r]}</th>" if rows else ""
        h.append("<tr>" + head + "".join(
            f"<td style='padding:0 6px;text-align:right'>{format_number(x, scale)}</td>"
            for x in row) + "</tr>")
    return "".join(h) + "</table>"


# =======================================================================================
# evaluation: generated code with the parameters as arguments, or the direct path
# =======================================================================================
_COMPILED_OUTPUTS = ("M", "S", "K", "QG", "QD", "M_links", "S_links", "K_links", "QG_links")


class _Dynamics:
    """M, S, K, Q_G (and per-link parts, Q_D) of a model at parameter values from sliders.

    With parameters on sliders the model is compiled once with its parameters as
    arguments (:func:`lelib.compiled.compile_model`, ``params='arguments'``; the code is
    cached on disk), so a refresh never builds a new numeric model; without, the fixed
    numeric model goes through the direct batched path.
    """

    def __init__(self, model, numeric, sliders):
        self.model, self.numeric, self.sliders = model, numeric, sliders
        self.compiled = None
        if sliders:
            from ..compiled import compile_model
            key = ("lelib.teach.widgets", _COMPILED_OUTPUTS)
            if key not in model.cache:
                model.cache[key] = compile_model(model, _COMPILED_OUTPUTS, params="arguments")
            self.compiled = model.cache[key]

    def values(self):
        return {k: float(s.value) for k, s in self.sliders.items()}

    def terms(self, Q, per_link=True):
        """DynamicsTerms (batch axis first) at configurations Q (N, n)."""
        if self.compiled is not None:
            return self.compiled.terms(Q, per_link=per_link, **self.values())
        return dynamics.dynamics_terms(self.numeric, Q, per_link=per_link)

    def Q_D(self, q, qd, qdd):
        if self.compiled is not None:
            return self.compiled.Q_D(q, qd, qdd, **self.values())
        return dynamics.Q_D(self.numeric, q, qd, qdd)


def _values_of(terms, name, n):
    """The values (N,) of a coefficient or of a sum of them in batched terms."""
    return sum(pick(terms, parse_name(p.strip(), n)) for p in name.split("+"))


def _per_link(names, n):
    """Whether any of these names (sums allowed) is a per-link coefficient (m311 …)."""
    return any(parse_name(p.strip(), n).link is not None for nm in names for p in nm.split("+"))


def _nonzero_names(model, numeric):
    """The coefficients of eqs. (2)–(4) and Q_G that are not identically zero, by name, in the
    order of :func:`lelib.dynamics.coefficients` (per link, totals, gravity) — found
    numerically at random configurations (and random parameter values for a symbolic
    model), so that no symbolic expansion is needed for a big arm."""
    rng = np.random.default_rng(1)
    n = model.n
    Q = rng.uniform(-np.pi, np.pi, (24, n))
    mn = numeric
    if not model.is_numeric:
        vals = {p.name: float(model.defaults.get(p, 1.0)) * rng.uniform(0.7, 1.4) for p in model.parameters}
        mn = model.numeric(vals)
    t = dynamics.dynamics_terms(mn, Q, per_link=True)
    scale = max(np.abs(t.M).max(), np.abs(t.QG).max(), 1e-300)
    out = []
    npair = len(pairs(n))
    for kind, arr, cols in (("m", t.M_links, n), ("s", t.S_links, n), ("k", t.K_links, npair)):
        for k in range(n):
            for i in range(n):
                for j in range(cols):
                    if not (kind == "m" and j < i) and np.abs(arr[:, k, i, j]).max() > 1e-9 * scale:
                        out.append(coefficient_name(kind, i + 1, j + 1, link=k + 1, n=n))
    for kind, arr, cols in (("m", t.M, n), ("s", t.S, n), ("k", t.K, npair)):
        for i in range(n):
            for j in range(cols):
                if not (kind == "m" and j < i) and np.abs(arr[:, i, j]).max() > 1e-9 * scale:
                    out.append(coefficient_name(kind, i + 1, j + 1, n=n))
    out += [f"QG{i + 1}" for i in range(n) if np.abs(t.QG[:, i]).max() > 1e-9 * scale]
    return out


def _scale_of(terms, name):
    """The size of the values of a coefficient's kind at these configurations (for rounding)."""
    c = parse_name(name.split("+")[0].strip(), terms.M.shape[-1])
    arr = {"m": terms.M, "s": terms.S, "k": terms.K, "QG": terms.QG}[c.kind]
    return float(max(np.abs(arr).max(), np.abs(terms.M).max() * 1e-3, 1e-300))


# =======================================================================================
class _Explorer:
    """Shared plumbing: the live figure, wiring, the status line, display."""

    dpi = 80

    def _setup(self, controls, figsize):
        w = _widgets()
        self.live = LiveFigure(figsize, dpi=self.dpi)
        self.fig = self.live.fig
        self.canvas = self.live.canvas
        self.status = w.HTML()
        self.data = {}
        self.updates = 0
        self.error = None
        self._built = None
        for c in controls:
            c.observe(self._changed, names="value")

    def _changed(self, change):
        self.update()

    # the layout (axes, legends) depends on these choices; a change rebuilds the figure
    def _layout_key(self):
        return ()

    def _build(self):
        raise NotImplementedError

    def _show(self):
        """Move the artists to ``data``; returns the axes whose static parts (limits, ticks)
        changed and must be redrawn (empty: a blit is enough), or True for the whole figure."""
        raise NotImplementedError

    def update(self):
        """Recompute and refresh; returns the figure.  Any error shows in ``status`` and
        veils the figure as not current.  The new picture goes to the browser before the new
        tables and readouts (they are held until it is sent): it is what a student watches."""
        from contextlib import ExitStack
        w = _widgets()
        with ExitStack() as hold:
            for v in list(vars(self).values()):
                if isinstance(v, w.HTML | w.HTMLMath):
                    hold.enter_context(v.hold_sync())
            return self._update()

    def _update(self):
        try:
            self._compute()
            key = self._layout_key()
            full = key != self._built
            if full:
                self._built = None
                self.live.clear()
                self._build()
                self._built = key
            redraw = self._show()
        except Exception as e:                     # every error is shown, none escapes
            self._fail(e)
            return self.fig
        self.error = None
        self.status.value = ""
        self.live.mark_current()
        self.live.refresh(full=full or redraw is True, axes=() if redraw is True else redraw)
        self.updates += 1
        return self.fig

    def _fail(self, e):
        msg = str(e) if isinstance(e, (ValueError, TypeError)) else f"{type(e).__name__}: {e}"
        self.error = msg
        self.status.value = ("<div style='color:#b00000;border-left:4px solid #b00000;padding:2px 6px'>"
                             + _("<b>Not updated</b> (the figure shows the last good input): {message}").format(
                                 message=_esc(msg)) + "</div>")
        try:
            self.live.mark_stale(_("see the message beside the controls"))
            self.live.refresh()
        except Exception:                          # the veil is a courtesy; the message is not
            pass

    def png(self):
        """The figure as shown now (PNG bytes)."""
        return self.live.png()

    def _repr_mimebundle_(self, **kw):
        return self.widget._repr_mimebundle_(**kw)


def _finite_range(*arrays):
    v = np.concatenate([np.ravel(a) for a in arrays])
    v = v[np.isfinite(v)]
    return (float(v.min()), float(v.max())) if v.size else (-1.0, 1.0)


# =======================================================================================
class PoseExplorer(_Explorer):
    """Pose a model with one slider per joint and see it drawn in 3-D (a planar arm in 2-D).

    Parameters
    ----------
    model : name or Model (symbolic models get their documented defaults)
    q : initial configuration (default zeros, clipped into the ranges)
    ranges : ``{'q2': (lo, hi)}`` slider ranges (defaults: :data:`DEFAULT_RANGES`, ±π)
    readout : which quantities to tabulate at the pose: any of ``'A'`` (A_0,k of eq. (5)
        for the link chosen in ``link``), ``'M'``, ``'S'``, ``'K'``, ``'QG'``
    velocities : draw ``∂p/∂q_i = ∂A_0,n/∂q_i p̃`` at the last body's centre of mass p —
        the velocity of p per unit rate of joint i (D-insertion, section 1)
    triads : draw every link frame's axes
    params : parameter overrides, e.g. ``m3=3.0``

    ``data`` holds the geometry of :func:`lelib.viz.armview.arm_geometry` plus the readout.
    The 3-D view turns with the mouse (left drag), zooms (wheel, right drag) and pans
    (middle drag).
    """

    def __init__(self, model="paper-3dof", q=None, *, ranges=None, readout=("A",),
                 velocities=False, triads=True, figsize=(6.0, 5.0), **params):
        w = _widgets()
        self.model, self.numeric = _models(model, params)
        mn = self.numeric
        rg = dict(DEFAULT_RANGES.get(mn.name, {}))
        rg.update(ranges or {})
        self.ranges = joint_ranges(mn, rg)
        self.plane = plane_of_motion(mn, self.ranges)
        self.limits = view_limits(mn, self.ranges)
        q0 = np.zeros(mn.n) if q is None else np.asarray(q, float)
        if q0.shape != (mn.n,) or not np.all(np.isfinite(q0)):
            raise ValueError(ngettext("q: expected {n} finite joint value for model {model}, got {q}",
                                      "q: expected {n} finite joint values for model {model}, got {q}",
                                      mn.n).format(n=mn.n, model=repr(mn.name), q=repr(q)))
        self.sliders = [_slider(_q_label(mn, i), lo, hi, q0[i]) for i, (lo, hi) in enumerate(self.ranges)]
        self.readout = tuple(readout)
        unknown = set(self.readout) - {"A", "M", "S", "K", "QG"}
        if unknown:
            raise ValueError(_("readout: unknown {names}; use 'A', 'M', 'S', 'K', 'QG'").format(
                names=sorted(unknown)))
        self.link = w.Dropdown(options=[(f"A_0,{k}", k) for k in range(1, mn.n + 1)], value=mn.n,
                               description=_("frame"))
        self.velocities = w.Checkbox(value=velocities, description=_("∂p/∂q_i arrows"))
        self.triads = w.Checkbox(value=triads, description=_("frame axes"))
        self.table = w.HTML()
        self._setup(self.sliders + [self.link, self.velocities, self.triads], figsize)
        controls = [w.HTML(_("<b>Joint variables</b>"))] + self.sliders + [self.triads, self.velocities]
        if "A" in self.readout:
            controls.append(self.link)
        self.widget = w.HBox([w.VBox(controls + [self.status, self.table]), self.canvas])
        self.update()

    @property
    def q(self):
        return np.array([s.value for s in self.sliders])

    def _compute(self):
        from ..kinematics import twists
        mn, q = self.numeric, self.q
        d = arm_geometry(mn, q)
        if self.velocities.value:
            k = max(i for i in range(mn.n) if np.isfinite(d["coms"][i]).all())
            p = np.append(d["coms"][k], 1.0)
            Dl = twists(mn, q)                           # ∂A_0,k/∂q_i = Δ_i A_0,k (i ≤ k)
            d["dp"] = np.array([(Dl[i] @ p)[:3] if i <= k else np.zeros(3) for i in range(mn.n)])
            d["dp_link"] = k + 1
        if set(self.readout) & {"M", "S", "K", "QG"}:
            d.update({key: v for key, v in dynamics.dynamics_terms(mn, q).arrays().items() if key != "h"})
        self.data = d

    def _build(self):
        from matplotlib.lines import Line2D
        mn, lo, hi = self.numeric, *self.limits
        if self.plane is None:
            ax = self.fig.add_axes((0.0, 0.03, 0.92, 0.92), projection="3d")
            frame_view(ax, lo, hi, zoom=1.05)
            ax.set_xlabel(_("x₀ [m]")); ax.set_ylabel(_("y₀ [m]")); ax.set_zlabel(_("z₀ [m]"))
        else:
            ax = self.fig.add_axes((0.13, 0.1, 0.84, 0.8))
            i, j = self.plane
            frame_view(ax, lo[[i, j]], hi[[i, j]])
            ax.set_xlabel(f"{'xyz'[i]}₀ [{unit_text('m')}]"); ax.set_ylabel(f"{'xyz'[j]}₀ [{unit_text('m')}]")
            ax.grid(alpha=0.3)
        for a in (ax.xaxis, ax.yaxis) + ((ax.zaxis,) if self.plane is None else ()):
            a.set_major_locator(_locator())
        self.ax = ax
        self.labels = LabelLayer(ax)
        self.arm = ArmArtists(ax, mn, plane=self.plane, triads=True, labels=self.labels,
                              size=float((hi - lo).max()))
        self.live.animate(*self.arm.artists)
        nan = np.full(5, np.nan)
        mk = (lambda: ax.plot(nan, nan, nan, color="k", lw=1.5)[0]) if self.plane is None else \
            (lambda: ax.plot(nan, nan, color="k", lw=1.5)[0])
        self.arrows = [self.live.animate(mk()) for _ in range(mn.n)]
        self.arrow_labels = [self.labels.add(f"∂p/∂q{i + 1}", "k") for i in range(mn.n)]
        handles = self.arm.handles + [Line2D([], [], color="k", lw=1.5,
                                             label=_("∂p/∂qᵢ: velocity of p per unit q̇ᵢ"))]
        ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.8)
        ax.set_title(mn.name, fontsize=10)

    def _show(self):
        mn, d = self.numeric, self.data
        self.arm.show(d, triads=self.triads.value)
        size = float((self.limits[1] - self.limits[0]).max())
        dims = [0, 1, 2] if self.plane is None else list(self.plane)
        on = "dp" in d
        for i, (ln, lab) in enumerate(zip(self.arrows, self.arrow_labels)):
            v = d["dp"][i] if on else np.zeros(3)
            show = on and np.linalg.norm(v) > 1e-12
            ln.set_visible(show)
            self.labels.move(lab, None, visible=False)
            if not show:
                continue
            p = d["coms"][d["dp_link"] - 1]
            scale = 0.25 * size / max(np.linalg.norm(d["dp"], axis=1).max(), 1e-12)
            P = _arrow(p, scale * v, dims)
            if self.plane is None:
                ln.set_data_3d(*P.T)
            else:
                ln.set_data(P[:, 0], P[:, 1])
            tip = (p + scale * v)[dims]
            self.labels.move(lab, tip, (scale * v)[dims])
        parts = [f"<b>q</b> = ({', '.join(format_number(x) for x in self.q)})"]
        names = [f"q{i + 1}" for i in range(mn.n)]
        if "A" in self.readout:
            k = self.link.value
            parts.append(f"<b>A<sub>0,{k}</sub></b> " + _eq(5) + _matrix_html(d["frames"][k - 1]))
        scale = max(np.abs(d["M"]).max(), 1e-300) if "M" in d else None
        if "M" in self.readout:
            parts.append("<b>M</b> " + _eq(2) + _matrix_html(d["M"], names, names, scale))
        if "S" in self.readout:
            parts.append("<b>S</b> " + _eq(3) + ", " + _("columns") + " q̇<sub>j</sub>²"
                         + _matrix_html(d["S"], names, names, scale))
        if "K" in self.readout:
            parts.append("<b>K</b> " + _eq(4) + ", " + _("columns") + " q̇<sub>l</sub>q̇<sub>t</sub>"
                         + _matrix_html(d["K"], names, [f"{l}{t}" for l, t in pairs(mn.n)], scale))
        if "QG" in self.readout:
            parts.append("<b>Q<sub>G</sub></b>" + _matrix_html(d["QG"][None], None, names))
        self.table.value = "<br>".join(parts)
        return []


def _eq(number):
    """``(eq. 5)``: a reference to the paper's equation, as the current language writes it."""
    return _("(eq. {number})").format(number=number)


def _locator():
    from matplotlib.ticker import MaxNLocator
    return MaxNLocator(4)


def _arrow(p, v, dims):
    """Polyline of an arrow from p along v (3-D), in the coordinates ``dims``: shaft, then
    a head of two short strokes."""
    p, v = np.asarray(p, float), np.asarray(v, float)
    L = np.linalg.norm(v)
    u = v / L
    e = np.zeros(3)
    e[dims[-1] if len(dims) == 2 else int(np.argmin(np.abs(u)))] = 1.0
    if len(dims) == 2:                                  # the head in the picture's plane
        e = np.zeros(3)
        e[dims[0]], e[dims[1]] = -u[dims[1]], u[dims[0]]
    side = np.cross(u, e) if len(dims) == 3 else e
    side /= max(np.linalg.norm(side), 1e-12)
    tip, h = p + v, 0.18 * L
    P = np.array([p, tip, tip - h * u + 0.5 * h * side, tip, tip - h * u - 0.5 * h * side])
    return P[:, dims]


# =======================================================================================
_BODY_KINDS = {
    # kind: (constructor name, [(parameter, default)], has origin choice)
    "point": ("point_mass", [("m", 2.0), ("x", 0.25)], False),
    "rod": ("slender_rod", [("m", 1.0), ("l", 0.5)], True),
    "tube": ("thin_tube", [("m", 8.0), ("R", 0.08), ("l", 0.6)], True),
    "cylinder": ("solid_cylinder", [("m", 8.0), ("R", 0.08), ("l", 0.6)], True),
    "bar": ("box", [("m", 4.0), ("l", 0.6), ("a", 0.06), ("x", 0.0)], False),
    "sphere": ("sphere", [("m", 1.0), ("R", 0.1)], False),
}
#: the body kinds as a legend names them (translated where they are said)
_BODY_NAMES = (N_("point"), N_("rod"), N_("tube"), N_("cylinder"), N_("bar"), N_("sphere"))
#: where a body's frame sits on its axis (translated where they are shown)
_ORIGINS = (N_("center"), N_("start"), N_("end"))


def _body(kind, vals, origin, sym=False):
    """The lelib primitive for ``kind`` with values (or symbols) — the body the explorer shows."""
    from .. import bodies
    v = {k: (sp.Symbol(k, positive=True) if k != "x" else sp.Symbol("x", real=True)) if sym else vals[k]
         for k in vals}
    if kind == "point":
        return bodies.point_mass(v["m"], (v["x"], 0, 0))
    if kind == "rod":
        return bodies.slender_rod(v["m"], v["l"], axis="x", origin=origin)
    if kind == "tube":
        return bodies.thin_tube(v["m"], v["R"], v["l"], axis="z", origin=origin)
    if kind == "cylinder":
        return bodies.solid_cylinder(v["m"], v["R"], v["l"], axis="z", origin=origin)
    if kind == "bar":
        return bodies.box(v["m"], (v["l"], v["a"], v["a"]), center=(v["x"], 0, 0))
    return bodies.sphere(v["m"], v["R"])


def _shape_faces(kind, v, origin):
    """Quadrilaterals (F, 4, 3) of a body's true shape (tube, cylinder, sphere), or None."""
    if kind in ("tube", "cylinder"):
        z0 = {"center": -v["l"] / 2, "start": 0.0, "end": -v["l"]}[origin]
        th = np.linspace(0, 2 * np.pi, 33)
        c, s = v["R"] * np.cos(th), v["R"] * np.sin(th)
        a, b = np.c_[c[:-1], s[:-1]], np.c_[c[1:], s[1:]]
        lo, hi = np.full((32, 1), z0), np.full((32, 1), z0 + v["l"])
        return np.stack([np.c_[a, lo], np.c_[b, lo], np.c_[b, hi], np.c_[a, hi]], axis=1)
    if kind == "sphere":
        u, t = np.linspace(0, 2 * np.pi, 21), np.linspace(0, np.pi, 11)
        P = v["R"] * np.stack([np.outer(np.sin(t), np.cos(u)), np.outer(np.sin(t), np.sin(u)),
                               np.outer(np.cos(t), np.ones_like(u))], -1)
        return np.stack([P[:-1, :-1], P[:-1, 1:], P[1:, 1:], P[1:, :-1]], axis=2).reshape(-1, 4, 3)
    return None


class BodyExplorer(_Explorer):
    """A body's 4×4 pseudo-inertia ``H = ∫ r rᵀ dm`` (section 1), symbolic and numeric.

    ``kind``: ``'point'`` (a mass at x on the x axis), ``'rod'`` (along x), ``'tube'`` and
    ``'cylinder'`` (along z), ``'bar'`` (edges l × a × a, centre at x), ``'sphere'``.
    The figure shows the body and its equivalent box (the uniform box with the same H).
    """

    def __init__(self, kind="tube", *, figsize=(5.2, 4.6)):
        w = _widgets()
        self.kind = w.Dropdown(options=[(_(k), k) for k in _BODY_KINDS], value=_choice("kind", kind, _BODY_KINDS),
                               description=_("body"))
        self.origin = w.Dropdown(options=[(_(o), o) for o in _ORIGINS], value="start",
                                 description=_("frame at"))
        self.sliders = {}
        for kd, (_kd, ps, _fn) in _BODY_KINDS.items():
            for p, v in ps:
                if p not in self.sliders:
                    lo, hi = (0.1, 20.0) if p == "m" else ((-0.5, 0.5) if p == "x" else (0.01, 1.0))
                    unit = "kg" if p == "m" else "m"
                    self.sliders[p] = _slider(f"{p} [{unit_text(unit)}]", lo, hi, v)
        self.H_sym = w.HTMLMath()
        self.H_num = w.HTML()
        self.box = w.VBox()
        self._symbolic = {}
        self._setup([self.kind, self.origin] + list(self.sliders.values()), figsize)
        self.kind.observe(self._relayout, names="value")
        self.widget = w.HBox([w.VBox([self.kind, self.box, self.status, self.H_sym, self.H_num]),
                              self.canvas])
        self._relayout()
        self.update()

    def _relayout(self, *_):
        _, ps, has_origin = _BODY_KINDS[self.kind.value]
        ctl = [self.sliders[p] for p, _ in ps] + ([self.origin] if has_origin else [])
        self.box.children = ctl

    def _values(self):
        return {p: self.sliders[p].value for p, _ in _BODY_KINDS[self.kind.value][1]}

    def _compute(self):
        kind, origin = self.kind.value, self.origin.value
        vals = self._values()
        H = np.array(_body(kind, vals, origin).H.evalf().tolist(), dtype=float)
        if (kind, origin) not in self._symbolic:       # the same for every slider value
            self._symbolic[kind, origin] = _body(kind, vals, origin, sym=True).H
        self.data = {"kind": kind, "values": vals, "H": H, "H_symbolic": self._symbolic[kind, origin]}

    def _layout_key(self):
        return (self.kind.value,)

    def _build(self):
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection
        kind = self.kind.value
        ax = self.fig.add_axes((0.0, 0.0, 1.0, 0.95), projection="3d")
        self.ax = ax
        handles = []
        self.shape = self.rod = None
        if kind in ("tube", "cylinder", "sphere"):
            self.shape = Poly3DCollection(np.zeros((1, 4, 3)), facecolor="tab:blue", edgecolor="none",
                                          alpha=0.3)
            ax.add_collection3d(self.shape)
            handles.append(Patch(color="tab:blue", alpha=0.4, label=_("{kind} (true shape)").format(kind=_(kind))))
        elif kind == "rod":
            self.rod = ax.plot([0, 0], [0, 0], [0, 0], color="tab:blue", lw=3)[0]
            handles.append(Line2D([], [], color="tab:blue", lw=3, label=_("rod (true shape)")))
        self.ebox = Poly3DCollection(np.zeros((6, 4, 3)), facecolor="tab:orange", edgecolor="tab:orange",
                                     alpha=0.25, linewidths=0.8)
        ax.add_collection3d(self.ebox)
        handles.append(Patch(color="tab:orange", alpha=0.4, label=_("equivalent box (same H)")))
        self.com = ax.plot([0], [0], [0], "o", color="k", ms=5)[0]
        handles.append(Line2D([], [], ls="", marker="o", color="k", label=_("centre of mass")))
        self.frame = [ax.plot([0, 0], [0, 0], [0, 0], color=c, lw=1.5)[0] for c in "rgb"]
        handles.append(Line2D([], [], color="r", label=_("link frame x, y, z (r, g, b)")))
        self.live.animate(*[a for a in (self.shape, self.rod, self.ebox, self.com, *self.frame) if a is not None])
        ax.set_box_aspect((1, 1, 1), zoom=1.1)
        ax.set_xlabel(_("x [m]")); ax.set_ylabel(_("y [m]")); ax.set_zlabel(_("z [m]"))
        for a in (ax.xaxis, ax.yaxis, ax.zaxis):
            a.set_major_locator(_locator())
        ax.legend(handles=handles, loc="upper left", fontsize=7)
        ax.set_title(_("{kind} and its equivalent box").format(kind=_(kind)), fontsize=10)
        self._half = None

    def _show(self):
        from ..viz.armview import BOX_FACES, equivalent_box
        d = self.data
        kind, v, origin = d["kind"], d["values"], self.origin.value
        self.H_sym.value = "$$H = " + sp.latex(d["H_symbolic"]) + "$$"
        self.H_num.value = (_("<b>H</b> at m = {m}").format(m=f"{format_number(v['m'])} {unit_text('kg')}")
                            + f" [{unit_text('kg·m², kg·m, kg')}]"
                            + _matrix_html(d["H"]))
        faces = _shape_faces(kind, v, origin)
        if self.shape is not None:
            self.shape.set_verts(faces)
        if self.rod is not None:
            x0 = {"center": -v["l"] / 2, "start": 0.0, "end": -v["l"]}[origin]
            self.rod.set_data_3d([x0, x0 + v["l"]], [0, 0], [0, 0])
        V = equivalent_box(d["H"])
        c = d["H"][:3, 3] / d["H"][3, 3]
        self.ebox.set_visible(np.ptp(V, axis=0).max() > 1e-9)
        self.ebox.set_verts([V[list(f)] for f in BOX_FACES])
        self.com.set_data_3d([c[0]], [c[1]], [c[2]])
        pts = np.concatenate([V, c[None], np.zeros((1, 3))] + ([faces.reshape(-1, 3)] if faces is not None else []))
        ext = float(np.abs(pts).max()) * 1.1 or 0.1
        (a, b), changed = nice_limits(-ext, ext, None if self._half is None else (-self._half, self._half),
                                      pad=0.0, fill=0.5)
        if changed:
            self._half = b
            self.ax.set_xlim3d(-b, b); self.ax.set_ylim3d(-b, b); self.ax.set_zlim3d(-b, b)
        for ax_, ln in zip(np.eye(3), self.frame):
            ln.set_data_3d(*zip((0, 0, 0), 0.5 * self._half * ax_))
        return [self.ax] if changed else []


# =======================================================================================
class _CoefficientBase(_Explorer):
    def _init_model(self, model, name, params, ranges, names):
        w = _widgets()
        self.model, self.numeric = _models(model, {})
        if self.model.is_numeric:
            params = ()
        self.param_sliders = _param_sliders(self.model, params, {})
        mn = self.numeric
        self.dyn = _Dynamics(self.model, mn, self.param_sliders)
        rg = dict(DEFAULT_RANGES.get(mn.name, {}))
        rg.update(ranges or {})
        self.ranges = joint_ranges(mn, rg)
        if names is None:
            names = _nonzero_names(self.model, mn)
        for nm in names:
            parse_name(nm, mn.n)
        if name not in names:
            raise ValueError(_("name: {name} is not among the offered coefficients {names}").format(
                name=repr(name), names=names))
        self.name = w.Dropdown(options=names, value=name, description=_("coefficient"))
        self.expr = w.HTMLMath()
        self.readout = w.HTML()
        self._expressions = {}
        return mn

    def _latex(self):
        """The coefficient's expression (symbolic in the parameters), when it is short."""
        name = self.name.value
        if name not in self._expressions:
            from ..viz.plots import tex_name
            if self.model.n > 3:
                self._expressions[name] = _("{name}: the expression of a {n}-joint arm is too long to show "
                                            "here — see its values").format(name=tex_name(name), n=self.model.n)
            else:
                e = dynamics.coefficient(self.model, name)
                self._expressions[name] = f"$${tex_name(name).strip('$')} = {sp.latex(e)}$$"
        return self._expressions[name]

    def _sliders_for(self, mn):
        q0 = [0.5 * (lo + hi) if lo > 0 or hi < 0 else 0.0 for lo, hi in self.ranges]
        return [_slider(_q_label(mn, i), lo, hi, q0[i]) for i, (lo, hi) in enumerate(self.ranges)]

    @property
    def q(self):
        return np.array([s.value for s in self.sliders])


class CoefficientExplorer(_CoefficientBase):
    """One coefficient against one joint variable, the other joints and chosen parameters on
    sliders; a total (``m11``) is drawn with its per-link parts (``m111 + m211 + m311``).

    Parameters
    ----------
    model : name or Model;  name : initial coefficient (``'m311'``, ``'s21'``, ``'QG3'`` …)
    variable : the joint on the horizontal axis (``'q3'``)
    params : parameter names to put on sliders (``('m3', 'l3')``)
    names : the coefficients offered (default every non-zero one of the model)

    ``data``: ``x`` (samples of the variable), ``y`` the coefficient there, ``parts`` the
    per-link parts of a total, ``value`` the coefficient at the sliders' pose, ``scale``
    the size of its kind (values below ``ZERO · scale`` print as 0).
    """

    def __init__(self, model="paper-3dof", name="m311", variable="q3", *, params=(), ranges=None,
                 names=None, samples=241, figsize=(6.0, 4.0)):
        w = _widgets()
        mn = self._init_model(model, name, params, ranges, names)
        opts = [f"q{i + 1}" for i in range(mn.n)]
        self.variable = w.Dropdown(options=opts, value=_choice("variable", variable, opts),
                                   description=_("against"))
        self.sliders = self._sliders_for(mn)
        self.samples = samples
        self._setup([self.name, self.variable] + self.sliders + list(self.param_sliders.values()), figsize)
        ps = list(self.param_sliders.values())
        self.widget = w.HBox([w.VBox([self.name, self.variable, w.HTML(_("<b>Pose</b>"))] + self.sliders
                                     + ([w.HTML(_("<b>Parameters</b>"))] + ps if ps else [])
                                     + [self.status]),
                              w.VBox([self.expr, self.readout, self.canvas])])
        self.update()

    def _parts(self):
        c = parse_name(self.name.value, self.model.n)
        if c.link is not None or c.kind == "QG":
            return []
        n = self.model.n
        parts = [coefficient_name(c.kind, c.i, c.j, link=k, n=n) for k in range(1, n + 1)]
        return [p for p in parts if p in self.name.options]    # the structurally non-zero ones

    def _compute(self):
        iv = int(self.variable.value[1:]) - 1
        lo, hi = self.ranges[iv]
        x = np.linspace(lo, hi, self.samples)
        Q = np.tile(self.q, (self.samples + 1, 1))
        Q[:-1, iv] = x                                 # the last row: the sliders' pose
        name = self.name.value
        n = self.model.n
        t = self.dyn.terms(Q, per_link=_per_link([name] + self._parts(), n))
        y = _values_of(t, name, n)
        parts = {p: _values_of(t, p, n)[:-1] for p in self._parts()} if len(self._parts()) > 1 else {}
        self.data = {"x": x, "y": y[:-1], "parts": parts, "value": float(y[-1]),
                     "variable": self.variable.value, "scale": _scale_of(t, name)}

    def _layout_key(self):
        return (self.name.value, self.variable.value)

    def _build(self):
        mn = self.numeric
        name = self.name.value
        iv = int(self.variable.value[1:]) - 1
        unit = coefficient_unit(name, mn.kinds)
        ax = self.fig.add_axes((0.14, 0.13, 0.82, 0.78))
        self.ax = ax
        self.line = ax.plot([], [], color="k", lw=2, label=name)[0]
        self.part_lines = {p: ax.plot([], [], lw=1.2, ls="--", label=_("{name} (link {link})").format(name=p, link=parse_name(p, mn.n).link))[0]
                           for p in (self._parts() if len(self._parts()) > 1 else [])}
        self.here = ax.plot([], [], "o", color="tab:red", label=_("{name} at the sliders' pose").format(name=name))[0]
        self.live.animate(self.line, self.here, *self.part_lines.values())
        ax.set_xlim(*self.ranges[iv])
        ax.set_xlabel(_q_label(mn, iv))
        ax.set_ylabel(f"{name} [{unit_text(unit)}]")
        self.yaxis = LadderAxis(self.live, ax, "y", intervals=5)
        self.live.animate(ax.axhline(0, color="0.7", lw=0.8))     # it moves with the limits
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
        ax.set_title(_("{name} against {variable}, other joints at the slider values").format(
            name=name, variable=self.variable.value), fontsize=10)

    def _show(self):
        d = self.data
        name = self.name.value
        self.expr.value = self._latex()
        iv = int(d["variable"][1:]) - 1
        self.line.set_data(d["x"], d["y"])
        for p, ln in self.part_lines.items():
            ln.set_data(d["x"], d["parts"][p])
        self.here.set_data([self.q[iv]], [d["value"]])
        unit = coefficient_unit(name, self.numeric.kinds)
        self.readout.value = _("{name} = {value} at the sliders' pose").format(
            name=f"<b>{_esc(name)}</b>", value=f"{format_number(d['value'], d['scale'])} {unit_text(unit)}")
        self.yaxis.fit(*_finite_range(0.0, d["y"], *d["parts"].values()), floor=1e-3 * d["scale"])
        return []


class SurfaceExplorer(_CoefficientBase):
    """A coefficient over two joint variables as a 3-D surface (the paper's Figs. 12–15).

    The remaining joints and the chosen parameters sit on sliders (the sliders of the two
    joints on the axes are disabled: the surface spans them).  The grid is batched (the
    compiled path when parameters are on sliders); with ``critical`` ticked, the critical
    points of :func:`lelib.analysis.extrema.find_extrema` (grid, then Newton) are marked by
    class.  When the coefficient does not depend on one of the axes' joints, its critical
    points are those of the other joint alone: they are drawn as lines across the surface
    and classified in that joint only.

    ``data``: ``X, Y, Z`` the grid, ``critical`` [(kind, (x, y), value)], ``independent``
    the axes' joints the coefficient does not depend on, ``grid_max``/``grid_min``.
    """

    def __init__(self, model="paper-3dof", name="m311", x="q2", y="q3", *, params=(), ranges=None,
                 names=None, resolution=61, critical=True, figsize=(6.4, 5.2)):
        w = _widgets()
        mn = self._init_model(model, name, params, ranges, names)
        opts = [f"q{i + 1}" for i in range(mn.n)]
        self.x = w.Dropdown(options=opts, value=_choice("x", x, opts), description=_("x axis"))
        self.y = w.Dropdown(options=opts, value=_choice("y", y, opts), description=_("y axis"))
        self.critical = w.Checkbox(value=critical, description=_("critical points"))
        self.sliders = self._sliders_for(mn)
        self.resolution = resolution
        self._numeric_cache = OrderedDict()
        self._searches = OrderedDict()
        self._setup([self.name, self.x, self.y, self.critical] + self.sliders
                    + list(self.param_sliders.values()), figsize)
        ps = list(self.param_sliders.values())
        self.widget = w.HBox([w.VBox([self.name, self.x, self.y, self.critical, w.HTML(_("<b>Other joints</b>"))]
                                     + self.sliders + ([w.HTML(_("<b>Parameters</b>"))] + ps if ps else [])
                                     + [self.status]),
                              w.VBox([self.expr, self.readout, self.canvas])])
        self.update()

    def _numeric_now(self):
        """The numeric model at the sliders' parameter values (for the Newton search), kept
        for the last few values."""
        if not self.param_sliders:
            return self.numeric
        key = tuple(self.dyn.values().items())
        if key not in self._numeric_cache:
            self._numeric_cache[key] = self.model.numeric(dict(key))
            while len(self._numeric_cache) > 8:
                self._numeric_cache.popitem(last=False)
        return self._numeric_cache[key]

    def _compute(self):
        from ..analysis.extrema import find_extrema
        ix, iy = int(self.x.value[1:]) - 1, int(self.y.value[1:]) - 1
        for i, s in enumerate(self.sliders):       # the joints on the axes are not free
            s.disabled = i in (ix, iy)
        if ix == iy:
            raise ValueError(_("x axis and y axis: choose two different joints"))
        box = [self.ranges[ix], self.ranges[iy]]
        r = self.resolution
        X, Y = np.meshgrid(np.linspace(*box[0], r), np.linspace(*box[1], r))
        Q = np.tile(self.q, (r * r, 1))
        Q[:, ix], Q[:, iy] = X.ravel(), Y.ravel()
        name = self.name.value
        t = self.dyn.terms(Q, per_link=_per_link([name], self.model.n))
        Z = _values_of(t, name, self.model.n).reshape(X.shape)
        scale = _scale_of(t, name)
        search = None
        if self.critical.value:
            # the search (grid, then Newton) is kept for the last few inputs: going back to a
            # slider value shows its critical points at once
            key = (name, ix, iy, tuple(self.q), tuple(self.dyn.values().items()))
            if key not in self._searches:
                self._searches[key] = find_extrema(self._numeric_now(), name, box, joints=(ix + 1, iy + 1),
                                                   q_fixed=self.q, grid=31)
                while len(self._searches) > 32:
                    self._searches.popitem(last=False)
            search = self._searches[key]
        crit = [] if search is None else [(c.kind, (float(c.q[ix]), float(c.q[iy])), float(c.value))
                                          for c in search.critical]
        a, b = np.argmax(Z), np.argmin(Z)
        self.data = {"X": X, "Y": Y, "Z": Z, "ix": ix, "iy": iy, "box": box, "joints": (ix + 1, iy + 1),
                     "search": search, "critical": crit, "scale": scale,
                     "independent": [] if search is None else [f"q{j}" for j in search.independent],
                     "constant": bool(search is not None and search.constant),
                     "grid_max": (X.flat[a], Y.flat[a], Z.flat[a]),
                     "grid_min": (X.flat[b], Y.flat[b], Z.flat[b])}

    def _layout_key(self):
        return (self.name.value, self.x.value, self.y.value)

    def _build(self):
        from matplotlib.lines import Line2D
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection
        from ..viz.plots import KIND_LABEL, KIND_STYLE, tex_name
        mn = self.numeric
        ax = self.fig.add_axes((0.0, 0.0, 1.0, 0.95), projection="3d", computed_zorder=False)
        self.ax = ax
        ix, iy = self.data["ix"], self.data["iy"]
        self.surf = Poly3DCollection(np.zeros((1, 4, 3)), cmap="viridis", edgecolor="none", alpha=0.85,
                                     zorder=1)
        ax.add_collection3d(self.surf)
        self.marks = {}
        handles = []
        for kind, st in KIND_STYLE.items():
            self.marks[kind] = (ax.plot([], [], [], ls="", ms=8 if kind != "degenerate" else 4, zorder=6, **st)[0],
                                ax.plot([], [], [], ls="", ms=5 if kind != "degenerate" else 3, zorder=2, **st)[0],
                                ax.plot([], [], [], lw=2.5, zorder=6, color=st["color"])[0])
            handles.append(Line2D([], [], ls="", **st, label=_(KIND_LABEL[kind])))
        self.big = ax.plot([], [], [], "o", ms=8, mfc="none", mec="tab:red", zorder=5)[0]
        self.small = ax.plot([], [], [], "o", ms=8, mfc="none", mec="tab:blue", zorder=5)[0]
        handles += [Line2D([], [], ls="", marker="o", mfc="none", mec="tab:red", label=_("largest on the box")),
                    Line2D([], [], ls="", marker="o", mfc="none", mec="tab:blue", label=_("smallest on the box"))]
        self.live.animate(self.surf, self.big, self.small, *[a for m in self.marks.values() for a in m])
        unit = lambda j: "m" if mn.kinds[j] == "prismatic" else "rad"
        ax.set_xlim(*self.ranges[ix]); ax.set_ylim(*self.ranges[iy])
        ax.set_xlabel(f"q{ix + 1} [{unit_text(unit(ix))}]")
        ax.set_ylabel(f"q{iy + 1} [{unit_text(unit(iy))}]")
        name = self.name.value
        ax.set_zlabel(f"{tex_name(name)} [{unit_text(coefficient_unit(name, mn.kinds))}]")
        for a in (ax.xaxis, ax.yaxis):
            a.set_major_locator(_locator())
        self.zscale = LadderAxis(self.live, ax, "z")          # new z limits: new labels only
        ax.legend(handles=handles, loc="upper left", fontsize=7)
        ax.set_title(f"{name}(q{ix + 1}, q{iy + 1}) — {mn.name}", fontsize=10)

    def _show(self):
        d = self.data
        name = self.name.value
        self.expr.value = self._latex()
        X, Y, Z = d["X"], d["Y"], d["Z"]
        step = max(1, (X.shape[0] - 1) // 30)           # the drawn mesh: ≤ 30 × 30 quadrilaterals
        Xs, Ys, Zs = X[::step, ::step], Y[::step, ::step], Z[::step, ::step]
        P = np.stack([Xs, Ys, Zs], -1)
        quads = np.stack([P[:-1, :-1], P[:-1, 1:], P[1:, 1:], P[1:, :-1]], axis=2).reshape(-1, 4, 3)
        self.surf.set_verts(quads)
        self.surf.set_array(quads[:, :, 2].mean(axis=1))
        zlo, zhi = float(np.nanmin(Z)), float(np.nanmax(Z))
        self.surf.set_clim(zlo, zhi if zhi > zlo else zlo + 1e-12)
        self.zscale.fit(zlo, zhi, floor=1e-3 * d["scale"], pad=0.15)
        floor = self.ax.get_zlim()[0]
        gx, gy, gz = d["grid_max"]
        self.big.set_data_3d([gx], [gy], [gz])
        sx, sy, sz = d["grid_min"]
        self.small.set_data_3d([sx], [sy], [sz])
        indep = d["independent"]
        ix, iy = d["ix"], d["iy"]
        for kind, (pt, shadow, lines) in self.marks.items():
            sel = [c for c in d["critical"] if c[0] == kind]
            xs = np.array([c[1][0] for c in sel]); ys = np.array([c[1][1] for c in sel])
            zs = np.array([c[2] for c in sel])
            if indep:               # a line of critical points across the joint it ignores
                seg = []
                for x, y, z in zip(xs, ys, zs):
                    if f"q{ix + 1}" in indep:
                        seg += [(self.ranges[ix][0], y, z), (self.ranges[ix][1], y, z), (np.nan,) * 3]
                    else:
                        seg += [(x, self.ranges[iy][0], z), (x, self.ranges[iy][1], z), (np.nan,) * 3]
                S = np.array(seg).reshape(-1, 3)
                lines.set_data_3d(S[:, 0], S[:, 1], S[:, 2])
                pt.set_data_3d([], [], []); shadow.set_data_3d([], [], [])
            else:
                lines.set_data_3d([], [], [])
                pt.set_data_3d(xs, ys, zs)
                shadow.set_data_3d(xs, ys, np.full(len(xs), floor))
            for a in (pt, shadow, lines):              # an empty marker is not drawn at all
                a.set_visible(len(a.get_data_3d()[0]) > 0)
        self.readout.value = self._describe(d)
        return []

    def _describe(self, d):
        from ..viz.plots import KIND_LABEL
        name, s = self.name.value, d["scale"]
        unit = coefficient_unit(name, self.numeric.kinds)
        jx, jy = f"q{d['ix'] + 1}", f"q{d['iy'] + 1}"
        gx, gy, gz = d["grid_max"]
        sx, sy, sz = d["grid_min"]
        f = lambda v: format_number(v, s)
        indep = d["independent"]
        dep = [j for j in (jx, jy) if j not in indep]
        unit = unit_text(unit)
        at = lambda x, y: (", ".join(f"{j} = {format_number(v)}" for j, v in ((jx, x), (jy, y)) if j in dep)
                           + (" " + _("(every {joints})").format(joints=", ".join(indep)) if indep else ""))
        out = [_("largest on the box {largest} at {at}; smallest {smallest} at {at_smallest}").format(
            largest=f"{f(gz)} {unit}", at=at(gx, gy), smallest=f"{f(sz)} {unit}", at_smallest=at(sx, sy))]
        if d["search"] is None:
            return "<br>".join(out)
        if d["constant"]:
            out[0] = _("{name} = {value}: it does not change over the box, no critical point to "
                       "classify").format(name=name, value=f"{f(gz)} {unit}")
            return "<br>".join(out)
        if indep:
            out.append(_("{name} does not depend on {indep}: its critical points are those of {dep} alone, "
                         "classified in {dep} (lines across the surface)").format(
                name=name, indep=", ".join(indep), dep=", ".join(dep)))
        for kind, (x, y), v in d["critical"]:
            what = _(KIND_LABEL[kind])
            if indep:
                what = _("{kind} in {joints}").format(kind=what, joints=", ".join(dep))
            out.append(_("{kind} at {at}: {name} = {value}").format(kind=what, at=at(x, y), name=name,
                                                                    value=f"{f(v)} {unit}"))
        if not d["critical"]:
            out.append(_("no critical point inside the box (the extremes are on its edge)"))
        return "<br>".join(out)


# =======================================================================================
# explorers along a motion (section 4: Figs. 2–3, 9–11)
# =======================================================================================
_PROFILES = [(N_("accelerate, then decelerate (paper)"), "accel-decel"),
             (N_("trapezoid (cruise phase)"), "trapezoid"), (N_("quintic (smooth ends)"), "quintic")]


def _task_components(model):
    """Task components of a straight-line motion for this arm: the point's position in the
    plane of a planar arm, x y z for three joints, plus orientation for more."""
    n = model.n
    plane = plane_of_motion(model)
    if plane is not None and n == 2:
        return ["xyz"[plane[0]], "xyz"[plane[1]]]
    if n == 3:
        return ["x", "y", "z"]
    if n == 4:
        return ["x", "y", "z", "rz"]
    if n == 6:
        return ["x", "y", "z", "rx", "ry", "rz"]
    raise ValueError(_("model {model}: a straight-line motion of its point needs {n} task components; the "
                       "explorers handle 2 (planar), 3, 4 (with rz) and 6 joints").format(model=repr(model.name), n=n))


def _default_line(model):
    """(start, end, q at start): the paper's line for paper-3dof, else a short line from a
    pose of the arm towards another (at most 0.2 m when the orientation is held too, so that
    the arm can follow it); the IK starts from the first pose."""
    if model.name == "paper-3dof":
        return np.asarray(paper.LINE_START, float), np.asarray(paper.LINE_END, float), None
    from ..analysis.trajectory import point_position
    rg = np.array(joint_ranges(model))
    qa = rg[:, 0] + 0.62 * (rg[:, 1] - rg[:, 0])
    qb = rg[:, 0] + 0.70 * (rg[:, 1] - rg[:, 0])
    pa, pb = point_position(model, qa), point_position(model, qb)
    d = pb - pa
    if model.n > 3:
        d *= min(1.0, 0.2 / max(np.linalg.norm(d), 1e-12))
    return pa, pa + d, qa


class _MotionBase(_Explorer):
    """A numeric arm (parameters on sliders) moving its point along a straight line."""

    def _init_motion(self, model, params, duration, start, end, samples, profile="accel-decel",
                     accel_fraction=0.5):
        w = _widgets()
        self.model = load_model(model) if not hasattr(model, "links") else model
        self.param_sliders = _param_sliders(self.model, () if self.model.is_numeric else params, {})
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not 0 < duration < np.inf:
            raise ValueError(_("duration: expected a positive number of seconds, got {value}").format(
                value=repr(duration)))
        self.duration = _slider(_("duration T [{unit}]").format(unit=unit_text("s")), 0.3, 6.0, duration)
        self.profile = w.Dropdown(options=[(_(label), v) for label, v in _PROFILES], value=profile,
                                  description=_("time law"),
                                  layout=w.Layout(width="max-content"))
        self.accel_fraction = _slider(_("acceleration fraction"), 0.1, 0.9, accel_fraction)
        self.numeric = self.model if self.model.is_numeric else self.model.numeric()
        self.dyn = _Dynamics(self.model, self.numeric, self.param_sliders)
        # the parameters the motion's geometry depends on (lengths): only they need a new
        # numeric model for the inverse kinematics; masses go to the compiled dynamics
        self._geometry_params = [k for k in self.param_sliders if self._is_geometric(k)]
        self._kinematics = OrderedDict()
        s0, e0, self.q_guess = _default_line(self.numeric)
        self.components = _task_components(self.numeric)
        self.start = np.asarray(s0 if start is None else start, float)
        self.end = np.asarray(e0 if end is None else end, float)
        self.samples = samples
        self._reference_duration = float(duration)
        self._paths = OrderedDict()
        return [self.duration, self.profile, self.accel_fraction] + list(self.param_sliders.values())

    def _is_geometric(self, name):
        s = self.model.symbol(name)
        for lk in self.model.links:
            H = lk.body.H
            com = H[:3, 3] / H[3, 3] if H[3, 3] != 0 else sp.zeros(3, 1)
            if s in lk.before.free_symbols or s in lk.after.free_symbols or s in sp.Matrix(com).free_symbols:
                return True
        return False

    def _lengths(self):
        return tuple((k, float(self.param_sliders[k].value)) for k in self._geometry_params)

    def _kinematic_model(self):
        """A numeric model with the sliders' lengths (masses at their defaults: the motion's
        geometry does not see them), kept for the last few length values."""
        key = self._lengths()
        if not key:
            return self.numeric
        if key not in self._kinematics:
            self._kinematics[key] = self.model.numeric(dict(key))
            while len(self._kinematics) > 8:
                self._kinematics.popitem(last=False)
        return self._kinematics[key]

    def _motion(self, mn=None, *, duration=None, profile=None, accel_fraction=None, start=None, end=None):
        from ..analysis.trajectory import line_trajectory
        mn = mn or self._kinematic_model()
        return line_trajectory(mn, self.start if start is None else start, self.end if end is None else end,
                               self.duration.value if duration is None else duration,
                               profile=self.profile.value if profile is None else profile,
                               accel_fraction=self.accel_fraction.value if accel_fraction is None
                               else accel_fraction, samples=self.samples, components=self.components,
                               q_guess=self.q_guess)

    def _path(self, *, start=None, end=None, profile=None, accel_fraction=None):
        """The motion along a line at the reference duration (the explorer's first), with
        what was computed along it (``'split'``, ``'terms'``), kept per line, time law and
        lengths: a new duration retimes it (:meth:`Trajectory.retimed`: the same joint path,
        no new inverse kinematics).  Returns ``(entry, the motion at the slider's duration)``."""
        mn = self._kinematic_model()
        start = self.start if start is None else np.asarray(start, float)
        end = self.end if end is None else np.asarray(end, float)
        profile = self.profile.value if profile is None else profile
        fraction = self.accel_fraction.value if accel_fraction is None else accel_fraction
        key = (self._lengths(), tuple(start), tuple(end), profile, fraction)
        if key not in self._paths:
            self._paths[key] = {"traj": self._motion(mn, duration=self._reference_duration, profile=profile,
                                                     accel_fraction=fraction, start=start, end=end),
                                "split": OrderedDict(), "terms": OrderedDict()}
            while len(self._paths) > 16:
                self._paths.popitem(last=False)
        self._paths.move_to_end(key)
        entry = self._paths[key]
        return entry, entry["traj"].retimed(self.duration.value)

    def _drive_forces(self, entry):
        """Q_D along ``entry``'s motion retimed to the slider's duration (eqs. (1), (6)): the inertial
        part ``M q̈ + S q̇² + 2K q̇_l q̇_t`` scales with 1/r² on the same path (q̇ ∝ 1/r,
        q̈ ∝ 1/r²), gravity does not — both are computed once per path and parameters."""
        ref = entry["traj"]
        key = tuple(self.dyn.values().items())
        split = entry["split"]
        if key not in split:
            zero = np.zeros_like(ref.qd)
            G = -self.dyn.Q_D(ref.q, zero, zero)                 # Q_D(q, 0, 0) = −Q_G
            split[key] = (self.dyn.Q_D(ref.q, ref.qd, ref.qdd) + G, G)
            while len(split) > 16:
                split.popitem(last=False)
        inertial, G = split[key]
        r = float(self.duration.value) / ref.duration         # as tr = ref.retimed(duration)
        return inertial / r ** 2 - G

    def _terms_along(self, entry, phase=None):
        """The per-link terms (M, S, K, Q_G …) at the joint values of ``entry``'s motion (or
        of one phase of it), at the sliders' parameters: they depend on q only, so every
        duration shares them."""
        key = (tuple(self.dyn.values().items()), phase)
        if key not in entry["terms"]:
            ref = entry["traj"] if phase is None else entry["traj"].phase(phase)
            entry["terms"][key] = self.dyn.terms(ref.q)
            while len(entry["terms"]) > 16:
                entry["terms"].popitem(last=False)
        return entry["terms"][key]

    def _arm_axes(self, spec, traj_q):
        """A 3-D axes (or 2-D for a planar arm) framed around the poses of the motion."""
        mn = self.numeric
        plane = plane_of_motion(mn)
        lo, hi = view_limits(mn, q=traj_q, pad=0.12)
        if plane is None:
            ax = self.fig.add_subplot(spec, projection="3d")
            frame_view(ax, lo, hi, zoom=1.1)
            ax.set_xlabel(_("x₀ [m]")); ax.set_ylabel(_("y₀ [m]")); ax.set_zlabel(_("z₀ [m]"))
            axes = (ax.xaxis, ax.yaxis, ax.zaxis)
        else:
            ax = self.fig.add_subplot(spec)
            frame_view(ax, lo[list(plane)], hi[list(plane)])
            ax.set_xlabel(f"{'xyz'[plane[0]]}₀ [{unit_text('m')}]")
            ax.set_ylabel(f"{'xyz'[plane[1]]}₀ [{unit_text('m')}]")
            ax.grid(alpha=0.3)
            axes = (ax.xaxis, ax.yaxis)
        for a in axes:
            a.set_major_locator(_locator())
        return ax, plane, float((hi - lo).max())


def _joint_axes_pair(live, ax, model, what, unit_of):
    """Empty curves per joint: revolute on ``ax``, prismatic on a twin axis (other units);
    the axes' scales (:class:`lelib.viz.live.LadderAxis`): ``x`` (time), ``y`` and ``twin``."""
    twin = None
    lines = []
    for i in range(model.n):
        rev = model.kinds[i] == "revolute"
        if not rev and twin is None:
            twin = ax.twinx()
        a = ax if rev else twin
        lines += a.plot([], [], "-" if rev else "--", lw=1.8, color=f"C{i}",
                        label=f"{what}{i + 1} [{unit_text(unit_of(i))}]")
    scales = {"x": LadderAxis(live, ax, "x"), "y": LadderAxis(live, ax, "y"),
              "twin": None if twin is None else LadderAxis(live, twin, "y", side="right")}
    ax.grid(alpha=0.3)
    return lines, twin, scales


def _fit_pair(scales, lines, model, t_end, zero=False):
    """Limits of a joint-curve axes and its twin for their curves (with 0 in the range when
    ``zero``), time from 0 to ``t_end``: new limits only change tick labels."""
    scales["x"].fit(0.0, t_end, start=0.0, pad=0.0)
    for key, rev in (("y", True), ("twin", False)):
        ys = [ln.get_ydata() for ln, k in zip(lines, model.kinds) if (k == "revolute") == rev]
        if scales[key] is not None and ys:
            scales[key].fit(*_finite_range(*ys, *([0.0] if zero else [])), floor=1e-6)


class TrajectoryExplorer(_MotionBase):
    """The paper's motion (Figs. 2–3) and its drive forces: change the line's end point,
    the duration and the time law, see the arm along the path, q(t) and Q_D(t).

    ``data``: ``traj`` (a :class:`lelib.analysis.trajectory.Trajectory`), ``QD`` (N, n) from
    :func:`lelib.Q_D`, ``peak`` max |Q_D,i| per drive.
    """

    def __init__(self, model="paper-3dof", *, start=None, end=None, duration=1.5, params=(),
                 samples=151, figsize=(10.0, 5.0)):
        w = _widgets()
        controls = self._init_motion(model, params, duration, start, end, samples)
        self.end_sliders = [_slider(_("end {axis} [{unit}]").format(axis=c, unit=unit_text("m")), v - 0.3, v + 0.3, v)
                            for c, v in zip("xyz", self.end)]
        self.table = w.HTML()
        self._setup(controls + self.end_sliders, figsize)
        self.widget = w.HBox([w.VBox([w.HTML(_("<b>Motion</b>")), self.duration, self.profile,
                                      self.accel_fraction, w.HTML(_("<b>End of the line</b>"))]
                                     + self.end_sliders
                                     + ([w.HTML(_("<b>Parameters</b>"))] + list(self.param_sliders.values())
                                        if self.param_sliders else []) + [self.status, self.table]),
                              self.canvas])
        self.update()

    def _compute(self):
        end = np.array([s.value for s in self.end_sliders])
        entry, tr = self._path(end=end)
        QD = self._drive_forces(entry)
        self.data = {"model": self.numeric, "traj": tr, "QD": QD, "peak": np.abs(QD).max(axis=0),
                     "end": end}

    def _build(self):
        mn = self.numeric
        tr = self.data["traj"]
        gs = self.fig.add_gridspec(2, 2, width_ratios=(1.1, 1), left=0.0, right=0.92, top=0.88,
                                   bottom=0.1, wspace=0.28, hspace=0.45)
        ax3, plane, size = self._arm_axes(gs[:, 0], tr.q)
        self.ax3, self.plane = ax3, plane
        self.arms = []
        for k in range(5):
            last = k == 4
            arm = ArmArtists(ax3, mn, plane=plane, alpha=0.3 if last else 0.08, label_joints=last,
                             color=None if last else "0.6", size=size,
                             skeleton_kw=None if last else dict(color="0.6", lw=1.2, ms=2))
            self.arms.append(arm)
            self.live.animate(*arm.artists, still=True)     # they move with the path, not with T
        dims = [0, 1, 2] if plane is None else list(plane)
        plot = (lambda *a, **k: ax3.plot([], [], [], *a, **k)[0]) if plane is None else \
            (lambda *a, **k: ax3.plot([], [], *a, **k)[0])
        self._dims = dims
        self.path = self.live.animate(plot(color="tab:red", lw=2.5), still=True)
        self.path_start = self.live.animate(plot("s", color="tab:red", ms=6), still=True)
        self._shown_path = None
        ax3.legend(handles=self.arms[-1].handles, loc="upper left", fontsize=7, framealpha=0.8)
        ax3.set_title(_("Fig. 2: the point on a straight line (start ■, arm at 5 instants)"), fontsize=9)
        unit_q = lambda i: "rad" if mn.kinds[i] == "revolute" else "m"
        self.axq = self.fig.add_subplot(gs[0, 1])
        self.qlines, self.qtwin, self.qscales = _joint_axes_pair(self.live, self.axq, mn, "q", unit_q)
        self.axq.set_ylabel(_("joint angles [rad]"))
        if self.qtwin is not None:
            self.qtwin.set_ylabel(_("slide [m]"))
        self.axq.set_title(_("Fig. 3: the joint motions q(t)"), fontsize=9)
        self.axf = self.fig.add_subplot(gs[1, 1], sharex=self.axq)
        self.flines, self.ftwin, self.fscales = _joint_axes_pair(self.live, self.axf, mn, "Q_D",
                                                                 lambda i: force_unit(mn, i + 1))
        self.axf.set_ylabel(_("drive torques [N·m]"))
        if self.ftwin is not None:
            self.ftwin.set_ylabel(_("drive forces [N]"))
        self.axf.set_xlabel(time_label())
        self.axf.set_title(_("drive forces Q_D(t) by inverse dynamics"), fontsize=9)
        self.phase_lines = [a.axvline(0, color="0.6", lw=0.8, ls=":") for a in (self.axq, self.axf)]
        # one legend for both panels, outside them (it is not redrawn when their axes change)
        from matplotlib.lines import Line2D
        self.fig.legend(handles=[Line2D([], [], color=f"C{i}", lw=1.8, ls="-" if k == "revolute" else "--",
                                        label=_("joint {i} ({units})").format(i=i + 1, units=_("rad, N·m") if k == "revolute"
                                                                           else _("m, N: right axis")))
                                 for i, k in enumerate(mn.kinds)],
                        loc="upper right", ncol=mn.n, fontsize=7, frameon=False, bbox_to_anchor=(0.99, 1.0))
        self.live.animate(*self.qlines, *self.flines, *self.phase_lines)
        self._lims = view_limits(mn, q=tr.q, pad=0.12)

    def _show(self):
        mn, d = self.numeric, self.data
        tr = d["traj"]
        moved = tr.q is not self._shown_path
        if moved:                                 # a new path (a retimed one keeps its q)
            self._shown_path = tr.q
            self.live.touch()
            for arm, idx in zip(self.arms, np.linspace(0, len(tr) - 1, 5).astype(int)):
                arm.update(tr.q[idx])
            P = tr.p[:, self._dims]
            if self.plane is None:
                self.path.set_data_3d(*P.T)
                self.path_start.set_data_3d(*P[:1].T)
            else:
                self.path.set_data(*P.T)
                self.path_start.set_data(*P[:1].T)
        for ln, y in zip(self.qlines, tr.q.T):
            ln.set_data(tr.t, y)
        for ln, y in zip(self.flines, d["QD"].T):
            ln.set_data(tr.t, y)
        tacc = tr.phases.get("acceleration", (0, tr.t[-1]))[1]
        for v in self.phase_lines:
            v.set_xdata([tacc, tacc])
            v.set_visible(tacc < tr.t[-1])
        _fit_pair(self.qscales, self.qlines, mn, tr.t[-1])
        _fit_pair(self.fscales, self.flines, mn, tr.t[-1], zero=True)
        redraw = []
        # the arm's view: kept while the poses stay inside it
        lo, hi = self._lims
        pts = np.concatenate([arm_geometry(mn, tr.q[::10])["skeleton"].reshape(-1, 3), tr.p]) if moved else lo
        if np.any(pts < lo - 1e-9) or np.any(pts > hi + 1e-9):
            self._lims = lo, hi = view_limits(mn, q=tr.q, pad=0.12)
            if self.plane is None:
                frame_view(self.ax3, lo, hi, zoom=1.1)
            else:
                frame_view(self.ax3, lo[self._dims], hi[self._dims])
            redraw.append(self.ax3)
        scale = max(np.abs(d["peak"]).max(), 1e-300)
        rows = "".join(f"<tr><td>{_('drive {i}').format(i=i + 1)}</td>"
                       f"<td style='text-align:right'>{format_number(p, scale)}</td>"
                       f"<td>{unit_text(force_unit(mn, i + 1))}</td></tr>" for i, p in enumerate(d["peak"]))
        self.table.value = f"<b>{_('peak')} |Q<sub>D</sub>|</b><table>{rows}</table>"
        return redraw


_EFFECT_COLORS = {"QM": "tab:blue", "QS": "tab:orange", "QK": "tab:green", "QG": "0.55"}
#: the table's heads of the effects' columns (translated where they are shown)
_EFFECT_HEADS = (N_("tangential"), N_("centrifugal"), N_("Coriolis"), N_("gravity"))
#: the measures a share is taken of, as the bars' axis says them (``_(measure)``)
_MEASURES = (N_("peak"), N_("rms"))


class AblationExplorer(_MotionBase):
    """The influence of each inertial effect on each drive (section 4, Figs. 9–11), live.

    Duration, masses and lengths on sliders; for the chosen part of the motion the
    explorer shows each drive force ``D_i`` with the paper's ablations (``D_i*``, ``D_i**``;
    for an arm other than the paper's, the drive's tangential, centrifugal, Coriolis and
    gravity parts) and the share of each part in each drive's peak
    (:func:`lelib.analysis.ablation.influence`).

    ``data``: ``traj``, ``influence`` (list per drive), ``ablations``
    (:func:`lelib.analysis.ablation.paper_ablations`, empty for other arms), ``shares`` (n, 4):
    peak shares of QM, QS, QK, QG.
    """

    EFFECTS = ("QM", "QS", "QK", "QG")

    def __init__(self, model="paper-3dof", *, params=("m1", "m2", "m3", "l2", "l3"), duration=1.5,
                 start=None, end=None, samples=121, figsize=(10.0, 6.2)):
        w = _widgets()
        controls = self._init_motion(model, params, duration, start, end, samples)
        self.phase = w.Dropdown(options=[(_("acceleration phase (paper)"), "acceleration"),
                                         (_("whole motion"), "all")], value="acceleration", description=_("part"))
        self.measure = w.Dropdown(options=[(_("peak"), "peak"), (_("RMS"), "rms")], value="peak",
                                  description=_("share by"))
        self.table = w.HTML()
        self._setup(controls + [self.phase, self.measure], figsize)
        self.widget = w.VBox([
            w.HBox([w.VBox([w.HTML(_("<b>Motion</b>")), self.duration, self.profile, self.accel_fraction,
                            self.phase, self.measure]),
                    w.VBox([w.HTML(_("<b>Design</b>"))] + list(self.param_sliders.values()))]),
            self.status, self.canvas, self.table])
        self.update()

    @property
    def _paper_arm(self):
        return self.numeric.n == 3

    def _compute(self):
        entry, tr = self._path()
        phase = "acceleration" if self.phase.value == "acceleration" and "acceleration" in tr.phases else None
        seg = tr if phase is None else tr.phase(phase)
        mn = self._kinematic_model()
        terms = self._terms_along(entry, phase)
        inf = influence(mn, seg, terms=terms)
        key = "share_peak" if self.measure.value == "peak" else "share_rms"
        shares = np.array([[d[key][c] or 0.0 for c in self.EFFECTS] for d in inf])
        abl = paper_ablations(mn, seg, terms=terms) if self._paper_arm else {}
        parts = {}
        if not self._paper_arm:
            from ..analysis.ablation import ablate_many
            full, *rest = ablate_many(mn, seg, [[], ["s", "k", "g"], ["m", "k", "g"], ["m", "s", "g"],
                                                ["m", "s", "k"]], terms=terms)
            parts = {"QD": full, "QM": rest[0], "QS": rest[1], "QK": rest[2], "-QG": rest[3]}
        self.data = {"model": mn, "traj": seg, "influence": inf, "ablations": abl, "parts": parts,
                     "shares": shares, "measure": self.measure.value}

    def _build(self):
        mn = self.numeric
        n = mn.n
        gs = self.fig.add_gridspec(2, n, height_ratios=(1.5, 1), left=0.07, right=0.98, top=0.86,
                                   bottom=0.17, wspace=0.32, hspace=0.45)
        self.drive_axes, self.curves, self.scales = [], [], []
        for i in range(n):
            ax = self.fig.add_subplot(gs[0, i])
            if self._paper_arm:
                specs = [(f"$D_{i + 1}$ = $Q_{{D{i + 1}}}$", "-", "black", 2.0, None)]
                for k, (key, v) in enumerate((k, v) for k, v in ABLATIONS.items() if v["drive"] == i + 1):
                    specs.append((v["label"] + "  [" + ", ".join(v["zero"]) + " = 0]", ["--", "-."][k % 2],
                                  None, 1.6, key))
            else:
                specs = [(f"$Q_{{D{i + 1}}}$", "-", "black", 2.0, "QD")] + [
                    (lab, "--", col, 1.2, key) for key, lab, col in
                    (("QM", "$Q_M$", "tab:blue"), ("QS", "$Q_S$", "tab:orange"),
                     ("QK", "$Q_K$", "tab:green"), ("-QG", "$-Q_G$", "0.55"))]
            lines = []
            for lab, ls, col, lw, key in specs:
                ln = ax.plot([], [], ls, color=col, lw=lw, label=lab)[0]
                lines.append((key, ln))
            self.live.animate(ax.axhline(0, color="0.7", lw=0.6))      # it moves with the limits
            ax.set_xlabel(time_label(), fontsize=8)
            ax.set_ylabel(f"$Q_{{D{i + 1}}}$ [{unit_text(force_unit(mn, i + 1))}]", fontsize=8)
            self.scales.append((LadderAxis(self.live, ax, "x", fontsize=7),
                                LadderAxis(self.live, ax, "y", fontsize=7)))
            ax.grid(alpha=0.3)
            if self._paper_arm:
                zeros = [f"{'*' * (k + 1)}: {', '.join(v['zero'])} = 0" for k, v in
                         enumerate(v for v in ABLATIONS.values() if v["drive"] == i + 1)]
                ax.set_title(drive_name(i + 1) + "   " + "   ".join(zeros), fontsize=7)
            else:
                ax.set_title(drive_name(i + 1), fontsize=9)
            self.drive_axes.append(ax)
            self.curves.append(lines)
            self.live.animate(*[ln for _, ln in lines])
        from matplotlib.lines import Line2D
        styles = ([("-", "black", "$D_i$ = $Q_{Di}$ " + _("(full)")), ("--", "C0", "$D_i^*$ " + _("(first ablation)")),
                   ("-.", "C1", "$D_i^{**}$ " + _("(second ablation)"))] if self._paper_arm else
                  [("-", "black", "$Q_{Di}$"), ("--", "tab:blue", "$Q_M$"), ("--", "tab:orange", "$Q_S$"),
                   ("--", "tab:green", "$Q_K$"), ("--", "0.55", "$-Q_G$")])
        self.fig.legend(handles=[Line2D([], [], ls=ls, color=c, label=lab) for ls, c, lab in styles],
                        loc="upper center", ncol=len(styles), fontsize=8, frameon=False,
                        bbox_to_anchor=(0.5, 0.955))
        ax = self.fig.add_subplot(gs[1, :])
        self.bar_ax = ax
        ylab = [drive_name(i + 1) for i in range(n)]
        self.bars, self.bar_texts = {}, {}
        for c, col in zip(self.EFFECTS, _EFFECT_COLORS.values()):
            bc = ax.barh(ylab, np.zeros(n), left=np.zeros(n), color=col, label=_(EFFECT_NAMES[c]))
            self.bars[c] = list(bc)
            self.bar_texts[c] = [ax.text(0, y, "", ha="center", va="center", fontsize=8, color="white")
                                 for y in range(n)]
            self.live.animate(*self.bars[c], *self.bar_texts[c])
        ax.set_xlim(0, 100)
        ax.invert_yaxis()
        ax.legend(fontsize=8, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.35))
        # the title in two texts: what changes only with the part of the motion, drawn in the
        # background, and the duration, animated (a long text costs ~10 ms to lay out and draw)
        self.title = self.fig.text(0.5, 0.97, "", ha="left", va="top", fontsize=10)
        self.title_value = self.live.animate(self.fig.text(0.5, 0.97, "", ha="left", va="top", fontsize=10))

    def _show(self):
        d = self.data
        mn, seg, n = d["model"], d["traj"], self.numeric.n
        redraw = []
        for i, (lines, (xs, ys_)) in enumerate(zip(self.curves, self.scales)):
            ys = []
            for key, ln in lines:
                if self._paper_arm:
                    y = d["ablations"][key]["QD"] if key else (
                        next(v["full"] for v in d["ablations"].values() if v["drive"] == i + 1))
                else:
                    y = d["parts"][key][:, i]
                ln.set_data(seg.t, y)
                ys.append(y)
            xs.fit(0.0, float(seg.t[-1]), start=0.0, pad=0.0)
            ys_.fit(*_finite_range(0.0, *ys), floor=1e-9)
        left = np.zeros(n)
        for c in self.EFFECTS:
            v = 100 * d["shares"][:, self.EFFECTS.index(c)]
            for y, (bar, txt) in enumerate(zip(self.bars[c], self.bar_texts[c])):
                bar.set_x(left[y]); bar.set_width(v[y])
                txt.set_position((left[y] + v[y] / 2, y))
                txt.set_text(f"{v[y]:.0f}%" if v[y] >= 6 else "")
            left += v
        part = _("acceleration phase") if "acceleration" in seg.phases and len(seg.phases) == 1 \
            else _("whole motion")
        head, _sep, tail = _("Influence of the inertial forces on the drives — {part}, T = {duration} s").format(
            part=part, duration="\0").partition("\0")
        value = f"{self.duration.value:.3g}{tail}"
        if head != self.title.get_text():            # a new part of the motion: the title is redrawn
            self._place_title(head, value)
            redraw = True
        self.title_value.set_text(value)
        label = _("share of each effect in the drive's {measure} [%] (sum of |parts| = 100 %)").format(
            measure=_(d['measure']))
        if label != self.bar_ax.get_xlabel():
            self.bar_ax.set_xlabel(label)
            redraw = redraw if redraw is True else redraw + [self.bar_ax]
        self.table.value = self._table(d)
        return redraw

    def _place_title(self, head, value):
        """The title's static ``head`` and its animated ``value`` side by side, centred as one
        text (for this value's width: a wider value later shifts the centre by a few pixels)."""
        r = self.canvas.get_renderer()
        self.title.set_text(head)
        self.title_value.set_text(value)
        w_head, w_value = (t.get_window_extent(r).width for t in (self.title, self.title_value))
        W = self.fig.bbox.width
        x = 0.5 - (w_head + w_value) / 2 / W
        self.title.set_x(x)
        self.title_value.set_x(x + w_head / W)

    def _table(self, d):
        td = "<td style='padding:0 8px;text-align:right'>{}</td>"
        head = (f"<tr><th></th><th style='padding:0 8px'>{_('peak')} |Q<sub>D</sub>|</th>"
                + "".join(f"<th style='padding:0 8px'>{_(c)}</th>" for c in _EFFECT_HEADS)
                + ("<th style='padding:0 8px'>" + _("error of each ablation (of the peak)") + "</th>"
                   if d["ablations"] else "")
                + "</tr>")
        rows = []
        for inf in d["influence"]:
            i = inf["drive"]
            abl = [v for v in d["ablations"].values() if v["drive"] == i]
            err = ", ".join(f"{v['label']}: {100 * (v['error_peak'] or 0):.1f} %" for v in abl)
            scale = max(inf["peak"].values())
            rows.append(f"<tr><th style='padding:0 8px'>{_('drive {i}').format(i=i)}</th>"
                        + td.format(f"{format_number(inf['peak']['QD'], scale)} {unit_text(inf['unit'])}")
                        + "".join(td.format(f"{100 * (inf['share_peak'][c] or 0):.1f} %") for c in self.EFFECTS)
                        + (f"<td style='padding:0 8px'>{err}</td>" if d["ablations"] else "") + "</tr>")
        return "<table>" + head + "".join(rows) + "</table>"


class DesignExplorer(_MotionBase):
    """Compare an alternative design or motion with a baseline (section 5 of the method's
    description: its purpose) — peak and RMS drive forces, and peak mechanical power per drive.

    The baseline is fixed at construction (the model's defaults, the given duration and
    the paper's time law); the sliders change the alternative: parameters, duration,
    time law, and an offset of the whole line (``dx``, ``dz``).

    ``data``: ``base`` and ``alt`` dicts with ``traj``, ``QD``, ``peak``, ``rms``, ``power``
    (max |Q_D,i q̇_i|); ``change`` the relative change of the peaks, alt/base − 1.
    """

    def __init__(self, model="paper-3dof", *, params=("m3", "l2", "l3"), duration=1.5, start=None,
                 end=None, samples=151, figsize=(10.0, 5.8)):
        w = _widgets()
        controls = self._init_motion(model, params, duration, start, end, samples)
        self.dx = _slider(_("line shift {d} [{unit}]").format(d="dx", unit=unit_text("m")), -0.3, 0.3, 0.0)
        self.dz = _slider(_("line shift {d} [{unit}]").format(d="dz", unit=unit_text("m")), -0.2, 0.2, 0.0)
        self.table = w.HTML()
        self._setup(controls + [self.dx, self.dz], figsize)
        self._base_args = (duration, "accel-decel", 0.5)
        self.base = None
        self.widget = w.VBox([
            w.HBox([w.VBox([w.HTML(_("<b>Alternative motion</b>")), self.duration, self.profile,
                            self.accel_fraction, self.dx, self.dz]),
                    w.VBox([w.HTML(_("<b>Alternative design</b>"))] + list(self.param_sliders.values()))]),
            self.status, self.canvas, self.table])
        self.update()

    @staticmethod
    def _summary(mn, tr, QD):
        return {"model": mn, "traj": tr, "QD": QD, "peak": np.abs(QD).max(axis=0),
                "rms": np.sqrt(np.mean(QD ** 2, axis=0)), "power": np.abs(QD * tr.qd).max(axis=0)}

    def _compute(self):
        if self.base is None:                      # the model's defaults, the paper's time law
            duration, profile, fraction = self._base_args
            tr = self._motion(self.numeric, duration=duration, profile=profile, accel_fraction=fraction)
            self.base = self._summary(self.numeric, tr, dynamics.Q_D(self.numeric, tr.q, tr.qd, tr.qdd))
        shift = np.array([self.dx.value, 0.0, self.dz.value])
        entry, tr = self._path(start=self.start + shift, end=self.end + shift)
        alt = self._summary(self._kinematic_model(), tr, self._drive_forces(entry))
        self.data = {"base": self.base, "alt": alt,
                     "change": {k: alt[k] / np.where(self.base[k] > 0, self.base[k], np.nan) - 1
                                for k in ("peak", "rms", "power")}}

    def _build(self):
        mn = self.numeric
        b = self.base
        n = mn.n
        gs = self.fig.add_gridspec(2, n, height_ratios=(1.4, 1), left=0.07, right=0.98, top=0.88,
                                   bottom=0.08, wspace=0.32, hspace=0.38)
        self.drive_axes, self.alt_lines, self.scales = [], [], []
        for i in range(n):
            ax = self.fig.add_subplot(gs[0, i])
            # the baseline is animated too: it moves when the limits change
            self.live.animate(ax.plot(b["traj"].t, b["QD"][:, i], color="0.5", ls="--", lw=1.5,
                                      label=_("baseline"))[0])
            self.alt_lines.append(self.live.animate(ax.plot([], [], color=f"C{i}", lw=2,
                                                            label=_("alternative"))[0]))
            ax.set_xlabel(time_label(), fontsize=8)
            ax.set_ylabel(f"Q_D{i + 1} [{unit_text(force_unit(mn, i + 1))}]", fontsize=8)
            self.scales.append((LadderAxis(self.live, ax, "x", fontsize=7),
                                LadderAxis(self.live, ax, "y", fontsize=7)))
            ax.set_title(drive_name(i + 1), fontsize=9)
            ax.grid(alpha=0.3)
            self.drive_axes.append(ax)
        self.fig.legend(handles=self.drive_axes[0].lines[:1] + self.alt_lines[:1], loc="upper right",
                        ncol=2, fontsize=8, frameon=False, bbox_to_anchor=(0.99, 0.99))
        ax = self.fig.add_subplot(gs[1, :])
        self.bar_ax = ax
        x = np.arange(n)
        self.bars, self.bar_texts = {}, {}
        for k, (key, lab) in enumerate((("peak", _("peak") + " |Q_D|"), ("rms", _("RMS") + " Q_D"),
                                         ("power", _("peak") + " |Q_D q̇|"))):
            self.bars[key] = list(ax.bar(x + (k - 1) * 0.27, np.zeros(n), 0.25, label=lab))
            self.bar_texts[key] = [ax.text(xx + (k - 1) * 0.27, 0, "", ha="center", va="bottom", fontsize=7)
                                   for xx in x]
            self.live.animate(*self.bars[key], *self.bar_texts[key])
        self.live.animate(ax.axhline(0, color="k", lw=0.8))          # it moves with the limits
        ax.set_xticks(x, [drive_name(i + 1) for i in range(n)])
        ax.set_ylabel(_("alternative vs baseline [%]"))
        self.bar_scale = LadderAxis(self.live, ax, "y")
        ax.legend(fontsize=8, ncol=3, loc="upper left")
        ax.grid(axis="y", alpha=0.3)
        self.fig.suptitle(_("Alternative against baseline: drive forces along the motion"), fontsize=10)

    def _show(self):
        d = self.data
        b, a = d["base"], d["alt"]
        mn = self.numeric
        n = mn.n
        redraw = []
        for i, (ln, (xs, ys)) in enumerate(zip(self.alt_lines, self.scales)):
            ln.set_data(a["traj"].t, a["QD"][:, i])
            xs.fit(0.0, max(a["traj"].t[-1], b["traj"].t[-1]), start=0.0, pad=0.0)
            ys.fit(*_finite_range(0.0, a["QD"][:, i], b["QD"][:, i]), floor=1e-9)
        vals = []
        for key in ("peak", "rms", "power"):
            v = 100 * np.nan_to_num(d["change"][key])
            v = np.where(np.abs(v) < 1e-9, 0.0, v)            # rounding residues are no change
            vals.append(v)
            for y, (bar, txt) in enumerate(zip(self.bars[key], self.bar_texts[key])):
                bar.set_height(v[y])
                txt.set_position((bar.get_x() + bar.get_width() / 2, v[y]))
                txt.set_va("bottom" if v[y] >= 0 else "top")
                txt.set_text(f"{v[y]:+.0f}%")
        self.bar_scale.fit(*_finite_range(0.0, *vals), floor=10.0)
        rows = "".join(
            f"<tr><td>{_('drive {i}').format(i=i + 1)}</td><td>{format_number(b['peak'][i], b['peak'].max())}</td>"
            f"<td>{format_number(a['peak'][i], a['peak'].max())}</td>"
            f"<td>{100 * np.nan_to_num(d['change']['peak'][i]):+.1f} %</td>"
            f"<td>{unit_text(force_unit(mn, i + 1))}</td></tr>"
            for i in range(n))
        heads = "".join(f"<th>{h}</th>" for h in ("", _("baseline peak"), _("alternative peak"), _("change"), ""))
        self.table.value = "<table><tr>" + heads + "</tr>" + rows + "</table>"
        return redraw
