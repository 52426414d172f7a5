"""Figures of the evidence and of what goes beyond the original: the simulated decay
against the certificates, β of the consensus mode, the protocols side by side, the gain
design's landscape and the asynchronous exchange.

Style, saving and the layout checks are :mod:`sdconsensus.output.figure_style`.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from sdconsensus.modes import PAPER_VARIANTS, variant_label  # noqa: E402
from sdconsensus.output.figure_style import (  # noqa: E402
    METHOD_STYLE,
    apply_style,
    fitting_legend,
    grid_height,
    lower_ylim,
    panel_grid,
    present_variants,
    save,
    shared_legend,
)


def decay_figure(decay, certs, paths, style=None):
    """Empirical decay rates per sampling law against every method's certificate and the bound."""
    s = apply_style(style)
    variants = present_variants(decay["variant"])
    # two panels a row; the rows share no axis, as an unstable protocol's rates are
    # negative and would flatten the others
    nrow, ncol = panel_grid(len(variants))
    fig, axes = plt.subplots(nrow, ncol, squeeze=False, sharey=len(variants) <= 2,
                             figsize=(s["width"], grid_height(s, nrow, 0.42, 1.1)),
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
                    st = METHOD_STYLE.get(r.method, {})
                    ax.axhline(r.alpha, color=st.get("color"), ls=st.get("ls", "-"), lw=1.1,
                               label=f"{r.method} certificate")
        ax.set_xticks(range(len(laws)), ticks, fontsize="small")
        ax.set_title(f"{variant_label(variant)} protocol", fontsize="medium")
        ax.set_xlim(-0.5, len(laws) - 0.5)
        ax.set_xlabel("sampling law")
    for ax in axes[:, 0]:
        ax.set_ylabel("decay rate (1/s)")
    fig.suptitle("Decay of the disagreement: simulation against certificates")
    shared_legend(fig, 12)
    save(fig, paths, s["dpi"])


def beta_figure(kp, kd, tau_bar, paths, style=None, variants=PAPER_VARIANTS):
    """|β(h)| of the consensus mode over h ∈ (0, τ̄], for each variant.

    In the self-sampled protocol (``self_sampled``) the consensus velocity is not
    damped: β = 1 for every h.  Such a curve lies on the reference |β| = 1, so the
    reference is a thin grey dotted line drawn under the curves, and a curve on it is
    drawn with markers and says so in its legend entry: neither hides the other.
    """
    from sdconsensus.modes import consensus_mode_map

    s = apply_style(style)
    fig, ax = plt.subplots(figsize=(s["width"], 0.6 * s["height"]), layout="constrained")
    h = np.linspace(tau_bar / 1000, tau_bar, 1000)
    ax.axhline(1.0, color="0.45", lw=0.9, ls=":", zorder=1,
               label="reference |β| = 1 (no contraction)")
    for variant, st in zip(present_variants(variants), ("-", "--", "-.", ":"), strict=False):
        _, beta = consensus_mode_map(kp, kd, variant, h)
        b = np.abs(beta)
        label = f"{variant_label(variant)} protocol"
        kw = dict(ls=st, lw=1.4, zorder=3)
        if np.allclose(b, 1.0):
            label += ": |β| = 1 for every h"
            kw.update(ls="-", lw=1.8, marker="o", ms=3.5, markevery=50)
        ax.plot(h, b, label=label, **kw)
    ax.set_xlabel("sampling interval $h$ (s)")
    # horizontal: a rotated β is drawn as a lone glyph (figure_style.RATE_LABEL)
    ax.set_ylabel(r"$|\beta(h)|$", rotation=0, ha="right", va="center")
    ax.set_ylim(0, 1.1)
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
    table : DataFrame of :func:`sdconsensus.output.tables.protocol_comparison` (one
        configuration)
    """
    from sdconsensus.families import METHODS, is_valid

    s = apply_style(style)
    methods = [m for m in METHODS if is_valid(m) and m in table.columns]
    fig, ax = plt.subplots(figsize=(s["width"], 0.7 * s["height"]), layout="constrained")
    variants = list(table["variant"])
    x = np.arange(len(variants))
    width = 0.8 / (len(methods) + 1)
    for k, m in enumerate(methods):
        vals = np.array([np.nan if pd.isna(v) else float(v) for v in table[m]])
        pos = x + (k - len(methods) / 2) * width
        ax.bar(pos, np.nan_to_num(vals), width, color=METHOD_STYLE[m]["color"],
               label=f"{m} certificate")
        miss = ~np.isfinite(vals)
        if miss.any():
            ax.plot(pos[miss], np.zeros(miss.sum()), ls="none", marker="x", ms=5,
                    color=METHOD_STYLE[m]["color"], label=f"{m}: not certified")
    ub = table["upper_bound"].to_numpy(float)
    ax.bar(x + (len(methods) / 2) * width, ub, width, color="0.3", label="best upper bound")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(x, [variant_label(v) for v in variants], fontsize="small")
    ax.set_ylabel("network decay rate (1/s)")
    r = table.iloc[0]
    ax.set_title(f"Paper's protocol against the self-sampled one: graph {r['graph']}, "
                 f"$k_p = {r['kp']:g}$, $k_d = {r['kd']:g}$, $\\bar\\tau = {r['tau_bar']:g}$ s",
                 fontsize="medium")
    shared_legend(fig, 12)
    save(fig, paths, s["dpi"])


def design_figure(record, paths, style=None):
    """The certified-rate landscape over (k_p, k_d), with the optimum and the compared gains.

    ``record`` is a :meth:`sdconsensus.analysis.design.GainDesign.to_dict` record: cells of the
    coarse log-spaced grid coloured by the certified network rate (grey: not certified),
    the proposed gains as a star and the comparison gains (the paper's) as a circle, each
    with its tight rate (the best valid certificate) where the record has it.
    """
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    s = apply_style(style)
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
    fig.colorbar(mesh, ax=ax, label="certified network rate (1/s)")
    handles = [Patch(facecolor="0.75", label="not certified")]
    if record.get("kp") is not None:
        ax.plot(record["kd"], record["kp"], marker="*", ms=14, color="white", mec="k",
                ls="none")
        handles.append(Line2D([], [], marker="*", ms=12, color="white", mec="k", ls="none",
                              label=f"designed ({record.get('proposed_by', 'certificate search')})"
                                    f": $k_p$ = {record['kp']:.3g}, $k_d$ = {record['kd']:.3g}, "
                                    + _rate_label(record["alpha"], record.get("tight"))))
    cmp = record.get("compare") or {}
    if cmp.get("kp") is not None:
        ax.plot(cmp["kd"], cmp["kp"], marker="o", ms=9, mfc="none", mec="red", mew=2,
                ls="none")
        handles.append(Line2D([], [], marker="o", ms=8, mfc="none", mec="red", mew=2,
                              ls="none", label=f"compared: $k_p$ = {cmp['kp']:g}, $k_d$ = "
                              f"{cmp['kd']:g}, "
                              + _rate_label(cmp.get("alpha"), record.get("compare_tight"))))
    ax.set_xlabel(r"derivative gain $k_d$")
    # horizontal, as a rotated k_p would be drawn glyph by glyph (figure_style.RATE_LABEL)
    ax.set_ylabel("$k_p$", rotation=0, ha="right", va="center")
    ax.set_title(f"Gain design: graph {record.get('graph')}, {variant_label(record['variant'])} "
                 f"protocol, $\\bar\\tau$ = {record['tau_bar']:g} s "
                 f"({'+'.join(record['methods'])})", fontsize="medium")
    fitting_legend(fig, handles, [h.get_label() for h in handles], 1)
    save(fig, paths, s["dpi"])


def _rate_label(alpha, tight):
    """A gain point's rate for a legend: the tight one (the best valid certificate, with
    its method) where the record has it, else the cheap certificate."""
    lower = (tight or {}).get("lower")
    if lower is not None:
        return f"$\\alpha$ = {lower:.4f} ({tight['lower_method']})"
    return "$\\alpha$ = " + ("not certified" if alpha is None else f"{alpha:.4f}")


def async_decay_figure(runs, records, certs, paths, style=None):
    """Asynchronous Monte Carlo rates per law against the certificates and bounds.

    One panel per (graph, variant): each run's fitted rate per law; the asynchronous
    certificate (when one was found), the slowest periodic asynchronous schedule (an
    upper bound on any guaranteed rate), and the synchronous protocol's best valid
    certificate and bound for the same graph and gains.
    """
    s = apply_style(style)
    keys = [(r["graph"], r["variant"]) for r in records]
    nrow, ncol = panel_grid(len(keys))
    fig, axes = plt.subplots(nrow, ncol, squeeze=False,
                             figsize=(s["width"], grid_height(s, nrow, 0.5, 1.4)),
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
        ax.set_ylim(bottom=lower_ylim(d["rate"], [0.0]))
        ax.set_title(f"{rec['graph']}, {variant_label(rec['variant'])} protocol",
                     fontsize="medium")
        ax.set_xlabel("per-agent broadcast law")
    for ax in axes[:, 0]:
        ax.set_ylabel("decay rate (1/s)")
    fig.suptitle("Asynchronous exchange: simulation against certificates and bounds")
    shared_legend(fig, 12)
    save(fig, paths, s["dpi"])
