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

When the figure does not show the current input (a callback failed), :meth:`mark_stale`
veils it and writes why; :meth:`mark_current` lifts the veil.
"""
from __future__ import annotations

import io
import warnings

import numpy as np

__all__ = ["LiveFigure", "nice_limits"]

#: the veil over a figure that is not current
_VEIL = dict(facecolor="white", alpha=0.72, edgecolor="tab:red", linewidth=3)


_CLASSES = []


def _canvas_class():
    if _CLASSES:
        return _CLASSES
    try:
        from ipympl.backend_nbagg import Canvas, FigureManager
    except ImportError:                                  # pragma: no cover - course extra
        raise ImportError("the explorers draw on ipympl's canvas: pip install ipympl "
                          "(or pip install -e '.[course]')") from None

    class FastCanvas(Canvas):
        """ipympl's canvas with a faster frame encoder: the pixels that changed, as a PNG at
        zlib level 1 (level 6, the default, costs several times more for the same picture)."""

        def get_diff_image(self):
            if not self._png_is_old:
                return None
            from PIL import Image
            pixels = np.asarray(self.get_renderer().buffer_rgba())
            buff = pixels.view(np.uint32).squeeze(2)
            if (self._force_full or buff.shape != self._last_buff.shape
                    or (pixels[:, :, 3] != 255).any()):
                self.set_image_mode("full")
                output = buff
            else:
                self.set_image_mode("diff")
                output = np.where(buff != self._last_buff, buff, 0)
            self._last_buff = buff.copy()
            self._force_full = False
            self._png_is_old = False
            data = output.view(dtype=np.uint8).reshape((*output.shape, 4))
            with io.BytesIO() as png:
                Image.fromarray(data).save(png, format="png", compress_level=1)
                return png.getvalue()

        def send_binary(self, data):
            # until a front end says it is there, the picture also travels in the widget's
            # state as a data URL (ipympl keeps it without the "data:" prefix here, which
            # the front end cannot show when the canvas is displayed inside a box)
            if self.syncing_data_url:
                from base64 import b64encode
                from PIL import Image
                with io.BytesIO() as png:
                    Image.fromarray(self._last_buff.view(dtype=np.uint8).reshape(
                        (*self._last_buff.shape, 4))).save(png, format="png", compress_level=1)
                    self._data_url = "data:image/png;base64," + b64encode(png.getvalue()).decode("ascii")
            self.send({"data": '{"type": "binary"}'}, buffers=[data])

    _CLASSES.extend([FastCanvas, FigureManager])
    return _CLASSES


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
        axes, or only blitted the animated artists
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
    def animate(self, *artists):
        """Draw these artists at every refresh (and leave them out of the background)."""
        for a in artists:
            if a is None:
                continue
            a.set_animated(True)
            self._animated.append(a)
        return artists[0] if len(artists) == 1 else artists

    def forget(self, *artists):
        """Remove animated artists from the figure (e.g. before drawing new ones)."""
        for a in artists:
            if a in self._animated:
                self._animated.remove(a)
            try:
                a.remove()
            except (ValueError, NotImplementedError, AttributeError):
                pass

    def clear(self):
        """Remove everything: the next refresh is a full draw of a new layout."""
        self._animated.clear()
        self._veil = self._veil_text = None
        self.fig.clear()
        self._background = None

    # -- drawing -------------------------------------------------------------------------
    def _on_draw(self, event):
        """After a full draw (also one the canvas asks for, e.g. when the view turns)."""
        self._background = self.canvas.copy_from_bbox(self.fig.bbox)
        self._size = self.canvas.get_width_height()
        self._cells = {}                         # a full draw may have changed any cell
        r = self.canvas.get_renderer()
        # where each 2-D axes draws (its tick labels may reach beyond its cell): a later
        # redraw of it repaints there too, so that no old label is left behind
        self._drawn = {ax: ax.get_tightbbox(r) for ax in self.fig.axes if ax.name != "3d"}
        self._draw_animated()

    def _paint(self, bb, r):
        """Fill a pixel box with the figure's background colour."""
        from matplotlib.patches import Rectangle
        patch = Rectangle((bb.x0, bb.y0), bb.width, bb.height, transform=None, lw=0,
                          facecolor=self.fig.get_facecolor())
        patch.set_figure(self.fig)
        patch.draw(r)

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
        r = self.canvas.get_renderer()
        for a in sorted(self._animated, key=lambda a: a.get_zorder()):
            if not a.get_visible() or a.axes is None and a.figure is None:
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
            self.canvas.draw()                   # the draw event keeps the background
            return
        r = self.canvas.get_renderer()
        if axes:
            self.partial_draws += 1
            self._redraw_axes(list(dict.fromkeys(axes)), r)
        else:
            self.blits += 1
            self.canvas.restore_region(self._background)
        self._draw_animated()
        self.canvas.blit(self.fig.bbox)

    def _redraw_axes(self, axes, r):
        """Repaint the background where these axes draw (their old and new extents) and draw
        their static parts again: the rest of the figure is not redrawn."""
        from matplotlib.transforms import Bbox
        self.canvas.restore_region(self._background)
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
        self._background = self.canvas.copy_from_bbox(self.fig.bbox)

    def png(self):
        """The picture as it is now (PNG bytes): what the canvas shows."""
        if self._background is None:
            self.refresh(full=True)
        buf = io.BytesIO()
        from PIL import Image
        Image.fromarray(np.asarray(self.canvas.get_renderer().buffer_rgba())).save(buf, format="png")
        return buf.getvalue()

    # -- not current ---------------------------------------------------------------------
    def mark_stale(self, reason="not current"):
        """Veil the figure: it no longer shows the current input (``reason`` is written on it)."""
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
        self._veil_text.set_text(f"NOT CURRENT\n{reason}")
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
