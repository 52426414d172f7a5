"""Evidence for the report: Monte Carlo decay rates, the consensus value, the claims audit."""

from __future__ import annotations

import numpy as np

from sdconsensus.analysis import bounds as _bounds
from sdconsensus.modes import beta_closed_form, consensus_mode_map, mode_parameter, system_matrices
from sdconsensus.simulate import disagreement, initial_conditions, sampling_intervals, simulate

LAWS = ("uniform", "periodic", "worst")
#: fraction of a run's time span dropped before its decay rate is fitted (the transient)
FIT_SKIP = 0.2
#: the ratios the claims audit reads as "almost half"
HALF_READING = (0.4, 0.6)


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


def worst_network_sequence(eigenvalues, kp, kd, tau_bar, variant, bounds=None):
    """The admissible sequence with the smallest exact rate found over the graph's modes.

    ``bounds`` holds the keyword arguments of :func:`bounds.mode_upper_bound` (the
    pipeline's ``bounds:`` settings and ``h_min``).

    Returns
    -------
    (rate, sequence text, lambda)
    """
    from sdconsensus.modes import distinct_modes

    A, B = system_matrices(kp, kd, variant)
    lams, _ = distinct_modes(eigenvalues)
    kw = dict(sequence_length=3, search_length=8) if bounds is None else dict(bounds)
    best = None
    for lam in lams:
        b = _bounds.mode_upper_bound(A, mode_parameter(variant, lam) * B, tau_bar, **kw)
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


def monte_carlo(adj, pi, eigenvalues, kp, kd, tau_bar, variant, runs, seed, horizon,
                low, high, skip=FIT_SKIP, bounds=None, worst=None):
    """Empirical decay rates of the disagreement under three sampling laws.

    ``uniform``: intervals i.i.d. on ``[low, high]``; ``periodic``: every interval
    ``τ̄``; ``worst``: the admissible sequence with the smallest exact rate found by the
    bounds (``worst = (rate, sequence text)``, or else :func:`worst_network_sequence`
    with the search settings ``bounds``; long intervals and bursts of short ones),
    repeated.  Each run draws its own initial conditions (and, for ``uniform``, its
    intervals) from ``numpy.random.default_rng([seed, run])``.

    Returns
    -------
    list of dict (one per run and law) with the fit of :func:`fit_decay` on
    ``‖x − 1πᵀx‖ + ‖v − 1πᵀv‖`` at the sampling instants.
    """
    if worst is None:
        worst = worst_network_sequence(eigenvalues, kp, kd, tau_bar, variant, bounds)[:2]
    worst_rate, worst_text = worst
    worst_seq = _bounds.parse_sequence(worst_text)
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


# -- consensus value ---------------------------------------------------------------
def consensus_prediction(kp, kd, variant, intervals, z0, zdot0):
    """Consensus position and velocity after ``intervals`` from the λ = 1 recursion.

    With ``Φ_k = [[1, μ_k], [0, β_k]]``, ``z(t_K) = z(0) + Σ_m μ_m Π_{j<m} β_j ż(0)``
    and ``ż(t_K) = Π_j β_j ż(0)``; as ``K → ∞`` the first tends to the final
    consensus value (it depends on the realised sequence).
    """
    mu, beta = consensus_mode_map(kp, kd, variant, np.asarray(intervals, float))
    prods = np.concatenate([[1.0], np.cumprod(beta)[:-1]])
    return float(z0 + np.sum(mu * prods) * zdot0), float(np.prod(beta) * zdot0)


def consensus_table(sims, kp, kd):
    """Predicted (λ = 1 recursion) against simulated consensus value, per variant.

    Parameters
    ----------
    sims : mapping variant -> simulation arrays (``x, v, pi, intervals, t_samples``)

    Returns
    -------
    list of dict
    """
    rows = []
    for variant, sim in sims.items():
        pi = sim["pi"]
        z0, zd0 = float(sim["x"][0] @ pi), float(sim["v"][0] @ pi)
        zk, zdk = consensus_prediction(kp, kd, variant, sim["intervals"], z0, zd0)
        zs, zds = float(sim["x"][-1] @ pi), float(sim["v"][-1] @ pi)
        rows.append(dict(variant=variant, intervals=int(sim["intervals"].size),
                         horizon=float(sim["t_samples"][-1]), predicted_position=zk,
                         simulated_position=zs, predicted_velocity=zdk,
                         simulated_velocity=zds, position_error=abs(zk - zs),
                         velocity_error=abs(zdk - zds), initial_position=z0,
                         initial_velocity=zd0))
    return rows


def paper_example(frame, facts=None):
    """Rows of a result table that belong to the paper's example (graph and gains)."""
    from sdconsensus.output.tables import paper_facts

    ex = (facts or paper_facts())["example"]
    return frame[(frame["graph"] == "paper") & (frame["kp"] == ex["kp"])
                 & (frame["kd"] == ex["kd"]) & (frame["tau_bar"] == ex["tau_bar"])]


# -- the claims audit ---------------------------------------------------------------
def _beta_grid(kp, kd, hmax=50.0, n=20000):
    h = np.linspace(hmax / n, hmax, n)
    _, beta = consensus_mode_map(kp, kd, "full", h)
    return h, beta


def lemma1_check(gains=((1.0, 2.0), (1.0, 3.0), (2.0, 1.0), (0.5, 0.2), (4.0, 4.0))):
    """max |β(h)| over h ∈ (0, 50] for several gains (σ > 0, = 0, < 0)."""
    worst = max(np.abs(_beta_grid(kp, kd)[1]).max() for kp, kd in gains)
    return float(worst), [f"kp={kp:g},kd={kd:g}" for kp, kd in gains]


def case_b_check(kp=1.0, kd=2.0):
    """The paper's Case B value β' = −e^{sT}, s = −k_d/2, against the exact β (k_d² = 4k_p)."""
    h, beta = _beta_grid(kp, kd, hmax=10.0, n=2000)
    printed = -np.exp(-kd / 2 * h)
    ours = beta_closed_form(kp, kd, h)
    return float(np.abs(printed - beta).max()), float(np.abs(ours - beta).max())


def case2_check(kp=2.0, kd=1.0):
    """Appendix A, σ < 0: the printed β = e^{−Tk_d/2} cos(√σ) against the exact β."""
    h, beta = _beta_grid(kp, kd, hmax=10.0, n=2000)
    w = np.sqrt(kp - kd * kd / 4)
    printed = np.exp(-h * kd / 2) * np.cos(w)  # as printed: no T inside the cosine
    return float(np.abs(printed - beta).max())


def case1_interval_check(kp=1.0, kd=3.0):
    """Appendix A, σ > 0: the claim β ∈ ((1+√k_p)/e^{√k_p}, 1) for every T > 0."""
    h, beta = _beta_grid(kp, kd)
    lower = (1 + np.sqrt(kp)) / np.exp(np.sqrt(kp))
    return float(beta.min()), float(lower), float(h[np.argmin(beta)])


def _verdict(holds, fails, reading=None):
    if holds:
        return "holds"
    if fails:
        return "fails"
    return "holds only under a stated reading"


def audit_claims(certs, modes, decay=None, facts=None, tol=1e-6):
    """One row per checkable claim of the paper, with our value and a computed verdict.

    Parameters
    ----------
    certs, modes : DataFrame
        ``results/tables/certificates.csv`` and ``modes.csv``.
    decay : DataFrame, optional
        ``results/tables/decay.csv`` (for the consensus claim).
    facts : dict
        The paper's facts (:func:`tables.paper_facts`).

    Returns
    -------
    list of dict with ``id, claim, computed, how, verdict, values`` (``values``: the
    numbers behind ``computed``, by name, for the article's text)
    """
    from sdconsensus.output.tables import paper_facts

    facts = facts or paper_facts()
    rows = []
    certs = paper_example(certs, facts)
    modes = paper_example(modes, facts)
    claimed = {c["variant"]: float(c["alpha"]) for c in facts["claims"] if "alpha" in c}
    best = {}
    for variant, alpha in claimed.items():
        c = certs[certs["variant"] == variant]
        m = modes[modes["variant"] == variant]
        if c.empty:
            continue
        bound = float(c["upper_bound"].iloc[0])
        best[variant] = (float(c["best_alpha"].iloc[0]), bound)
        lam2 = m.sort_values("lambda", ascending=False)
        lam2 = lam2[lam2["lambda"] == lam2["lambda"].max()]
        parts = [f"{r.method} network {r.alpha:.4f}" for r in c.itertuples() if r.alpha == r.alpha]
        parts += [f"{r.method} mode lambda_2 {r.alpha:.4f} (bound {r.upper_bound:.4f})"
                  for r in lam2.itertuples() if r.alpha == r.alpha]
        reproduced = [r.method for r in lam2.itertuples() if abs(r.alpha - alpha) < 0.005]
        fails = alpha > bound + tol
        rows.append(dict(
            id=f"alpha_{variant}",
            claim=f"decay rate {alpha:g} certified by the LMIs ({variant} protocol)",
            computed=(f"exact network bound {bound:.4f}; best sound certificate "
                      f"{best[variant][0]:.4f}; " + "; ".join(parts)
                      + (f"; {alpha:g} is reproduced (to 0.005) by: " + ", ".join(reproduced)
                         + " for mode lambda_2 only" if reproduced else "")),
            how="bisection on the LMIs (printed, derived, lifted); exact bound = smallest "
                "decay rate of constant and periodic sampling in (0, tau_bar]",
            verdict=_verdict(alpha <= best[variant][0] + tol, fails),
            values=dict(claimed=alpha, bound=bound, best=best[variant][0],
                        best_over_claim=best[variant][0] / alpha,
                        reproduced_by=", ".join(reproduced))))
    if {"full", "position"} <= set(best):
        ratio_claim = claimed["position"] / claimed["full"]
        ratio_cert = best["position"][0] / best["full"][0]
        ratio_bound = best["position"][1] / best["full"][1]

        def near_half(r):
            return HALF_READING[0] <= r <= HALF_READING[1]
        rows.append(dict(
            id="almost_half",
            claim=f"position-only rate is almost half the full one ({claimed['position']:g} "
                  f"vs {claimed['full']:g}, ratio {ratio_claim:.3f})",
            computed=f"ratio of best sound certificates {ratio_cert:.3f}; ratio of exact "
                     f"bounds {ratio_bound:.3f}",
            how=f"'almost half' read as a ratio in [{HALF_READING[0]:g}, {HALF_READING[1]:g}]",
            verdict=_verdict(near_half(ratio_cert) and near_half(ratio_bound),
                             not near_half(ratio_cert) and not near_half(ratio_bound))
            + ("" if near_half(ratio_cert) == near_half(ratio_bound) else
               f": the exact bounds' ratio {'is' if near_half(ratio_bound) else 'is not'} near "
               f"half, the certificates' {'is' if near_half(ratio_cert) else 'is not'}"),
            values=dict(claimed=ratio_claim, certificates=ratio_cert, bounds=ratio_bound,
                        low=HALF_READING[0], high=HALF_READING[1])))
    worst, gains = lemma1_check()
    rows.append(dict(id="lemma1_beta", claim="|beta(T)| < 1 for every T > 0 (Lemma 1)",
                     computed=f"max |beta(T)| = {worst:.6f} over T in (0, 50] s for "
                              + ", ".join(gains),
                     how="beta from the exact interval map of the lambda = 1 mode",
                     verdict=_verdict(worst < 1, worst >= 1),
                     values=dict(max_beta=worst, gains=len(gains), h_max=50.0)))
    err, ours = case_b_check()
    rows.append(dict(id="caseB_beta",
                     claim="Case B (k_d^2 = 4k_p): beta'(T) = -e^{sT}, s = -k_d/2",
                     computed=f"max |printed - exact| = {err:.4f} over T in (0, 10] s at k_p=1, "
                              f"k_d=2; the exact value is e^(-k_d T/2)(1 + k_d T/2) (matches the "
                              f"interval map to {ours:.1e})",
                     how="closed form against the exact interval map",
                     verdict=_verdict(err < 1e-6, err >= 1e-6),
                     values=dict(error=err, closed_form_error=ours, h_max=10.0)))
    err2 = case2_check()
    rows.append(dict(id="appendix_case2_beta",
                     claim="Appendix A, sigma < 0: beta = e^{-T k_d/2} cos(sqrt(sigma))",
                     computed=f"max |printed - exact| = {err2:.4f} over T in (0, 10] s at k_p=2, "
                              "k_d=1 (the exact value has cos(wT) + (k_d/2w) sin(wT), "
                              "w = sqrt(k_p - k_d^2/4))",
                     how="closed form against the exact interval map",
                     verdict=_verdict(err2 < 1e-6, err2 >= 1e-6),
                     values=dict(error=err2, h_max=10.0)))
    bmin, lower, at = case1_interval_check()
    rows.append(dict(id="appendix_case1_interval",
                     claim="Appendix A, sigma > 0: beta in ((1+sqrt(k_p))/e^sqrt(k_p), 1) for "
                           "every T > 0",
                     computed=f"at k_p=1, k_d=3: min beta = {bmin:.3g} (T = {at:.3g} s) against "
                              f"the claimed lower end {lower:.4f}",
                     how="exact interval map on T in (0, 50] s",
                     verdict=_verdict(bmin > lower, bmin <= lower),
                     values=dict(min_beta=bmin, claimed_lower=lower, at=at, h_max=50.0)))
    if decay is not None and len(decay) and best:
        rows.append(_consensus_claim(decay, best))
    return rows


def _consensus_claim(decay, best):
    parts, ok_all, bad_any, values = [], True, False, {}
    for variant, (alpha, _) in sorted(best.items()):
        d = decay[decay["variant"] == variant]
        if d.empty:
            continue
        low = float((d["rate"] + 3 * d["stderr"]).min())
        ok = alpha <= low
        ok_all &= ok
        bad_any |= not ok
        values[f"{variant}_empirical"] = float(d["rate"].min())
        values[f"{variant}_certified"] = alpha
        parts.append(f"{variant}: slowest empirical rate {d['rate'].min():.4f} "
                     f"(fit error {d.loc[d['rate'].idxmin(), 'stderr']:.1e}), best sound "
                     f"certificate {alpha:.4f}")
    return dict(id="consensus_rate",
                claim="consensus is reached with rate at least the certified alpha (Theorem)",
                computed="; ".join(parts),
                how="Monte Carlo runs (uniform, periodic tau_bar, worst sequence), rate fitted "
                    "to the disagreement norm",
                verdict=_verdict(ok_all, bad_any), values=values)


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
    from sdconsensus.graphs import spectrum
    from sdconsensus.modes import interval_map, mode_parameter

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
