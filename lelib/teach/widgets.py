"""Interactive explorers for the course (ipywidgets + matplotlib).

Every explorer is a small class: its controls are attributes (``sliders``, ``name``, …),
``update()`` recomputes through lelib's batched numeric path, stores what it computed in
``data`` and redraws ``fig`` (a matplotlib ``Figure``, shown as a PNG in ``image``).
Displaying the explorer in a notebook shows ``widget``.  Tests set a control's value
and read ``data``::

    ex = PoseExplorer('paper-3dof')
    ex.sliders[2].value = 0.5         # q3 — observers call update()
    ex.data['coms'][2]                # where the point mass went

Sliders use ``continuous_update=False``: the figure is redrawn when a slider is
released, so a drag never queues a backlog of redraws.

=====================  ==============================================================
``PoseExplorer``       pose a model with joint sliders, see it in 3-D; A_0,k (5) and
                       M, S, K, Q_G at the pose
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

import io

import numpy as np
import sympy as sp

from .. import dynamics, paper
from ..viz.armview import draw_arm, joint_ranges, view_box
from ..models import load_model
from ..notation import parse_name, coefficient_unit

__all__ = ["PoseExplorer", "BodyExplorer", "CoefficientExplorer", "SurfaceExplorer",
           "TrajectoryExplorer", "AblationExplorer", "DesignExplorer", "DEFAULT_RANGES"]

# Slider ranges for the built-in models' prismatic joints (revolute joints: ±π).
#: slider ranges of the joints per model (others: ±π for revolute joints)
DEFAULT_RANGES = {"paper-3dof": paper.EXPLORER_RANGES}


def _widgets():
    import ipywidgets as w
    return w


def _figure(size, layout="constrained"):
    from matplotlib.figure import Figure
    return Figure(figsize=size, layout=layout)


def _models(model, params):
    """(symbolic-or-numeric model, numeric model) from a name, a Model and overrides."""
    m = load_model(model) if not hasattr(model, "links") else model
    names = {p.name for p in m.parameters}
    unknown = sorted(set(params) - names)
    if unknown:
        raise ValueError(f"parameters: {unknown} are not parameters of model {m.name!r}; "
                         f"its parameters are {sorted(names) or 'none (it is numeric)'}")
    return m, (m.numeric(params) if not m.is_numeric or params else m)


def _choice(field, value, options):
    """``value`` if it is one of ``options``, else a ValueError naming the field and the choices."""
    if value not in options:
        raise ValueError(f"{field}: expected one of {list(options)}, got {value!r}")
    return value


def _q_label(model, i):
    return f"q{i + 1} [{'rad' if model.kinds[i] == 'revolute' else 'm'}]"


class _Explorer:
    """Shared plumbing: rendering to an Image widget, wiring, error line, display."""

    dpi = 80
    #: None for explorers with many axes: a fixed grid, since constrained layout would cost
    #: a few tenths of a second on every redraw
    layout = "constrained"

    def _setup(self, controls, figsize):
        w = _widgets()
        self.fig = _figure(figsize, self.layout)
        self.image = w.Image(format="png", layout=w.Layout(width="auto"))
        self.status = w.HTML()
        self.data = {}
        self.updates = 0
        for c in controls:
            c.observe(self._changed, names="value")

    def _changed(self, change):
        self.update()

    def _render(self):
        buf = io.BytesIO()
        self.fig.savefig(buf, format="png", dpi=self.dpi)
        self.image.value = buf.getvalue()

    def update(self):
        """Recompute and redraw; returns the figure.  Bad input shows in ``status``."""
        try:
            self._compute()
        except (ValueError, TypeError) as e:
            self.status.value = f"<span style='color:#b00'>{_esc(e)}</span>"
            return self.fig
        self.status.value = ""
        self.fig.clear()
        self._draw()
        self._render()
        self.updates += 1
        return self.fig

    def _repr_mimebundle_(self, **kw):
        return self.widget._repr_mimebundle_(**kw)


def _esc(x):
    import html
    return html.escape(str(x))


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
            raise ValueError(f"params: {name!r} is not a parameter of model {model.name!r}; "
                             f"its parameters are {[p.name for p in model.parameters]}")
        s = model.symbol(name)
        v0 = float(values.get(name, model.defaults.get(s, 1.0)))
        unit = {"m": "kg", "l": "m", "R": "m", "a": "m", "g": "m/s²"}.get(name[0], "")
        out[name] = _slider(f"{name} [{unit}]" if unit else name, 0.1 * v0, 3 * v0, v0)
    return out


def _matrix_html(A, rows=None, cols=None, fmt="{:.4g}"):
    h = ["<table style='font-family:monospace;border-collapse:collapse'>"]
    if cols:
        h.append("<tr><td></td>" + "".join(f"<th style='padding:0 6px'>{c}</th>" for c in cols) + "</tr>")
    for r, row in enumerate(np.atleast_2d(A)):
        head = f"<th style='padding:0 6px'>{rows[r]}</th>" if rows else ""
        h.append("<tr>" + head + "".join(
            f"<td style='padding:0 6px;text-align:right'>{fmt.format(0.0 if abs(x) < 1e-12 else x)}</td>"
            for x in row) + "</tr>")
    return "".join(h) + "</table>"


# =======================================================================================
class PoseExplorer(_Explorer):
    """Pose a model with one slider per joint and see it drawn in 3-D.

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

    ``data`` holds the geometry of :func:`lelib.armview.arm_geometry` plus the readout.
    """

    def __init__(self, model="paper-3dof", q=None, *, ranges=None, readout=("A",),
                 velocities=False, triads=True, figsize=(6.4, 5.6), **params):
        w = _widgets()
        self.model, self.numeric = _models(model, params)
        mn = self.numeric
        rg = dict(DEFAULT_RANGES.get(mn.name, {}))
        rg.update(ranges or {})
        self.ranges = joint_ranges(mn, rg)
        self.box = view_box(mn, self.ranges)
        q0 = np.zeros(mn.n) if q is None else np.asarray(q, float)
        if q0.shape != (mn.n,) or not np.all(np.isfinite(q0)):
            raise ValueError(f"q: expected {mn.n} finite joint values for model {mn.name!r}, got {q!r}")
        self.sliders = [_slider(_q_label(mn, i), lo, hi, q0[i]) for i, (lo, hi) in enumerate(self.ranges)]
        self.readout = tuple(readout)
        unknown = set(self.readout) - {"A", "M", "S", "K", "QG"}
        if unknown:
            raise ValueError(f"readout: unknown {sorted(unknown)}; use 'A', 'M', 'S', 'K', 'QG'")
        self.link = w.Dropdown(options=[(f"A_0,{k}", k) for k in range(1, mn.n + 1)], value=mn.n,
                               description="frame")
        self.velocities = w.Checkbox(value=velocities, description="∂p/∂q_i arrows")
        self.triads = w.Checkbox(value=triads, description="frame axes")
        self.table = w.HTML()
        self._setup(self.sliders + [self.link, self.velocities, self.triads], figsize)
        controls = [w.HTML("<b>Joint variables</b>")] + self.sliders + [self.triads, self.velocities]
        if "A" in self.readout:
            controls.append(self.link)
        self.widget = w.HBox([w.VBox(controls + [self.table, self.status]), self.image])
        self.update()

    @property
    def q(self):
        return np.array([s.value for s in self.sliders])

    def _compute(self):
        from ..viz.armview import arm_geometry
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

    def _draw(self):
        mn, d = self.numeric, self.data
        ax = self.fig.add_subplot(projection="3d")
        draw_arm(ax, mn, self.q, triads=self.triads.value, box=self.box)
        if "dp" in d:
            p = d["coms"][d["dp_link"] - 1]
            scale = 0.25 * self.box[1] / max(np.linalg.norm(d["dp"], axis=1).max(), 1e-12)
            for i, v in enumerate(d["dp"]):
                if np.linalg.norm(v) > 1e-12:
                    ax.quiver(*p, *(scale * v), color="k", lw=1.5, arrow_length_ratio=0.2)
                    ax.text(*(p + scale * v), f"∂p/∂q{i + 1}", fontsize=8)
        qs = ", ".join(f"{x:.3g}" for x in self.q)
        ax.set_title(f"{mn.name} at q = ({qs})", fontsize=10)
        parts = []
        n = mn.n
        if "A" in self.readout:
            k = self.link.value
            parts.append(f"<b>A<sub>0,{k}</sub></b> (eq. 5)" + _matrix_html(d["frames"][k - 1]))
        names = [f"q{i + 1}" for i in range(n)]
        if "M" in self.readout:
            parts.append("<b>M</b> (eq. 2)" + _matrix_html(d["M"], names, names))
        if "S" in self.readout:
            parts.append("<b>S</b> (eq. 3), columns q̇<sub>j</sub>²" + _matrix_html(d["S"], names, names))
        if "K" in self.readout:
            from ..notation import pairs
            parts.append("<b>K</b> (eq. 4), columns q̇<sub>l</sub>q̇<sub>t</sub>"
                         + _matrix_html(d["K"], names, [f"{l}{t}" for l, t in pairs(n)]))
        if "QG" in self.readout:
            parts.append("<b>Q<sub>G</sub></b>" + _matrix_html(d["QG"][None], None, names))
        self.table.value = "<br>".join(parts)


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


class BodyExplorer(_Explorer):
    """A body's 4×4 pseudo-inertia ``H = ∫ r rᵀ dm`` (section 1), symbolic and numeric.

    ``kind``: ``'point'`` (a mass at x on the x axis), ``'rod'`` (along x), ``'tube'`` and
    ``'cylinder'`` (along z), ``'bar'`` (edges l × a × a, centre at x), ``'sphere'``.
    The figure shows the body and its equivalent box (the uniform box with the same H).
    """

    def __init__(self, kind="tube", *, figsize=(5.6, 5.0)):
        w = _widgets()
        self.kind = w.Dropdown(options=list(_BODY_KINDS), value=_choice("kind", kind, _BODY_KINDS),
                               description="body")
        self.origin = w.Dropdown(options=["center", "start", "end"], value="start",
                                 description="frame at")
        self.sliders = {}
        for kd, (_, ps, _) in _BODY_KINDS.items():
            for p, v in ps:
                if p not in self.sliders:
                    lo, hi = (0.1, 20.0) if p == "m" else ((-0.5, 0.5) if p == "x" else (0.01, 1.0))
                    unit = "kg" if p == "m" else "m"
                    self.sliders[p] = _slider(f"{p} [{unit}]", lo, hi, v)
        self.H_sym = w.HTMLMath()
        self.H_num = w.HTML()
        self.box = w.VBox()
        self._setup([self.kind, self.origin] + list(self.sliders.values()), figsize)
        self.kind.observe(self._relayout, names="value")
        self.widget = w.HBox([w.VBox([self.kind, self.box, self.H_sym, self.H_num, self.status]),
                              self.image])
        self._relayout()
        self.update()

    def _relayout(self, *_):
        _, ps, has_origin = _BODY_KINDS[self.kind.value]
        ctl = [self.sliders[p] for p, _ in ps] + ([self.origin] if has_origin else [])
        self.box.children = ctl

    def _values(self):
        return {p: self.sliders[p].value for p, _ in _BODY_KINDS[self.kind.value][1]}

    def _compute(self):
        kind = self.kind.value
        vals = self._values()
        body = _body(kind, vals, self.origin.value)
        H = np.array(body.H.evalf().tolist(), dtype=float)
        Hs = _body(kind, vals, self.origin.value, sym=True).H
        self.data = {"kind": kind, "values": vals, "H": H, "H_symbolic": Hs}

    def _draw(self):
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch
        from ..viz.armview import BOX_FACES, equivalent_box
        d = self.data
        self.H_sym.value = "$$H = " + sp.latex(d["H_symbolic"]) + "$$"
        self.H_num.value = "<b>H</b> at these values [kg·m², kg·m, kg]" + _matrix_html(d["H"])
        ax = self.fig.add_subplot(projection="3d")
        kind, v = d["kind"], d["values"]
        handles = []
        # the true shape
        if kind in ("tube", "cylinder"):
            z0 = {"center": -v["l"] / 2, "start": 0.0, "end": -v["l"]}[self.origin.value]
            th, z = np.meshgrid(np.linspace(0, 2 * np.pi, 40), [z0, z0 + v["l"]])
            ax.plot_surface(v["R"] * np.cos(th), v["R"] * np.sin(th), z, color="tab:blue", alpha=0.3)
            handles.append(Patch(color="tab:blue", alpha=0.4, label=f"{kind} (true shape)"))
        elif kind == "sphere":
            u, t = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.linspace(0, np.pi, 15))
            ax.plot_surface(v["R"] * np.cos(u) * np.sin(t), v["R"] * np.sin(u) * np.sin(t),
                            v["R"] * np.cos(t), color="tab:blue", alpha=0.3)
            handles.append(Patch(color="tab:blue", alpha=0.4, label="sphere (true shape)"))
        elif kind == "rod":
            x0 = {"center": -v["l"] / 2, "start": 0.0, "end": -v["l"]}[self.origin.value]
            ax.plot([x0, x0 + v["l"]], [0, 0], [0, 0], color="tab:blue", lw=3)
            handles.append(Line2D([], [], color="tab:blue", lw=3, label="rod (true shape)"))
        # the equivalent box (same H) and the centre of mass
        V = equivalent_box(d["H"])
        c = d["H"][:3, 3] / d["H"][3, 3]
        if np.ptp(V, axis=0).max() > 1e-9:
            faces = [[V[i] for i in f] for f in BOX_FACES]
            ax.add_collection3d(Poly3DCollection(faces, facecolor="tab:orange", edgecolor="tab:orange",
                                                 alpha=0.25, linewidths=0.8))
            handles.append(Patch(color="tab:orange", alpha=0.4, label="equivalent box (same H)"))
        ax.scatter(*c, color="k", s=30)
        handles.append(Line2D([], [], ls="", marker="o", color="k", label="centre of mass"))
        L = 0.6
        for a, col in zip(np.eye(3), "rgb"):
            ax.plot(*zip((0, 0, 0), L * 0.5 * a), color=col, lw=1.5)
        handles.append(Line2D([], [], color="r", label="link frame x, y, z (r, g, b)"))
        ax.set_xlim(-L, L); ax.set_ylim(-L, L); ax.set_zlim(-L, L)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x [m]"); ax.set_ylabel("y [m]"); ax.set_zlabel("z [m]")
        ax.legend(handles=handles, loc="upper left", fontsize=7)
        ax.set_title(f"{kind}: m = {v['m']:.3g} kg", fontsize=10)


# =======================================================================================
class _CoefficientBase(_Explorer):
    def _init_model(self, model, name, params, ranges, names):
        w = _widgets()
        self.model, self.numeric = _models(model, {})
        if self.model.is_numeric:
            params = ()
        self.param_sliders = _param_sliders(self.model, params, {})
        mn = self._numeric_now()
        rg = dict(DEFAULT_RANGES.get(mn.name, {}))
        rg.update(ranges or {})
        self.ranges = joint_ranges(mn, rg)
        if names is None:
            names = list(dynamics.coefficients(self.model, gravity=True))
        for nm in names:
            parse_name(nm, mn.n)
        if name not in names:
            raise ValueError(f"name: {name!r} is not among the offered coefficients {names}")
        self.name = w.Dropdown(options=names, value=name, description="coefficient")
        self.expr = w.HTMLMath()
        return mn

    def _numeric_now(self):
        vals = {k: s.value for k, s in self.param_sliders.items()}
        if self.model.is_numeric:
            return self.model
        return self.model.numeric(vals)

    def _latex(self):
        e = dynamics.coefficient(self.model, self.name.value)
        from ..viz.plots import tex_name
        return f"$${tex_name(self.name.value).strip('$')} = {sp.latex(e)}$$"


class CoefficientExplorer(_CoefficientBase):
    """One coefficient against one joint variable, the other joints and chosen parameters on
    sliders; a total (``m11``) is drawn with its per-link parts (``m111 + m211 + m311``).

    Parameters
    ----------
    model : name or Model;  name : initial coefficient (``'m311'``, ``'s21'``, ``'QG3'`` …)
    variable : the joint on the horizontal axis (``'q3'``)
    params : parameter names to put on sliders (``('m3', 'l3')``)
    names : the coefficients offered (default every non-zero one of the model)
    """

    def __init__(self, model="paper-3dof", name="m311", variable="q3", *, params=(), ranges=None,
                 names=None, samples=241, figsize=(6.4, 4.2)):
        w = _widgets()
        mn = self._init_model(model, name, params, ranges, names)
        opts = [f"q{i + 1}" for i in range(mn.n)]
        self.variable = w.Dropdown(options=opts, value=_choice("variable", variable, opts),
                                   description="against")
        q0 = [0.5 * (lo + hi) if lo > 0 or hi < 0 else 0.0 for lo, hi in self.ranges]
        self.sliders = [_slider(_q_label(mn, i), lo, hi, q0[i]) for i, (lo, hi) in enumerate(self.ranges)]
        self.samples = samples
        self._setup([self.name, self.variable] + self.sliders + list(self.param_sliders.values()), figsize)
        ps = list(self.param_sliders.values())
        self.widget = w.HBox([w.VBox([self.name, self.variable, w.HTML("<b>Pose</b>")] + self.sliders
                                     + ([w.HTML("<b>Parameters</b>")] + ps if ps else []) + [self.status]),
                              w.VBox([self.expr, self.image])])
        self.update()

    @property
    def q(self):
        return np.array([s.value for s in self.sliders])

    def _parts(self):
        c = parse_name(self.name.value, self.model.n)
        if c.link is not None or c.kind == "QG":
            return []
        n = self.model.n
        return [f"{c.kind}{k}{c.i}{c.j}" for k in range(1, n + 1)]

    def _compute(self):
        mn = self._numeric_now()
        iv = int(self.variable.value[1:]) - 1
        lo, hi = self.ranges[iv]
        x = np.linspace(lo, hi, self.samples)
        Q = np.tile(self.q, (self.samples, 1))
        Q[:, iv] = x
        name = self.name.value
        y = dynamics.coefficient(mn, name, Q)
        parts = {}
        for p in self._parts():
            v = dynamics.coefficient(mn, p, Q)
            if np.abs(v).max() > 1e-12 * max(1.0, np.abs(y).max()):
                parts[p] = v
        here = float(dynamics.coefficient(mn, name, self.q))
        self.data = {"x": x, "y": y, "parts": parts, "value": here, "variable": self.variable.value}

    def _draw(self):
        d = self.data
        mn = self.numeric
        name = self.name.value
        self.expr.value = self._latex()
        unit = coefficient_unit(name, mn.kinds)
        ax = self.fig.add_subplot()
        ax.plot(d["x"], d["y"], color="k", lw=2, label=name)
        if len(d["parts"]) > 1:
            for p, v in d["parts"].items():
                ax.plot(d["x"], v, lw=1.2, ls="--", label=f"{p} (link {p[1]})")
        iv = int(d["variable"][1:]) - 1
        ax.plot([self.q[iv]], [d["value"]], "o", color="tab:red", label=f"{name} = {d['value']:.4g} here")
        ax.set_xlabel(_q_label(mn, iv))
        ax.set_ylabel(f"{name} [{unit}]")
        ax.axhline(0, color="0.7", lw=0.8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{name} against {d['variable']}, other joints at the slider values", fontsize=10)


class SurfaceExplorer(_CoefficientBase):
    """A coefficient over two joint variables as a 3-D surface (the paper's Figs. 12–15).

    The remaining joints and the chosen parameters sit on sliders.  The grid is
    :func:`lelib.extrema.surface` (one batched evaluation), the picture
    :func:`lelib.plots.surface_figure`; with ``critical`` ticked, the critical points of
    :func:`lelib.extrema.find_extrema` (grid, then Newton) are marked by class.
    """

    def __init__(self, model="paper-3dof", name="m311", x="q2", y="q3", *, params=(), ranges=None,
                 names=None, resolution=61, critical=True, figsize=(6.8, 5.4)):
        w = _widgets()
        mn = self._init_model(model, name, params, ranges, names)
        opts = [f"q{i + 1}" for i in range(mn.n)]
        self.x = w.Dropdown(options=opts, value=_choice("x", x, opts), description="x axis")
        self.y = w.Dropdown(options=opts, value=_choice("y", y, opts), description="y axis")
        self.critical = w.Checkbox(value=critical, description="critical points")
        q0 = [0.5 * (lo + hi) if lo > 0 or hi < 0 else 0.0 for lo, hi in self.ranges]
        self.sliders = [_slider(_q_label(mn, i), lo, hi, q0[i]) for i, (lo, hi) in enumerate(self.ranges)]
        self.resolution = resolution
        self._setup([self.name, self.x, self.y, self.critical] + self.sliders
                    + list(self.param_sliders.values()), figsize)
        ps = list(self.param_sliders.values())
        self.widget = w.HBox([w.VBox([self.name, self.x, self.y, self.critical, w.HTML("<b>Other joints</b>")]
                                     + self.sliders + ([w.HTML("<b>Parameters</b>")] + ps if ps else [])
                                     + [self.status]),
                              w.VBox([self.expr, self.image])])
        self.update()

    @property
    def q(self):
        return np.array([s.value for s in self.sliders])

    def _compute(self):
        from ..analysis.extrema import find_extrema, surface
        ix, iy = int(self.x.value[1:]) - 1, int(self.y.value[1:]) - 1
        if ix == iy:
            raise ValueError("x axis and y axis: choose two different joints")
        mn = self._numeric_now()
        box = [self.ranges[ix], self.ranges[iy]]
        joints = (ix + 1, iy + 1)
        X, Y, Z = surface(mn, self.name.value, box, joints=joints, q_fixed=self.q,
                          resolution=self.resolution)
        search = (find_extrema(mn, self.name.value, box, joints=joints, q_fixed=self.q, grid=31)
                  if self.critical.value else None)
        a, b = np.argmax(Z), np.argmin(Z)
        self.data = {"X": X, "Y": Y, "Z": Z, "ix": ix, "iy": iy, "box": box, "joints": joints,
                     "model": mn, "search": search,
                     "critical": [] if search is None else [(r.kind, r.x, r.value) for r in search.critical],
                     "grid_max": (X.flat[a], Y.flat[a], Z.flat[a]),
                     "grid_min": (X.flat[b], Y.flat[b], Z.flat[b])}

    def _draw(self):
        from ..viz.plots import surface_figure
        d = self.data
        self.expr.value = self._latex()
        ax = self.fig.add_subplot(projection="3d", computed_zorder=False)
        surface_figure(d["model"], self.name.value, d["box"], joints=d["joints"], q_fixed=self.q,
                       resolution=self.resolution, search=d["search"], ax=ax, polygons=40)


# =======================================================================================
# explorers along a motion (section 4: Figs. 2–3, 9–11)
# =======================================================================================
_PROFILES = [("accelerate, then decelerate (paper)", "accel-decel"),
             ("trapezoid (cruise phase)", "trapezoid"), ("quintic (smooth ends)", "quintic")]


class _MotionBase(_Explorer):
    """A numeric arm (parameters on sliders) moving its point mass along a straight line."""

    def _init_motion(self, model, params, duration, start, end, samples, profile="accel-decel",
                     accel_fraction=0.5):
        w = _widgets()
        self.model = load_model(model) if not hasattr(model, "links") else model
        self.param_sliders = _param_sliders(self.model, () if self.model.is_numeric else params, {})
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not 0 < duration < np.inf:
            raise ValueError(f"duration: expected a positive number of seconds, got {duration!r}")
        self.duration = _slider("duration T [s]", 0.3, 6.0, duration)
        self.profile = w.Dropdown(options=_PROFILES, value=profile, description="time law",
                                  layout=w.Layout(width="max-content"))
        self.accel_fraction = _slider("acceleration fraction", 0.1, 0.9, accel_fraction)
        self.start = np.asarray(paper.LINE_START if start is None else start, float)
        self.end = np.asarray(paper.LINE_END if end is None else end, float)
        self.samples = samples
        return [self.duration, self.profile, self.accel_fraction] + list(self.param_sliders.values())

    def _numeric_now(self):
        vals = {k: s.value for k, s in self.param_sliders.items()}
        return self.model if self.model.is_numeric else self.model.numeric(vals)

    def _motion(self, mn=None, *, duration=None, profile=None, accel_fraction=None, start=None, end=None):
        from ..analysis.trajectory import line_trajectory
        mn = mn or self._numeric_now()
        return line_trajectory(mn, self.start if start is None else start, self.end if end is None else end,
                               self.duration.value if duration is None else duration,
                               profile=self.profile.value if profile is None else profile,
                               accel_fraction=self.accel_fraction.value if accel_fraction is None
                               else accel_fraction, samples=self.samples)


def _joint_axes_pair(ax, t, Y, model, what, unit_of):
    """Plot revolute-joint curves on ``ax`` and prismatic ones on a twin axis (different units)."""
    twin = None
    lines = []
    for i in range(model.n):
        rev = model.kinds[i] == "revolute"
        a = ax if rev else (twin or ax.twinx())
        if not rev:
            twin = a
        lines += a.plot(t, Y[:, i], "-" if rev else "--", lw=1.8, color=f"C{i}",
                        label=f"{what}{i + 1} [{unit_of(i)}]")
    ax.legend(handles=lines, fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return twin


class TrajectoryExplorer(_MotionBase):
    """The paper's motion (Figs. 2–3) and its drive forces: change the line's end point,
    the duration and the time law, see the arm along the path, q(t) and Q_D(t).

    ``data``: ``traj`` (a :class:`lelib.analysis.trajectory.Trajectory`), ``QD`` (N, n) from
    :func:`lelib.Q_D`, ``peak`` max |Q_D,i| per drive.
    """

    layout = None

    def __init__(self, model="paper-3dof", *, start=None, end=None, duration=1.5, params=(),
                 samples=151, figsize=(10.5, 5.4)):
        w = _widgets()
        controls = self._init_motion(model, params, duration, start, end, samples)
        self.end_sliders = [_slider(f"end {c} [m]", v - 0.3, v + 0.3, v) for c, v in zip("xyz", self.end)]
        self.table = w.HTML()
        self._setup(controls + self.end_sliders, figsize)
        self.widget = w.HBox([w.VBox([w.HTML("<b>Motion</b>"), self.duration, self.profile,
                                      self.accel_fraction, w.HTML("<b>End of the line</b>")]
                                     + self.end_sliders
                                     + ([w.HTML("<b>Parameters</b>")] + list(self.param_sliders.values())
                                        if self.param_sliders else []) + [self.table, self.status]),
                              self.image])
        self.update()

    def _compute(self):
        from ..dynamics import Q_D
        mn = self._numeric_now()
        end = np.array([s.value for s in self.end_sliders])
        tr = self._motion(mn, end=end)
        QD = Q_D(mn, tr.q, tr.qd, tr.qdd)
        self.data = {"model": mn, "traj": tr, "QD": QD, "peak": np.abs(QD).max(axis=0), "end": end}

    def _draw(self):
        from ..analysis.ablation import force_unit
        d = self.data
        mn, tr = d["model"], d["traj"]
        gs = self.fig.add_gridspec(2, 2, width_ratios=(1.1, 1), left=0.0, right=0.92, top=0.94,
                                   bottom=0.09, wspace=0.25, hspace=0.35)
        ax3 = self.fig.add_subplot(gs[:, 0], projection="3d")
        box = view_box(mn, q=tr.q)
        for k, idx in enumerate(np.linspace(0, len(tr) - 1, 5).astype(int)):
            last = idx == len(tr) - 1
            draw_arm(ax3, mn, tr.q[idx], box=box, alpha=0.3 if last else 0.08, legend=last,
                     label_joints=last, color=None if last else "0.6",
                     skeleton_kw=None if last else dict(color="0.6", lw=1.2, ms=2))
        ax3.plot(*tr.p.T, color="tab:red", lw=2.5)
        ax3.scatter(*tr.p[0], color="tab:red", marker="s", s=30)
        ax3.set_title("Fig. 2: the point mass on a straight line (start ■, arm at 5 instants)",
                      fontsize=9)
        unit_q = lambda i: "rad" if mn.kinds[i] == "revolute" else "m"
        axq = self.fig.add_subplot(gs[0, 1])
        tw = _joint_axes_pair(axq, tr.t, tr.q, mn, "q", unit_q)
        axq.set_ylabel("joint angles [rad]")
        if tw is not None:
            tw.set_ylabel("slide [m]")
        axq.set_title("Fig. 3: the joint motions q(t)", fontsize=9)
        axf = self.fig.add_subplot(gs[1, 1], sharex=axq)
        tw = _joint_axes_pair(axf, tr.t, d["QD"], mn, "Q_D", lambda i: force_unit(mn, i + 1))
        axf.set_ylabel("drive torques [N·m]")
        if tw is not None:
            tw.set_ylabel("drive forces [N]")
        axf.set_xlabel("time t [s]")
        axf.set_title("drive forces Q_D(t) by inverse dynamics", fontsize=9)
        for a in (axq, axf):
            if "acceleration" in tr.phases and tr.phases["acceleration"][1] < tr.t[-1]:
                a.axvline(tr.phases["acceleration"][1], color="0.6", lw=0.8, ls=":")
        rows = "".join(f"<tr><td>drive {i + 1}</td><td style='text-align:right'>{p:.4g}</td>"
                       f"<td>{force_unit(mn, i + 1)}</td></tr>" for i, p in enumerate(d["peak"]))
        self.table.value = f"<b>peak |Q<sub>D</sub>|</b><table>{rows}</table>"


_EFFECT_COLORS = {"QM": "tab:blue", "QS": "tab:orange", "QK": "tab:green", "QG": "0.55"}


class AblationExplorer(_MotionBase):
    """The influence of each inertial effect on each drive (section 4, Figs. 9–11), live.

    Duration, masses and lengths on sliders; for the chosen part of the motion the
    explorer shows each drive force ``D_i`` with the paper's ablations (``D_i*``, ``D_i**``;
    :func:`lelib.plots.drive_figure`) and the share of the tangential (M q̈), centrifugal
    (S q̇²), Coriolis (2K q̇q̇) and gravity parts in each drive's peak
    (:func:`lelib.analysis.ablation.influence`).

    ``data``: ``traj``, ``influence`` (list per drive), ``ablations``
    (:func:`lelib.analysis.ablation.paper_ablations`), ``shares`` (n, 4): peak shares of QM, QS, QK, QG.
    """

    EFFECTS = ("QM", "QS", "QK", "QG")
    layout = None

    def __init__(self, model="paper-3dof", *, params=("m1", "m2", "m3", "l2", "l3"), duration=1.5,
                 start=None, end=None, samples=121, figsize=(10.5, 6.6)):
        w = _widgets()
        controls = self._init_motion(model, params, duration, start, end, samples)
        self.phase = w.Dropdown(options=[("acceleration phase (paper)", "acceleration"),
                                         ("whole motion", "all")], value="acceleration", description="part")
        self.measure = w.Dropdown(options=[("peak", "peak"), ("RMS", "rms")], value="peak",
                                  description="share by")
        self.table = w.HTML()
        self._setup(controls + [self.phase, self.measure], figsize)
        self.widget = w.VBox([
            w.HBox([w.VBox([w.HTML("<b>Motion</b>"), self.duration, self.profile, self.accel_fraction,
                            self.phase, self.measure]),
                    w.VBox([w.HTML("<b>Design</b>")] + list(self.param_sliders.values()))]),
            self.status, self.image, self.table])
        self.update()

    def _compute(self):
        from ..analysis.ablation import influence, paper_ablations
        mn = self._numeric_now()
        tr = self._motion(mn)
        seg = tr.phase("acceleration") if self.phase.value == "acceleration" and "acceleration" in tr.phases else tr
        inf = influence(mn, seg)
        key = "share_peak" if self.measure.value == "peak" else "share_rms"
        shares = np.array([[d[key][c] or 0.0 for c in self.EFFECTS] for d in inf])
        self.data = {"model": mn, "traj": seg, "influence": inf, "ablations": paper_ablations(mn, seg),
                     "shares": shares, "measure": self.measure.value}

    def _draw(self):
        from ..analysis.ablation import EFFECT_NAMES
        from ..viz.plots import drive_figure
        d = self.data
        mn, seg, n = d["model"], d["traj"], d["model"].n
        gs = self.fig.add_gridspec(2, n, height_ratios=(1.5, 1), left=0.08, right=0.98, top=0.9,
                                   bottom=0.17, wspace=0.3, hspace=0.42)
        for i in range(n):
            ax = self.fig.add_subplot(gs[0, i])
            drive_figure(mn, seg, i + 1, ax=ax)
            ax.legend(fontsize=7, loc="best")
            ax.set_title(f"drive {i + 1}", fontsize=9)
        ax = self.fig.add_subplot(gs[1, :])
        left = np.zeros(n)
        ylab = [f"drive {i + 1}" for i in range(n)]
        for c, col in zip(self.EFFECTS, _EFFECT_COLORS.values()):
            v = 100 * d["shares"][:, self.EFFECTS.index(c)]
            ax.barh(ylab, v, left=left, color=col, label=EFFECT_NAMES[c])
            for y, (l, x) in enumerate(zip(left, v)):
                if x >= 6:
                    ax.text(l + x / 2, y, f"{x:.0f}%", ha="center", va="center", fontsize=8, color="white")
            left += v
        ax.set_xlim(0, 100)
        ax.invert_yaxis()
        ax.set_xlabel(f"share of each effect in the drive's {d['measure']} [%] (sum of |parts| = 100 %)")
        ax.legend(fontsize=8, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.35))
        part = "acceleration phase" if "acceleration" in seg.phases and len(seg.phases) == 1 else "whole motion"
        self.fig.suptitle(f"Influence of the inertial forces on the drives — {part}, "
                          f"T = {self.duration.value:.3g} s", fontsize=10)
        td = "<td style='padding:0 8px;text-align:right'>{}</td>"
        head = ("<tr><th></th><th style='padding:0 8px'>peak |Q<sub>D</sub>|</th>"
                + "".join(f"<th style='padding:0 8px'>{c}</th>" for c in ("tangential", "centrifugal",
                                                                         "Coriolis", "gravity"))
                + "<th style='padding:0 8px'>error of each ablation (of the peak)</th></tr>")
        rows = []
        for inf in d["influence"]:
            i = inf["drive"]
            abl = [v for v in d["ablations"].values() if v["drive"] == i]
            err = ", ".join(f"{v['label']}: {100 * (v['error_peak'] or 0):.1f} %" for v in abl)
            rows.append(f"<tr><th style='padding:0 8px'>drive {i}</th>"
                        + td.format(f"{inf['peak']['QD']:.4g} {inf['unit']}")
                        + "".join(td.format(f"{100 * (inf['share_peak'][c] or 0):.1f} %") for c in self.EFFECTS)
                        + f"<td style='padding:0 8px'>{err}</td></tr>")
        self.table.value = "<table>" + head + "".join(rows) + "</table>"


class DesignExplorer(_MotionBase):
    """Compare an alternative design or motion with a baseline (section 5 of METHOD.md: the
    method's purpose) — peak and RMS drive forces, and peak mechanical power per drive.

    The baseline is fixed at construction (the model's defaults, the given duration and
    the paper's time law); the sliders change the alternative: parameters, duration,
    time law, and an offset of the whole line (``dx``, ``dz``).

    ``data``: ``base`` and ``alt`` dicts with ``traj``, ``QD``, ``peak``, ``rms``, ``power``
    (max |Q_D,i q̇_i|); ``change`` the relative change of the peaks, alt/base − 1.
    """

    layout = None

    def __init__(self, model="paper-3dof", *, params=("m3", "l2", "l3"), duration=1.5, start=None,
                 end=None, samples=151, figsize=(10.5, 6.0)):
        w = _widgets()
        controls = self._init_motion(model, params, duration, start, end, samples)
        self.dx = _slider("line shift dx [m]", -0.3, 0.3, 0.0)
        self.dz = _slider("line shift dz [m]", -0.2, 0.2, 0.0)
        self.table = w.HTML()
        self._setup(controls + [self.dx, self.dz], figsize)
        self.base = self._run(self.model if self.model.is_numeric else self.model.numeric(),
                              duration, "accel-decel", 0.5, self.start, self.end)
        self.widget = w.VBox([
            w.HBox([w.VBox([w.HTML("<b>Alternative motion</b>"), self.duration, self.profile,
                            self.accel_fraction, self.dx, self.dz]),
                    w.VBox([w.HTML("<b>Alternative design</b>")] + list(self.param_sliders.values()))]),
            self.status, self.image, self.table])
        self.update()

    def _run(self, mn, duration, profile, accel_fraction, start, end):
        from ..dynamics import Q_D
        tr = self._motion(mn, duration=duration, profile=profile, accel_fraction=accel_fraction,
                          start=start, end=end)
        QD = Q_D(mn, tr.q, tr.qd, tr.qdd)
        return {"model": mn, "traj": tr, "QD": QD, "peak": np.abs(QD).max(axis=0),
                "rms": np.sqrt(np.mean(QD ** 2, axis=0)), "power": np.abs(QD * tr.qd).max(axis=0)}

    def _compute(self):
        shift = np.array([self.dx.value, 0.0, self.dz.value])
        alt = self._run(self._numeric_now(), self.duration.value, self.profile.value,
                        self.accel_fraction.value, self.start + shift, self.end + shift)
        self.data = {"base": self.base, "alt": alt,
                     "change": {k: alt[k] / np.where(self.base[k] > 0, self.base[k], np.nan) - 1
                                for k in ("peak", "rms", "power")}}

    def _draw(self):
        from ..analysis.ablation import force_unit
        d = self.data
        b, a = d["base"], d["alt"]
        mn = a["model"]
        n = mn.n
        gs = self.fig.add_gridspec(2, n, height_ratios=(1.4, 1), left=0.08, right=0.98, top=0.9,
                                   bottom=0.08, wspace=0.3, hspace=0.35)
        for i in range(n):
            ax = self.fig.add_subplot(gs[0, i])
            ax.plot(b["traj"].t, b["QD"][:, i], color="0.5", ls="--", lw=1.5, label="baseline")
            ax.plot(a["traj"].t, a["QD"][:, i], color=f"C{i}", lw=2, label="alternative")
            ax.set_xlabel("time t [s]")
            ax.set_ylabel(f"Q_D{i + 1} [{force_unit(mn, i + 1)}]")
            ax.set_title(f"drive {i + 1}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        ax = self.fig.add_subplot(gs[1, :])
        x = np.arange(n)
        for k, (key, lab) in enumerate((("peak", "peak |Q_D|"), ("rms", "RMS Q_D"),
                                        ("power", "peak |Q_D q̇|"))):
            v = 100 * d["change"][key]
            bars = ax.bar(x + (k - 1) * 0.27, v, 0.25, label=lab)
            ax.bar_label(bars, fmt="%+.0f%%", fontsize=7, padding=2)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(x, [f"drive {i + 1}" for i in range(n)])
        ax.set_ylabel("alternative vs baseline [%]")
        ax.legend(fontsize=8, ncol=3)
        ax.grid(axis="y", alpha=0.3)
        self.fig.suptitle("Alternative against baseline: drive forces along the motion", fontsize=10)
        rows = "".join(
            f"<tr><td>drive {i + 1}</td><td>{b['peak'][i]:.4g}</td><td>{a['peak'][i]:.4g}</td>"
            f"<td>{100 * d['change']['peak'][i]:+.1f} %</td><td>{force_unit(mn, i + 1)}</td></tr>"
            for i in range(n))
        self.table.value = ("<table><tr><th></th><th>baseline peak</th><th>alternative peak</th>"
                            "<th>change</th><th></th></tr>" + rows + "</table>")
