"""Figures of the replication: the paper's two-panel layouts, the graph, the curves of
certified rates and bounds, the brackets of the true rate and the sweeps.

Style, saving and the layout checks are :mod:`sdconsensus.output.figure_style`; the
figures of the evidence and the extensions are :mod:`sdconsensus.output.evidence_figures`.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from sdconsensus.modes import variant_label  # noqa: E402
from sdconsensus.output.figure_style import (  # noqa: E402
    METHOD_STYLE,
    agent_colors,
    apply_style,
    fitting_legend,
    lower_ylim,
    mark_uncertified,
    present_variants,
    rows_height,
    save,
    shared_legend,
)


def states_figure(sim, title, paths, style=None):
    """Two panels, positions (top) and velocities (bottom) against time.

    A run whose states grow beyond 100 times their initial size (an unstable protocol)
    is drawn on a symmetric-log axis, so that its start stays readable; the label says so.

    Parameters
    ----------
    sim : mapping with arrays ``t, x, v`` (see :class:`simulate.Simulation`)
    title : str
    paths : list of output paths (``.pdf``, ``.png``)
    """
    s = apply_style(style)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(s["width"], s["height"]),
                                   layout="constrained")
    n = sim["x"].shape[1]
    for i, c in enumerate(agent_colors(n)):
        ax1.plot(sim["t"], sim["x"][:, i], color=c, lw=1.2, label=f"agent {i + 1}")
        ax2.plot(sim["t"], sim["v"][:, i], color=c, lw=1.2, label=f"agent {i + 1}")
    for ax, key in ((ax1, "x"), (ax2, "v")):
        a = np.abs(np.asarray(sim[key], float))
        start = max(float(a[0].max()), 1e-12)
        if a.max() > 100 * start:
            ax.set_yscale("symlog", linthresh=start)
    for ax, label in ((ax1, "position $x_i$ (m)"), (ax2, "velocity $v_i$ (m/s)")):
        ax.set_ylabel(label + (", symlog" if ax.get_yscale() == "symlog" else ""))
    ax2.set_xlabel("time $t$ (s)")
    fig.suptitle(title)
    shared_legend(fig, n)
    save(fig, paths, s["dpi"])


def held_figure(sim, title, paths, style=None):
    """Two panels of the sampled (held) positions and velocities as staircases."""
    s = apply_style(style)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(s["width"], s["height"]),
                                   layout="constrained")
    t = sim["t_samples"]
    n = sim["x_held"].shape[1]
    # agents whose held values coincide (all reach 0) would hide each other: the first
    # agents are drawn widest, the later ones narrower and dashed on top of them
    dashes = ["-", "--", "-.", ":"]
    for i, c in enumerate(agent_colors(n)):
        kw = dict(where="post", color=c, lw=max(2.6 - 0.35 * i, 0.7), ls=dashes[i % 4],
                  label=f"agent {i + 1}")
        ax1.step(t, sim["x_held"][:, i], **kw)
        ax2.step(t, sim["v_held"][:, i], **kw)
    title = f"{title}: {len(t) - 1} sampling instants"
    ax1.set_ylabel("sent position $x_i(t_k)$ (m)")
    ax2.set_ylabel("sent velocity $v_i(t_k)$ (m/s)")
    ax2.set_xlabel("time $t$ (s)")
    fig.suptitle(title)
    shared_legend(fig, n)
    save(fig, paths, s["dpi"])


def graph_figure(adjacency, title, paths, seed=0, style=None):
    """A small drawing of the communication graph (node labels from 1)."""
    import networkx as nx

    s = apply_style(style)
    G = nx.from_numpy_array(np.asarray(adjacency))
    n = G.number_of_nodes()
    pos = nx.kamada_kawai_layout(G) if n <= 60 else nx.spring_layout(G, seed=seed)
    fig, ax = plt.subplots(figsize=(3.2, 3.0), layout="constrained")
    nx.draw_networkx_edges(G, pos, ax=ax, width=1.0, alpha=0.7)
    nx.draw_networkx_nodes(G, pos, ax=ax, node_size=300 if n <= 30 else 20,
                           node_color="#8fb8de", edgecolors="k", linewidths=0.6)
    if n <= 30:
        nx.draw_networkx_labels(G, pos, {i: str(i + 1) for i in G.nodes}, ax=ax, font_size=8)
    ax.set_title(title, fontsize=9)
    ax.set_axis_off()
    save(fig, paths, s["dpi"])


def curve_figure(certs, bounds, x, xlabel, title, paths, style=None, refined=None):
    """Certified α of each method against ``x``, with the exact upper bound, per variant.

    Parameters
    ----------
    certs : DataFrame with columns ``variant, method, x, alpha``
    bounds : DataFrame with columns ``variant, x, upper_bound``
    x : str
        Column of the horizontal axis (``lambda`` or ``tau_bar``).
    refined : DataFrame, optional
        The curve's brackets (``results/curves/brackets.csv`` rows: ``variant, x, lower,
        lower_method, upper``): their upper side is drawn as the bound, and the polar
        certificates of the refinement as points.
    """
    s = apply_style(style)
    variants = present_variants(certs["variant"])
    fig, axes = plt.subplots(len(variants), 1, sharex=True, squeeze=False,
                             figsize=(s["width"], rows_height(s, len(variants))),
                             layout="constrained")
    for ax, variant in zip(axes[:, 0], variants, strict=True):
        b = bounds[bounds["variant"] == variant].sort_values(x)
        if refined is not None:
            r = refined[refined["variant"] == variant].sort_values(x)
            if len(r):
                b = r.rename(columns={"upper": "upper_bound"})
                polar = r["lower_method"].astype(str).str.startswith("polar:")
                ax.plot(r.loc[polar, x], r.loc[polar, "lower"], "o", ms=2.6, color="tab:green",
                        label="polar (refinement, best valid)")
        ax.plot(b[x], b["upper_bound"], color="k", lw=1.4, label="best upper bound")
        for method, grp in certs[certs["variant"] == variant].groupby("method", sort=True):
            g = grp.sort_values(x)
            ax.plot(g[x], g["alpha"], ms=3.5, lw=1.1, label=f"{method}",
                    **METHOD_STYLE.get(method, {}))
            mark_uncertified(ax, g[x], g["alpha"], method)
        ax.set_ylabel(r"decay rate $\alpha$ (1/s)")
        ax.set_title(f"{variant_label(variant)} protocol", fontsize="medium")
        top = np.nanmax(np.r_[b["upper_bound"].to_numpy(float), certs["alpha"].to_numpy(float)])
        # a negative bound (an unstable mode) stays in view
        ax.set_ylim(bottom=lower_ylim(b["upper_bound"]),
                    top=1.08 * top if np.isfinite(top) and top > 0 else None)
    axes[-1, 0].set_xlabel(xlabel)
    fig.suptitle(title)
    shared_legend(fig, 6)
    save(fig, paths, s["dpi"])


def bracket_figure(brackets, paths, style=None):
    """The bracket [best valid certificate, best upper bound] along both curves.

    Parameters
    ----------
    brackets : pandas.DataFrame
        ``results/curves/brackets.csv`` (:data:`sdconsensus.analysis.refinement.
        BRACKET_COLUMNS`): one row per curve point, refined to the configured target;
        the points where the budget was spent first are marked.
    """
    s = apply_style(style)
    variants = present_variants(brackets["variant"])
    fig, axes = plt.subplots(len(variants), 2, squeeze=False,
                             figsize=(s["width"], rows_height(s, len(variants))),
                             layout="constrained")
    labels = {"lambda": r"mode eigenvalue $\lambda$",
              "tau_bar": r"maximal sampling interval $\bar\tau$ (s)"}
    for j, x in enumerate(("lambda", "tau_bar")):
        for i, variant in enumerate(variants):
            ax = axes[i, j]
            b = brackets[(brackets["curve"] == x) & (brackets["variant"] == variant)]
            b = b.sort_values(x)
            xs = b[x].to_numpy(float)
            up = b["upper"].to_numpy(float)
            low = pd.to_numeric(b["lower"], errors="coerce").to_numpy(float)
            ax.fill_between(xs, np.nan_to_num(low, nan=0.0), up, where=np.isfinite(low),
                            color="tab:green", alpha=0.3, lw=0, label="true rate lies here")
            ax.plot(xs, up, color="k", lw=1.2, label="best upper bound")
            ax.plot(xs, low, color="tab:green", lw=1.2, label="best valid certificate")
            polar = b["lower_method"].astype(str).str.startswith("polar:").to_numpy()
            ax.plot(xs[polar], low[polar], ".", color="tab:green", ms=3,
                    label="refined: polar certificate")
            spent = (b["refined"] == "budget").to_numpy()
            ax.plot(xs[spent], up[spent], "x", color="tab:red", ms=3.5, mew=0.8,
                    label="target width not reached (budget spent)")
            mark_uncertified(ax, xs, low, "no valid method")
            ax.set_ylim(bottom=lower_ylim(up))
            ax.set_title(f"{variant_label(variant)} protocol", fontsize="medium")
            if i == len(variants) - 1:
                ax.set_xlabel(labels[x])
            if j == 0:
                ax.set_ylabel(r"decay rate $\alpha$ (1/s)")
    fig.suptitle("The true decay rate, bracketed")
    shared_legend(fig, 6)
    save(fig, paths, s["dpi"])


def _pick(values, preferred):
    vals = sorted(set(values))
    return preferred if preferred in vals else vals[0]


def sweep_figure(df, kind, title, paths, style=None):
    """Figure of one sweep table; every graph of the sweep is drawn.

    ``tau``: network α against τ̄, one panel per variant, a line per (graph, method)
    and the bound (the worst sequence found) of each graph dotted; ``gains``: heat maps of α
    over the swept (k_p, k_d) grid, one row per (graph, method) and one column per
    variant, each swept value one cell, with the value written in it, "not certified"
    and "unstable" (a negative bound) told apart, the best gains and the paper's
    (1, 2) marked; ``size``: α against the number of agents, a line per family and
    method.  Values not on an axis are held at the paper's (k_p = 1, k_d = 2,
    τ̄ = 1 s) where swept, else at the first value; the titles say which.
    """
    s = apply_style(style)
    variants = present_variants(df["variant"])
    if kind == "gains":
        _gains_figure(df, variants, title, paths, s)
        return
    fig, axes = plt.subplots(len(variants), 1, sharex=True, squeeze=False,
                             figsize=(s["width"], s["height"]), layout="constrained")
    kp, kd = _pick(df["kp"], 1.0), _pick(df["kd"], 2.0)
    sub = df[(df["kp"] == kp) & (df["kd"] == kd)]
    held = f"$k_p = {kp:g}$, $k_d = {kd:g}$"
    graphs_ = sorted(set(sub["graph"]))
    colors = {g: plt.get_cmap("tab10")(k % 10) for k, g in enumerate(graphs_)}
    styles = {"printed": "--", "derived": "-", "lifted": "-.", "polar": ":"}
    for ax, variant in zip(axes[:, 0], variants, strict=True):
        g = sub[sub["variant"] == variant]
        if kind == "tau":
            for graph in graphs_:
                gg = g[g["graph"] == graph]
                b = gg.drop_duplicates("tau_bar").sort_values("tau_bar")
                ax.plot(b["tau_bar"], b["upper_bound"], color=colors[graph], lw=0.9, ls=":",
                        label=f"{graph}: bound (worst sequence found)")
                for method, gm in gg.groupby("method", sort=True):
                    gm = gm.sort_values("tau_bar")
                    st = METHOD_STYLE.get(method, {})
                    ax.plot(gm["tau_bar"], gm["alpha"], ms=3.5, lw=1.1, color=colors[graph],
                            ls=styles.get(method, "-"), marker=st.get("marker"),
                            label=f"{graph}, {method}")
                    mark_uncertified(ax, gm["tau_bar"], gm["alpha"], f"{graph}, {method}",
                                      color=colors[graph])
            ax.set_xlabel(r"maximal sampling interval $\bar\tau$ (s)")
        else:
            tau = _pick(g["tau_bar"], 1.0) if len(g) else 1.0
            held = f"$k_p = {kp:g}$, $k_d = {kd:g}$, $\\bar\\tau = {tau:g}$ s"
            g = g[g["tau_bar"] == tau] if len(g) else g
            for k, ((fam, method), gm) in enumerate(g.groupby(["family", "method"], sort=True)):
                gm = gm.sort_values("n")
                st = dict(METHOD_STYLE.get(method, {}))
                st["color"] = plt.get_cmap("tab10")(k % 10)
                ax.plot(gm["n"], gm["alpha"], ms=3.5, lw=1.1, label=f"{fam}, {method}", **st)
                ax.plot(gm["n"], gm["upper_bound"], color=st["color"], lw=0.8, ls=":",
                        label=f"{fam}, bound")
            ax.set_xscale("log")
            ax.set_xlabel("number of agents $n$")
        ax.set_ylabel(r"decay rate $\alpha$ (1/s)")
        ax.set_title(f"{variant_label(variant)} protocol", fontsize="medium")
        ax.set_ylim(bottom=lower_ylim(g["upper_bound"]))
    fig.suptitle(f"{title} ({held})")
    shared_legend(fig, 12)
    save(fig, paths, s["dpi"])


#: the gains map's row of each cell's best valid certificate over the sweep's methods
BEST_VALID = "best valid"


def _gains_figure(df, variants, title, paths, s):
    from matplotlib import patheffects
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch, Rectangle

    tau = _pick(df["tau_bar"], 1.0)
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
                             figsize=(s["width"], max(3.0, 2.9 * len(rows)) + 0.6),
                             layout="constrained")
    finite = sub["alpha"].to_numpy(float)
    vmax = np.nanmax(finite) if np.isfinite(finite).any() else 1.0
    cells = []
    for i, (graph, method) in enumerate(rows):
        for j, variant in enumerate(variants):
            ax = axes[i, j]
            g = sub[(sub["graph"] == graph) & (sub["method"] == method)
                    & (sub["variant"] == variant)]
            Z = np.full((len(kds), len(kps)), np.nan)
            W = np.full_like(Z, np.nan)
            unstable = np.zeros_like(Z, bool)
            for r in g.itertuples(index=False):
                a, b = kds.index(r.kd), kps.index(r.kp)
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
                                       ec="tab:orange", zorder=5, label="best certified gains"))
            if 1.0 in kps and 2.0 in kds:
                ax.add_patch(Rectangle((kps.index(1.0) - 0.5, kds.index(2.0) - 0.5), 1, 1,
                                       fill=False, lw=1.4, ec="w", ls="--", zorder=6,
                                       label="paper's gains (1, 2)",
                                       path_effects=[patheffects.withStroke(linewidth=2.6,
                                                                            foreground="k")]))
            ax.grid(False)
            ax.set_xticks(range(len(kps)), [f"{x:.3g}" for x in kps], rotation=90,
                          fontsize="x-small")
            ax.set_yticks(range(len(kds)), [f"{x:.3g}" for x in kds], fontsize="x-small")
            ax.set_xlabel("$k_p$")
            ax.set_ylabel("$k_d$")
            name = f"{method}, width" if method == BEST_VALID else method
            ax.set_title(f"{graph}, {variant_label(variant)}, {name}", fontsize="medium")
    fig.colorbar(im, ax=axes, label=r"certified $\alpha$ (1/s)", shrink=0.8)
    note = ("\nbest valid: under each value its bracket's width (upper − lower)/upper"
            if any(W is not None for _, _, W in cells) else "")
    fig.suptitle(f"{title} ($\\bar\\tau = {tau:g}$ s){note}")
    _cell_values(fig, cells, vmax)
    handles, labels = [], []
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    handles += [Patch(color="0.85"), Patch(color="#5b1a1a")]
    labels += ["not certified", "unstable (a negative upper bound)"]
    fitting_legend(fig, handles, labels, 2)
    save(fig, paths, s["dpi"])


def _cell_values(fig, cells, vmax):
    """Write each certified value in its cell, in the largest font the cells hold.

    The font follows the cells' size on the laid-out canvas; below 3.5 pt (a large grid
    on a small figure) the colour alone carries the value.
    """
    fig.canvas.draw()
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
            ax.text(b, a, text, ha="center", va="center", fontsize=size,
                    color="w" if Z[a, b] < 0.6 * vmax else "k", linespacing=0.9)
