"""Figures of the replication: the paper's two-panel layouts and a graph drawing.

Every figure is written as PDF and PNG with fixed metadata (no creation dates or
version strings), so that reruns produce identical bytes.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .io import atomic_path  # noqa: E402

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


def save(fig, paths, dpi=150):
    """Save ``fig`` to every path (suffix picks the format), atomically, then close it."""
    for p in paths:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=dpi, metadata=_METADATA.get(tmp.suffix, {}))
    plt.close(fig)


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
        fig.legend(list(seen.values()), list(seen), ncol=min(len(seen), 3), fontsize="small",
                   loc="outside lower center", frameon=False)


def states_figure(sim, title, paths, style=None):
    """Two panels, positions (top) and velocities (bottom) against time.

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
    ax1.set_ylabel("position $x_i$ (m)")
    ax2.set_ylabel("velocity $v_i$ (m/s)")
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
    for i, c in enumerate(_agent_colors(n)):
        ax1.step(t, sim["x_held"][:, i], where="post", color=c, lw=1.0, label=f"agent {i + 1}")
        ax2.step(t, sim["v_held"][:, i], where="post", color=c, lw=1.0, label=f"agent {i + 1}")
    title = f"{title}, {len(t) - 1} sampling instants)"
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
    variants = [v for v in ("full", "position") if v in set(certs["variant"])]
    fig, axes = plt.subplots(len(variants), 1, sharex=True, squeeze=False,
                             figsize=(s["width"], s["height"]), layout="constrained")
    for ax, variant in zip(axes[:, 0], variants, strict=True):
        b = bounds[bounds["variant"] == variant].sort_values(x)
        ax.plot(b[x], b["upper_bound"], color="k", lw=1.4, label="best upper bound")
        for method, grp in certs[certs["variant"] == variant].groupby("method", sort=True):
            g = grp.sort_values(x)
            ax.plot(g[x], g["alpha"], ms=3.5, lw=1.1, label=f"{method}",
                    **_METHOD_STYLE.get(method, {}))
            _mark_uncertified(ax, g[x], g["alpha"], method)
        ax.set_ylabel(r"decay rate $\alpha$ (1/s)")
        ax.set_title(f"{variant} protocol", fontsize="medium")
        top = np.nanmax(np.r_[b["upper_bound"].to_numpy(float), certs["alpha"].to_numpy(float)])
        ax.set_ylim(bottom=0, top=1.08 * top if np.isfinite(top) and top > 0 else None)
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
    from .families import is_valid

    s = _style(style)
    certs_all = pd_concat([c for c, _ in curves.values()])
    variants = [v for v in ("full", "position") if v in set(certs_all["variant"])]
    fig, axes = plt.subplots(len(variants), 2, squeeze=False,
                             figsize=(s["width"], s["height"]), layout="constrained")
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
            ax.set_ylim(bottom=0)
            ax.set_title(f"{variant} protocol", fontsize="medium")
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


def _mark_uncertified(ax, x, alpha, method):
    """Crosses on the axis where ``method`` certified nothing: a gap is never silent."""
    miss = np.asarray(pd_isna_array(alpha))
    if miss.any():
        color = _METHOD_STYLE.get(method, {}).get("color")
        ax.plot(np.asarray(x, float)[miss], np.zeros(miss.sum()), ls="none", marker="x",
                ms=4, color=color, clip_on=False, zorder=4,
                label=f"{method}: not certified")


def pd_isna_array(values):
    return np.array([pd_isna(v) for v in values], bool)


def _pick(values, preferred):
    vals = sorted(set(values))
    return preferred if preferred in vals else vals[0]


def sweep_figure(df, kind, title, paths, style=None):
    """Figure of one sweep table.

    ``tau``: α against τ̄ per method with the exact bound, one panel per variant;
    ``gains``: heat map of α over (k_p, k_d), a column per variant and a row per
    method, the paper's point (1, 2) marked; ``size``: α against the number of agents,
    a line per family and method, one panel per variant.  Other swept values are
    held at the paper's where present, else at their first value.
    """
    s = _style(style)
    variants = [v for v in ("full", "position") if v in set(df["variant"])]
    methods = sorted(set(df["method"]))
    if kind == "gains":
        sub = df[(df["graph"] == df["graph"].iloc[0])
                 & (df["tau_bar"] == _pick(df["tau_bar"], 1.0))]
        kps, kds = sorted(set(sub["kp"])), sorted(set(sub["kd"]))
        fig, axes = plt.subplots(len(methods), len(variants), squeeze=False,
                                 figsize=(s["width"], max(2.6, 2.4 * len(methods))),
                                 layout="constrained")
        vmax = np.nanmax(sub["alpha"].to_numpy(float)) if sub["alpha"].notna().any() else 1.0
        for i, method in enumerate(methods):
            for j, variant in enumerate(variants):
                ax = axes[i, j]
                g = sub[(sub["method"] == method) & (sub["variant"] == variant)]
                Z = np.full((len(kds), len(kps)), np.nan)
                for r in g.itertuples(index=False):
                    Z[kds.index(r.kd), kps.index(r.kp)] = np.nan if pd_isna(r.alpha) else r.alpha
                im = ax.pcolormesh(_edges(kps), _edges(kds), Z, cmap="viridis", vmin=0,
                                   vmax=vmax, shading="flat")
                ax.grid(False)
                if kps[0] <= 1.0 <= kps[-1] and kds[0] <= 2.0 <= kds[-1]:
                    ax.plot([1.0], [2.0], marker="*", ms=12, color="w", mec="k",
                            label="paper's gains")
                ax.set_title(f"{variant}, {method}", fontsize="medium")
                ax.set_xlabel("$k_p$")
                ax.set_ylabel("$k_d$")
        fig.colorbar(im, ax=axes, label=r"certified $\alpha$ (1/s); blank: not certified",
                     shrink=0.8)
        fig.suptitle(title)
        handles, labels = axes[0, 0].get_legend_handles_labels()
        if handles:
            fig.legend(handles, labels, loc="outside lower center", frameon=False,
                       fontsize="small")
        save(fig, paths, s["dpi"])
        return
    fig, axes = plt.subplots(len(variants), 1, sharex=True, squeeze=False,
                             figsize=(s["width"], s["height"]), layout="constrained")
    kp, kd = _pick(df["kp"], 1.0), _pick(df["kd"], 2.0)
    sub = df[(df["kp"] == kp) & (df["kd"] == kd)]
    for ax, variant in zip(axes[:, 0], variants, strict=True):
        g = sub[sub["variant"] == variant]
        if kind == "tau":
            g = g[g["graph"] == g["graph"].iloc[0]] if len(g) else g
            b = g.drop_duplicates("tau_bar").sort_values("tau_bar")
            ax.plot(b["tau_bar"], b["upper_bound"], color="k", lw=1.4,
                    label="upper bound (constant sampling)")
            for method, gm in g.groupby("method", sort=True):
                gm = gm.sort_values("tau_bar")
                ax.plot(gm["tau_bar"], gm["alpha"], ms=3.5, lw=1.1, label=method,
                        **_METHOD_STYLE.get(method, {}))
                _mark_uncertified(ax, gm["tau_bar"], gm["alpha"], method)
            ax.set_xlabel(r"maximal sampling interval $\bar\tau$ (s)")
        else:
            g = g[g["tau_bar"] == _pick(g["tau_bar"], 1.0)] if len(g) else g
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
        ax.set_title(f"{variant} protocol", fontsize="medium")
        ax.set_ylim(bottom=0)
    fig.suptitle(title)
    _legend(fig, axes[0, 0], 6)
    save(fig, paths, s["dpi"])


def pd_isna(x):
    return x is None or (isinstance(x, float) and np.isnan(x))


def _edges(v):
    """Cell edges around grid values (midpoints inside, half a step beyond the ends)."""
    v = np.asarray(v, float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def decay_figure(decay, certs, paths, style=None):
    """Empirical decay rates per sampling law against every method's certificate and the bound."""
    s = _style(style)
    variants = [v for v in ("full", "position") if v in set(decay["variant"])]
    fig, axes = plt.subplots(1, len(variants), squeeze=False, sharey=True,
                             figsize=(s["width"], 0.7 * s["height"]), layout="constrained")
    laws = ["uniform", "periodic", "worst"]
    for ax, variant in zip(axes[0], variants, strict=True):
        d = decay[decay["variant"] == variant]
        for i, law in enumerate(laws):
            r = d[d["law"] == law]["rate"].to_numpy(float)
            ax.scatter(np.full(r.size, i) + np.linspace(-0.15, 0.15, max(r.size, 1))[:r.size],
                       r, s=14, color="0.3", zorder=3, label="empirical rate" if i == 0 else None)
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
        ax.set_xticks(range(len(laws)), ["uniform", r"periodic $\bar\tau$", "worst sequence"])
        ax.set_title(f"{variant} protocol", fontsize="medium")
        ax.set_xlim(-0.5, len(laws) - 0.5)
    axes[0, 0].set_ylabel(r"decay rate (1/s)")
    fig.suptitle("Decay of the disagreement: simulation against certificates")
    _legend(fig, axes[0, 0], 6)
    save(fig, paths, s["dpi"])


def beta_figure(kp, kd, tau_bar, paths, style=None):
    """|β(h)| of the consensus mode over h ∈ (0, τ̄], both variants."""
    from .modes import consensus_mode_map

    s = _style(style)
    fig, ax = plt.subplots(figsize=(s["width"], 0.6 * s["height"]), layout="constrained")
    h = np.linspace(tau_bar / 1000, tau_bar, 1000)
    for variant, st in (("full", "-"), ("position", "--")):
        _, beta = consensus_mode_map(kp, kd, variant, h)
        ax.plot(h, np.abs(beta), ls=st, lw=1.4, label=f"{variant} protocol")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("sampling interval $h$ (s)")
    ax.set_ylabel(r"$|\beta(h)|$")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"Consensus mode: velocity factor per interval, k_p = {kp:g}, k_d = {kd:g}")
    ax.legend(loc="lower left")
    save(fig, paths, s["dpi"])
