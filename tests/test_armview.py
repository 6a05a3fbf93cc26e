"""lelib.viz.armview: the 3-D drawing's geometry against closed forms of the bodies and the arm."""
from __future__ import annotations

import doctest

import numpy as np
import pytest

import lelib.viz.armview as av
from lelib import bodies
from lelib.models import PAPER_3DOF_DEFAULTS as P, load_model


def edges(V):
    """Edge lengths of a box given by its 8 vertices (sorted)."""
    c = V.mean(axis=0)
    _, s, _ = np.linalg.svd(V - c)
    # for a box, the singular values of the centred vertices are √8·(edge/2)
    return np.sort(2 * s / np.sqrt(8))


def H(body):
    return np.array(body.H.evalf().tolist(), dtype=float)


def test_equivalent_box_of_a_box_is_the_box():
    V = av.equivalent_box(H(bodies.box(3.0, (0.4, 0.1, 0.2), center=(0.1, -0.2, 0.3))))
    np.testing.assert_allclose(edges(V), [0.1, 0.2, 0.4], rtol=1e-12)
    np.testing.assert_allclose(V.mean(axis=0), [0.1, -0.2, 0.3], atol=1e-15)


def test_equivalent_box_of_the_tube_and_the_point_mass():
    R, l = 0.08, 0.6
    V = av.equivalent_box(H(bodies.thin_tube(8.0, R, l, axis="z", origin="start")))
    # a thin wall: ∫x² dm = m R²/2 → edge √(12 · R²/2) = √6 R; along the axis the length itself
    np.testing.assert_allclose(edges(V), sorted([np.sqrt(6) * R, np.sqrt(6) * R, l]), rtol=1e-12)
    assert V[:, 2].min() == pytest.approx(0.0, abs=1e-15) and V[:, 2].max() == pytest.approx(l)
    Vp = av.equivalent_box(H(bodies.point_mass(2.0, (0.25, 0, 0))))
    np.testing.assert_allclose(Vp, np.tile([0.25, 0, 0], (8, 1)), atol=1e-15)
    with pytest.raises(ValueError, match="mass"):
        av.equivalent_box(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="4×4"):
        av.equivalent_box(np.eye(3))


def test_arm_geometry_of_the_paper_arm():
    arm = load_model("paper-3dof").numeric()
    rng = np.random.default_rng(7)
    Q = rng.uniform([-3, 0, -3], [3, 0.6, 3], (20, 3))
    g = av.arm_geometry(arm, Q)
    q1, q2, q3 = Q.T
    u = np.stack([np.cos(q1), np.sin(q1), np.zeros_like(q1)], -1)
    # joint 2 at height l1 on the axis, frame 2 (the bar's centre) q2 out, joint 3 l2 beyond it
    np.testing.assert_allclose(g["joints"][:, 1], np.tile([0, 0, P["l1"]], (20, 1)), atol=1e-12)
    np.testing.assert_allclose(g["frames"][:, 1, :3, 3], q2[:, None] * u + [0, 0, P["l1"]], atol=1e-12)
    np.testing.assert_allclose(g["joints"][:, 2], (q2 + P["l2"])[:, None] * u + [0, 0, P["l1"]], atol=1e-12)
    rho = P["l2"] + q2 + P["l3"] * np.cos(q3)
    np.testing.assert_allclose(g["coms"][:, 2], rho[:, None] * u + np.outer(P["l1"] + P["l3"] * np.sin(q3), [0, 0, 1]),
                               atol=1e-12)
    # joint axes: z0, the slide direction, and the wrist axis −y2 (horizontal, ⟂ the arm)
    np.testing.assert_allclose(g["axes"][:, 0], np.tile([0, 0, 1.0], (20, 1)), atol=1e-12)
    np.testing.assert_allclose(g["axes"][:, 1], u, atol=1e-12)
    np.testing.assert_allclose(g["axes"][:, 2], -np.stack([-np.sin(q1), np.cos(q1), 0 * q1], -1), atol=1e-12)
    one = av.arm_geometry(arm, Q[3])
    for k in g:
        np.testing.assert_allclose(one[k], g[k][3])
    centre, half = av.view_box(arm, q=Q)
    pts = np.concatenate([g["skeleton"].reshape(-1, 3), g["boxes"].reshape(-1, 3)])
    assert np.all(np.abs(pts - centre) <= half + 1e-12)


def test_joint_ranges_and_errors():
    arm = load_model("paper-3dof").numeric()
    rg = av.joint_ranges(arm, {"q2": (0, 0.6)})
    assert rg[0] == (-np.pi, np.pi) and rg[1] == (0.0, 0.6)
    with pytest.raises(ValueError, match="q7"):
        av.joint_ranges(arm, {"q7": (0, 1)})
    with pytest.raises(ValueError, match="symbolic|numbers"):
        av.arm_geometry(load_model("paper-3dof"), [0, 0, 0])


def test_docstring_examples():
    res = doctest.testmod(av)
    assert res.attempted > 0 and res.failed == 0


def test_plane_of_motion_and_the_2d_drawing_of_a_planar_arm():
    from matplotlib.figure import Figure
    two = load_model("planar-2r").numeric()
    assert av.plane_of_motion(two) == (0, 1)
    for name in ("paper-3dof", "scara", "puma560"):
        m = load_model(name)
        assert av.plane_of_motion(m if m.is_numeric else m.numeric()) is None
    fig = Figure()
    ax = fig.add_subplot()
    q = [0.3, 1.0]
    g = av.draw_arm(ax, two, q)
    # the elbow at (l1 cos q1, l1 sin q1), the tip l2 further along q1 + q2 (l1 = l2 = 1)
    elbow = [np.cos(0.3), np.sin(0.3)]
    tip = [elbow[0] + np.cos(1.3), elbow[1] + np.sin(1.3)]
    xy = np.column_stack(ax.lines[0].get_data())
    np.testing.assert_allclose(xy[[2, 4]], [elbow, tip], atol=1e-12)
    np.testing.assert_allclose(g["frames"][1][:2, 3], tip, atol=1e-12)
    with pytest.raises(ValueError, match="3-D axes"):
        av.draw_arm(Figure().add_subplot(), load_model("paper-3dof").numeric(), [0, 0, 0])


def test_view_limits_are_tight_and_hold_every_pose():
    arm = load_model("paper-3dof").numeric()
    rg = av.joint_ranges(arm, {"q2": (0, 0.6)})
    lo, hi = av.view_limits(arm, rg, pad=0.0)
    q1 = np.linspace(-np.pi, np.pi, 9)                 # the extremes: every quadrant, full reach
    Q = np.array(np.meshgrid(q1, [0.0, 0.6], np.linspace(-np.pi, np.pi, 9))).reshape(3, -1).T
    g = av.arm_geometry(arm, Q)
    pts = np.concatenate([g["skeleton"].reshape(-1, 3), g["boxes"].reshape(-1, 3)])
    pts = pts[np.isfinite(pts).all(axis=1)]
    assert np.all(lo <= pts.min(axis=0) + 1e-12) and np.all(hi >= pts.max(axis=0) - 1e-12)
    # the farthest reach: the point mass at l2 + 0.6 + l3 from the axis, in every direction of q1
    reach = P["l2"] + 0.6 + P["l3"]
    assert hi[0] == pytest.approx(reach, rel=1e-9) and lo[1] == pytest.approx(-reach, rel=1e-9)
    assert lo[2] == pytest.approx(0.0, abs=1e-12)            # the base of the column
    # the cube of view_box is larger than the tight box on the short axis
    c, half = av.view_box(arm, rg)
    assert 2 * half > (hi - lo)[2] * 1.5


def test_arm_artists_move_in_place():
    from matplotlib.figure import Figure
    arm = load_model("paper-3dof").numeric()
    ax = Figure().add_subplot(projection="3d")
    a = av.ArmArtists(ax, arm, triads=True)
    n_artists = len(ax.get_children())
    for q in ([0.1, 0.2, 0.3], [1.0, 0.5, -0.7]):
        g = a.update(q)
        assert len(ax.get_children()) == n_artists        # nothing new is created
        xs, ys, zs = a.skeleton.get_data_3d()
        np.testing.assert_allclose(np.column_stack([xs, ys, zs]), g["skeleton"], atol=1e-15)
        # the point mass is drawn at the closed-form position of m3
        q1, q2, q3 = q
        r = P["l2"] + q2 + P["l3"] * np.cos(q3)
        x3, y3, z3 = (np.ravel(v)[0] for v in a.bodies[2].get_data_3d())
        np.testing.assert_allclose([x3, y3, z3], [r * np.cos(q1), r * np.sin(q1), P["l1"] + P["l3"] * np.sin(q3)],
                                   atol=1e-12)
    a.update([0, 0, 0], triads=False)
    assert len(a.triads) == 3 and not any(ln.get_visible() for ln in a.triads)


def test_label_layer_keeps_labels_apart():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    layer = av.LabelLayer(ax)
    for k in range(5):                          # five labels at one anchor, pointing the same way
        layer.move(layer.add(f"label {k}"), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    fig.canvas.draw()
    boxes = layer.extents(fig.canvas.get_renderer())
    assert len(boxes) == 5
    assert not any(boxes[i].overlaps(boxes[j]) for i in range(5) for j in range(i + 1, 5))


def test_live_figure_blits_and_redraws_only_what_changed():
    from lelib.viz.live import LiveFigure, nice_limits
    live = LiveFigure((4, 3))
    ax = live.fig.add_subplot()
    ln = live.animate(ax.plot([0, 1], [0, 1])[0])
    live.refresh()
    assert live.full_draws == 1 and live.png()[:4] == b"\x89PNG"
    png = live.png()
    ln.set_data([0, 1], [1, 0])
    live.refresh()
    assert live.blits == 1 and live.png() != png and live.full_draws == 1
    ax.set_ylim(-5, 5)
    live.refresh(axes=[ax])
    assert live.partial_draws == 1 and live.full_draws == 1
    live.mark_stale("x")
    assert live.stale and "NOT CURRENT" in live._veil_text.get_text()
    live.mark_current()
    assert not live.stale
    # limits: kept while the data fit and fill them, renewed with headroom when outgrown
    assert nice_limits(0.2, 0.8, (0.0, 1.0)) == ((0.0, 1.0), False)
    # outgrown: 20 % headroom (−0.4 … 2.4), rounded out to the 1-2-5 step 0.5
    assert nice_limits(0.0, 2.0, (0.0, 1.0)) == ((-0.5, 2.5), True)
    assert nice_limits(0.0, 0.1, (0.0, 1.0))[1]                  # too small a share: renewed
    assert nice_limits(3.0, 3.0)[0] == (2.6, 3.4)                # a constant: 3 ± 10 %, rounded out
    # the same data give the same limits (so a redrawn axes can be reused)
    assert nice_limits(0.13, 1.91) == nice_limits(0.1301, 1.9099)


def test_ladder_limits_span_a_fixed_number_of_round_steps():
    from lelib.viz.live import LADDER, ladder_limits
    rng = np.random.default_rng(3)
    for _ in range(300):
        c, w = rng.normal() * 10 ** rng.uniform(-6, 6), 10 ** rng.uniform(-7, 5)
        lo, hi = c - w * rng.uniform(0, 1), c + w * rng.uniform(0, 1)
        for K in (4, 5):
            (a, b), step, changed = ladder_limits(lo, hi, intervals=K)
            assert changed and a <= lo and hi <= b
            assert b - a == pytest.approx(K * step, rel=1e-9, abs=1e-15 * max(abs(a), abs(b)))
            m = step / 10 ** np.floor(np.log10(step) + 1e-12)
            assert any(m == pytest.approx(x) for x in LADDER)
            assert a / step == pytest.approx(round(a / step), abs=1e-6 + 1e-15 * abs(a) / step)  # round
            assert (hi - lo) >= 0.2 * (b - a) or hi - lo < 1e-9 * max(abs(lo), abs(hi))
            if lo >= 0:
                assert a >= 0                     # positive data: no negative half
            # the same data give the same limits; a small change keeps them
            assert ladder_limits(lo, hi, (a, b), intervals=K)[2] is False
    assert ladder_limits(0.0, 1.3, start=0.0) == ((0.0, 2.0), 0.5, True)
    assert ladder_limits(0.0, 1.0, (0.0, 10.0))[2]                      # too small a share: renewed


def test_ladder_axis_keeps_its_ticks_where_they_are():
    from lelib.viz.live import LadderAxis, LiveFigure
    live = LiveFigure((4, 3))
    ax = live.fig.add_subplot()
    ax.set_ylabel("force [N]")
    ax.grid(True)
    scale = LadderAxis(live, ax, "y")
    ln = live.animate(ax.plot([], [])[0])
    x = np.linspace(0, 1, 50)
    pixels, labels = [], []
    for k, amp in enumerate((1.0, 37.0, 0.004, -2e5, 1.0)):
        y = amp * np.sin(6 * x)
        ln.set_data(x, y)
        scale.fit(y.min(), y.max())
        live.refresh()
        lo, hi = ax.get_ylim()
        ticks = ax.yaxis.get_majorticklocs()
        assert len(ticks) == 5 and ticks[0] == pytest.approx(lo) and ticks[-1] == pytest.approx(hi)
        pixels.append(ax.transData.transform(np.c_[np.zeros(5), ticks])[:, 1])
        labels.append(scale.texts() + [scale.power.get_text()])
        # the labels say the tick values (a power of ten apart when large or small)
        p = scale.power.get_text()
        mult = 10.0 ** int(p.replace("×1e", "").replace("\N{MINUS SIGN}", "-")) if p else 1.0
        got = [float(t.replace("\N{MINUS SIGN}", "-")) * mult for t in scale.texts()]
        np.testing.assert_allclose(got, ticks, rtol=1e-9, atol=1e-12 * abs(hi - lo))
    # one full draw, then blits only: the ticks never moved, so the background stayed valid
    assert live.full_draws == 1 and live.partial_draws == 0 and live.blits == 4
    for p in pixels[1:]:
        np.testing.assert_allclose(p, pixels[0], atol=1e-6)
    assert labels[0] == labels[-1] and labels[1] != labels[0]
    assert labels[3][-1] == "×1e5"
    # the picture after these repaints (the last one from kept label pixels) is the picture
    # a full draw of the same state makes
    from PIL import Image
    import io
    shown = np.asarray(Image.open(io.BytesIO(live.png()))).astype(int)
    live.refresh(full=True)
    fresh = np.asarray(Image.open(io.BytesIO(live.png()))).astype(int)
    assert (np.abs(shown - fresh).max(-1) > 0).sum() <= 8


def test_frames_are_valid_png_of_the_same_pixels():
    import io
    from PIL import Image
    from lelib.viz.live import png_bytes
    rgba = np.random.default_rng(5).integers(0, 256, (37, 53, 4), dtype=np.uint8)
    rgba[5:20] = 0                                   # a diff frame: unchanged pixels are 0
    img = Image.open(io.BytesIO(png_bytes(rgba)))
    assert img.mode == "RGBA" and img.size == (53, 37)
    np.testing.assert_array_equal(np.asarray(img), rgba)
    with pytest.raises(ValueError, match="rgba"):
        png_bytes(rgba[..., :3])


def test_animated_texts_from_kept_pixels_are_the_texts_drawn():
    import io
    from PIL import Image
    from matplotlib.transforms import IdentityTransform
    from lelib.viz.live import LiveFigure
    live = LiveFigure((4, 3))
    ax = live.fig.add_subplot()
    ax.barh([0, 1], [3, 2], color="tab:blue")
    label = live.animate(ax.text(1.5, 0, "", ha="center", va="center", color="white", fontsize=8))
    title = live.animate(live.fig.text(0.5, 0.95, "", ha="center", va="top", fontsize=10))
    boxed = live.animate(ax.text(0.2, 1.3, "boxed", bbox=dict(facecolor="y")))   # drawn as usual
    texts = (label, title)
    img = lambda: np.asarray(Image.open(io.BytesIO(live.png()))).astype(int)
    s = live._sprites
    for k, (x, text) in enumerate([(1.5, "43%"), (1.1237, "43%"), (2.2, "$D_1^*$ 7%"), (1.5, "43%")]):
        label.set_position((x, 0))
        label.set_text(text)
        title.set_text(f"T = {1.5 + 0.25 * k:.3g} s — {'ab' * k}")
        live.refresh()
        kept = img()
        # the same texts drawn by matplotlib with their anchors on the nearest whole pixel
        own = [(t.get_transform(), t.get_position()) for t in texts]
        for t in texts:
            x, y = t.get_transform().transform(t.get_position())
            t.set_transform(IdentityTransform())
            t.set_position((np.floor(x + 0.5), np.floor(y + 0.5)))
        live.text_sprites = False
        live.refresh()
        drawn = img()
        live.text_sprites = True
        for t, (tr, pos) in zip(texts, own):
            t.set_transform(tr)
            t.set_position(pos)
        # the same pixels but for compositing's rounding (±2 of 255)
        assert np.abs(kept - drawn).max() <= 2, k
    # each new string rendered once; "43%" moved (to another fraction of a pixel) and came
    # back from its kept pixels; the boxed text drawn as usual
    assert (s.misses, s.hits) == (6, 2)
    assert boxed.get_bbox_patch() is not None and s._key(boxed, live.fig.dpi) is None


def test_diff_frames_rebuild_the_picture_as_the_front_end_draws_them():
    import io
    from PIL import Image
    from lelib.viz.live import LiveFigure
    live = LiveFigure((4, 3))
    ax = live.fig.add_subplot()
    ax.set_xlim(0, 1)
    ax.set_ylim(-1.2, 1.2)
    ln = live.animate(ax.plot([], [])[0])
    dot = live.animate(ax.plot([], [], "o")[0])
    frames = []
    live.canvas.send_binary = lambda data: frames.append((live.canvas._image_mode, data))
    live.refresh()
    shown = None
    x = np.linspace(0, 1, 40)
    for k, (amp, top) in enumerate([(1.0, 0.9), (0.5, 0.1), (0.5, 0.1), (0.3, 0.05)]):
        ln.set_data(x * top, amp * np.sin(6 * x))          # changes that end short of the edges
        dot.set_data([top], [amp])
        live.refresh()
        for mode, data in frames:
            img = np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))
            if mode == "full":
                shown = img.copy()
            else:                                           # drawn at the corner, over the picture
                h, w = img.shape[:2]
                shown[:h, :w] = np.where(img[..., 3:] > 0, img, shown[:h, :w])
        frames.clear()
        np.testing.assert_array_equal(shown, np.asarray(live.canvas.get_renderer().buffer_rgba()))
    assert live.blits == 4 and live.canvas._image_mode == "diff"
