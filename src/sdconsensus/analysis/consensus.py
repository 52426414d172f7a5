"""The consensus value: where the network ends up, from the λ = 1 mode's recursion.

:func:`consensus_prediction` runs the consensus mode's interval maps over a realised
sequence of intervals, :func:`consensus_table` compares it with simulations, and the
checks of Lemma 1 and the paper's closed forms of β (the λ = 1 mode's velocity factor)
compare them with the exact interval map (used by :mod:`sdconsensus.analysis.claims`).
"""

from __future__ import annotations

import numpy as np

from sdconsensus.modes import beta_closed_form, consensus_mode_map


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


# -- β against the paper's closed forms -----------------------------------------------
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
