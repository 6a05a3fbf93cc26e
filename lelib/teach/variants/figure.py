"""A variant's figure: the arm drawn by :func:`lelib.viz.armview.draw_arm` with its link
frames (the ``A_0,k`` of eq. (5)), dimension lines for its lengths and radii, and a panel
listing the joints, the bodies and the values."""
from __future__ import annotations

import numpy as np

from ...i18n import gettext as _

__all__ = ["variant_figure", "dimension_lines"]


def _numeric_values(variant):
    """Floats for every parameter: the variant's values, or the paper's for its symbolic arm."""
    if variant.is_paper:
        from ... import paper
        return {n: paper.PARAMETERS[n] for n in variant.parameters}
    return {n: float(f) for n, f in variant.values}


def _numeric_model(variant):
    vals = _numeric_values(variant)
    return variant.spec.model(variant.bodies, vals).numeric()


def dimension_lines(variant, q):
    """``[(parameter, p0 (3,), p1 (3,))]`` in the base frame at configuration ``q``: the segment
    each dimension of the figure measures."""
    from ...viz.armview import arm_geometry
    model = _numeric_model(variant)
    frames = arm_geometry(model, np.asarray(q, float))["frames"]
    vals = _numeric_values(variant)
    out = []
    for name, (fa, pa), (fb, pb) in variant.spec.dimensions(vals, variant.bodies):
        pts = []
        for f, p in ((fa, pa), (fb, pb)):
            T = np.eye(4) if f == 0 else frames[f - 1]
            pts.append((T @ np.array([float(c) for c in p] + [1.0]))[:3])
        out.append((name, pts[0], pts[1]))
    return out


def _offset(p0, p1, size, name):
    """Where a dimension line is drawn: beside the segment, so that it does not cover the link
    (radii are drawn in place)."""
    if name[0] in "Rr":
        return np.zeros(3)
    d = p1 - p0
    up = np.array([0.0, 0.0, 1.0])
    if np.linalg.norm(np.cross(d, up)) < 1e-9 * max(1.0, np.linalg.norm(d)):
        side = np.array([-1.0, -1.0, 0.0]) / np.sqrt(2)       # a vertical segment: to one side
    else:
        side = up - d * (d @ up) / (d @ d)                      # else above it
        side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-12 else up
    return 0.09 * size * side


def variant_figure(variant, q=None, *, figsize=(10.5, 5.6), dpi=100, title=None):
    """The arm of ``variant`` at ``q`` (default: the structure's drawing pose) with its frames
    and dimensions, and a side panel with the problem's data.  Returns the Figure."""
    import matplotlib.pyplot as plt
    from ...viz.armview import draw_arm, view_box
    from .variant import value_text

    model = _numeric_model(variant)
    vals = _numeric_values(variant)
    q = np.asarray(variant.spec.pose(vals) if q is None else q, dtype=float)
    if q.shape != (variant.n,) or not np.all(np.isfinite(q)):
        raise ValueError(f"q: expected {variant.n} finite joint values for this arm, got {q!r}")
    fig = plt.figure(figsize=figsize, dpi=dpi, layout="constrained")
    grid = fig.add_gridspec(1, 2, width_ratios=(1.55, 1))
    ax = fig.add_subplot(grid[0, 0], projection="3d")
    centre, size = view_box(model, q=np.array([q, np.zeros_like(q)]))
    size = max(size, 0.35)
    draw_arm(ax, model, q, triads=True, box=(centre, size), legend=True)
    for name, p0, p1 in dimension_lines(variant, q):
        off = _offset(p0, p1, size, name)
        a, b = p0 + off, p1 + off
        if np.any(off):
            for p, e in ((p0, a), (p1, b)):
                ax.plot(*zip(p, e), color="0.45", lw=0.6)
        ax.plot(*zip(a, b), color="k", lw=1.0, marker="|", ms=6)
        label = name if variant.is_paper else value_text(variant, name, tex=False)
        vertical = abs((b - a)[2]) > 0.9 * np.linalg.norm(b - a)
        ax.text(*((a + b) / 2 + 0.3 * off), label, fontsize=8, color="k",
                ha="right" if vertical else "center", va="center" if vertical else "bottom",
                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75))
    ax.view_init(elev=variant.spec.view[0], azim=variant.spec.view[1])
    qtxt = ", ".join(f"{x:.2g}" for x in q)
    ax.set_title(_("drawn at q = ({q})").format(q=qtxt), fontsize=9)
    side = fig.add_subplot(grid[0, 1])
    side.axis("off")
    st = variant.spec
    rows = [title or (_(st.title) + ("" if variant.is_paper else "\n" + _("variant {arm}").format(
        arm=variant.arm_id))), ""]
    for i, spec in enumerate(st.links, start=1):
        rows.append((_("joint {i} (R, {name}): about local {axis}") if spec.joint == "revolute" else
                     _("joint {i} (P, {name}): along local {axis}")).format(
                         i=i, name=_(spec.name), axis=spec.axis))
    rows.append("")
    for i, (spec, key) in enumerate(zip(st.links, variant.bodies), start=1):
        rows.append(_("link {i}: {body}").format(i=i, body=_(spec.option(key).label)))
    rows.append("")
    if variant.is_paper:
        rows.append(_("parameters: {names}").format(names=", ".join(variant.parameters)))
        rows.append(_("(drawn with lelib.paper.PARAMETERS)"))
    else:
        for name in variant.parameters:
            rows.append(value_text(variant, name, tex=False))
    rows += ["", _("gravity: g along −z0"), _("frames: x red, y green, z blue")]
    side.text(0.0, 1.0, "\n".join(rows), va="top", ha="left", fontsize=9, family="monospace",
              transform=side.transAxes)
    return fig
