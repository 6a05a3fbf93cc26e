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

from ..kinematics import as_q, frames

__all__ = ["arm_geometry", "equivalent_box", "equivalent_boxes", "draw_arm", "view_box", "joint_ranges"]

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


def view_box(model, ranges=None, *, q=None):
    """``(centre (3,), half-width)`` of a cube that holds every pose over the joint ``ranges``
    (sampled), or every configuration of ``q`` (N, n) when given (e.g. a trajectory's)."""
    if q is None:
        rg = np.array(joint_ranges(model, ranges))
        rng = np.random.default_rng(0)
        u = rng.uniform(size=(256, model.n))
        corners = np.array(np.meshgrid(*[[0.0, 1.0]] * model.n)).reshape(model.n, -1).T
        s = rg[:, 0] + np.concatenate([u, corners]) * (rg[:, 1] - rg[:, 0])
    else:
        s = np.atleast_2d(np.asarray(q, dtype=float))
    g = arm_geometry(model, s)
    pts = np.concatenate([g["skeleton"].reshape(-1, 3), g["boxes"].reshape(-1, 3)])
    pts = pts[np.isfinite(pts).all(axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (lo + hi) / 2, 0.52 * float((hi - lo).max()) or 1.0


def draw_arm(ax, model, q, *, triads=False, label_joints=True, alpha=0.35, color=None,
             box=None, legend=True, skeleton_kw=None):
    """Draw the arm at one configuration q (n,) on a 3-D axes; returns the geometry dict.

    ``triads`` draws every link frame's axes (x red, y green, z blue); ``color`` one colour
    for all links (to overlay several instants); ``box`` the ``(centre, half-width)`` of
    the view cube (default :func:`view_box` over the default joint ranges).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    g = arm_geometry(model, np.asarray(q, dtype=float))
    n = model.n
    centre, size = box if box is not None else view_box(model)
    kw = dict(color="0.25", lw=2.5, marker="o", ms=4)
    kw.update(skeleton_kw or {})
    sk = g["skeleton"]
    ax.plot(sk[:, 0], sk[:, 1], sk[:, 2], **kw)
    handles = [Line2D([], [], **kw, label="chain (joints and frame origins)")]
    for k in range(n):
        col = color or _COLORS[k % len(_COLORS)]
        name = model.links[k].name or f"link {k + 1}"
        if np.isfinite(g["boxes"][k]).all():
            V = g["boxes"][k]
            ext = np.ptp(V, axis=0).max()
            if ext < 1e-9:                              # a point mass
                c = g["coms"][k]
                ax.scatter(*c, s=80, color=col, depthshade=False)
                handles.append(Line2D([], [], ls="", marker="o", ms=8, color=col,
                                      label=f"{k + 1}: {name} (point mass)"))
            else:
                faces = [[V[i] for i in f] for f in BOX_FACES]
                ax.add_collection3d(Poly3DCollection(faces, facecolor=col, edgecolor=col,
                                                     alpha=alpha, linewidths=0.5))
                handles.append(Patch(facecolor=col, alpha=0.6, label=f"{k + 1}: {name}"))
        P, w = g["joints"][k], g["axes"][k]
        h = 0.12 * size
        seg = np.array([P - h * w, P + h * w])
        kind = "R" if model.arrays.revolute[k] else "P"
        ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=col, lw=1.2, ls="--")
        if label_joints:
            ax.text(*(P + 1.15 * h * w), f"q{k + 1} ({kind})", color=col, fontsize=8)
    if triads:
        for k in range(n):
            T = g["frames"][k]
            for a, c in zip(range(3), ("r", "g", "b")):
                e = T[:3, 3] + 0.1 * size * T[:3, a]
                ax.plot(*zip(T[:3, 3], e), color=c, lw=1)
        handles.append(Line2D([], [], color="r", lw=1, label="frame axes x, y, z (r, g, b)"))
    ax.set_xlim(centre[0] - size, centre[0] + size)
    ax.set_ylim(centre[1] - size, centre[1] + size)
    ax.set_zlim(centre[2] - size, centre[2] + size)
    ax.set_box_aspect((1, 1, 1), zoom=1.1)
    ax.set_xlabel("x₀ [m]"); ax.set_ylabel("y₀ [m]"); ax.set_zlabel("z₀ [m]")
    if legend:
        ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.8)
    return g
