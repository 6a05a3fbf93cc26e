"""A matplotlib figure that lives in a notebook: an interactive canvas redrawn by blitting.

:class:`LiveFigure` holds a :class:`matplotlib.figure.Figure` shown by ipympl's canvas widget
(``%matplotlib widget`` is not needed: the canvas is a widget of its own).  3-D axes turn
with the mouse (left drag), zoom (right drag, scroll wheel) and pan (middle drag) — the
canvas sends the events to the kernel, matplotlib redraws.

A refresh after new data draws only what changed.  The artists registered with
:meth:`LiveFigure.animate` are left out of a full draw; after each full draw the picture
without them is kept as the *background*, and :meth:`LiveFigure.refresh` restores it,
draws the animated artists on top and sends the new pixels (ipympl sends only the pixels
that changed).  Axes, ticks, labels and legends are drawn once, not at every refresh; a
caller that changes them (limits, a title) asks for ``refresh(full=True)``.

An axis whose limits follow the data (:class:`LadderAxis`) keeps its ticks, grid lines and
spine at the same pixels whatever its limits — the limits always span the same number of
steps of a 1-2-2.5-5 ladder — and draws its tick labels as animated texts: new limits change
a few strings, the background stays valid and the refresh is still a blit.  Texts are the
costly part of a frame: an animated text (a bar's label) or a new tick label is composited
from pixels kept per string and style (:class:`TextSprites`), not laid out and rendered
again, and a frame sends only the top-left part of the canvas that holds every change.

When the figure does not show the current input (a callback failed), :meth:`mark_stale`
veils it and writes why; :meth:`mark_current` lifts the veil.
"""
from __future__ import annotations

import sys
import warnings

import numpy as np

from ..i18n import gettext as _

__all__ = ["LiveFigure", "LadderAxis", "TextSprites", "nice_limits", "ladder_limits", "png_bytes"]

#: the veil over a figure that is not current
_VEIL = dict(facecolor="white", alpha=0.72, edgecolor="tab:red", linewidth=3)


_CLASSES = []


def _canvas_class():
    if _CLASSES:
        return _CLASSES
    import matplotlib
    backend = dict.__getitem__(matplotlib.rcParams, "backend")     # as set, not resolved
    try:
        from ipympl.backend_nbagg import Canvas, FigureManager
    except ImportError:                                  # pragma: no cover - course extra
        raise ImportError("the explorers draw on ipympl's canvas: pip install ipympl "
                          "(or pip install -e '.[course]')") from None
    # importing ipympl's backend makes it pyplot's: the notebook's own figures after an explorer
    # (%matplotlib inline) would become canvases with ipympl's header, "Figure"
    if dict.__getitem__(matplotlib.rcParams, "backend") != backend and "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].switch_backend(backend)

    class FastCanvas(Canvas):
        """ipympl's canvas with a faster frame encoder: the pixels that changed, as a PNG
        without row filters at zlib level 1 (:func:`png_bytes`; PIL's encoder, which tries
        every row filter, costs ~3× more for the same picture), cut to the top-left part
        of the canvas that holds every change (the front end draws a diff frame at the
        canvas's corner over what it shows, so the pixels beyond stay as they were)."""

        def get_diff_image(self):
            if not self._png_is_old:
                return None
            pixels = np.asarray(self.get_renderer().buffer_rgba())
            buff = pixels.view(np.uint32).squeeze(2)
            if (self._force_full or buff.shape != self._last_buff.shape
                    or (pixels[:, :, 3] != 255).any()):
                self.set_image_mode("full")
                output = buff
            else:
                self.set_image_mode("diff")
                changed = buff != self._last_buff
                rows, cols = np.flatnonzero(changed.any(1)), np.flatnonzero(changed.any(0))
                h, w = (rows[-1] + 1, cols[-1] + 1) if rows.size else (1, 1)
                output = np.where(changed[:h, :w], buff[:h, :w], 0)
            self._last_buff = buff.copy()
            self._force_full = False
            self._png_is_old = False
            return png_bytes(output.view(dtype=np.uint8).reshape((*output.shape, 4)))

        def send_binary(self, data):
            # until a front end says it is there, the picture also travels in the widget's
            # state as a data URL (ipympl keeps it without the "data:" prefix here, which
            # the front end cannot show when the canvas is displayed inside a box)
            if self.syncing_data_url:
                from base64 import b64encode
                png = png_bytes(self._last_buff.view(dtype=np.uint8).reshape((*self._last_buff.shape, 4)))
                self._data_url = "data:image/png;base64," + b64encode(png).decode("ascii")
            self.send({"data": '{"type": "binary"}'}, buffers=[data])

    _CLASSES.extend([FastCanvas, FigureManager])
    return _CLASSES


def png_bytes(rgba, level=1):
    """An RGBA image (H, W, 4) uint8 as PNG bytes: every row unfiltered (filter type 0),
    zlib at ``level`` — what a frame of mostly unchanged (zero) pixels needs, fast."""
    import struct
    import zlib
    rgba = np.ascontiguousarray(rgba, dtype=np.uint8)
    if rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ValueError(f"rgba: expected an (H, W, 4) array, got shape {rgba.shape}")
    h, w = rgba.shape[:2]
    rows = np.zeros((h, 1 + 4 * w), np.uint8)            # a 0 (no filter) before each row
    rows[:, 1:] = rgba.reshape(h, -1)

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows, level)) + chunk(b"IEND", b""))


class TextSprites:
    """Texts drawn from their kept pixels.

    A text whose anchor stands on a whole pixel has the same raster wherever it stands (Agg
    renders glyphs at sub-pixel positions, so only the anchor's fraction of a pixel changes
    it).  These texts are drawn with their anchors rounded to the nearest pixel (at most
    ½ px from where their own draw puts them): the first time a string is drawn in a style
    it is rendered onto a transparent canvas and its pixels kept; later it is composited
    at the text's new anchor — text layout and glyph rendering are the costly part of a
    frame that moves bar labels.  A text that is clipped, wraps, has a box or path effects,
    or would reach the canvas's edge is left to its own draw.

    Attributes
    ----------
    hits, misses : texts composited from kept pixels, and rendered anew
    """

    def __init__(self, limit=512):
        from collections import OrderedDict
        self._kept = OrderedDict()
        self._limit = limit
        self._scratch = None
        self.hits = self.misses = 0

    @staticmethod
    def _key(t, dpi):
        from matplotlib.colors import to_rgba
        from matplotlib.text import Text
        if (type(t) is not Text or t.get_wrap() or t.get_bbox_patch() is not None or t.get_path_effects()
                or t.get_transform_rotates_text()
                or t.get_clip_on() and (t.get_clip_box() is not None or t.get_clip_path() is not None)):
            return None
        return (t.get_text(), hash(t.get_fontproperties()), to_rgba(t.get_color(), t.get_alpha()),
                t.get_ha(), t.get_va(), t.get_rotation(), t.get_rotation_mode(), t.get_linespacing(),
                t._multialignment, t.get_usetex(), t.get_parse_math(), t.get_antialiased(), dpi,
                tuple(getattr(t, "get_fontfeatures", lambda: None)() or ()),
                getattr(t, "get_language", lambda: None)())

    def _render(self, t, r, shift, anchor):
        """(row, column offset from the anchor pixel, straight-alpha RGBA pixels) of ``t``
        drawn alone, moved by ``shift`` (display units) to a whole-pixel anchor, or None when
        it reaches the canvas's edge (pixels would be missing)."""
        from matplotlib.backends.backend_agg import RendererAgg
        from matplotlib.transforms import Affine2D
        W, H = int(r.width), int(r.height)
        if self._scratch is None or (self._scratch.width, self._scratch.height, self._scratch.dpi) != (W, H, r.dpi):
            self._scratch = RendererAgg(W, H, r.dpi)
        s = self._scratch
        s.clear()
        own = t.get_transform()
        t.set_transform(own + Affine2D().translate(*shift))
        try:
            t.draw(s)
        finally:
            t.set_transform(own)
            t._renderer = r                          # Text.draw keeps the renderer it was given
        pixels = np.asarray(s.buffer_rgba())
        # the glyphs' pixels: looked for around the anchor, as far as any alignment and
        # rotation may put ``n`` characters (≤ 1 em each) on so many lines — everywhere when
        # they reach that box's edge
        lines = t.get_text().split("\n")
        em = t.get_fontsize() * r.dpi / 72
        reach = int(em * max(max(map(len, lines)) + 2, 3 * len(lines) + 2))     # line spacing ≤ 1.5
        ar, ac = anchor
        r0, r1, c0, c1 = max(0, ar - reach), min(H, ar + reach), max(0, ac - reach), min(W, ac + reach)
        alpha = pixels[r0:r1, c0:c1, 3]
        rows, cols = np.flatnonzero(alpha.any(1)), np.flatnonzero(alpha.any(0))
        if rows.size and (rows[0] == 0 or cols[0] == 0 or rows[-1] == alpha.shape[0] - 1
                          or cols[-1] == alpha.shape[1] - 1):
            alpha, r0, c0 = pixels[..., 3], 0, 0
            rows, cols = np.flatnonzero(alpha.any(1)), np.flatnonzero(alpha.any(0))
        if not rows.size:
            return 0, 0, np.zeros((0, 0, 4), np.uint8)
        r0, r1, c0, c1 = r0 + rows[0], r0 + rows[-1] + 1, c0 + cols[0], c0 + cols[-1] + 1
        if r0 == 0 or c0 == 0 or r1 == H or c1 == W:
            return None
        return r0 - anchor[0], c0 - anchor[1], pixels[r0:r1, c0:c1].copy()

    def draw(self, t, r, buf):
        """Draw text ``t`` onto ``buf`` (the renderer's pixels, H × W × 4); False when it
        must be drawn by ``t.draw(r)`` instead (not a plain :class:`~matplotlib.text.Text`,
        or one of the kinds above)."""
        if not t.get_text():
            return True                              # Text.draw draws nothing either
        key = self._key(t, r.dpi)
        if key is None:
            return False
        x, y = t.get_transform().transform(t.get_unitless_position())
        if not (np.isfinite(x) and np.isfinite(y)):
            return True
        H, W = buf.shape[:2]
        xs, ys = np.floor(x + 0.5), np.floor(y + 0.5)
        anchor = (H - int(ys), int(xs))              # (row, column) of the whole-pixel anchor
        if key not in self._kept:
            self.misses += 1
            # None: it reached the canvas's edge; such a text keeps its own draw
            self._kept[key] = self._render(t, r, (xs - x, ys - y), anchor)
            while len(self._kept) > self._limit:
                self._kept.popitem(last=False)
        else:
            self.hits += 1
            self._kept.move_to_end(key)
        kept = self._kept[key]
        if kept is None:
            return False
        dr, dc, pix = kept
        r0, c0 = anchor[0] + dr, anchor[1] + dc
        h, w = pix.shape[:2]
        if r0 < 0 or c0 < 0 or r0 + h > H or c0 + w > W:
            return False
        if h and w:
            dst = buf[r0:r0 + h, c0:c0 + w]
            a = pix[..., 3:4].astype(np.float32) / 255
            out = pix.astype(np.float32) * a + dst.astype(np.float32) * (1 - a)
            out[..., 3] = 255 * a[..., 0] + dst[..., 3] * (1 - a[..., 0])
            dst[...] = np.rint(out).astype(np.uint8)
        return True


class LiveFigure:
    """A Figure on an ipympl canvas, refreshed by blitting its animated artists.

    Parameters
    ----------
    figsize : (width, height) in inches
    dpi : dots per inch of the canvas (its size in pixels is figsize × dpi)
    toolbar : show ipympl's toolbar (home, pan, zoom, save) when the mouse is over the canvas

    Attributes
    ----------
    fig : the Figure;  canvas : the ipympl Canvas widget (display it, or put it in a box)
    full_draws, partial_draws, blits : how many refreshes drew the whole figure, redrew some
        axes, or only blitted the animated artists;  repaints : how many of the latter two
        also repainted changed static texts (:meth:`repaint`)
    text_sprites : draw the animated texts from their kept pixels (:class:`TextSprites`;
        default True)
    """

    def __init__(self, figsize, *, dpi=80, toolbar=True):
        from matplotlib.figure import Figure
        Canvas, FigureManager = _canvas_class()
        self.fig = Figure(figsize=figsize, dpi=dpi)
        self.canvas = Canvas(self.fig)
        with warnings.catch_warnings():
            # ipympl's toolbar passes its canvas on to traitlets, which warns about it
            warnings.filterwarnings("ignore", "Passing unrecognized arguments", DeprecationWarning)
            self.manager = FigureManager(self.canvas, id(self))
        c = self.canvas
        c.header_visible = False
        c.footer_visible = False
        c.resizable = False
        c.capture_scroll = True                  # the wheel zooms a 3-D view, not the page
        c.toolbar_visible = "fade-in-fade-out" if toolbar else False
        c.toolbar_position = "right"
        self._animated = []
        self._still = []
        self._still_bg = None                  # the background with the still artists on it
        self._before_animated = []
        self._repaints = []
        self._text_pixels = {}                 # (text, string, where) -> its pixels
        self._sprites = TextSprites()
        self._extents = {}                     # (text, string, place) -> its pixel box
        self.text_sprites = True               # animated texts from kept pixels (TextSprites)
        self.repaints = 0
        self.still_draws = 0
        self._background = None
        self._size = None
        self.full_draws = 0
        self.partial_draws = 0
        self.blits = 0
        self._cells = {}
        self._drawn = {}
        self.stale = False
        self._veil = self._veil_text = None
        c.mpl_connect("draw_event", self._on_draw)
        c.mpl_connect("scroll_event", self._on_scroll)

    # -- artists -------------------------------------------------------------------------
    def animate(self, *artists, still=False):
        """Draw these artists at every refresh (and leave them out of the background).

        ``still``: artists that change less often than the others (an arm view along a
        path, when only the duration changes): they are drawn once onto a copy of the
        background, which later refreshes reuse until :meth:`touch` says they moved."""
        for a in artists:
            if a is None:
                continue
            a.set_animated(True)
            (self._still if still else self._animated).append(a)
        return artists[0] if len(artists) == 1 else artists

    def touch(self):
        """The still artists (:meth:`animate` with ``still=True``) changed: draw them again."""
        self._still_bg = None

    def repaint(self, texts, overlapping=()):
        """Static texts that changed (e.g. a :class:`LadderAxis`'s tick labels): ``texts`` is a
        list of ``(text, old box, new box)`` (pixel Bboxes that hold the text's old and new
        strings).  At the next refresh both boxes are painted with the figure's colour in
        the kept background and the text drawn again there — or its pixels copied from the
        last time it showed that string there — and so is any of ``overlapping`` (e.g. an
        axis label) whose extent a box overlaps.  Nothing else is redrawn."""
        self._repaints.append((list(texts), list(overlapping)))

    def _apply_repaints(self, r):
        painted = []
        buf = self._buffer()
        for texts, overlapping in self._repaints:
            boxes = [b for _, old, new in texts for b in (old, new) if b is not None]
            for bb in boxes:
                painted.append(self._paint(bb, r, buf))
            again = []
            for a in overlapping:
                ext = self._extent(a, r) if a.get_visible() and a.get_text() else None
                if ext is not None and any(ext.overlaps(bb) for bb in boxes):
                    painted.append(self._paint(ext.padded(1), r, buf))
                    again.append(a)
            for t, _, new in texts:
                if new is None or not t.get_text():
                    continue
                sl = self._slices(new, buf)
                key = (id(t), t.get_text(), sl[0].start, sl[0].stop, sl[1].start, sl[1].stop)
                if key in self._text_pixels:         # drawn here before: its pixels again
                    buf[sl] = self._text_pixels[key]
                    continue
                if not (self.text_sprites and self._sprites.draw(t, r, buf)):
                    t.draw(r)
                if len(self._text_pixels) > 512:
                    self._text_pixels.pop(next(iter(self._text_pixels)))
                self._text_pixels[key] = buf[sl].copy()
            for a in again:
                a.draw(r)
        self._repaints.clear()
        self.repaints += 1
        self._background = self._keep()
        if self._still_bg is not None:
            # the repainted boxes (tick labels, outside the axes) into the still layer too
            for rows, cols in painted:
                self._still_bg[rows, cols] = self._background[rows, cols]

    def _extent(self, a, r):
        """A static text's pixel box (an axis label a repaint may overlap), kept per string
        and place until the next full draw: laying a text out costs ~1 ms."""
        key = (id(a), a.get_text(), tuple(a.get_position()), a.get_rotation(), a.get_fontsize())
        if key not in self._extents:
            self._extents[key] = a.get_window_extent(r)
        return self._extents[key]

    def before_animated(self, fn):
        """Call ``fn()`` each time before the animated artists are drawn (after a full draw,
        and at every refresh) — e.g. to place texts where the last full draw put something."""
        self._before_animated.append(fn)

    def forget(self, *artists):
        """Remove animated artists from the figure (e.g. before drawing new ones)."""
        for a in artists:
            for group in (self._animated, self._still):
                if a in group:
                    group.remove(a)
            try:
                a.remove()
            except (ValueError, NotImplementedError, AttributeError):
                pass

    def clear(self):
        """Remove everything: the next refresh is a full draw of a new layout."""
        self._animated.clear()
        self._before_animated.clear()
        self._repaints.clear()
        self._still.clear()
        self._still_bg = None
        self._veil = self._veil_text = None
        self.fig.clear()
        self._background = None

    # -- drawing -------------------------------------------------------------------------
    def _on_draw(self, event):
        """After a full draw (also one the canvas asks for, e.g. when the view turns)."""
        self._background = self._keep()
        self._still_bg = None
        self._text_pixels = {}                   # a full draw may have changed what lies under them
        self._extents = {}
        self._size = self.canvas.get_width_height()
        self._cells = {}                         # a full draw may have changed any cell
        r = self.canvas.get_renderer()
        # where each 2-D axes draws (its tick labels may reach beyond its cell): a later
        # redraw of it repaints there too, so that no old label is left behind
        self._drawn = {ax: ax.get_tightbbox(r) for ax in self.fig.axes if ax.name != "3d"}
        self._draw_animated()

    def _buffer(self):
        """The canvas's pixels (H, W, 4), writable, row 0 at the top."""
        return np.asarray(self.canvas.get_renderer().buffer_rgba())

    def _keep(self):
        return self._buffer().copy()

    def _restore(self, pixels):
        self._buffer()[...] = pixels

    def _slices(self, bb, buf=None):
        """The (rows, columns) of the canvas's pixels (``buf``, default: the canvas's) in a
        box (display coordinates, y up), rounded out to whole pixels."""
        H, W = (self._buffer() if buf is None else buf).shape[:2]
        c0, c1 = max(0, int(np.floor(bb.x0))), min(W, int(np.ceil(bb.x1)))
        r0, r1 = max(0, H - int(np.ceil(bb.y1))), min(H, H - int(np.floor(bb.y0)))
        return slice(r0, max(r0, r1)), slice(c0, max(c0, c1))

    def _paint(self, bb, r=None, buf=None):
        """Fill a pixel box (display coordinates, y up) of ``buf`` (default: the canvas's
        pixels) with the figure's background colour; returns the (rows, columns) it filled."""
        from matplotlib.colors import to_rgba
        buf = self._buffer() if buf is None else buf
        sl = self._slices(bb, buf)
        buf[sl] = np.round(255 * np.array(to_rgba(self.fig.get_facecolor()))).astype(np.uint8)
        return sl

    def _cell(self, ax):
        """The part of the canvas an axes owns, in pixels: its grid cell with half the space to
        each neighbour (where its tick labels, axis labels and title go), or — for an axes
        placed by hand — its box with a margin for those."""
        from matplotlib.transforms import Bbox
        W, H = self.fig.bbox.width, self.fig.bbox.height
        spec = ax.get_subplotspec() if hasattr(ax, "get_subplotspec") else None
        if spec is None or ax.name == "3d":
            b = ax.bbox
            return Bbox.from_extents(max(0, b.x0 - 60), max(0, b.y0 - 45), min(W, b.x1 + 12),
                                     min(H, b.y1 + 22))
        gs = spec.get_gridspec()
        bottoms, tops, lefts, rights = gs.get_grid_positions(self.fig)
        nrows, ncols = gs.get_geometry()
        r0, r1 = spec.rowspan.start, spec.rowspan.stop - 1
        c0, c1 = spec.colspan.start, spec.colspan.stop - 1
        left = 0.0 if c0 == 0 else (rights[c0 - 1] + lefts[c0]) / 2
        right = 1.0 if c1 == ncols - 1 else (rights[c1] + lefts[c1 + 1]) / 2
        top = 1.0 if r0 == 0 else (bottoms[r0 - 1] + tops[r0]) / 2
        bottom = 0.0 if r1 == nrows - 1 else (bottoms[r1] + tops[r1 + 1]) / 2
        # the outer cells stop short of the figure's edges, where a title may sit
        top = min(top, tops[r0] + 0.06) if r0 == 0 else top
        return Bbox.from_extents(left * W, bottom * H, right * W, top * H)

    def _draw_animated(self):
        """The still layer (drawn anew, or its kept copy), then the animated artists, onto
        the background on the canvas."""
        for fn in self._before_animated:
            fn()
        r = self.canvas.get_renderer()
        if self._still:
            if self._still_bg is None:
                self.still_draws += 1
                self._draw_artists(self._still, r)
                self._still_bg = self._keep()
            else:
                self._restore(self._still_bg)
        self._draw_artists(self._animated, r)

    def _draw_artists(self, artists, r):
        from matplotlib.text import Text
        buf = None
        for a in sorted(artists, key=lambda a: a.get_zorder()):
            if not a.get_visible() or a.axes is None and a.figure is None:
                continue
            if self.text_sprites and type(a) is Text:
                buf = self._buffer() if buf is None else buf
                if self._sprites.draw(a, r, buf):
                    continue
            if hasattr(a, "do_3d_projection"):
                a.do_3d_projection()
            a.draw(r)

    def refresh(self, full=False, axes=()):
        """Show the current artists: a blit; ``axes`` whose static parts changed (limits,
        ticks) are redrawn into the background first; a full draw when ``full``, before the
        first draw, or after the canvas changed size."""
        if full or self._background is None or self._size != self.canvas.get_width_height():
            self.full_draws += 1
            self._repaints.clear()               # a full draw draws them
            self.canvas.draw()                   # the draw event keeps the background
            return
        r = self.canvas.get_renderer()
        if axes:
            self.partial_draws += 1
            self._redraw_axes(list(dict.fromkeys(axes)), r)
        else:
            self.blits += 1
            self._restore(self._background)
        if self._repaints:
            self._apply_repaints(r)
        self._draw_animated()
        self.canvas.blit(self.fig.bbox)

    def _redraw_axes(self, axes, r):
        """Repaint the background where these axes draw (their old and new extents) and draw
        their static parts again: the rest of the figure is not redrawn."""
        from matplotlib.transforms import Bbox
        self._restore(self._background)
        self._still_bg = None                    # the still layer is drawn again on the new one
        for ax in axes:
            cell = self._cell(ax)
            # the axes drawn in this cell (a twin shares it) and what their static parts show
            inside = [a for a in self.fig.axes if a is ax or cell.overlaps(a.bbox)]
            key = (id(ax),) + tuple((a.get_xlim(), a.get_ylim(), a.get_xlabel(), a.get_ylabel(),
                                     a.get_title()) for a in inside)
            old = [self._drawn.get(a) for a in inside]
            area = Bbox.union([cell] + [b.padded(1) for b in old if b is not None])
            if key in self._cells:               # drawn before with these limits: reuse it
                region, drawn = self._cells[key]
                self._paint(area, r)
                self.canvas.restore_region(region)
                self._drawn.update(drawn)
                continue
            self._paint(area, r)
            for a in inside:
                a.draw(r)                        # animated artists are left out
            drawn = {a: a.get_tightbbox(r) for a in inside if a.name != "3d"}
            self._drawn.update(drawn)
            region_box = Bbox.union([cell] + [b.padded(1) for b in drawn.values() if b is not None])
            if len(self._cells) > 96:
                self._cells.pop(next(iter(self._cells)))
            self._cells[key] = (self.canvas.copy_from_bbox(region_box), drawn)
        self._background = self._keep()

    def png(self):
        """The picture as it is now (PNG bytes): what the canvas shows."""
        if self._background is None:
            self.refresh(full=True)
        return png_bytes(np.asarray(self.canvas.get_renderer().buffer_rgba()))

    # -- not current ---------------------------------------------------------------------
    def mark_stale(self, reason=None):
        """Veil the figure: it no longer shows the current input (``reason`` is written on it;
        default: "not current")."""
        reason = _("not current") if reason is None else reason
        if self._veil is None:
            from matplotlib.patches import Rectangle
            self._veil = self.animate(Rectangle((0, 0), 1, 1, transform=self.fig.transFigure,
                                                zorder=1e6, **_VEIL))
            self.fig.add_artist(self._veil)
            self._veil_text = self.animate(self.fig.text(
                0.5, 0.5, "", ha="center", va="center", zorder=1e6 + 1, color="tab:red",
                fontsize=11, wrap=True))
        self._veil.set_visible(True)
        self._veil_text.set_visible(True)
        self._veil_text.set_text(_("NOT CURRENT") + f"\n{reason}")
        self.stale = True

    def mark_current(self):
        """Lift the veil of :meth:`mark_stale`."""
        if self._veil is not None:
            self._veil.set_visible(False)
            self._veil_text.set_visible(False)
        self.stale = False

    # -- zoom with the wheel -------------------------------------------------------------
    def _on_scroll(self, event):
        ax = event.inaxes
        if ax is None or ax.name != "3d":
            return
        f = 0.85 if event.button == "up" else 1 / 0.85
        for get, put in ((ax.get_xlim3d, ax.set_xlim3d), (ax.get_ylim3d, ax.set_ylim3d),
                         (ax.get_zlim3d, ax.set_zlim3d)):
            lo, hi = get()
            c, h = (lo + hi) / 2, (hi - lo) / 2 * f
            put(c - h, c + h)
        self.canvas.draw_idle()


def _step(x):
    """The 1-2-5 ladder value at or above x > 0."""
    e = np.floor(np.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10 ** e >= x * (1 - 1e-12):
            return float(m * 10 ** e)


def nice_limits(lo, hi, current=None, *, pad=0.06, fill=0.35, headroom=0.2):
    """Axis limits for data in ``[lo, hi]``: ``current`` when the data fit in it and fill at
    least ``fill`` of it (so a small change keeps the axis and its ticks), else new limits:
    the data with a margin ``pad`` (``headroom`` when the data grew out of ``current``: a
    growing quantity is likely to grow on), rounded out to a multiple of a 1-2-5 step — so
    that the same limits come back as a slider goes back and forth.  Returns
    ``(limits, changed)``.

    >>> nice_limits(0.0, 1.0)
    ((-0.2, 1.2), True)
    >>> nice_limits(0.1, 0.9, (-0.2, 1.2))
    ((-0.2, 1.2), False)
    """
    lo, hi = float(lo), float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        lo, hi = -1.0, 1.0
    span = hi - lo
    if span <= 1e-12 * max(1.0, abs(lo), abs(hi)):       # a constant: a window around it
        span = 0.2 * max(abs(lo), abs(hi)) or 1.0
        lo, hi = lo - span / 2, hi + span / 2
    m = pad * span
    if current is not None:
        a, b = current
        if a <= lo and hi <= b and span >= fill * (b - a):
            return (a, b), False
        if lo < a or hi > b:
            m = headroom * span
    lo, hi = lo - m, hi + m
    step = _step((hi - lo) / 8)
    a, b = np.floor(lo / step + 1e-9) * step, np.ceil(hi / step - 1e-9) * step
    return (round(float(a), 12) + 0.0, round(float(b), 12) + 0.0), True


#: the steps of a :class:`LadderAxis` (times a power of ten)
LADDER = (1.0, 2.0, 2.5, 5.0)


def _ladder_step(x):
    """The smallest step of :data:`LADDER` at or above x > 0, as (step, mantissa, exponent)."""
    e = int(np.floor(np.log10(x)))
    for k in (e, e + 1):
        for m in LADDER:
            if m * 10.0 ** k >= x * (1 - 1e-12):
                return m * 10.0 ** k, m, k
    raise AssertionError(x)                               # pragma: no cover


def ladder_limits(lo, hi, current=None, *, intervals=4, pad=0.06, fill=0.35, headroom=0.2,
                  floor=0.0, start=None):
    """Limits for data in ``[lo, hi]`` that span exactly ``intervals`` steps of the ladder
    1-2-2.5-5 (× 10^k), starting at a multiple of the step — so that ticks placed evenly
    between the limits are round numbers and sit at the same pixels for any limits.

    ``current`` is kept while the data fit in it and fill at least ``fill`` of it; new
    limits give the data a margin ``pad`` (``headroom`` when they grew out of ``current``),
    are centred on the data where there is room (not across 0 when the data keep one
    sign) and start at ``start`` when it is given (time from 0).  A span below ``floor``
    is widened to ``floor`` around its middle (a constant gets a window of ±10 %).
    Returns ``(limits, step, changed)``.

    >>> ladder_limits(-0.2, 1.0)
    ((-0.5, 1.5), 0.5, True)
    >>> ladder_limits(0.1, 0.9, (-0.5, 1.5))
    ((-0.5, 1.5), 0.5, False)
    >>> ladder_limits(0.0, 1.0)                          # positive data: from 0
    ((0.0, 2.0), 0.5, True)
    >>> ladder_limits(0.0, 1.3, start=0.0)
    ((0.0, 2.0), 0.5, True)
    """
    lo, hi = float(lo), float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        lo, hi = -1.0, 1.0
    if hi - lo < floor:
        c = (hi + lo) / 2
        lo, hi = c - floor / 2, c + floor / 2
    span = hi - lo
    if span <= 1e-12 * max(1.0, abs(lo), abs(hi)):       # a constant: a window around it
        span = 0.2 * max(abs(lo), abs(hi)) or 1.0
        lo, hi = lo - span / 2, hi + span / 2
    K = int(intervals)
    cur_step = None
    if current is not None:
        a, b = current
        cur_step = (b - a) / K
        if a <= lo and hi <= b and span >= fill * (b - a):
            return (a, b), cur_step, False
    m = headroom if current is not None and (lo < current[0] or hi > current[1]) else pad
    lo2 = lo - m * span if start is None else float(start)
    hi2 = hi + m * span
    if start is None and lo >= 0 > lo2:                   # a margin, but not across 0
        lo2 = 0.0
    if hi <= 0 < hi2:
        hi2 = 0.0
    step, *_ = _ladder_step((hi2 - lo2) / K)
    while True:
        a = int(np.floor(lo2 / step + 1e-9))
        top = int(np.ceil(hi2 / step - 1e-9))
        if top - a <= K:
            break
        step, *_ = _ladder_step(step * (1 + 1e-9))
    spare = K - (top - a)
    d = 0 if start is not None else spare // 2
    if start is None and lo >= 0:
        d = min(d, max(a, 0))                             # positive data: not below 0
    if start is None and hi <= 0:
        d = max(d, spare + min(top, 0))                   # negative data: not above 0
    a -= d
    dec = max(0, 3 - int(np.floor(np.log10(step))))       # clean of rounding residues
    lim = (round(a * step, dec) + 0.0, round((a + K) * step, dec) + 0.0)
    changed = current is None or tuple(current) != lim
    return lim, step, changed


def _tick_texts(values, step):
    """Tick labels of evenly spaced round values: plain decimals, or mantissas and a common
    power of ten (returned apart, e.g. ``'×1e−6'``) when the numbers are large or small."""
    _, m, e = _ladder_step(step)
    big = max(abs(values[0]), abs(values[-1]))
    p = int(np.floor(np.log10(big))) if big > 0 and (big >= 1e4 or step < 1e-3) else 0
    dec = max(0, p - e + (1 if m == 2.5 else 0))
    out = []
    for v in values:
        t = f"{v / 10.0 ** p:.{dec}f}"
        if float(t) == 0:
            t = f"{0:.{dec}f}"                             # no "-0"
        out.append(t.replace("-", "\N{MINUS SIGN}"))
    return out, (f"×1e{p}".replace("-", "\N{MINUS SIGN}") if p else "")


def _whole_pixel():
    """A transform that rounds display coordinates to the nearest whole pixel."""
    from matplotlib.transforms import IdentityTransform, Transform

    class WholePixel(Transform):
        input_dims = output_dims = 2

        def transform_non_affine(self, values):
            return np.floor(np.asarray(values, float) + 0.5)

        def inverted(self):
            return IdentityTransform()                    # within half a pixel
    return WholePixel()


class LadderAxis:
    """One axis whose limits change without redrawing its axes.

    Its limits always span ``intervals`` steps (:func:`ladder_limits`) and its ticks divide
    them evenly, so ticks, grid lines and spine stay at the same pixels for any limits and
    the background of the :class:`LiveFigure` stays valid.  The tick labels are texts of
    their own whose strings :meth:`fit` sets; when they change, only the boxes they fill are
    painted over and drawn again in the background (:meth:`LiveFigure.repaint`) — text is
    the costly part of a matplotlib frame, so unchanged labels are never drawn again.  (On
    a 3-D axes the labels are animated: matplotlib places them by the view.)  Every artist
    of these axes that is placed in data coordinates (curves, a zero line, bars) must be
    animated.

    Parameters
    ----------
    live : the LiveFigure;  ax : a 2-D axes of its figure
    axis : ``'x'`` or ``'y'`` (or ``'z'`` of a 3-D axes, whose labels go where matplotlib
        places tick labels for the view);  side : ``'left'``/``'right'`` (y), ``'bottom'``
        (x); default left, bottom (``'right'`` for the y axis of a twin)
    intervals : steps between the limits;  fontsize : of the tick labels (default:
        matplotlib's)
    chars : the widest tick label expected (the axis label is placed beyond it)
    """

    def __init__(self, live, ax, axis="y", *, side=None, intervals=4, fontsize=None, chars=5):
        from matplotlib import rcParams
        from matplotlib.font_manager import FontProperties
        from matplotlib.ticker import LinearLocator, NullFormatter, NullLocator
        from matplotlib.transforms import ScaledTranslation
        is3d = getattr(ax, "name", "") == "3d"
        if axis not in (("x", "y", "z") if is3d else ("x", "y")):
            raise ValueError(f"axis: expected 'x' or 'y'{' or z' if is3d else ''}, got {axis!r}")
        side = side or ("left" if axis == "y" else "bottom")
        if not is3d and side not in (("left", "right") if axis == "y" else ("bottom",)):
            raise ValueError(f"side: {side!r} is not a side of the {axis} axis")
        self.live, self.ax, self.axis, self.intervals = live, ax, axis, int(intervals)
        self._is3d = is3d
        self.limits, self.step = None, None
        if fontsize is None:                              # as matplotlib's tick labels
            rc = "y" if axis == "z" else axis
            fontsize = FontProperties(size=rcParams[f"{rc}tick.labelsize"]).get_size_in_points()
        a = getattr(ax, f"{axis}axis")
        a.set_major_locator(LinearLocator(self.intervals + 1))
        a.set_major_formatter(NullFormatter())
        a.set_minor_locator(NullLocator())
        self._put = getattr(ax, f"set_{axis}lim")
        if is3d:
            # matplotlib places the (empty) tick labels of a 3-D axis at each full draw, by
            # the view; the animated labels take those places before they are drawn
            self.labels = [ax.text2D(0, 0, "", fontsize=fontsize) for _ in range(self.intervals + 1)]
            self.power = ax.text2D(0, 0, "", fontsize=fontsize)
            self._axis = a
            live.before_animated(self._follow)
            live.animate(*self.labels, self.power)
            return
        fig = ax.figure
        off = (rcParams[f"{axis}tick.major.size"] + rcParams[f"{axis}tick.major.pad"]) / 72
        # the labels stand on whole pixels: a full draw and a repaint from kept glyphs
        # (:class:`TextSprites`) then put the same pixels
        shift = lambda dx, dy: ax.transAxes + ScaledTranslation(dx, dy, fig.dpi_scale_trans) + _whole_pixel()
        K = self.intervals
        if axis == "y":
            x, sgn, ha = (0.0, -1, "right") if side == "left" else (1.0, 1, "left")
            tr = shift(sgn * off, 0)
            self.labels = [ax.text(x, i / K, "", transform=tr, ha=ha, va="center", fontsize=fontsize)
                           for i in range(K + 1)]
            self.power = ax.text(x, 1.0, "", transform=shift(0, 2 / 72), ha=ha, va="bottom",
                                 fontsize=fontsize)
            a.set_label_coords(x, 0.5, transform=shift(sgn * (off + (0.62 * chars * fontsize + 2) / 72), 0))
        else:
            tr = shift(0, -off)
            self.labels = [ax.text(i / K, 0.0, "", transform=tr, ha="center", va="top", fontsize=fontsize)
                           for i in range(K + 1)]
            self.power = ax.text(1.0, 0.0, "", transform=shift(0, -off - 1.3 * fontsize / 72), ha="right",
                                 va="top", fontsize=fontsize)
            a.set_label_coords(0.5, 0.0, transform=shift(0, -(off + (1.25 * fontsize + 2) / 72)))
        self._shown = [""] * (K + 2)                      # the strings drawn last (labels, power)
        self._anchors = {}

    def fit(self, lo, hi, **kw):
        """Limits for data in [lo, hi] (keywords of :func:`ladder_limits`); True when they
        changed (the labels then say so — nothing needs a redraw)."""
        lim, step, changed = ladder_limits(lo, hi, self.limits, intervals=self.intervals, **kw)
        if changed:
            self._put(*lim)
            self.limits, self.step = lim, step
            vals = [lim[0] + i * step for i in range(self.intervals + 1)]
            texts, power = _tick_texts(vals, step)
            for t, s in zip(self.labels, texts):
                t.set_text(s)
            self.power.set_text(power)
            if not self._is3d:
                # every label is painted over and drawn again (an unchanged one drawn over
                # itself would turn bold), in the boxes of its old and new strings
                arts = self.labels + [self.power]
                new = texts + [power]
                box = lambda t, x: self._box(t, x) if x else None
                label = getattr(self.ax, f"{self.axis}axis").label
                self.live.repaint([(t, box(t, old), box(t, nw)) for t, old, nw in zip(arts, self._shown, new)],
                                  overlapping=[label])
                self._shown = new
        return changed

    def _box(self, t, s):
        """The pixels text ``t`` covers when it shows ``s``: an estimate from the widths of
        DejaVu Sans's characters (digits 0.64 em, '−' and '×' 0.84 em), with a margin."""
        from matplotlib.transforms import Bbox
        fig = self.ax.figure
        px = t.get_fontsize() * fig.dpi / 72
        w = px * sum(0.86 if c in "\N{MINUS SIGN}×" else 0.34 if c in ".," else 0.66 for c in s) + 4
        h = 1.3 * px + 3
        # where the label stands, kept while the figure keeps its size (the axes do not move)
        key = (id(t), tuple(t.get_position()), fig.dpi, tuple(fig.bbox.size))
        if key not in self._anchors:
            self._anchors[key] = t.get_transform().transform(t.get_position())
        x, y = self._anchors[key]
        x0 = {"left": x - 2, "right": x - w + 2}.get(t.get_ha(), x - w / 2)
        y0 = {"bottom": y - 2, "top": y - h + 2}.get(t.get_va(), y - h / 2)
        return Bbox.from_bounds(x0, y0, w, h)

    def _follow(self):
        """3-D: each label where matplotlib placed the tick's own (empty) label."""
        ticks = self._axis.get_major_ticks()
        for t, tick in zip(self.labels, ticks):
            src = tick.label1
            t.set_position(src.get_position())
            t.set_transform(src.get_transform())
            t.set_ha(src.get_ha())
            t.set_va(src.get_va())
        off = self._axis.offsetText
        self.power.set_position(off.get_position())
        self.power.set_transform(off.get_transform())
        self.power.set_ha(off.get_ha())
        self.power.set_va(off.get_va())

    def texts(self):
        """The tick labels shown now (strings, from the lowest)."""
        return [t.get_text() for t in self.labels]
