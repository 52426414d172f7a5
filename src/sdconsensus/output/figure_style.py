"""The figures' common ground: style, saving with fixed metadata, layout checks, legends.

Every figure is written as PDF and PNG with fixed metadata (no creation dates or
version strings), so that reruns produce identical bytes; :func:`save` warns
(:class:`FigureLayoutWarning`) about every text the canvas cuts off.  The figures
themselves are in :mod:`sdconsensus.output.figures` (states, curves, brackets, sweeps)
and :mod:`sdconsensus.output.evidence_figures` (decay, β, protocols, design,
asynchronous exchange).
"""

from __future__ import annotations

import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from sdconsensus.io import atomic_path  # noqa: E402
from sdconsensus.modes import VARIANTS  # noqa: E402

_METADATA = {
    ".pdf": {"Creator": "sdconsensus", "Producer": "sdconsensus", "CreationDate": None,
             "ModDate": None},
    ".png": {"Software": "sdconsensus"},
}

#: the default figure style: size in inches, resolution in dots per inch, font size in points
STYLE = {"width": 6.4, "height": 5.2, "dpi": 150, "font_size": 9}

#: the article's text block (in): US letter with 2.3 cm margins (paper/replication.tex).
#: Its figures are drawn at the size they print at, so that a font of the style prints
#: at its size: none is shrunk to fit the page
TEXT_WIDTH_IN, TEXT_HEIGHT_IN = 483.41 / 72.27, 664.09 / 72.27
#: the smallest text (pt) a figure may print, and the size of its smallest texts
MIN_PRINT_PT = 6.0

#: the y label of every rate axis.  Rotated labels are plain ASCII, never mathtext nor a
#: Greek letter: those are drawn glyph by glyph, and PDF text extraction (pdftotext) then
#: reports each rotated glyph as a word whose "height" is its width, which no reader can
#: check against a minimum size.  Symbols go into horizontal texts (titles, x labels)
RATE_LABEL = "decay rate (1/s)"


def apply_style(style):
    """The figure style: :data:`STYLE` updated with ``style``; sets matplotlib's rcParams.

    ``width`` and ``height`` are in inches, ``font_size`` in points.
    """
    s = dict(STYLE)
    s.update(style or {})
    plt.rcParams.update({"font.size": s["font_size"], "pdf.fonttype": 42,
                         "svg.hashsalt": "sdconsensus", "axes.grid": True,
                         "grid.alpha": 0.3, "savefig.dpi": s["dpi"]})
    return s


class FigureLayoutWarning(UserWarning):
    """A label, legend or title of a figure is cut off by its canvas or overlaps another."""


def _texts(fig):
    """(description, artist) of every text a reader needs: titles, labels, ticks, legends."""
    out = [("suptitle", fig._suptitle)] if fig._suptitle is not None else []
    out += [(f"figure legend {k}", leg) for k, leg in enumerate(fig.legends)]
    for k, ax in enumerate(fig.axes):
        name = f"axes {k} ({ax.get_title() or ax.get_label()})"
        out += [(f"{name} title", ax.title), (f"{name} x label", ax.xaxis.label),
                (f"{name} y label", ax.yaxis.label)]
        if ax.get_legend() is not None:
            out.append((f"{name} legend", ax.get_legend()))
    return out


def layout_problems(fig, tol=1.0):
    """What a reader of the saved canvas would miss, as one line per problem.

    A title, axis label or legend (every entry of it) that reaches outside the canvas,
    and tick labels of one axis that overlap each other, as matplotlib's renderer places
    them (the figure is drawn).  ``tol`` is in pixels at the figure's dpi.
    """
    # the layout as a draw places it, without rasterising (savefig draws it again)
    fig.draw_without_rendering()
    r = fig.canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    problems = []
    for name, art in _texts(fig):
        if not art.get_visible() or (hasattr(art, "get_text") and not art.get_text()):
            continue
        e = art.get_window_extent(r)
        if e.x0 < -tol or e.y0 < -tol or e.x1 > W + tol or e.y1 > H + tol:
            problems.append(f"{name} lies outside the canvas ({e.x0:.0f}, {e.y0:.0f}, "
                            f"{e.x1:.0f}, {e.y1:.0f}) of {W:.0f}x{H:.0f} px")
    for k, ax in enumerate(fig.axes):
        for axis in (ax.xaxis, ax.yaxis):
            boxes = [t.get_window_extent(r) for t in axis.get_ticklabels()
                     if t.get_visible() and t.get_text()]
            for a, b in zip(boxes, boxes[1:], strict=False):
                if a.overlaps(b) and min(a.x1, b.x1) - max(a.x0, b.x0) > tol \
                        and min(a.y1, b.y1) - max(a.y0, b.y0) > tol:
                    problems.append(f"axes {k} ({ax.get_title()}): tick labels overlap on "
                                    f"the {axis.axis_name} axis")
                    break
    return problems


def save(fig, paths, dpi=150):
    """Save ``fig`` to every path (suffix picks the format), atomically, then close it.

    A :class:`FigureLayoutWarning` names every text of the figure that the canvas cuts
    off or that overlaps another (see :func:`layout_problems`).
    """
    import warnings

    for problem in layout_problems(fig):
        warnings.warn(problem, FigureLayoutWarning, stacklevel=2)
    # the check's draw has placed everything: each format is drawn at that layout rather
    # than running the layout engine again for each
    fig.set_layout_engine("none")
    for p in paths:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=dpi, metadata=_METADATA.get(tmp.suffix.lower(), {}))
    plt.close(fig)


#: colour, line style and marker of each method's curves and lines
METHOD_STYLE = {"printed": dict(color="tab:red", ls="--", marker="v"),
                "derived": dict(color="tab:blue", ls="-", marker="o"),
                "lifted": dict(color="tab:green", ls="-", marker="s"),
                "polar": dict(color="tab:purple", ls="-", marker="D")}


def present_variants(present):
    """The variants among ``present``, in the order of :data:`modes.VARIANTS`."""
    have = set(present)
    return [v for v in VARIANTS if v in have]


def rows_height(s, rows):
    """Figure height for ``rows`` stacked panels: the style's height holds two."""
    return s["height"] * max(1.0, rows / 2.0)


def panel_grid(n, ncol=2):
    """``(rows, columns)`` of a grid of ``n`` panels, ``ncol`` a row (fewer if fewer)."""
    ncol = max(1, min(ncol, n))
    return -(-n // ncol), ncol


def grid_height(s, rows, per_row=0.45, extra=0.9):
    """Height (in) of a figure of ``rows`` rows of panels: ``per_row`` of the style's
    height a row, ``extra`` inches for the title and the legend below, at most the
    article's text height less room for a caption (0.85 of it)."""
    return min(per_row * s["height"] * rows + extra, 0.85 * TEXT_HEIGHT_IN)


def small_texts(fig, scale=1.0, min_pt=MIN_PRINT_PT):
    """Texts of ``fig`` that print below ``min_pt`` when the figure is scaled by ``scale``.

    Every visible text artist (titles, labels, tick labels, legend entries, annotations)
    with its size; a mathtext sub- or superscript prints at 70 % of its text's size, so a
    text with one counts at that size.  Returns ``[(text, printed size in pt)]``.
    """
    from matplotlib.text import Text

    fig.canvas.draw()
    out = []
    for t in fig.findobj(Text):
        text = t.get_text()
        if not text.strip() or not t.get_visible():
            continue
        size = t.get_fontsize() * scale
        if "$" in text and re.search(r"[_^]", text):
            size *= 0.7
        if size < min_pt - 1e-9:
            out.append((text, round(size, 2)))
    return out


def rotated_glyph_texts(fig):
    """Rotated texts of ``fig`` in mathtext or with non-ASCII letters (see
    :data:`RATE_LABEL`): there should be none."""
    from matplotlib.text import Text

    return [t.get_text() for t in fig.findobj(Text)
            if t.get_visible() and t.get_rotation() % 180 and t.get_text()
            and ("$" in t.get_text() or not t.get_text().isascii())]


def lower_ylim(*arrays):
    """Lower y limit: 0, or below the lowest value when a rate is negative (unstable)."""
    vals = np.concatenate([np.asarray(a, float).ravel() for a in arrays])
    vals = vals[np.isfinite(vals)]
    low = vals.min() if vals.size else 0.0
    return 0.0 if low >= 0 else 1.08 * low


def agent_colors(n):
    """``n`` distinct colours, one per agent (tab10 up to ten agents, else viridis)."""
    cmap = plt.get_cmap("tab10" if n <= 10 else "viridis")
    return [cmap(i if n <= 10 else i / max(n - 1, 1)) for i in range(n)]


def shared_legend(fig, n, ncol=3):
    """One legend for all panels, below them, so that it never hides a curve.

    Entries are gathered from every panel (a marker drawn in one panel only still gets
    its entry), each label once, in at most ``ncol`` columns.  ``n`` is the number of
    curves the caller labels (agents, say): above 12 the legend would crowd the canvas and
    is left out.
    """
    if n <= 12:
        seen = {}
        for a in fig.axes:
            for h, lab in zip(*a.get_legend_handles_labels(), strict=True):
                seen.setdefault(lab, h)
        fitting_legend(fig, list(seen.values()), list(seen), ncol)


def fitting_legend(fig, handles, labels, ncol):
    """A legend below the panels in as many columns (at most ``ncol``) as the width holds.

    The width is measured at the larger of the figure's resolution and the PNG's
    (``savefig.dpi``, which :func:`apply_style` sets): text is hinted to other widths at
    other resolutions, a long legend row of small text about 6 % wider, relative to the
    canvas, at 150 dpi than at 100, so a legend that fits at one may be cut off at the
    other.
    """
    saved = plt.rcParams["savefig.dpi"]
    own = fig.dpi
    widest = max(own, saved) if isinstance(saved, (int, float)) else own
    fig.set_dpi(widest)
    try:
        r = fig.canvas.get_renderer()
        for k in range(min(ncol, len(labels)), 0, -1):
            leg = fig.legend(handles, labels, ncol=k, fontsize="small",
                             loc="outside lower center", frameon=False)
            if k == 1 or leg.get_window_extent(r).width <= fig.bbox.width - 4 * widest / own:
                return leg
            leg.remove()
    finally:
        fig.set_dpi(own)


def mark_uncertified(ax, x, alpha, method, color=None, level=None):
    """Crosses at the foot of the panel where ``method`` certified nothing: a gap is never
    silent.

    Each method has its own row of crosses (``level``, by default its place in
    :data:`METHOD_STYLE`), a few per cent of the panel's height apart, so that the crosses
    of two methods that both fail at one point do not hide each other.
    """
    from matplotlib.transforms import blended_transform_factory

    miss = np.asarray(pd.isna(alpha))
    if miss.any():
        color = color or METHOD_STYLE.get(method, {}).get("color")
        if level is None:
            level = list(METHOD_STYLE).index(method) if method in METHOD_STYLE else 0
        # x in data, y in the panel's height: the rows stay apart at any y scale
        trans = blended_transform_factory(ax.transData, ax.transAxes)
        ax.plot(np.asarray(x, float)[miss], np.full(miss.sum(), 0.03 + 0.055 * level),
                ls="none", marker="x", ms=4, color=color, zorder=4, transform=trans,
                label=f"{method}: not certified")
