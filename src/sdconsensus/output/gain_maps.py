"""The gains sweep's heat maps: the certified rate over a (k_p, k_d) grid.

The axes are those of the design figure (:func:`sdconsensus.output.evidence_figures.
design_figure`): the derivative gain k_d across, the proportional gain k_p up, so that
the two maps can be read side by side.  Where the derived LMI cannot hold at all
(:func:`derived_kd_limit`), a line and a legend entry say so, so that a block of
"not certified" cells is never left unexplained.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from sdconsensus.modes import variant_label  # noqa: E402
from sdconsensus.output.figure_style import fitting_legend  # noqa: E402

#: the gains map's row of each cell's best valid certificate over the sweep's methods
BEST_VALID = "best valid"
#: the y label, set horizontally: a rotated k_p would be drawn glyph by glyph
#: (figure_style.RATE_LABEL says why)
KP_LABEL = "$k_p$"
#: the legend entry of the paper's gains (1, 2)
PAPER_GAINS = "paper's gains (1, 2)"


def derived_kd_limit(lambda_min, tau_bar):
    """The k_d from which the derived LMI has no solution for the full protocol.

    The derived LMI (:mod:`sdconsensus.families.lmi`) of a mode λ < 0 has no solution,
    at any rate, once ``|λ| k_d τ̄ ≥ 2``, whatever k_p.  This is found numerically, not
    proved: the threshold is 2 to three decimals for k_p ∈ {0.25, 1} and
    λ ∈ {−0.25, −0.5, −0.9} (tests/output/test_gain_maps.py checks one case).  It is the
    exact stability limit ``|b| τ̄ < 2`` of the sampled scalar loop ``v̇ = b v(t_k)`` with
    ``b = λ k_d``, as if the functional could not use the continuous damping ``−k_d v``
    against the held term.  The network's most negative eigenvalue ``lambda_min`` sets
    the limit ``2/(|λ_n| τ̄)``;
    ``None`` when no eigenvalue is negative.
    """
    if lambda_min is None or not lambda_min < 0:
        return None
    return 2.0 / (abs(lambda_min) * tau_bar)


def _lambda_min(graph):
    """λ_n of the graph named ``graph`` (a spec), or ``None`` if it cannot be built here."""
    from sdconsensus import graphs
    from sdconsensus.graphs.spectra import spectrum

    try:
        g = graphs.from_spec(str(graph))
    except Exception:  # noqa: BLE001 - a name this process cannot rebuild: no line
        return None
    if g.n > 2000:  # a dense eigen-decomposition would cost more than the figure
        return None
    return float(spectrum(g.adjacency).eigenvalues.min())


def _index_position(values, x):
    """Where ``x`` falls on an axis of cells centred on ``values`` (log-interpolated)."""
    lv = np.log(np.asarray(values, float))
    return float(np.interp(np.log(x), lv, np.arange(len(values))))


def gains_figure(df, variants, title, s):
    """Heat maps of α over the swept (k_d, k_p) grid, one row per (graph, method): the
    figure, which the caller saves.

    One column per variant, each swept value one cell with its value written in it,
    "not certified" and "unstable" (a negative bound) told apart, the best certified
    gains and the paper's (1, 2) outlined (solid outlines, which the legend draws as
    they are), and on the derived panels of the full protocol the k_d beyond which the
    derived LMI cannot hold (:func:`derived_kd_limit`).  τ̄ is held at 1 s where swept.
    """
    from matplotlib import patheffects
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle

    vals = sorted(set(df["tau_bar"]))
    tau = 1.0 if 1.0 in vals else vals[0]
    sub = df[df["tau_bar"] == tau]
    if "lower" in sub.columns and sub["method"].nunique() > 1:
        # one more row: each cell's best valid certificate over the methods, with the
        # bracket's relative width written under it
        best = sub.drop_duplicates(["graph", "variant", "kp", "kd"]).assign(
            method=BEST_VALID, alpha=lambda d: d["lower"], upper_bound=lambda d: d["upper"])
        sub = pd.concat([sub, best], ignore_index=True)
    rows = sorted({(g, m) for g, m in zip(sub["graph"], sub["method"], strict=True)},
                  key=lambda gm: (gm[0], gm[1] == BEST_VALID, gm[1]))
    kps, kds = sorted(set(sub["kp"])), sorted(set(sub["kd"]))
    fig, axes = plt.subplots(len(rows), len(variants), squeeze=False,
                             figsize=(s["width"], max(3.0, 2.9 * len(rows)) + 0.8),
                             layout="constrained")
    finite = sub["alpha"].to_numpy(float)
    vmax = np.nanmax(finite) if np.isfinite(finite).any() else 1.0
    stroke = [patheffects.withStroke(linewidth=2.6, foreground="k")]
    cells, limits = [], {}
    for i, (graph, method) in enumerate(rows):
        for j, variant in enumerate(variants):
            ax = axes[i, j]
            g = sub[(sub["graph"] == graph) & (sub["method"] == method)
                    & (sub["variant"] == variant)]
            # rows: k_p (up), columns: k_d (across)
            Z = np.full((len(kps), len(kds)), np.nan)
            W = np.full_like(Z, np.nan)
            unstable = np.zeros_like(Z, bool)
            for r in g.itertuples(index=False):
                a, b = kps.index(r.kp), kds.index(r.kd)
                if not pd.isna(r.alpha):
                    Z[a, b] = r.alpha
                elif r.upper_bound < 0:
                    unstable[a, b] = True
                if method == BEST_VALID and not pd.isna(r.width):
                    W[a, b] = r.width
            ax.imshow(np.where(np.isnan(Z) & ~unstable, 1.0, np.nan), origin="lower",
                      cmap=ListedColormap(["0.85"]), vmin=0, vmax=1, aspect="auto")
            ax.imshow(np.where(unstable, 1.0, np.nan), origin="lower",
                      cmap=ListedColormap(["#5b1a1a"]), vmin=0, vmax=1, aspect="auto")
            im = ax.imshow(Z, origin="lower", cmap="viridis", vmin=0, vmax=vmax,
                           aspect="auto")
            cells.append((ax, Z, W if method == BEST_VALID else None))
            # outlines, not markers, so that the value in the cell stays readable
            if np.isfinite(Z).any():
                a, b = np.unravel_index(np.nanargmax(Z), Z.shape)
                ax.add_patch(Rectangle((b - 0.5, a - 0.5), 1, 1, fill=False, lw=2.2,
                                       ec="tab:orange", zorder=5))
            if 1.0 in kps and 2.0 in kds:
                ax.add_patch(Rectangle((kds.index(2.0) - 0.5, kps.index(1.0) - 0.5), 1, 1,
                                       fill=False, lw=1.4, ec="w", zorder=6,
                                       path_effects=stroke))
            if method == "derived" and variant == "full":
                if graph not in limits:
                    limits[graph] = derived_kd_limit(_lambda_min(graph), tau)
                lim = limits[graph]
                if lim is not None and kds[0] < lim < kds[-1]:
                    ax.axvline(_index_position(kds, lim), color="tab:red", lw=1.6, ls="--",
                               zorder=7)
            ax.grid(False)
            ax.set_xticks(range(len(kds)), [f"{x:.3g}" for x in kds], rotation=90,
                          fontsize="x-small")
            ax.set_yticks(range(len(kps)), [f"{x:.3g}" for x in kps], fontsize="x-small")
            ax.set_xlabel("derivative gain $k_d$")
            ax.set_ylabel(KP_LABEL, rotation=0, ha="right", va="center")
            name = f"{method}, width" if method == BEST_VALID else method
            ax.set_title(f"{graph}, {variant_label(variant)}, {name}", fontsize="medium")
    fig.colorbar(im, ax=axes, label="certified rate (1/s)", shrink=0.8)
    note = ("\nbest valid: under each value its bracket's width (upper − lower)/upper"
            if any(W is not None for _, _, W in cells) else "")
    fig.suptitle(f"{title} ($\\bar\\tau = {tau:g}$ s){note}")
    _cell_values(fig, cells, vmax)
    # proxies drawn as the map draws them: a solid outline, never a dashed glyph
    handles = [Patch(fill=False, ec="tab:orange", lw=2.2, label="best certified gains")]
    if 1.0 in kps and 2.0 in kds:
        handles.append(Patch(fill=False, ec="w", lw=1.4, path_effects=stroke,
                             label=PAPER_GAINS))
    if any(v is not None and kds[0] < v < kds[-1] for v in limits.values()):
        handles.append(Line2D([], [], color="tab:red", lw=1.6, ls="--", label=(
            r"derived LMI infeasible to the right: $|\lambda_n|\,k_d\,\bar\tau \geq 2$")))
    handles += [Patch(color="0.85", label="not certified"),
                Patch(color="#5b1a1a", label="unstable (a negative upper bound)")]
    fitting_legend(fig, handles, [h.get_label() for h in handles], 2)
    return fig


def _cell_values(fig, cells, vmax):
    """Write each certified value in its cell, in the largest font the cells hold.

    The font follows the cells' size on the laid-out canvas; below 3.5 pt (a large grid
    on a small figure) the colour alone carries the value.
    """
    # the layout as a draw places it, without rasterising (savefig draws it again)
    fig.draw_without_rendering()
    for ax, Z, W in cells:
        box = ax.get_window_extent()
        w = box.width * 72 / fig.dpi / Z.shape[1]
        h = box.height * 72 / fig.dpi / Z.shape[0]
        # a second line (the bracket's width) halves the height each line may take
        size = min(w / 2.6, h * (0.7 if W is None else 0.4), 7.0)
        if size < 3.5:
            continue
        for a, b in zip(*np.nonzero(np.isfinite(Z)), strict=True):
            text = f"{Z[a, b]:.2f}"
            if W is not None and np.isfinite(W[a, b]):
                text += f"\n{100 * W[a, b]:.0f}%"
            # inside its cell: the layout need not measure it (hundreds of texts)
            ax.text(b, a, text, ha="center", va="center", fontsize=size,
                    color="w" if Z[a, b] < 0.6 * vmax else "k", linespacing=0.9,
                    in_layout=False)
