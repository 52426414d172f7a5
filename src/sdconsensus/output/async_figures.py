"""The asynchronous bracket's figure: certified rate below, slowest admissible schedule above.

:func:`async_bracket_figure` draws, from the bracket table
(:func:`sdconsensus.asynchronous.experiment.bracket_rows`), the full protocol's upper side
against the minimum broadcast interval ``h_min`` and both protocols' brackets against τ̄.
Style, saving (PDF and PNG with fixed metadata) and the legend come from
:mod:`sdconsensus.output.figure_style`.
"""

from __future__ import annotations

import numpy as np

from sdconsensus.output.figure_style import (
    RATE_LABEL,
    apply_style,
    fitting_legend,
    grid_height,
    plt,
    save,
)

#: line style per protocol variant, marker per graph (colours cycle over the graphs)
VARIANT_LS = {"full": "-", "position": "--"}
MARKERS = ("o", "s", "^", "D", "v", "P")


def _graph_styles(graphs):
    cmap = plt.get_cmap("tab10")
    return {g: dict(color=cmap(i % 10), marker=MARKERS[i % len(MARKERS)])
            for i, g in enumerate(graphs)}


def async_bracket_figure(table, paths, style=None):
    """Two panels of the asynchronous bracket.

    Left: the full protocol's upper side (slowest admissible periodic schedule found)
    against ``h_min``, one line per graph, at the largest τ̄ with the most ``h_min`` values
    and positive upper sides, and its certificates with a minimum interval (the lower
    sides, ``docs/asynchronous.md`` §3b) as filled markers joined by a dotted line where
    they were computed (at ``h_min = 0`` no positive rate exists, §5).  Right: both
    protocols' upper sides against τ̄ at the smallest ``h_min``, with the certificates
    (the lower sides) as filled markers where they were computed.

    Parameters
    ----------
    table : pandas.DataFrame
        The bracket table (columns ``graph, variant, tau_bar, h_min, lower, upper``).
    paths : sequence of str
        The PDF and PNG to write.
    style : dict, optional
        Figure style (:data:`sdconsensus.output.figure_style.STYLE`).
    """
    s = apply_style(style)
    fig, (left, right) = plt.subplots(1, 2, figsize=(s["width"], grid_height(s, 1, 0.75, 1.3)),
                                      layout="constrained")
    graphs = list(dict.fromkeys(table["graph"])) if len(table) else []
    gs = _graph_styles(graphs)
    full = table[table["variant"] == "full"] if len(table) else table
    if len(full):
        # the largest τ̄ with the most h_min values whose upper sides are all positive (at
        # a larger τ̄ a synchronous schedule may diverge and every row is the same): 1 s
        # in the default config
        counts = full.groupby("tau_bar")["h_min"].nunique()
        best = counts[counts == counts.max()].index
        pos = [t for t in best if (full[full["tau_bar"] == t]["upper"] > 0).all()]
        tau = max(pos) if pos else max(best)
        for g in graphs:
            d = full[(full["graph"] == g) & (full["tau_bar"] == tau)].sort_values("h_min")
            if len(d):
                left.plot(d["h_min"], d["upper"], ls="-", mfc="none", **gs[g])
                lo = d[d["lower"].notna()]
                if len(lo):
                    left.plot(lo["h_min"], lo["lower"], ls=":", color=gs[g]["color"],
                              marker=gs[g]["marker"], label="_nolegend_")
        left.set_title(f"Full protocol, $\\bar\\tau$ = {tau:g} s", fontsize="medium")
    else:
        left.text(0.5, 0.5, "no full-protocol rows", transform=left.transAxes, ha="center")
    left.set_xlabel("minimum broadcast interval $h_{min}$ (s)")
    left.set_ylabel(RATE_LABEL)
    if len(table):
        h0 = table["h_min"].min()
        for g in graphs:
            for v, ls in VARIANT_LS.items():
                d = table[(table["graph"] == g) & (table["variant"] == v)
                          & (table["h_min"] == h0)].sort_values("tau_bar")
                if not len(d):
                    continue
                right.plot(d["tau_bar"], d["upper"], ls=ls, mfc="none", **gs[g])
                lo = d[d["lower"].notna()]
                if len(lo):
                    right.scatter(lo["tau_bar"], lo["lower"], s=36, zorder=5,
                                  color=gs[g]["color"], marker=gs[g]["marker"])
        right.axhline(0.0, color="0.4", lw=0.8)
        right.set_title(f"Both protocols, $h_{{min}}$ = {h0:g} s", fontsize="medium")
    right.set_xlabel(r"longest broadcast interval $\bar\tau$ (s)")
    right.set_ylabel(RATE_LABEL)
    for ax in (left, right):
        vals = [np.asarray(line.get_ydata(), float) for line in ax.get_lines()]
        low = min([0.0] + [float(np.nanmin(v)) for v in vals if v.size])
        ax.set_ylim(1.08 * low, None)
    fig.suptitle("Asynchronous exchange: certified rate (below) and slowest admissible "
                 "schedule (above)", fontsize="medium")
    # one entry per graph (colour and marker), per protocol (line style) and per side
    # (open marker on a line: slowest schedule found; filled marker: certificate)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], ls="", **gs[g], label=f"graph {g}") for g in graphs]
    handles += [Line2D([], [], color="0.2", ls=ls, label=f"{v} protocol")
                for v, ls in VARIANT_LS.items()]
    handles += [Line2D([], [], color="0.2", marker="o", mfc="none", ls="-",
                       label="upper: slowest admissible schedule found"),
                Line2D([], [], color="0.2", marker="o", ls="",
                       label="lower: certificate (where computed)")]
    fitting_legend(fig, handles, [h.get_label() for h in handles], 3)
    save(fig, paths, s["dpi"])
