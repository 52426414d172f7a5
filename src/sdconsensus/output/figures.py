"""Figures of the replication: the paper's two-panel layouts and a graph drawing.

Every figure is written as PDF and PNG with fixed metadata (no creation dates or
version strings), so that reruns produce identical bytes.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sdconsensus.io import atomic_path  # noqa: E402
from sdconsensus.modes import VARIANTS, variant_label  # noqa: E402

_METADATA = {
    ".pdf": {"Creator": "sdconsensus", "Producer": "sdconsensus", "CreationDate": None,
             "ModDate": None},
    ".png": {"Software": "sdconsensus"},
}

STYLE = {"width": 6.4, "height": 5.2, "dpi": 150, "font_size": 9}


def _style(style):
    s = dict(STYLE)
    s.update(style or {})
    plt.rcParams.update({"font.size": s["font_size"], "pdf.fonttype": 42,
                         "svg.hashsalt": "sdconsensus", "axes.grid": True,
                         "grid.alpha": 0.3})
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
    fig.canvas.draw()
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
    for p in paths:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=dpi, metadata=_METADATA.get(tmp.suffix, {}))
    plt.close(fig)


def _variants(present):
    """The variants among ``present``, in the order of :data:`modes.VARIANTS`."""
    have = set(present)
    return [v for v in VARIANTS if v in have]


def _rows_height(s, rows):
    """Figure height for ``rows`` stacked panels: the style's height holds two."""
    return s["height"] * max(1.0, rows / 2.0)


def _bottom(*arrays):
    """Lower y limit: 0, or below the lowest value when a rate is negative (unstable)."""
    vals = np.concatenate([np.asarray(a, float).ravel() for a in arrays])
    vals = vals[np.isfinite(vals)]
    low = vals.min() if vals.size else 0.0
    return 0.0 if low >= 0 else 1.08 * low


def _agent_colors(n):
    cmap = plt.get_cmap("tab10" if n <= 10 else "viridis")
    return [cmap(i if n <= 10 else i / max(n - 1, 1)) for i in range(n)]


def _legend(fig, ax, n):
    """One legend for all panels, below them, so that it never hides a curve.

    Entries are gathered from every panel (a marker drawn in one panel only still gets
    its entry), each label once.
    """
    if n <= 12:
        seen = {}
        for a in fig.axes:
            for h, lab in zip(*a.get_legend_handles_labels(), strict=True):
                seen.setdefault(lab, h)
        _fitting_legend(fig, list(seen.values()), list(seen), 3)


def _fitting_legend(fig, handles, labels, ncol):
    """A legend below the panels in as many columns (at most ``ncol``) as the width holds."""
    r = fig.canvas.get_renderer()
    for k in range(min(ncol, len(labels)), 0, -1):
        leg = fig.legend(handles, labels, ncol=k, fontsize="small", loc="outside lower center",
                         frameon=False)
        if k == 1 or leg.get_window_extent(r).width <= fig.bbox.width - 4:
            return leg
        leg.remove()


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
    s = _style(style)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(s["width"], s["height"]),
                                   layout="constrained")
    n = sim["x"].shape[1]
    for i, c in enumerate(_agent_colors(n)):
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
    _legend(fig, ax1, n)
    save(fig, paths, s["dpi"])


def held_figure(sim, title, paths, style=None):
    """Two panels of the sampled (held) positions and velocities as staircases."""
    s = _style(style)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(s["width"], s["height"]),
                                   layout="constrained")
    t = sim["t_samples"]
    n = sim["x_held"].shape[1]
    # agents whose held values coincide (all reach 0) would hide each other: the first
    # agents are drawn widest, the later ones narrower and dashed on top of them
    dashes = ["-", "--", "-.", ":"]
    for i, c in enumerate(_agent_colors(n)):
        kw = dict(where="post", color=c, lw=max(2.6 - 0.35 * i, 0.7), ls=dashes[i % 4],
                  label=f"agent {i + 1}")
        ax1.step(t, sim["x_held"][:, i], **kw)
        ax2.step(t, sim["v_held"][:, i], **kw)
    title = f"{title}: {len(t) - 1} sampling instants"
    ax1.set_ylabel("sent position $x_i(t_k)$ (m)")
    ax2.set_ylabel("sent velocity $v_i(t_k)$ (m/s)")
    ax2.set_xlabel("time $t$ (s)")
    fig.suptitle(title)
    _legend(fig, ax1, n)
    save(fig, paths, s["dpi"])


def graph_figure(adjacency, title, paths, seed=0, style=None):
    """A small drawing of the communication graph (node labels from 1)."""
    import networkx as nx

    s = _style(style)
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


_METHOD_STYLE = {"printed": dict(color="tab:red", ls="--", marker="v"),
                 "derived": dict(color="tab:blue", ls="-", marker="o"),
                 "lifted": dict(color="tab:green", ls="-", marker="s"),
                 "polar": dict(color="tab:purple", ls="-", marker="D")}


def curve_figure(certs, bounds, x, xlabel, title, paths, style=None):
    """Certified α of each method against ``x``, with the exact upper bound, per variant.

    Parameters
    ----------
    certs : DataFrame with columns ``variant, method, x, alpha``
    bounds : DataFrame with columns ``variant, x, upper_bound``
    x : str
        Column of the horizontal axis (``lambda`` or ``tau_bar``).
    """
    s = _style(style)
    variants = _variants(certs["variant"])
    fig, axes = plt.subplots(len(variants), 1, sharex=True, squeeze=False,
                             figsize=(s["width"], _rows_height(s, len(variants))),
                             layout="constrained")
    for ax, variant in zip(axes[:, 0], variants, strict=True):
        b = bounds[bounds["variant"] == variant].sort_values(x)
        ax.plot(b[x], b["upper_bound"], color="k", lw=1.4, label="best upper bound")
        for method, grp in certs[certs["variant"] == variant].groupby("method", sort=True):
            g = grp.sort_values(x)
            ax.plot(g[x], g["alpha"], ms=3.5, lw=1.1, label=f"{method}",
                    **_METHOD_STYLE.get(method, {}))
            _mark_uncertified(ax, g[x], g["alpha"], method)
        ax.set_ylabel(r"decay rate $\alpha$ (1/s)")
        ax.set_title(f"{variant_label(variant)} protocol", fontsize="medium")
        top = np.nanmax(np.r_[b["upper_bound"].to_numpy(float), certs["alpha"].to_numpy(float)])
        # a negative bound (an unstable mode) stays in view
        ax.set_ylim(bottom=_bottom(b["upper_bound"]),
                    top=1.08 * top if np.isfinite(top) and top > 0 else None)
    axes[-1, 0].set_xlabel(xlabel)
    fig.suptitle(title)
    _legend(fig, axes[0, 0], 6)
    save(fig, paths, s["dpi"])


def bracket_figure(curves, paths, style=None):
    """The bracket [best valid certificate, best upper bound] along both curves.

    Parameters
    ----------
    curves : dict ``{"lambda": (certs, bounds), "tau_bar": (certs, bounds)}`` of the
        curves' tables (see :func:`curve_figure`)
    """
    from sdconsensus.families import is_valid

    s = _style(style)
    certs_all = pd_concat([c for c, _ in curves.values()])
    variants = _variants(certs_all["variant"])
    fig, axes = plt.subplots(len(variants), 2, squeeze=False,
                             figsize=(s["width"], _rows_height(s, len(variants))),
                             layout="constrained")
    labels = {"lambda": r"mode eigenvalue $\lambda$",
              "tau_bar": r"maximal sampling interval $\bar\tau$ (s)"}
    for j, x in enumerate(("lambda", "tau_bar")):
        certs, bounds = curves[x]
        valid = certs[[is_valid(m) for m in certs["method"]]]
        for i, variant in enumerate(variants):
            ax = axes[i, j]
            b = bounds[bounds["variant"] == variant].sort_values(x)
            v = valid[valid["variant"] == variant]
            lo = v.groupby(x)["alpha"].max().reindex(b[x].to_numpy())
            xs, up, low = b[x].to_numpy(float), b["upper_bound"].to_numpy(float), lo.to_numpy(float)
            ax.fill_between(xs, np.nan_to_num(low, nan=0.0), up, where=np.isfinite(low),
                            color="tab:green", alpha=0.3, lw=0, label="true rate lies here")
            ax.plot(xs, up, color="k", lw=1.2, label="best upper bound")
            ax.plot(xs, low, color="tab:green", lw=1.2, label="best valid certificate")
            _mark_uncertified(ax, xs, low, "no valid method")
            ax.set_ylim(bottom=_bottom(up))
            ax.set_title(f"{variant_label(variant)} protocol", fontsize="medium")
            if i == len(variants) - 1:
                ax.set_xlabel(labels[x])
            if j == 0:
                ax.set_ylabel(r"decay rate $\alpha$ (1/s)")
    fig.suptitle("The true decay rate, bracketed")
    _legend(fig, axes[0, 0], 6)
    save(fig, paths, s["dpi"])


def pd_concat(frames):
    import pandas as pd

    return pd.concat(frames, ignore_index=True)


def _mark_uncertified(ax, x, alpha, method, color=None):
    """Crosses on the axis where ``method`` certified nothing: a gap is never silent."""
    miss = np.asarray(pd_isna_array(alpha))
    if miss.any():
        color = color or _METHOD_STYLE.get(method, {}).get("color")
        ax.plot(np.asarray(x, float)[miss], np.zeros(miss.sum()), ls="none", marker="x",
                ms=4, color=color, clip_on=False, zorder=4,
                label=f"{method}: not certified")


def pd_isna_array(values):
    return np.array([pd_isna(v) for v in values], bool)


def _pick(values, preferred):
    vals = sorted(set(values))
    return preferred if preferred in vals else vals[0]


def sweep_figure(df, kind, title, paths, style=None):
    """Figure of one sweep table; every graph of the sweep is drawn.

    ``tau``: network α against τ̄, one panel per variant, a line per (graph, method)
    and the bound (constant sampling) of each graph dotted; ``gains``: heat maps of α
    over the swept (k_p, k_d) grid, one row per (graph, method) and one column per
    variant, each swept value one cell, with the value written in it, "not certified"
    and "unstable" (a negative bound) told apart, the best gains and the paper's
    (1, 2) marked; ``size``: α against the number of agents, a line per family and
    method.  Values not on an axis are held at the paper's (k_p = 1, k_d = 2,
    τ̄ = 1 s) where swept, else at the first value; the titles say which.
    """
    s = _style(style)
    variants = _variants(df["variant"])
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
                        label=f"{graph}: bound (constant sampling)")
                for method, gm in gg.groupby("method", sort=True):
                    gm = gm.sort_values("tau_bar")
                    st = _METHOD_STYLE.get(method, {})
                    ax.plot(gm["tau_bar"], gm["alpha"], ms=3.5, lw=1.1, color=colors[graph],
                            ls=styles.get(method, "-"), marker=st.get("marker"),
                            label=f"{graph}, {method}")
                    _mark_uncertified(ax, gm["tau_bar"], gm["alpha"], f"{graph}, {method}",
                                      color=colors[graph])
            ax.set_xlabel(r"maximal sampling interval $\bar\tau$ (s)")
        else:
            tau = _pick(g["tau_bar"], 1.0) if len(g) else 1.0
            held = f"$k_p = {kp:g}$, $k_d = {kd:g}$, $\\bar\\tau = {tau:g}$ s"
            g = g[g["tau_bar"] == tau] if len(g) else g
            for k, ((fam, method), gm) in enumerate(g.groupby(["family", "method"], sort=True)):
                gm = gm.sort_values("n")
                st = dict(_METHOD_STYLE.get(method, {}))
                st["color"] = plt.get_cmap("tab10")(k % 10)
                ax.plot(gm["n"], gm["alpha"], ms=3.5, lw=1.1, label=f"{fam}, {method}", **st)
                ax.plot(gm["n"], gm["upper_bound"], color=st["color"], lw=0.8, ls=":",
                        label=f"{fam}, bound")
            ax.set_xscale("log")
            ax.set_xlabel("number of agents $n$")
        ax.set_ylabel(r"decay rate $\alpha$ (1/s)")
        ax.set_title(f"{variant_label(variant)} protocol", fontsize="medium")
        ax.set_ylim(bottom=_bottom(g["upper_bound"]))
    fig.suptitle(f"{title} ({held})")
    _legend(fig, axes[0, 0], 12)
    save(fig, paths, s["dpi"])


def _gains_figure(df, variants, title, paths, s):
    from matplotlib import patheffects
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch, Rectangle

    tau = _pick(df["tau_bar"], 1.0)
    sub = df[df["tau_bar"] == tau]
    rows = sorted({(g, m) for g, m in zip(sub["graph"], sub["method"], strict=True)})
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
            unstable = np.zeros_like(Z, bool)
            for r in g.itertuples(index=False):
                a, b = kds.index(r.kd), kps.index(r.kp)
                if not pd_isna(r.alpha):
                    Z[a, b] = r.alpha
                elif r.upper_bound < 0:
                    unstable[a, b] = True
            ax.imshow(np.where(np.isnan(Z) & ~unstable, 1.0, np.nan), origin="lower",
                      cmap=ListedColormap(["0.85"]), vmin=0, vmax=1, aspect="auto")
            ax.imshow(np.where(unstable, 1.0, np.nan), origin="lower",
                      cmap=ListedColormap(["#5b1a1a"]), vmin=0, vmax=1, aspect="auto")
            im = ax.imshow(Z, origin="lower", cmap="viridis", vmin=0, vmax=vmax,
                           aspect="auto")
            cells.append((ax, Z))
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
            ax.set_title(f"{graph}, {variant_label(variant)}, {method}", fontsize="medium")
    fig.colorbar(im, ax=axes, label=r"certified $\alpha$ (1/s)", shrink=0.8)
    fig.suptitle(f"{title} ($\\bar\\tau = {tau:g}$ s)")
    _cell_values(fig, cells, vmax)
    handles, labels = [], []
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    handles += [Patch(color="0.85"), Patch(color="#5b1a1a")]
    labels += ["not certified", "unstable (a negative upper bound)"]
    _fitting_legend(fig, handles, labels, 2)
    save(fig, paths, s["dpi"])


def _cell_values(fig, cells, vmax):
    """Write each certified value in its cell, in the largest font the cells hold.

    The font follows the cells' size on the laid-out canvas; below 3.5 pt (a large grid
    on a small figure) the colour alone carries the value.
    """
    fig.canvas.draw()
    for ax, Z in cells:
        box = ax.get_window_extent()
        w = box.width * 72 / fig.dpi / Z.shape[1]
        h = box.height * 72 / fig.dpi / Z.shape[0]
        size = min(w / 2.6, h * 0.7, 7.0)
        if size < 3.5:
            continue
        for a, b in zip(*np.nonzero(np.isfinite(Z)), strict=True):
            ax.text(b, a, f"{Z[a, b]:.2f}", ha="center", va="center", fontsize=size,
                    color="w" if Z[a, b] < 0.6 * vmax else "k")


def pd_isna(x):
    return x is None or (isinstance(x, float) and np.isnan(x))


def decay_figure(decay, certs, paths, style=None):
    """Empirical decay rates per sampling law against every method's certificate and the bound."""
    s = _style(style)
    variants = _variants(decay["variant"])
    # two panels a row; the rows share no axis, as an unstable protocol's rates are
    # negative and would flatten the others
    ncol = min(2, len(variants))
    nrow = -(-len(variants) // ncol)
    fig, axes = plt.subplots(nrow, ncol, squeeze=False, sharey=len(variants) <= 2,
                             figsize=(s["width"], 0.8 * s["height"] * nrow),
                             layout="constrained")
    for ax in axes.ravel()[len(variants):]:
        ax.set_visible(False)
    laws = ["uniform", "periodic", "worst"]
    ticks = ["uniform", r"periodic $\bar\tau$", "worst seq."]
    for ax, variant in zip(axes.ravel(), variants, strict=False):
        d = decay[decay["variant"] == variant]
        for i, law in enumerate(laws):
            r = d[d["law"] == law]["rate"].to_numpy(float)
            ax.scatter(np.full(r.size, i) + np.linspace(-0.15, 0.15, max(r.size, 1))[:r.size],
                       r, s=16, marker="o", color="0.2", zorder=5,
                       label="empirical rate (one run)")
        g = d.iloc[0]
        c = certs[(certs["graph"] == g["graph"]) & (certs["kp"] == g["kp"])
                  & (certs["kd"] == g["kd"]) & (certs["tau_bar"] == g["tau_bar"])
                  & (certs["variant"] == variant)]
        if len(c):
            ax.axhline(c["upper_bound"].iloc[0], color="k", lw=1.4, label="best upper bound")
            for r in c.itertuples():
                if r.alpha == r.alpha:
                    st = _METHOD_STYLE.get(r.method, {})
                    ax.axhline(r.alpha, color=st.get("color"), ls=st.get("ls", "-"), lw=1.1,
                               label=f"{r.method} certificate")
        ax.set_xticks(range(len(laws)), ticks, fontsize="small")
        ax.set_title(f"{variant_label(variant)} protocol", fontsize="medium")
        ax.set_xlim(-0.5, len(laws) - 0.5)
        ax.set_xlabel("sampling law")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"decay rate (1/s)")
    fig.suptitle("Decay of the disagreement: simulation against certificates")
    _legend(fig, axes[0, 0], 12)
    save(fig, paths, s["dpi"])


def beta_figure(kp, kd, tau_bar, paths, style=None, variants=("full", "position")):
    """|β(h)| of the consensus mode over h ∈ (0, τ̄], for each variant.

    In the self-sampled protocol (``self_sampled``) the consensus velocity is not
    damped: β = 1 for every h.
    """
    from sdconsensus.modes import consensus_mode_map

    s = _style(style)
    fig, ax = plt.subplots(figsize=(s["width"], 0.6 * s["height"]), layout="constrained")
    h = np.linspace(tau_bar / 1000, tau_bar, 1000)
    for variant, st in zip(_variants(variants), ("-", "--", "-.", ":"), strict=False):
        _, beta = consensus_mode_map(kp, kd, variant, h)
        ax.plot(h, np.abs(beta), ls=st, lw=1.4, label=f"{variant_label(variant)} protocol")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("sampling interval $h$ (s)")
    ax.set_ylabel(r"$|\beta(h)|$")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"Consensus mode: velocity factor per interval, $k_p = {kp:g}$, "
                 f"$k_d = {kd:g}$")
    ax.legend(loc="lower left")
    save(fig, paths, s["dpi"])


def protocols_figure(table, paths, style=None):
    """Certified rate of each valid method and the network bound, per protocol variant.

    One group of bars per variant (the paper's protocol, then the self-sampled one);
    a method that certifies nothing is marked with a cross at zero, and a negative
    bound (a mode that no sampling law in the admissible set stabilises at this τ̄) is
    drawn below the axis.

    Parameters
    ----------
    table : DataFrame of :func:`tables.protocol_comparison` (one configuration)
    """
    from sdconsensus.families import METHODS, is_valid

    s = _style(style)
    methods = [m for m in METHODS if is_valid(m) and m in table.columns]
    fig, ax = plt.subplots(figsize=(s["width"], 0.7 * s["height"]), layout="constrained")
    variants = list(table["variant"])
    x = np.arange(len(variants))
    width = 0.8 / (len(methods) + 1)
    for k, m in enumerate(methods):
        vals = np.array([np.nan if pd_isna(v) else float(v) for v in table[m]])
        pos = x + (k - len(methods) / 2) * width
        ax.bar(pos, np.nan_to_num(vals), width, color=_METHOD_STYLE[m]["color"],
               label=f"{m} certificate")
        miss = ~np.isfinite(vals)
        if miss.any():
            ax.plot(pos[miss], np.zeros(miss.sum()), ls="none", marker="x", ms=5,
                    color=_METHOD_STYLE[m]["color"], label=f"{m}: not certified")
    ub = table["upper_bound"].to_numpy(float)
    ax.bar(x + (len(methods) / 2) * width, ub, width, color="0.3", label="best upper bound")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(x, [variant_label(v) for v in variants], fontsize="small")
    ax.set_ylabel(r"network decay rate (1/s)")
    r = table.iloc[0]
    ax.set_title(f"Paper's protocol against the self-sampled one: graph {r['graph']}, "
                 f"$k_p = {r['kp']:g}$, $k_d = {r['kd']:g}$, $\\bar\\tau = {r['tau_bar']:g}$ s",
                 fontsize="medium")
    _legend(fig, ax, 12)
    save(fig, paths, s["dpi"])


def design_figure(record, paths, style=None):
    """The certified-rate landscape over (k_p, k_d), with the optimum and the compared gains.

    ``record`` is a :meth:`sdconsensus.analysis.design.GainDesign.to_dict` record: cells of the
    coarse log-spaced grid coloured by the certified network rate (grey: not certified),
    the refined optimum as a star and the comparison gains (the paper's) as a circle.
    """
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    s = _style(style)
    kp = np.asarray(record["kp_grid"], float)
    kd = np.asarray(record["kd_grid"], float)
    z = np.array([[np.nan if v is None else v for v in row] for row in record["landscape"]],
                 float)

    def edges(x):
        lx = np.log(x)
        mid = 0.5 * (lx[1:] + lx[:-1])
        return np.exp(np.concatenate([[2 * lx[0] - mid[0]], mid, [2 * lx[-1] - mid[-1]]]))

    fig, ax = plt.subplots(figsize=(s["width"], 0.85 * s["height"]), layout="constrained")
    ok = np.isfinite(z)
    vmax = float(np.nanmax(z)) if ok.any() else 1.0
    vmin = min(0.0, float(np.nanmin(z))) if ok.any() else 0.0
    ax.pcolormesh(edges(kd), edges(kp), np.where(ok, np.nan, 0.0), cmap="Greys", vmin=-1,
                  vmax=3)
    mesh = ax.pcolormesh(edges(kd), edges(kp), z, cmap="viridis",
                         norm=Normalize(vmin, vmax))
    ax.set_xscale("log")
    ax.set_yscale("log")
    fig.colorbar(mesh, ax=ax, label=r"certified network rate $\alpha$ (1/s)")
    handles = [Patch(facecolor="0.75", label="not certified")]
    if record.get("kp") is not None:
        ax.plot(record["kd"], record["kp"], marker="*", ms=14, color="white", mec="k",
                ls="none")
        handles.append(Line2D([], [], marker="*", ms=12, color="white", mec="k", ls="none",
                              label=f"designed: $k_p$ = {record['kp']:.3g}, $k_d$ = "
                                    f"{record['kd']:.3g}, $\\alpha$ = {record['alpha']:.4f}"))
    cmp = record.get("compare") or {}
    if cmp.get("kp") is not None:
        ax.plot(cmp["kd"], cmp["kp"], marker="o", ms=9, mfc="none", mec="red", mew=2,
                ls="none")
        alpha = cmp.get("alpha")
        handles.append(Line2D([], [], marker="o", ms=8, mfc="none", mec="red", mew=2,
                              ls="none", label=f"compared: $k_p$ = {cmp['kp']:g}, $k_d$ = "
                              f"{cmp['kd']:g}, $\\alpha$ = "
                              + ("not certified" if alpha is None else f"{alpha:.4f}")))
    ax.set_xlabel(r"derivative gain $k_d$")
    ax.set_ylabel(r"proportional gain $k_p$")
    ax.set_title(f"Gain design: graph {record.get('graph')}, {variant_label(record['variant'])} "
                 f"protocol, $\\bar\\tau$ = {record['tau_bar']:g} s "
                 f"({'+'.join(record['methods'])})", fontsize="medium")
    _fitting_legend(fig, handles, [h.get_label() for h in handles], 1)
    save(fig, paths, s["dpi"])


def async_decay_figure(runs, records, certs, paths, style=None):
    """Asynchronous Monte Carlo rates per law against the certificates and bounds.

    One panel per (graph, variant): each run's fitted rate per law; the asynchronous
    certificate (when one was found), the slowest periodic asynchronous schedule (an
    upper bound on any guaranteed rate), and the synchronous protocol's best valid
    certificate and bound for the same graph and gains.
    """
    s = _style(style)
    keys = [(r["graph"], r["variant"]) for r in records]
    ncol = min(2, len(keys))
    nrow = -(-len(keys) // ncol)
    fig, axes = plt.subplots(nrow, ncol, squeeze=False,
                             figsize=(s["width"], 0.9 * s["height"] * nrow),
                             layout="constrained")
    for ax in axes.ravel()[len(keys):]:
        ax.set_visible(False)
    for ax, rec in zip(axes.ravel(), records, strict=False):
        d = runs[(runs["graph"] == rec["graph"]) & (runs["variant"] == rec["variant"])]
        laws = list(dict.fromkeys(d["law"]))
        for i, law in enumerate(laws):
            r = d[d["law"] == law]["rate"].to_numpy(float)
            ax.scatter(np.full(r.size, i) + np.linspace(-0.15, 0.15, max(r.size, 1))[:r.size],
                       r, s=16, color="0.2", zorder=5, label="empirical rate (one run)")
        ax.axhline(rec["slowest_schedule_rate"], color="k", lw=1.4,
                   label="slowest asynchronous schedule found")
        if rec.get("certified") is not None:
            ax.axhline(rec["certified"], color="tab:green", lw=1.4,
                       label="asynchronous certificate")
        c = certs[(certs["graph"] == rec["graph"]) & (certs["kp"] == rec["kp"])
                  & (certs["kd"] == rec["kd"]) & (certs["tau_bar"] == rec["tau_bar"])
                  & (certs["variant"] == rec["variant"])]
        if len(c):
            ax.axhline(c["upper_bound"].iloc[0], color="0.5", ls="--", lw=1.1,
                       label="synchronous exact bound")
            best = c["best_alpha"].iloc[0]
            if best == best:
                ax.axhline(best, color="tab:blue", ls=":", lw=1.4,
                           label="synchronous best valid certificate")
        ax.set_xticks(range(len(laws)), laws, fontsize="small", rotation=30)
        ax.set_xlim(-0.5, len(laws) - 0.5)
        ax.set_ylim(bottom=_bottom(d["rate"], [0.0]))
        ax.set_title(f"{rec['graph']}, {variant_label(rec['variant'])} protocol",
                     fontsize="medium")
        ax.set_xlabel("per-agent broadcast law")
    for ax in axes[:, 0]:
        ax.set_ylabel("decay rate (1/s)")
    fig.suptitle("Asynchronous exchange: simulation against certificates and bounds")
    _legend(fig, axes[0, 0], 12)
    save(fig, paths, s["dpi"])
