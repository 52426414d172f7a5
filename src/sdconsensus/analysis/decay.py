"""Monte Carlo decay rates: the disagreement's empirical rate under three sampling laws.

Seeded simulations of the network under i.i.d. uniform intervals, periodic sampling at
τ̄ and the slowest admissible sequence the bounds found (:data:`LAWS`), each fitted by
:func:`fit_decay` (a least-squares rate, 1/s, on the log of the disagreement norm after
a transient); :func:`decay_table` gathers the runs, and :func:`periodic_fit_modes` takes
the periodic runs apart mode by mode to show why a fitted rate can exceed the exact one.
"""

from __future__ import annotations

import numpy as np

from sdconsensus.analysis.bounds import (
    format_sequence,
    mode_upper_bound,
    parse_sequence,
    sequence_rate,
)
from sdconsensus.graphs import spectrum
from sdconsensus.modes import distinct_modes, interval_map, mode_parameter, system_matrices
from sdconsensus.settings import EvidenceSettings, SearchSettings
from sdconsensus.simulate import disagreement, initial_conditions, sampling_intervals, simulate

LAWS = ("uniform", "periodic", "worst")
#: fraction of a run's time span dropped before its decay rate is fitted (the transient)
FIT_SKIP = 0.2


# -- decay-rate fits -------------------------------------------------------------
def fit_decay(t, norms, skip=FIT_SKIP, floor=1e-11):
    """Exponential rate of ``norms(t)`` by least squares on ``log norms``.

    The window drops the first ``skip`` fraction of the time span (transient) and
    every point after the norm first falls below ``floor`` times its initial value
    (round-off).

    Returns
    -------
    dict with ``rate`` (1/s), ``stderr`` (standard error of the slope), ``residual``
    (RMS of the log residuals), ``t_start``, ``t_end`` (s), ``points``
    """
    t = np.asarray(t, float)
    y = np.asarray(norms, float)
    ok = y > floor * y[0]
    end = int(np.argmin(ok)) if not ok.all() else y.size
    t0 = t[0] + skip * (t[end - 1] - t[0])
    sel = np.arange(end)[t[:end] >= t0]
    if sel.size < 3:
        return {"rate": np.nan, "stderr": np.nan, "residual": np.nan, "t_start": np.nan,
                "t_end": np.nan, "points": int(sel.size)}
    X = np.vstack([t[sel], np.ones(sel.size)]).T
    coef, *_ = np.linalg.lstsq(X, np.log(y[sel]), rcond=None)
    res = np.log(y[sel]) - X @ coef
    dof = max(sel.size - 2, 1)
    s2 = float(res @ res) / dof
    cov = s2 * np.linalg.inv(X.T @ X)
    return {"rate": float(-coef[0]), "stderr": float(np.sqrt(cov[0, 0])),
            "residual": float(np.sqrt(np.mean(res ** 2))), "t_start": float(t[sel[0]]),
            "t_end": float(t[sel[-1]]), "points": int(sel.size)}


def worst_network_sequence(eigenvalues, kp, kd, tau_bar, variant,
                           search: SearchSettings | None = None):
    """The admissible sequence with the smallest exact rate found over the graph's modes.

    ``search``: the sequences tried by :func:`bounds.mode_upper_bound` (default
    ``SearchSettings()``, the pipeline's ``bounds:`` defaults).

    Returns
    -------
    (rate, sequence text, lambda)
    """
    A, B = system_matrices(kp, kd, variant)
    lams, _ = distinct_modes(eigenvalues)
    best = None
    for lam in lams:
        b = mode_upper_bound(A, mode_parameter(variant, lam) * B, tau_bar, search)
        if best is None or b["upper_bound"] < best[0]:
            best = (b["upper_bound"], b["worst_sequence"], float(lam))
    return best


def stored_worst_sequence(bounds_table, kp, kd, tau_bar):
    """``(rate, sequence text)`` of the slowest stored sequence for these gains, or None.

    ``bounds_table`` is a per-mode bounds table (``results/bounds/…``); the Monte Carlo
    replays what the bounds found rather than searching again.
    """
    b = bounds_table[(bounds_table["kp"] == kp) & (bounds_table["kd"] == kd)
                     & (bounds_table["tau_bar"] == tau_bar)]
    if b.empty:
        return None
    r = b.loc[b["upper_bound"].idxmin()]
    return float(r["upper_bound"]), str(r["worst_sequence"])


def monte_carlo(adj, pi, eigenvalues, variant, evidence: EvidenceSettings | None = None,
                search: SearchSettings | None = None, worst=None, skip=FIT_SKIP,
                progress=None):
    """Empirical decay rates of the disagreement under three sampling laws.

    With the gains, τ̄, law bounds, runs, horizon and seed of ``evidence`` (default
    ``EvidenceSettings()``): ``uniform``: intervals i.i.d. on ``[low, high]``;
    ``periodic``: every interval ``τ̄``; ``worst``: the admissible sequence with the
    smallest exact rate found by the bounds (``worst = (rate, sequence text)``, or else
    :func:`worst_network_sequence` with ``search``; long intervals and bursts of short
    ones), repeated.  Each run draws its own initial conditions (and, for ``uniform``,
    its intervals) from ``numpy.random.default_rng([seed, run])``; ``progress``
    (optional) gets one line (str) per run.

    Returns
    -------
    list of dict (one per run and law) with the fit of :func:`fit_decay` on
    ``‖x − 1πᵀx‖ + ‖v − 1πᵀv‖`` at the sampling instants.
    """
    e = EvidenceSettings() if evidence is None else evidence
    kp, kd, tau_bar, low, high = e.kp, e.kd, e.tau_bar, e.low, e.high
    runs, seed, horizon = e.runs, e.seed, e.horizon
    if worst is None:
        worst = worst_network_sequence(eigenvalues, kp, kd, tau_bar, variant, search)[:2]
    worst_rate, worst_text = worst
    worst_seq = parse_sequence(worst_text)
    if not worst_seq.sum() > 0:
        # the limit h → 0 is no sequence: it is replayed by constant sampling at τ̄/1000,
        # and the rows report that sequence and its own exact rate
        worst_seq = np.array([tau_bar / 1000.0])
        worst_text = format_sequence(worst_seq)
        A, B = system_matrices(kp, kd, variant)
        lams, _ = distinct_modes(eigenvalues)
        worst_rate = min(sequence_rate(A, mode_parameter(variant, lam) * B, worst_seq)
                         for lam in lams)
    rows = []
    n = len(pi)
    for run in range(runs):
        rng = np.random.default_rng([int(seed), run])
        x0, v0 = initial_conditions(rng, n)
        for law in LAWS:
            if law == "uniform":
                h = sampling_intervals(rng, tau_bar, horizon, "uniform", low, high)
            elif law == "periodic":
                h = sampling_intervals(rng, tau_bar, horizon, "periodic", high=tau_bar)
            else:
                reps = int(np.ceil(horizon / worst_seq.sum()))
                h = np.tile(worst_seq, reps)
            sim = simulate(adj, kp, kd, variant, x0, v0, h, dense=1)
            d = (np.linalg.norm(disagreement(sim.x, pi), axis=1)
                 + np.linalg.norm(disagreement(sim.v, pi), axis=1))
            # a burst packs thousands of instants into a short time: fit on points spread
            # evenly in time (at most 4000), not in index
            grid = np.linspace(sim.t[0], sim.t[-1], min(sim.t.size, 4000))
            keep = np.unique(np.minimum(np.searchsorted(sim.t, grid), sim.t.size - 1))
            fit = fit_decay(sim.t[keep], d[keep], skip=skip)
            rows.append(dict(law=law, run=run, intervals=int(h.size),
                             sequence=worst_text if law == "worst" else "",
                             exact_rate=worst_rate if law == "worst" else np.nan, **fit))
        if progress:
            progress(f"run {run + 1}/{runs}: fitted rates "
                     + ", ".join(f"{r['law']} {r['rate']:.4f}" for r in rows[-len(LAWS):]))
    return rows


DECAY_COLUMNS = ["graph", "kp", "kd", "tau_bar", "variant", "law", "run", "rate", "stderr",
                 "residual", "t_start", "t_end", "points", "intervals", "sequence",
                 "exact_rate"]


def decay_table(frames):
    """One sorted table of Monte Carlo runs from the per-(graph, variant) tables."""
    import pandas as pd

    df = pd.concat(frames, ignore_index=True)[DECAY_COLUMNS]
    return df.sort_values(["graph", "variant", "law", "run"], kind="mergesort").reset_index(
        drop=True)


# -- why a fitted rate can exceed the exact one ---------------------------------------
def periodic_fit_modes(adj, kp, kd, tau_bar, variant, runs, seed, t_start, t_end,
                       long_end=None):
    """The periodic-τ̄ runs of :func:`monte_carlo` taken apart mode by mode.

    Under constant sampling at ``τ̄`` the disagreement at the k-th instant is a sum over
    the modes λ_2..λ_n of ``T_i (Φ_i^k y_i)``, each decaying at its exact rate
    ``−ln ρ(Φ_i(τ̄))/τ̄``; the network's exact rate is the smallest of them, but a fit on a
    finite window sees their mixture.  This recomputes each run's norm from that sum
    (scaled by the slowest mode, so it does not underflow on long windows), fits it on the
    pipeline's window ``[t_start, t_end]`` (which reproduces the simulated fit) and on
    ``[t_start, long_end]`` (default ``20 t_end``), and reports the slowest mode's share of
    the norm at both ends of the window.

    Returns
    -------
    dict with ``rates`` (exact rate per mode, λ_2 first), ``slowest_rate``,
    ``slowest_lambda``, ``next_rate`` (the second-smallest), and ``runs``: one dict per run
    with ``window_rate``, ``long_rate``, ``share_start``, ``share_end`` (fractions).
    """
    sp = spectrum(adj)
    lam, T = sp.eigenvalues, sp.T
    Tinv = np.linalg.inv(T)
    A, B = system_matrices(kp, kd, variant)
    Phis = [interval_map(A, mode_parameter(variant, float(x)) * B, tau_bar) for x in lam[1:]]
    rates = np.array([-np.log(max(abs(np.linalg.eigvals(P)))) / tau_bar for P in Phis])
    s = int(np.argmin(rates))
    rho = np.exp(-rates[s] * tau_bar)
    long_end = 20.0 * t_end if long_end is None else float(long_end)
    k_all = np.arange(int(np.floor(long_end / tau_bar)) + 1)
    t = k_all * tau_bar
    out = []
    for run in range(int(runs)):
        rng = np.random.default_rng([int(seed), run])
        x0, v0 = initial_conditions(rng, len(lam))
        y0 = np.stack([Tinv @ x0, Tinv @ v0])            # (2, n) mode coordinates
        comps = np.zeros((k_all.size, len(lam) - 1, 2))   # scaled by rho^k
        for i, P in enumerate(Phis):
            Q, yi = P / rho, y0[:, i + 1].copy()
            for k in range(k_all.size):
                comps[k, i] = yi
                yi = Q @ yi
        # back to agents: x = Σ_i T[:, i] z_i; the norm is ‖x − 1πᵀx‖ + ‖v − 1πᵀv‖
        xs = np.einsum("ni,ki->kn", T[:, 1:], comps[:, :, 0])
        vs = np.einsum("ni,ki->kn", T[:, 1:], comps[:, :, 1])
        norm = np.linalg.norm(xs, axis=1) + np.linalg.norm(vs, axis=1)
        xs_s = np.outer(comps[:, s, 0], T[:, s + 1])
        vs_s = np.outer(comps[:, s, 1], T[:, s + 1])
        share = (np.linalg.norm(xs_s, axis=1) + np.linalg.norm(vs_s, axis=1)) / norm
        logn = np.log(norm) + k_all * np.log(rho)

        def slope(t0, t1, logn=logn):
            sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
            return float(-np.polyfit(t[sel], logn[sel], 1)[0])

        i0 = int(np.argmin(np.abs(t - t_start)))
        i1 = int(np.argmin(np.abs(t - t_end)))
        out.append(dict(run=run, window_rate=slope(t_start, t_end),
                        long_rate=slope(t_start, long_end), share_start=float(share[i0]),
                        share_end=float(share[i1])))
    return {"rates": rates.tolist(), "slowest_rate": float(rates[s]),
            "slowest_lambda": float(lam[s + 1]),
            "next_rate": float(np.sort(rates)[1]) if rates.size > 1 else float("nan"),
            "t_start": float(t_start), "t_end": float(t_end), "long_end": long_end,
            "runs": out}
