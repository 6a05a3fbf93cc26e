"""3-D pictures of a chain: joints, frames ``A_0,k`` (5) and each link's body.

A body is drawn as its *equivalent box*: the uniform box with the same pseudo-inertia
``H`` (same mass, centre of mass and second moments about it).  A box of edges
``s_x, s_y, s_z`` has ``∫(x − x̄)² dm = m s_x²/12``, so the edges follow from the
eigenvalues λ of ``J_c = H[:3, :3] − m c cᵀ`` as ``s = √(12 λ / m)``.  The tube of the
paper's link 1 becomes a square column, the bar of link 2 itself, and a point mass
(all λ = 0) a dot.

Everything is batched: ``arm_geometry(model, q)`` with q of shape (N, n) returns
arrays with a leading N axis, ready for drawing several instants of a motion.

>>> from lelib.models import load_model
>>> g = arm_geometry(load_model('paper-3dof').numeric(), [0.0, 0.2, 0.0])
>>> g['coms'][2].round(3).tolist()          # the point mass m3: l2 + q2 + l3 out, at height l1
[0.75, 0.0, 0.6]
"""
from __future__ import annotations

import numpy as np

from ..i18n import gettext as _
from ..kinematics import as_q, frames
from ..notation import link_name

__all__ = ["arm_geometry", "equivalent_box", "equivalent_boxes", "draw_arm", "view_box", "view_limits",
           "joint_ranges", "plane_of_motion", "frame_view", "ArmArtists", "LabelLayer"]

BOX_FACES = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
_COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
           "tab:pink", "tab:olive", "tab:cyan"]


def _numeric(model):
    if not model.is_numeric:
        raise ValueError(f"model {model.name!r}: drawing needs numbers for "
                         f"{[s.name for s in model.parameters]}; use model.numeric(...)")
    return model


def equivalent_box(H):
    """Vertices (8, 3), in the body's frame, of the uniform box with pseudo-inertia ``H``
    (a numeric 4×4 with mass > 0)."""
    H = np.asarray(H, dtype=float)
    if H.shape != (4, 4):
        raise ValueError(f"H: expected a 4×4 pseudo-inertia, got shape {H.shape}")
    m = H[3, 3]
    if not m > 0:
        raise ValueError(f"H: the equivalent box needs a mass > 0, got H[4,4] = {m:g}")
    c = H[:3, 3] / m
    Jc = H[:3, :3] - m * np.outer(c, c)            # second moments about the centre of mass
    lam, V = np.linalg.eigh((Jc + Jc.T) / 2)
    s = np.sqrt(12.0 * np.clip(lam, 0.0, None) / m)
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    return c + (signs * s / 2) @ V.T


def equivalent_boxes(model):
    """Per link: ``(mass, vertices (8, 3) in the link's own frame)`` or None if massless."""
    _numeric(model)
    return [(H[3, 3], equivalent_box(H)) if H[3, 3] > 0 else None for H in model.arrays.H]


def arm_geometry(model, q):
    """Points of the chain at configuration(s) q, base frame.

    Returns a dict of arrays (leading axis N dropped for a single q):

    ``frames`` A_0,k (N, n, 4, 4); ``joints`` joint positions (N, n, 3) and ``axes`` their
    unit axes (N, n, 3); ``skeleton`` the polyline base → joint 1 → frame 1 → joint 2 … →
    frame n (N, 2n + 1, 3); ``coms`` every link's centre of mass (N, n, 3), NaN for a
    massless link; ``boxes`` equivalent-box vertices (N, n, 8, 3), NaN for a massless link.
    """
    model = _numeric(model)
    qa, one = as_q(model, q)
    N, n = qa.shape
    A0 = frames(model, qa)                                      # (N, n, 4, 4)
    prev = np.concatenate([np.broadcast_to(np.eye(4), (N, 1, 4, 4)), A0[:, :-1]], axis=1)
    J = prev @ model.arrays.before[None]                         # frame in which joint i moves
    joints = J[..., :3, 3]
    axes = np.einsum("nkab,kb->nka", J[..., :3, :3], model.arrays.axes)
    skel = np.empty((N, 2 * n + 1, 3))
    skel[:, 0] = 0.0
    skel[:, 1::2] = joints
    skel[:, 2::2] = A0[..., :3, 3]
    coms = np.full((N, n, 3), np.nan)
    boxes = np.full((N, n, 8, 3), np.nan)
    for k, eb in enumerate(equivalent_boxes(model)):
        if eb is None:
            continue
        m, verts = eb
        H = model.arrays.H[k]
        c = np.append(H[:3, 3] / m, 1.0)
        coms[:, k] = (A0[:, k] @ c)[:, :3]
        boxes[:, k] = np.einsum("nab,vb->nva", A0[:, k, :3, :3], verts) + A0[:, k, None, :3, 3]
    out = {"frames": A0, "joints": joints, "axes": axes, "skeleton": skel, "coms": coms,
           "boxes": boxes}
    return {k: v[0] for k, v in out.items()} if one else out


def joint_ranges(model, ranges=None):
    """(lo, hi) per joint: revolute ±π, prismatic ±(sum of the fixed offsets, at least 0.5 m);
    ``ranges`` ({'q2': (0, 0.6)} or a list) overrides."""
    _numeric(model)
    arr = model.arrays
    L = max(0.5, float(np.linalg.norm(arr.before[:, :3, 3], axis=1).sum()
                       + np.linalg.norm(arr.after[:, :3, 3], axis=1).sum()))
    out = [(-np.pi, np.pi) if r else (-L, L) for r in arr.revolute]
    if isinstance(ranges, dict):
        for name, lohi in ranges.items():
            i = int(str(name).lstrip("q")) - 1
            if not 0 <= i < model.n:
                raise ValueError(f"ranges: {name!r} is not a joint of model {model.name!r} (q1..q{model.n})")
            out[i] = tuple(float(v) for v in lohi)
    elif ranges is not None:
        out = [tuple(float(v) for v in lohi) for lohi in ranges]
        if len(out) != model.n:
            raise ValueError(f"ranges: expected {model.n} (lo, hi) pairs, got {len(out)}")
    for i, (lo, hi) in enumerate(out):
        if not lo < hi:
            raise ValueError(f"ranges: q{i + 1} needs lo < hi, got ({lo}, {hi})")
    return out


def _poses(model, ranges=None, q=None):
    """Configurations that stand for the workspace: ``q`` itself, or a sample of the joint
    ranges (random poses and every corner)."""
    if q is not None:
        return np.atleast_2d(np.asarray(q, dtype=float))
    rg = np.array(joint_ranges(model, ranges))
    n = model.n
    u = np.random.default_rng(0).uniform(size=(256, n))
    # a grid of about 2000 poses (at least the ends and middle of every range; ±π/2 for ±π)
    levels = int(min(9, max(3, round(2000 ** (1 / n))))) if n <= 6 else 3
    m = min(n, 7)
    grid = np.array(np.meshgrid(*[np.linspace(0.0, 1.0, levels)] * m)).reshape(m, -1).T
    if n > m:
        grid = np.hstack([grid, np.full((len(grid), n - m), 0.5)])
    return rg[:, 0] + np.concatenate([u, grid]) * (rg[:, 1] - rg[:, 0])


def _geometry(model, ranges=None, q=None):
    """:func:`arm_geometry` of :func:`_poses`; the workspace sample's (``q`` None) is kept in
    ``model.cache`` per joint ranges — the view's box, limits and plane all read it."""
    if q is not None or not isinstance(getattr(model, "cache", None), dict):
        return arm_geometry(model, _poses(model, ranges, q))
    key = tuple(map(tuple, np.array(joint_ranges(model, ranges), float)))
    kept = model.cache.setdefault("workspace", {})
    if key not in kept:
        if len(kept) >= 8:                    # a few ranges per model (explorers' boxes)
            kept.pop(next(iter(kept)))
        kept[key] = arm_geometry(model, _poses(model, ranges))
    return kept[key]


def _points(g):
    pts = np.concatenate([g["skeleton"].reshape(-1, 3), g["boxes"].reshape(-1, 3)])
    return pts[np.isfinite(pts).all(axis=1)]


def view_box(model, ranges=None, *, q=None):
    """``(centre (3,), half-width)`` of a cube that holds every pose over the joint ``ranges``
    (sampled), or every configuration of ``q`` (N, n) when given (e.g. a trajectory's)."""
    pts = _points(_geometry(model, ranges, q))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (lo + hi) / 2, 0.52 * float((hi - lo).max()) or 1.0


def view_limits(model, ranges=None, *, q=None, pad=0.05):
    """``(lo (3,), hi (3,))``: the tight per-axis bounds of every pose over the joint ``ranges``
    (or of the configurations ``q``), with a margin of ``pad`` times the largest extent."""
    pts = _points(_geometry(model, ranges, q))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    m = pad * max(float((hi - lo).max()), 1e-3)
    return lo - m, hi + m


def plane_of_motion(model, ranges=None):
    """The base-frame axes ``(i, j)`` (0 = x, 1 = y, 2 = z) of the plane a planar arm moves in,
    or None when the arm moves in space.

    Planar: every joint and centre of mass stays in one coordinate plane over the joint
    ranges, every revolute axis is normal to it and every prismatic axis lies in it.

    >>> from lelib.models import load_model
    >>> plane_of_motion(load_model('planar-2r').numeric()), plane_of_motion(load_model('paper-3dof').numeric())
    ((0, 1), None)
    """
    g = _geometry(model, ranges)
    pts = np.concatenate([g["skeleton"].reshape(-1, 3), g["coms"].reshape(-1, 3)])
    pts = pts[np.isfinite(pts).all(axis=1)]
    ext = max(float(np.ptp(pts, axis=0).max()), 1e-9)
    rev = np.asarray(model.arrays.revolute, bool)
    for c in range(3):
        if np.ptp(pts[:, c]) > 1e-9 * ext:
            continue
        a = np.abs(g["axes"][..., c])                  # |component of each joint axis along e_c|
        if np.all(a[:, rev] > 1 - 1e-9) and np.all(a[:, ~rev] < 1e-9):
            return tuple(k for k in range(3) if k != c)
    return None


def frame_view(ax, lo, hi, *, zoom=1.0):
    """Limits ``lo..hi`` on every axis of ``ax`` with equal scales (a 3-D box shaped like the
    workspace, or a 2-D axes with aspect 1): the arm fills the view."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    if getattr(ax, "name", "") == "3d":
        ax.set_xlim3d(lo[0], hi[0]); ax.set_ylim3d(lo[1], hi[1]); ax.set_zlim3d(lo[2], hi[2])
        ax.set_box_aspect(np.maximum(hi - lo, 1e-6 * (hi - lo).max()), zoom=zoom)
    else:
        ax.set_xlim(lo[0], hi[0]); ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")


def _hull(P):
    """Convex hull (counter-clockwise) of 2-D points (Andrew's monotone chain)."""
    P = sorted(map(tuple, np.round(P, 15)))
    if len(P) <= 2:
        return np.array(P)
    cross = lambda o, a, b: (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for p in P:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(P):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


class LabelLayer:
    """Text labels at points of a 2-D or 3-D axes, placed at draw time so that none overlaps
    another: each label sits beside its anchor on the side of its direction (e.g. an arrow's
    tip, away from the arrow), and a label that would cover one placed before it moves
    aside.  One matplotlib artist (:attr:`artist`), redrawn with the view (3-D rotation too).
    """

    def __init__(self, ax, *, fontsize=8, zorder=20):
        from matplotlib.artist import Artist

        layer = self

        class _Layer(Artist):
            def draw(self, renderer):
                if self.get_visible():
                    layer._draw(renderer)

        self.ax = ax
        self.items = []                 # (text, anchor (3,) or (2,), direction or None)
        self.fontsize = fontsize
        self.artist = _Layer()
        self.artist.set_zorder(zorder)
        ax.add_artist(self.artist)

    def add(self, text, color="k"):
        """A new label; returns its index for :meth:`move`."""
        from matplotlib.text import Text
        from matplotlib.transforms import IdentityTransform
        t = Text(0, 0, text, color=color, fontsize=self.fontsize, transform=IdentityTransform())
        t.set_figure(self.ax.figure)
        self.items.append([t, None, None, True])
        return len(self.items) - 1

    def move(self, i, anchor, direction=None, visible=True):
        """Put label i at ``anchor`` (data coordinates), beside it towards ``direction``."""
        it = self.items[i]
        it[1] = None if anchor is None else np.asarray(anchor, float)
        it[2] = None if direction is None else np.asarray(direction, float)
        it[3] = bool(visible) and anchor is not None and np.all(np.isfinite(anchor))

    def _display(self, P):
        P = np.atleast_2d(P)
        if P.shape[1] == 3:
            from mpl_toolkits.mplot3d import proj3d
            x, y, _z = proj3d.proj_transform(P[:, 0], P[:, 1], P[:, 2], self.ax.M)
            P = np.column_stack([x, y])
        return self.ax.transData.transform(P)

    def _draw(self, renderer):
        placed = []
        pad = 3.0
        for t, anchor, d, vis in self.items:
            if not vis:
                continue
            a = self._display(anchor)[0]
            u = np.array([1.0, 1.0]) / np.sqrt(2)
            if d is not None and np.linalg.norm(d) > 0:
                v = self._display(anchor + d)[0] - a
                if np.linalg.norm(v) > 1e-9:
                    u = v / np.linalg.norm(v)
            t.set_ha("left" if u[0] >= -0.3 else "right")
            t.set_va("bottom" if u[1] >= -0.3 else "top")
            pos = a + 6.0 * u
            for _k in range(12):
                t.set_position(pos)
                bb = t.get_window_extent(renderer)
                hit = next((b for b in placed if bb.x0 < b.x1 + pad and b.x0 < bb.x1 + pad
                            and bb.y0 < b.y1 + pad and b.y0 < bb.y1 + pad), None)
                if hit is None:
                    break
                # step clear of the label in the way, vertically (text is wider than tall)
                up = bb.y0 + bb.y1 >= hit.y0 + hit.y1
                pos = pos + np.array([0.0, (hit.y1 - bb.y0 + pad) if up else (hit.y0 - bb.y1 - pad)])
            placed.append(t.get_window_extent(renderer))
            t.draw(renderer)

    def extents(self, renderer):
        """Window extents of the visible labels as last placed (for tests)."""
        return [t.get_window_extent(renderer) for t, _, _, vis in self.items if vis]


class ArmArtists:
    """The arm drawn once and moved in place: :meth:`update` sets every artist to a new
    configuration without creating any (a slider refresh).

    ``ax`` is a 3-D axes, or a 2-D one for a planar arm with ``plane`` the base-frame axes
    it shows (see :func:`plane_of_motion`).  Bodies are their equivalent boxes (a point
    mass a dot), joints their axes (dashed) with labels ``q1 (R)``, frames optional triads.
    ``artists`` lists everything drawn (for :class:`lelib.viz.live.LiveFigure.animate`);
    ``handles`` the legend entries.
    """

    def __init__(self, ax, model, *, plane=None, triads=False, label_joints=True, alpha=0.35,
                 color=None, size=None, skeleton_kw=None, labels=None):
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch, Polygon

        self.ax, self.model = ax, _numeric(model)
        self.plane = None if plane is None else tuple(plane)
        self.is3d = getattr(ax, "name", "") == "3d"
        if self.is3d == (self.plane is not None):
            raise ValueError("plane: give the plane for a 2-D axes and none for a 3-D one")
        n = model.n
        self.size = float(size) if size else 2 * view_box(model)[1]
        kw = dict(color="0.25", lw=2.5, marker="o", ms=4)
        kw.update(skeleton_kw or {})
        nan3 = np.full((2, 3), np.nan)
        line = (lambda **k: ax.plot(nan3[:, 0], nan3[:, 1], nan3[:, 2], **k)[0]) if self.is3d else \
            (lambda **k: ax.plot(nan3[:, 0], nan3[:, 1], **k)[0])
        self.skeleton = line(**kw)
        self.handles = [Line2D([], [], **kw, label=_("chain (joints and frame origins)"))]
        self.bodies, self.joint_axes, self.triads = [], [], []
        self.labels = labels if labels is not None else (LabelLayer(ax) if label_joints else None)
        self.joint_labels = []
        boxes = equivalent_boxes(model)
        for k in range(n):
            col = color or _COLORS[k % len(_COLORS)]
            # a built-in arm's link names are in the catalog (lelib.models); others stay as they are
            name = _(model.links[k].name) if model.links[k].name else link_name(k + 1)
            eb = boxes[k]
            if eb is None:
                self.bodies.append(None)
            elif np.ptp(eb[1], axis=0).max() < 1e-9:            # a point mass
                self.bodies.append(line(ls="", marker="o", ms=9, color=col))
                self.handles.append(Line2D([], [], ls="", marker="o", ms=8, color=col,
                                           label=_("{k}: {name} (point mass)").format(k=k + 1, name=name)))
            else:
                if self.is3d:
                    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
                    pc = Poly3DCollection([np.zeros((4, 3))] * 6, facecolor=col, edgecolor=col,
                                          alpha=alpha, linewidths=0.5)
                    ax.add_collection3d(pc)
                else:
                    pc = Polygon(np.zeros((4, 2)), closed=True, facecolor=col, edgecolor=col,
                                 alpha=alpha, lw=0.8)
                    ax.add_patch(pc)
                self.bodies.append(pc)
                self.handles.append(Patch(facecolor=col, alpha=0.6, label=f"{k + 1}: {name}"))
            rev = model.arrays.revolute[k]
            if self.is3d or not rev:
                self.joint_axes.append(line(color=col, lw=1.2, ls="--"))
            else:                       # a revolute axis normal to the picture: a ring
                self.joint_axes.append(line(ls="", marker="o", ms=11, mfc="none", mec=col, mew=1.5))
            if self.labels is not None and label_joints:
                self.joint_labels.append(self.labels.add(f"q{k + 1} ({'R' if rev else 'P'})", col))
        if triads:                      # one line per colour, the frames' axes NaN-separated
            self.triads = [line(color=c, lw=1) for c in ("r", "g", "b")]
            self.handles.append(Line2D([], [], color="r", lw=1, label=_("frame axes x, y, z (r, g, b)")))
        self.geometry = None

    @property
    def artists(self):
        out = [self.skeleton] + [b for b in self.bodies if b is not None] + self.joint_axes
        out += self.triads
        if self.labels is not None:
            out.append(self.labels.artist)
        return out

    def _set(self, line, P):
        P = np.atleast_2d(P)
        if self.is3d:
            line.set_data_3d(P[:, 0], P[:, 1], P[:, 2])
        else:
            i, j = self.plane
            line.set_data(P[:, i], P[:, j])

    def update(self, q, *, triads=None):
        """Move every artist to configuration q (n,); returns the geometry dict
        (:func:`arm_geometry`).  ``triads`` shows or hides the frame axes."""
        return self.show(arm_geometry(self.model, np.asarray(q, dtype=float)), triads=triads)

    def show(self, g, *, triads=None):
        """Move every artist to the geometry ``g`` of one configuration (:func:`arm_geometry`)."""
        self.geometry = g
        self._set(self.skeleton, g["skeleton"])
        for k, b in enumerate(self.bodies):
            if b is None:
                continue
            V = g["boxes"][k]
            if hasattr(b, "set_marker"):
                self._set(b, g["coms"][k])
            elif self.is3d:
                b.set_verts([V[list(f)] for f in BOX_FACES])
            else:
                b.set_xy(_hull(V[:, list(self.plane)]))
        h = 0.12 * self.size
        for k, ln in enumerate(self.joint_axes):
            P, w = g["joints"][k], g["axes"][k]
            self._set(ln, P if ln.get_linestyle() == "None" else np.array([P - h * w, P + h * w]))
            if self.joint_labels:
                d = w if self.is3d else np.array([0.7, 0.7, 0.7])
                anchor = P + 1.05 * h * w if self.is3d else P
                self.labels.move(self.joint_labels[k], anchor if self.plane is None else anchor[list(self.plane)],
                                 d if self.plane is None else d[list(self.plane)])
        T = g["frames"]
        for a, ln in enumerate(self.triads):
            o, e = T[:, :3, 3], T[:, :3, 3] + 0.1 * self.size * T[:, :3, a]
            self._set(ln, np.stack([o, e, np.full_like(o, np.nan)], axis=1).reshape(-1, 3))
            if triads is not None:
                ln.set_visible(bool(triads))
        return g


def draw_arm(ax, model, q, *, triads=False, label_joints=True, alpha=0.35, color=None,
             box=None, legend=True, skeleton_kw=None):
    """Draw the arm at one configuration q (n,) on a 3-D axes; returns the geometry dict.

    ``triads`` draws every link frame's axes (x red, y green, z blue); ``color`` one colour
    for all links (to overlay several instants); ``box`` the view: ``(centre, half-width)``
    of a cube, or ``(lo (3,), hi (3,))`` per axis (default :func:`view_limits` over the
    default joint ranges, tight around the workspace).  On a 2-D axes the arm is drawn in
    its plane of motion (a planar arm, :func:`plane_of_motion`).
    """
    model = _numeric(model)
    plane = None
    if getattr(ax, "name", "") != "3d":
        plane = plane_of_motion(model)
        if plane is None:
            raise ValueError(f"ax: model {model.name!r} moves in space; draw it on a 3-D axes "
                             "(projection='3d')")
    if box is None:
        lo, hi = view_limits(model)
    elif np.ndim(box[1]) == 0:
        c, s = np.asarray(box[0], float), float(box[1])
        lo, hi = c - s, c + s
    else:
        lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
    arm = ArmArtists(ax, model, plane=plane, triads=triads, label_joints=label_joints, alpha=alpha,
                     color=color, size=float((hi - lo).max()), skeleton_kw=skeleton_kw)
    g = arm.update(q)
    if plane is None:
        frame_view(ax, lo, hi)
        ax.set_xlabel(_("x₀ [m]")); ax.set_ylabel(_("y₀ [m]")); ax.set_zlabel(_("z₀ [m]"))
    else:
        frame_view(ax, lo[list(plane)], hi[list(plane)])
        ax.set_xlabel(f"{'xyz'[plane[0]]}₀ [m]"); ax.set_ylabel(f"{'xyz'[plane[1]]}₀ [m]")
    if legend:
        ax.legend(handles=arm.handles, loc="upper left", fontsize=7, framealpha=0.8)
    return g
