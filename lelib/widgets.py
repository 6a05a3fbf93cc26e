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
``SurfaceExplorer``    a coefficient over two joint variables in 3-D (Figs. 12–15)
=====================  ==============================================================
"""
from __future__ import annotations

import io

import numpy as np
import sympy as sp

from . import dynamics
from .armview import draw_arm, joint_ranges, view_box
from .models import load_model
from .notation import parse_name, coefficient_unit

__all__ = ["PoseExplorer", "BodyExplorer", "CoefficientExplorer", "SurfaceExplorer",
           "DEFAULT_RANGES"]

# Slider ranges for the built-in models' prismatic joints (revolute joints: ±π).
DEFAULT_RANGES = {"paper-3dof": {"q2": (0.0, 0.6)}}


def _widgets():
    import ipywidgets as w
    return w


def _figure(size):
    from matplotlib.figure import Figure
    return Figure(figsize=size, layout="constrained")


def _models(model, params):
    """(symbolic-or-numeric model, numeric model) from a name, a Model and overrides."""
    m = load_model(model) if not hasattr(model, "links") else model
    return m, (m.numeric(params) if not m.is_numeric or params else m)


def _q_label(model, i):
    return f"q{i + 1} [{'rad' if model.kinds[i] == 'revolute' else 'm'}]"


class _Explorer:
    """Shared plumbing: rendering to an Image widget, wiring, error line, display."""

    dpi = 80

    def _setup(self, controls, figsize):
        w = _widgets()
        self.fig = _figure(figsize)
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
    step = step or (hi - lo) / 200
    return w.FloatSlider(value=float(np.clip(value, lo, hi)), min=lo, max=hi, step=step,
                         description=desc, continuous_update=False, readout_format=".3g",
                         style={"description_width": "initial"})


def _param_sliders(model, names, values):
    """Sliders for model parameters (``'m3'``, ``'l3'`` …): 0.1× … 3× the default value."""
    out = {}
    for name in names or ():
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
        from .armview import arm_geometry
        from .kinematics import twists
        mn, q = self.numeric, self.q
        d = arm_geometry(mn, q)
        if self.velocities.value:
            k = max(i for i in range(mn.n) if np.isfinite(d["coms"][i]).all())
            p = np.append(d["coms"][k], 1.0)
            Dl = twists(mn, q)                           # ∂A_0,k/∂q_i = Δ_i A_0,k (i ≤ k)
            d["dp"] = np.array([(Dl[i] @ p)[:3] if i <= k else np.zeros(3) for i in range(mn.n)])
            d["dp_link"] = k + 1
        if set(self.readout) & {"M", "S", "K", "QG"}:
            d.update({key: v for key, v in dynamics.dynamics_terms(mn, q).items() if key != "h"})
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
            from .notation import pairs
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
    from . import bodies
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
        self.kind = w.Dropdown(options=list(_BODY_KINDS), value=kind, description="body")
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
        from .armview import _BOX_FACES, equivalent_box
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
            faces = [[V[i] for i in f] for f in _BOX_FACES]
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
        return f"$${_tex_name(self.name.value)} = {sp.latex(e)}$$"


def _tex_name(name):
    if name.startswith("QG"):
        return "Q_{G" + name[2:] + "}"
    return f"{name[0]}_{{{name[1:]}}}"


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
        self.variable = w.Dropdown(options=[f"q{i + 1}" for i in range(mn.n)], value=variable,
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

    The remaining joints and the chosen parameters sit on sliders; the grid's largest and
    smallest values are marked.  The grid is one batched call of
    :func:`lelib.coefficient`.
    """

    def __init__(self, model="paper-3dof", name="m311", x="q2", y="q3", *, params=(), ranges=None,
                 names=None, resolution=61, figsize=(6.4, 5.2)):
        w = _widgets()
        mn = self._init_model(model, name, params, ranges, names)
        opts = [f"q{i + 1}" for i in range(mn.n)]
        self.x = w.Dropdown(options=opts, value=x, description="x axis")
        self.y = w.Dropdown(options=opts, value=y, description="y axis")
        q0 = [0.5 * (lo + hi) if lo > 0 or hi < 0 else 0.0 for lo, hi in self.ranges]
        self.sliders = [_slider(_q_label(mn, i), lo, hi, q0[i]) for i, (lo, hi) in enumerate(self.ranges)]
        self.resolution = resolution
        self._setup([self.name, self.x, self.y] + self.sliders + list(self.param_sliders.values()), figsize)
        ps = list(self.param_sliders.values())
        self.widget = w.HBox([w.VBox([self.name, self.x, self.y, w.HTML("<b>Other joints</b>")]
                                     + self.sliders + ([w.HTML("<b>Parameters</b>")] + ps if ps else [])
                                     + [self.status]),
                              w.VBox([self.expr, self.image])])
        self.update()

    @property
    def q(self):
        return np.array([s.value for s in self.sliders])

    def _compute(self):
        ix, iy = int(self.x.value[1:]) - 1, int(self.y.value[1:]) - 1
        if ix == iy:
            raise ValueError("x axis and y axis: choose two different joints")
        mn = self._numeric_now()
        r = self.resolution
        X, Y = np.meshgrid(np.linspace(*self.ranges[ix], r), np.linspace(*self.ranges[iy], r))
        Q = np.tile(self.q, (r * r, 1))
        Q[:, ix], Q[:, iy] = X.ravel(), Y.ravel()
        Z = dynamics.coefficient(mn, self.name.value, Q).reshape(r, r)
        a, b = np.argmax(Z), np.argmin(Z)
        self.data = {"X": X, "Y": Y, "Z": Z, "ix": ix, "iy": iy,
                     "grid_max": (X.flat[a], Y.flat[a], Z.flat[a]),
                     "grid_min": (X.flat[b], Y.flat[b], Z.flat[b])}

    def _draw(self):
        d = self.data
        mn = self.numeric
        name = self.name.value
        self.expr.value = self._latex()
        ax = self.fig.add_subplot(projection="3d")
        surf = ax.plot_surface(d["X"], d["Y"], d["Z"], cmap="viridis", alpha=0.85, lw=0)
        unit = coefficient_unit(name, mn.kinds)
        self.fig.colorbar(surf, ax=ax, shrink=0.6, pad=0.1, label=f"{name} [{unit}]")
        for key, col, lab in (("grid_max", "tab:red", "largest on grid"),
                              ("grid_min", "tab:blue", "smallest on grid")):
            px, py, pz = d[key]
            ax.scatter([px], [py], [pz], color=col, s=40, depthshade=False,
                       label=f"{lab}: {pz:.4g} at ({px:.3g}, {py:.3g})")
        ax.set_xlabel(_q_label(mn, d["ix"])); ax.set_ylabel(_q_label(mn, d["iy"]))
        ax.set_zlabel(f"{name} [{unit}]")
        ax.legend(fontsize=7, loc="upper left")
        ax.set_title(f"{name}({self.x.value}, {self.y.value})", fontsize=10)
