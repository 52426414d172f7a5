"""Per-agent sampling laws and the exact rates of periodic asynchronous schedules.

* :func:`async_intervals` — seeded per-agent sampling sequences, random and adversarial
  (the laws of :data:`ASYNC_LAWS`).
* :func:`periodic_schedule_rate` and :func:`async_upper_bound` — the exact decay rate of a
  periodic asynchronous schedule (monodromy of the sampled network), and the slowest one
  a small search finds: no sound certificate may exceed them.

Coordinates: ``y = (x_1, v_1, …, x_n, v_n)`` (agent-major), ``y_j = (x_j, v_j)``.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import null_space

from sdconsensus.asynchronous.simulator import broadcast_events, broadcast_vector
from sdconsensus.graphs import weighted_adjacency
from sdconsensus.settings import AsyncSettings
from sdconsensus.simulate import input_maps, law_bounds

ASYNC_LAWS = ("uniform", "periodic", "staggered", "phases", "mixed", "fast")


def _cover(h, horizon):
    """Truncate a sequence of intervals to the first ones whose sum reaches ``horizon``."""
    ends = np.cumsum(h)
    k = int(np.searchsorted(ends, horizon)) + 1
    if k > h.size:
        raise ValueError("interval sequence too short for the horizon")
    return h[:k].copy()


def async_intervals(rng: np.random.Generator, n: int, tau_bar: float, horizon: float,
                    law: str = "uniform", low: float | None = None,
                    high: float | None = None) -> list:
    """Per-agent broadcast intervals that cover ``horizon`` seconds.

    Every interval lies in ``(0, τ̄]``; agent ``j``'s first instant after 0 is at its first
    interval, so a first interval shorter than the rest sets its phase.

    Parameters
    ----------
    rng : numpy.random.Generator
        The only source of randomness (drawn agent by agent, so a seed fixes every
        sequence).
    n : int
        Number of agents.
    tau_bar : float
        Maximal interval (s).
    horizon : float
        Time to cover (s); the last interval of each agent reaches or passes it.
    law : str
        ``uniform``: i.i.d. ``U[low, high]`` per agent, independent across agents
        (default ``[τ̄/10, τ̄]``);
        ``periodic``: every agent at ``high`` (default τ̄), all in phase — the synchronous
        protocol;
        ``staggered``: every agent at ``high`` with phases spread evenly, agent ``j``
        first at ``high·(j + 1)/n``;
        ``phases``: every agent at ``high`` with a phase ``U(0, high]`` drawn per agent;
        ``mixed``: even-numbered agents at ``low`` (fast), odd-numbered ones at ``high``
        with staggered phases;
        ``fast``: every agent at ``low`` with staggered phases.
    low, high : float, optional
        Bounds in seconds, ``0 < low ≤ high ≤ τ̄``.

    Returns
    -------
    list of n ndarray
    """
    if law not in ASYNC_LAWS:
        raise ValueError(f"law must be one of {ASYNC_LAWS}, got {law!r}")
    low, high = law_bounds(tau_bar, horizon, low, high)
    n = int(n)

    def periodic(h, phase):
        count = int(np.ceil(max(horizon - phase, 0.0) / h)) + 2
        return _cover(np.concatenate([[phase], np.full(count, h)]), horizon)

    out = []
    for j in range(n):
        if law == "uniform":
            h = rng.uniform(low, high, size=int(np.ceil(horizon / low)) + 2)
            out.append(_cover(h, horizon))
        elif law == "periodic":
            out.append(periodic(high, high))
        elif law == "staggered":
            out.append(periodic(high, high * (j + 1) / n))
        elif law == "phases":
            out.append(periodic(high, high * (1.0 - rng.uniform(0.0, 1.0))))
        elif law == "mixed":
            out.append(periodic(low, low) if j % 2 == 0 else
                       periodic(high, high * (j + 1) / n))
        else:  # fast
            out.append(periodic(low, low * (j + 1) / n))
    return out



# -- exact rates of periodic schedules -------------------------------------------------
def _flow_matrix(A, W, gap):
    """Map of ``(y, q̂)`` over a gap with the held values ``q̂`` fixed, shape (3n, 3n)."""
    n = W.shape[0]
    E, g = input_maps(A, [gap])
    out = np.eye(3 * n)
    out[:2 * n, :2 * n] = np.kron(np.eye(n), E[0])
    out[:2 * n, 2 * n:] = np.kron(W, g[0][:, None])
    return out


def periodic_schedule_rate(adj, kp: float, kd: float, variant: str, instants, period: float,
                           visible: float = 1e-6):
    """Exact decay rate of the network under a periodic asynchronous schedule.

    Agent ``j`` broadcasts at ``instants[j] + m·period`` (m = 0, 1, …).  The state that
    evolves is ``(y, q̂)``, ``q̂_j = bᵀ y_j`` at ``j``'s last broadcast (all a neighbour
    uses), so one period is a linear map ``Π``; it fixes the consensus equilibrium
    ``(1 ⊗ e_1, k_p 1)``, and on the complement of that direction its spectral radius
    ``ρ`` gives the rate ``−ln ρ / period`` at which generic solutions approach consensus
    (position equal, velocity zero).  Any admissible schedule's rate bounds every sound
    certificate from above.

    Parameters
    ----------
    adj : array_like, shape (n, n)
    kp, kd : float
    variant : {"full", "position"}
    instants : sequence of n array_like
        Broadcast instants of each agent in ``[0, period)`` (s), at least one each.
    period : float
        The period (s).
    visible : float
        An eigenvector counts as seen by the disagreement when its disagreement part has
        at least this relative norm.

    Returns
    -------
    dict
        ``rate`` (1/s) and ``rho``: the approach to the consensus set (this includes the
        consensus velocity); ``disagreement_rate`` (1/s): the same over the eigenvalues
        whose eigenvectors the disagreement sees (the rate of ``x − 1πᵀx, v − 1πᵀv`` for
        generic initial conditions, ``≥ rate``); ``max_gap``: the longest cyclic gap
        between an agent's broadcasts (s), the schedule is admissible for ``τ̄ ≥ max_gap``.
    """
    b = broadcast_vector(kp, kd, variant)
    W = weighted_adjacency(adj)
    n = W.shape[0]
    A = np.array([[0.0, 1.0], [-kp, -kd]])
    inst = [np.sort(np.asarray(s, float).ravel()) for s in instants]
    if len(inst) != n or any(s.size == 0 for s in inst):
        raise ValueError("need at least one broadcast instant per agent")
    if any(s[0] < 0 or s[-1] >= period for s in inst):
        raise ValueError("broadcast instants must lie in [0, period)")
    max_gap = max(float(np.max(np.diff(np.concatenate([s, [s[0] + period]])))) for s in inst)
    t_ev, who = broadcast_events(inst)
    Pi = np.eye(3 * n)
    t_prev = 0.0
    for t, J in zip(t_ev, who, strict=True):
        if t > t_prev:
            Pi = _flow_matrix(A, W, t - t_prev) @ Pi
        reset = np.eye(3 * n)
        for j in J:
            reset[2 * n + j] = 0.0
            reset[2 * n + j, 2 * j:2 * j + 2] = b
        Pi = reset @ Pi
        t_prev = t
    if period > t_prev:
        Pi = _flow_matrix(A, W, period - t_prev) @ Pi
    fixed = np.concatenate([np.kron(np.ones(n), [1.0, 0.0]), np.full(n, float(kp))])
    Cq = null_space(fixed[None]).T
    mu, vec = np.linalg.eig(Cq @ Pi @ Cq.T)
    order = np.argsort(-np.abs(mu))
    mu, vec = mu[order], vec[:, order]
    # which eigenvectors the disagreement (x − 1πᵀx, v − 1πᵀv) sees: a mode with none
    # (the consensus velocity of the synchronous full protocol) leaves it unaffected
    deg = np.asarray(adj, float).sum(axis=1)
    L = np.kron(np.eye(n) - np.outer(np.ones(n), deg / deg.sum()), np.eye(2))
    seen = np.linalg.norm(L @ (Cq.T @ vec)[:2 * n], axis=0) > visible * np.linalg.norm(vec, axis=0)

    def to_rate(r):
        return float(-np.log(r) / period) if r > 0 else np.inf

    rho = float(np.abs(mu[0]))
    rho_d = float(np.abs(mu[seen][0])) if seen.any() else 0.0
    return {"rate": to_rate(rho), "rho": rho, "disagreement_rate": to_rate(rho_d),
            "max_gap": max_gap}


def async_upper_bound(adj, kp: float, kd: float, variant: str, tau_bar: float,
                      rng: np.random.Generator, starts: int = AsyncSettings.bound_starts,
                      grid: int = 8, sweeps: int = 2, fast: int = 8, key: str = "rate"):
    """The slowest periodic asynchronous schedule a small search finds.

    Candidates of period τ̄: agent ``j`` broadcasts either once per period at a phase
    ``φ_j`` (every interval τ̄) or, if marked fast, ``fast`` times per period at evenly
    spaced instants.  Starting from the synchronous schedule, staggered phases and
    ``starts`` random ones (drawn from ``rng``), a coordinate descent moves each agent's
    phase over a grid of ``grid`` phases and toggles it fast or slow, keeping the
    slowest exact rate (:func:`periodic_schedule_rate`).

    Parameters
    ----------
    key : {"rate", "disagreement_rate"}
        What is minimised: the approach to the consensus set (what the certificate of
        :class:`AsyncLKF` bounds) or the disagreement's own rate (the paper's question;
        it differs when a slow mode is invisible in the disagreement, as the consensus
        velocity of the synchronous full protocol is).

    Returns
    -------
    dict with ``rate`` (the minimised quantity, 1/s), ``instants`` (list of arrays),
    ``period`` (s) and ``evaluations``
    """
    if key not in ("rate", "disagreement_rate"):
        raise ValueError(f"key must be 'rate' or 'disagreement_rate', got {key!r}")
    n = np.asarray(adj).shape[0]
    count = 0

    def schedule(phase, is_fast):
        out = []
        for p, f in zip(phase, is_fast, strict=True):
            if f:
                out.append(np.sort((p + tau_bar * np.arange(fast) / fast) % tau_bar))
            else:
                out.append(np.array([p % tau_bar]))
        return out

    def rate(phase, is_fast):
        nonlocal count
        count += 1
        return periodic_schedule_rate(adj, kp, kd, variant, schedule(phase, is_fast),
                                      tau_bar)[key]

    phase_grid = tau_bar * np.arange(grid) / grid
    inits = [np.zeros(n), tau_bar * np.arange(n) / n]
    inits += [rng.uniform(0.0, tau_bar, size=n) for _ in range(int(starts))]
    best = None
    for phase in inits:
        phase = phase.copy()
        is_fast = np.zeros(n, bool)
        r = rate(phase, is_fast)
        for _ in range(int(sweeps)):
            for j in range(n):
                for f in (False, True):
                    for p in phase_grid:
                        ph, fs = phase.copy(), is_fast.copy()
                        ph[j], fs[j] = p, f
                        rr = rate(ph, fs)
                        if rr < r:
                            r, phase, is_fast = rr, ph, fs
        if best is None or r < best[0]:
            best = (r, schedule(phase, is_fast))
    return {"rate": float(best[0]), "instants": best[1], "period": float(tau_bar),
            "evaluations": count}
