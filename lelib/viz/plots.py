"""The paper's figures: time histories (Figs. 4–11) and coefficient surfaces (Figs. 12–15).

Every function builds a standalone :class:`matplotlib.figure.Figure` (no pyplot state,
safe under the Agg backend and in notebooks) or draws into a given ``ax``.

=========  ============================================================================
Fig. 4     ``m11(t) = m111 + m211 + m311``, ``m211(t)``, ``m311(t)``
Fig. 5     ``s21(t) = s221 + s321`` with its per-link parts
Fig. 6     ``s23(t) = s323``, ``s31(t) = s331``
Fig. 7     ``k11(t) = k211 + k311`` with its per-link parts
Fig. 8     ``k12(t) = k312``
Fig. 9–11  drive forces ``Q_D1 … Q_D3`` on the acceleration phase (solid ``D_i``) and the
           ablations (dashed ``D_i*``, dash-dotted ``D_i**``) of :data:`lelib.paper.ABLATIONS`
Fig. 12–15 surfaces ``m311(q2, q3)``, ``m11(q2, q3)``, ``s31(q2, q3)``, ``k12(q2, q3)``
=========  ============================================================================

The paper's Figs. 5–6 and 7–8 each show three and two coefficients over two figures;
the split above (a total with its per-link parts, then the rest) is this library's
reading — the figures themselves were lost.

>>> import lelib
>>> from lelib.analysis.trajectory import line_trajectory
>>> arm = lelib.load_model('paper-3dof').numeric()
>>> tr = line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5, samples=41)
>>> fig = coefficient_figure(arm, tr, ['m11', 'm211', 'm311'], title='Fig. 4')
>>> [a.get_ylabel() for a in fig.axes]
['coefficient [kg·m²]']
"""
from __future__ import annotations

import re

import numpy as np

from ..analysis.ablation import ablate_many, coefficient_history, force_unit
from ..analysis.extrema import KIND_LABEL       # what a legend calls a critical point of each class
from ..i18n import N_, gettext as _, unit as unit_text
from ..paper import ABLATIONS, FIGURES
from ..notation import coefficient_unit, time_label

__all__ = ["KIND_STYLE", "KIND_LABEL", "tex_name", "spec_title", "coefficient_figure", "drive_figure", "surface_figure",
           "spec_figure", "paper_figure", "save_figure", "new_figure"]

#: marker style of a critical point by its class (:func:`lelib.analysis.extrema.classify`)
KIND_STYLE = {"minimum": dict(marker="v", color="tab:blue"),
               "maximum": dict(marker="^", color="tab:red"),
               "saddle": dict(marker="X", color="black"),
               "degenerate": dict(marker=".", color="0.4")}


def new_figure(*, figsize=(7.0, 4.2), rows=1, projection=None, sharex=True):
    """A standalone Figure with ``rows`` stacked axes (no pyplot)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    if projection == "3d":
        # markers must stay visible over the surface: explicit z-order instead of mplot3d's
        fig.add_subplot(1, 1, 1, projection="3d", computed_zorder=False)
    elif projection:
        fig.add_subplot(1, 1, 1, projection=projection)
    else:
        fig.subplots(rows, 1, sharex=sharex, squeeze=False)
    return fig


def tex_name(name):
    """Mathtext for a paper name: ``'m311'`` → ``$m_{311}$``, ``'QG3'`` → ``$Q_{G3}$``, sums too."""
    out = []
    for part in str(name).split("+"):
        p = part.strip()
        m = re.fullmatch(r"(QG|QD|QM|QS|QK|QF)_?(\d+)", p)
        if m:
            out.append(f"Q_{{{m.group(1)[1:]}{m.group(2)}}}")
            continue
        m = re.fullmatch(r"([msk])_?([\d_]+)", p)
        out.append(f"{m.group(1)}_{{{m.group(2).strip('_').replace('_', ',')}}}" if m else p)
    return "$" + " + ".join(out) + "$"


def _unit(model, name):
    return coefficient_unit(name.split("+")[0].strip(), model.kinds)


def _axes_list(ax, rows):
    if ax is not None:
        return ax.figure, [ax] * rows
    fig = new_figure(rows=rows, figsize=(7.0, 3.2 + 1.6 * rows))
    return fig, list(fig.axes)


def coefficient_figure(model, traj, names, *, title=None, ax=None):
    """Coefficient histories along a trajectory (Figs. 4–8), one axes per unit.

    ``names`` are paper names (``'m11'``, ``'m211'``, sums ``'m211+m311'``); values come
    from :func:`lelib.analysis.ablation.coefficient_history`.  Returns the Figure.
    """
    _need_times(traj)
    names = [names] if isinstance(names, str) else list(names)
    hist = coefficient_history(model, traj, names)
    units = []
    for nm in names:
        u = _unit(model, nm)
        if u not in units:
            units.append(u)
    fig, axes = _axes_list(ax, len(units))
    styles = ["-", "--", "-.", ":"]
    for a, u in zip(axes, units):
        k = 0
        for nm in names:
            if _unit(model, nm) != u:
                continue
            a.plot(traj.t, hist[nm], styles[k % 4], lw=1.8, label=tex_name(nm))
            k += 1
        a.set_ylabel(_("coefficient [{unit}]").format(unit=unit_text(u)))
        a.grid(True, alpha=0.3)
        a.legend(loc="best")
    axes[-1].set_xlabel(time_label())
    _mark_phases(axes, traj)
    fig.suptitle(title or _("{names} along the motion — {model}").format(names=", ".join(names), model=model.name))
    return fig


def _need_times(traj):
    """Time histories need the sample times: a Trajectory, not bare joint values."""
    if not hasattr(traj, "t"):
        raise TypeError(f"traj: expected a lelib Trajectory (with times t), got {type(traj).__name__}; "
                        "make one with lelib.analysis.trajectory.line_trajectory or joint_trajectory")


def _mark_phases(axes, traj):
    ph = getattr(traj, "phases", {}) or {}
    for name, (a, b) in ph.items():
        if name != "acceleration":
            continue
        for k, ax in enumerate(dict.fromkeys(axes)):
            if b < traj.t[-1]:
                ax.axvline(b, color="0.6", lw=0.8, ls=":", label=_("end of acceleration") if k == 0 else None)
                ax.legend(loc="best")


def drive_figure(model, traj, drive, *, ablations=None, loads=None, title=None, ax=None):
    """Drive force ``Q_Di`` (solid ``D_i``) and ablated forces (dashed) — Figs. 9–11.

    ``ablations``: keys of :data:`lelib.paper.ABLATIONS` (default: the paper's two
    for this drive) or a dict ``{label: zero-list}`` for any user-chosen ablation.
    Pass ``traj.phase('acceleration')`` for the paper's acceleration phase.
    """
    if isinstance(drive, bool) or not isinstance(drive, (int, np.integer)) or not 1 <= drive <= model.n:
        raise ValueError(f"drive: expected 1..{model.n} (1-based), got {drive!r}")
    i = int(drive) - 1
    _need_times(traj)
    if isinstance(ablations, str):
        ablations = [ablations]
    if ablations is None:
        ablations = [k for k, v in ABLATIONS.items() if v["drive"] == drive]
    if isinstance(ablations, dict):
        specs = [(lab, zero) for lab, zero in ablations.items()]
    else:
        specs = []
        for k in ablations:
            if k not in ABLATIONS:
                raise ValueError(f"ablations: unknown key {k!r}; the paper's are {', '.join(ABLATIONS)}")
            if ABLATIONS[k]["drive"] != drive:
                raise ValueError(f"ablations: {k} belongs to drive {ABLATIONS[k]['drive']}, not {drive}")
            specs.append((ABLATIONS[k]["label"] + "  [" + ", ".join(ABLATIONS[k]["zero"])
                          + " = 0]", ABLATIONS[k]["zero"]))
    full, *curves = (np.atleast_2d(x)[:, i] for x in
                     ablate_many(model, traj, [[]] + [zero for _, zero in specs], loads=loads))
    fig, axes = _axes_list(ax, 1)
    a = axes[0]
    a.plot(traj.t, full, "-", color="black", lw=2.0, label=f"$D_{drive}$ = $Q_{{D{drive}}}$")
    for k, ((lab, _zero), y) in enumerate(zip(specs, curves)):
        a.plot(traj.t, y, ["--", "-."][k % 2], lw=1.6, label=lab)
    a.axhline(0, color="0.7", lw=0.6)
    a.set_xlabel(time_label())
    a.set_ylabel(_("drive force {Q} [{unit}]").format(Q=f"$Q_{{D{drive}}}$",
                                                      unit=unit_text(force_unit(model, drive))))
    a.grid(True, alpha=0.3)
    a.legend(loc="best")
    fig.suptitle(title or _("Drive {drive}: full force and ablations — {model}").format(drive=drive, model=model.name))
    return fig


def surface_figure(model, name, box, *, joints=(2, 3), q_fixed=None, resolution=200, search=None,
                   title=None, ax=None, polygons=60):
    """A coefficient over two joints as a 3-D surface with its critical points (Figs. 12–15).

    Values from :func:`lelib.analysis.extrema.surface` (batched); ``search`` is an
    :class:`lelib.analysis.extrema.ExtremaSearch` (e.g. from :func:`lelib.analysis.extrema.find_extrema`)
    whose critical points are marked by class, with the largest and smallest values on
    the box.  ``polygons`` caps the drawn mesh (the data keep full resolution).
    """
    from ..analysis.extrema import surface

    joints = (2, 3) if joints is None else joints
    X, Y, Z = surface(model, name, box, joints=joints, q_fixed=q_fixed, resolution=resolution)
    if ax is None:
        fig = new_figure(figsize=(7.0, 5.6), projection="3d")
        ax = fig.axes[0]
    fig = ax.figure
    # the surface is rasterized so that the SVG stays small; axes and text stay vector
    ax.plot_surface(X, Y, Z, cmap="viridis", rcount=polygons, ccount=polygons, linewidth=0,
                    antialiased=True, alpha=0.85, zorder=1, rasterized=True)
    floor = float(Z.min() - 0.15 * (Z.max() - Z.min() + 1e-300))
    ax.contour(X, Y, Z, levels=15, zdir="z", offset=floor, cmap="viridis", linewidths=0.7, zorder=0)
    ax.set_zlim(floor, float(Z.max()))
    j1, j2 = joints
    unit = lambda j: "m" if model.kinds[j - 1] == "prismatic" else "rad"
    ax.set_xlabel(f"$q_{j1}$ [{unit_text(unit(j1))}]")
    ax.set_ylabel(f"$q_{j2}$ [{unit_text(unit(j2))}]")
    ax.set_zlabel(f"{tex_name(name)} [{unit_text(_unit(model, name))}]")
    k = np.unravel_index(np.argmax(Z), Z.shape)
    l = np.unravel_index(np.argmin(Z), Z.shape)
    ax.scatter([X[k]], [Y[k]], [Z[k]], marker="o", s=50, facecolors="none", edgecolors="tab:red",
               label=_("largest on box: {value}").format(value=f"{Z[k]:.4g}"), depthshade=False, zorder=5)
    ax.scatter([X[l]], [Y[l]], [Z[l]], marker="o", s=50, facecolors="none", edgecolors="tab:blue",
               label=_("smallest on box: {value}").format(value=f"{Z[l]:.4g}"), depthshade=False, zorder=5)
    if search is not None:
        seen = set()
        for r in search.critical:
            st = KIND_STYLE[r.kind]
            lab = _(KIND_LABEL[r.kind]) if r.kind not in seen else None
            seen.add(r.kind)
            ax.scatter([r.q[j1 - 1]], [r.q[j2 - 1]], [r.value], s=60 if r.kind != "degenerate" else 12,
                       label=lab, depthshade=False, zorder=6, **st)
            ax.scatter([r.q[j1 - 1]], [r.q[j2 - 1]], [floor], s=25 if r.kind != "degenerate" else 6,
                       depthshade=False, zorder=2, **st)
    ax.legend(loc="upper left", fontsize=8)
    fixed = [f"q{j} = {0 if q_fixed is None else float(np.asarray(q_fixed)[j - 1]):g}"
             for j in range(1, model.n + 1) if j not in (j1, j2)]
    fig.suptitle(title or f"{name}(q{j1}, q{j2}) — {model.name}" + (f", {', '.join(fixed)}" if fixed else ""))
    return fig


def spec_title(spec, *, translate=True):
    """A figure spec's title (None when it has none) in the current language (``translate=False``:
    in English); ``title_fields`` fill its ``{placeholders}`` after the lookup."""
    title = spec.get("title")
    if not title:
        return None
    title = _(title) if translate else title
    return title.format(**spec["title_fields"]) if "title_fields" in spec else title


def spec_figure(spec, model, traj=None, *, box=None, joints=(2, 3), q_fixed=None, resolution=200,
                search=None, loads=None):
    """The figure a spec describes — one entry of :data:`lelib.paper.FIGURES` or of a study of
    :mod:`lelib.reproduce` (``kind`` ``'coefficients'`` with ``names``, ``'drive'`` with
    ``drive`` and optional ``ablations``, ``'surface'`` with ``name``; ``title``).

    Histories and drive forces need ``traj`` (for a drive, pass the phase to show); a
    surface needs ``box`` over ``joints`` (the others at ``q_fixed``).
    """
    kind = spec.get("kind")
    title = spec_title(spec)
    if kind in ("coefficients", "drive") and traj is None:
        raise ValueError(f"figure {title or kind!r}: needs a trajectory (traj=...)")
    if kind == "coefficients":
        return coefficient_figure(model, traj, spec["names"], title=title)
    if kind == "drive":
        return drive_figure(model, traj, spec["drive"], ablations=spec.get("ablations"), loads=loads,
                            title=title)
    if kind == "surface":
        if box is None:
            raise ValueError(f"figure {title or kind!r}: needs box=[(low, high), (low, high)] for "
                             f"joints {tuple(joints)}")
        return surface_figure(model, spec["name"], box, joints=joints, q_fixed=q_fixed,
                              resolution=resolution, search=search, title=title)
    raise ValueError(f"figure: unknown kind {kind!r}; use 'coefficients', 'drive' or 'surface'")


def paper_figure(number, model, traj=None, *, box=None, resolution=200, search=None, loads=None):
    """One of the paper's Figs. 4–15 (see :data:`lelib.paper.FIGURES`) for ``paper-3dof``-like models.

    Figs. 4–8 need ``traj`` (the whole motion), Figs. 9–11 ``traj`` (the acceleration phase
    is selected here when the trajectory has one), Figs. 12–15 ``box`` for (q2, q3).
    """
    if number not in FIGURES:
        raise ValueError(f"figure: the paper's figures here are {min(FIGURES)}–{max(FIGURES)}, "
                         f"got {number!r}")
    spec = FIGURES[number]
    if spec["kind"] == "drive" and "acceleration" in getattr(traj, "phases", {}):
        traj = traj.phase("acceleration")
    if spec["kind"] == "surface" and box is None:
        raise ValueError(f"figure {number}: needs box=[(q2_low, q2_high), (q3_low, q3_high)]")
    return spec_figure(spec, model, traj, box=box, resolution=resolution, search=search, loads=loads)


def save_figure(fig, stem, formats=("png", "svg"), dpi=110):
    """Write ``stem.png``, ``stem.svg`` …; returns the paths."""
    paths = []
    for f in formats:
        p = f"{stem}.{f}"
        fig.savefig(p, dpi=dpi)
        paths.append(p)
    return paths

