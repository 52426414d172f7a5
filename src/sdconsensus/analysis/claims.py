"""The claims audit: each checkable claim of the paper, our value and a computed verdict.

:func:`audit_claims` reads the certificate, mode and decay tables of the paper's example
(:func:`paper_example` selects its rows), checks the claimed decay rates against the
exact bounds and the best sound certificates, the "almost half" ratio (read as
:data:`HALF_READING`), Lemma 1 and the closed forms of β
(:mod:`sdconsensus.analysis.consensus`), and the consensus rate against the Monte Carlo
runs (:mod:`sdconsensus.analysis.decay`).
"""

from __future__ import annotations

from sdconsensus.analysis.consensus import (
    case1_interval_check,
    case2_check,
    case_b_check,
    lemma1_check,
)

#: the ratios the claims audit reads as "almost half"
HALF_READING = (0.4, 0.6)


def paper_example(frame, facts=None):
    """Rows of a result table that belong to the paper's example (graph and gains)."""
    from sdconsensus.paper_facts import paper_facts

    ex = (facts or paper_facts())["example"]
    return frame[(frame["graph"] == "paper") & (frame["kp"] == ex["kp"])
                 & (frame["kd"] == ex["kd"]) & (frame["tau_bar"] == ex["tau_bar"])]


# -- the claims audit ---------------------------------------------------------------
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
        The paper's facts (:func:`sdconsensus.paper_facts.paper_facts`).

    Returns
    -------
    list of dict with ``id, claim, computed, how, verdict, values`` (``values``: the
    numbers behind ``computed``, by name, for the article's text)
    """
    from sdconsensus.paper_facts import paper_facts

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
