"""Per-agent sampling laws and the exact rates of periodic asynchronous schedules.

* :func:`async_intervals` — seeded per-agent sampling sequences, random and adversarial
  (the laws of :data:`ASYNC_LAWS`).
* :func:`periodic_schedule_rate` — the exact decay rate of a periodic asynchronous
  schedule (monodromy of the sampled network): no sound certificate may exceed it.  The
  slowest-schedule search that uses it is :mod:`sdconsensus.asynchronous.search`.

Coordinates: ``y = (x_1, v_1, …, x_n, v_n)`` (agent-major), ``y_j = (x_j, v_j)``.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from scipy.linalg import null_space

from sdconsensus.asynchronous.simulator import broadcast_events, broadcast_vector
from sdconsensus.graphs import weighted_adjacency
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
def _monodromy(A, W, b, inst, period):
    """The map ``Π`` of ``(y, q̂)`` over one period, shape (3n, 3n).

    Flow over each gap with ``q̂`` held (one 3×3 exponential per *distinct* gap length),
    and at each event the rows ``q̂_j ← bᵀ y_j`` of the broadcasting agents (a row
    operation, not a product with a reset matrix: the search calls this thousands of
    times, so the cost per event matters).
    """
    n = W.shape[0]
    t_ev, who = broadcast_events(inst)
    stops = np.concatenate([t_ev, [period]])
    gaps = np.diff(np.concatenate([[0.0], stops]))
    lengths, which = np.unique(gaps, return_inverse=True)
    E, g = input_maps(A, lengths)
    # all distinct flows at once: I ⊗ e^{Ag} on the diagonal blocks and W ⊗ g(g) on the
    # held values, written by index rather than by np.kron (which dominated the cost)
    k = lengths.size
    flows = np.tile(np.eye(3 * n), (k, 1, 1))
    idx = np.arange(n)
    for a in range(2):
        for c in range(2):
            flows[:, 2 * idx + a, 2 * idx + c] = E[:, a, c][:, None]
    flows[:, :2 * n, 2 * n:] = (W[None, :, None, :] * g[:, None, :, None]).reshape(k, 2 * n, n)
    Pi = np.eye(3 * n)
    for e in range(stops.size):
        if gaps[e] > 0:
            Pi = flows[which[e]] @ Pi
        if e < t_ev.size:
            for j in who[e]:
                Pi[2 * n + j] = b[0] * Pi[2 * j] + b[1] * Pi[2 * j + 1]
    return Pi


def cyclic_gaps(instants, period):
    """Every agent's cyclic gaps between broadcasts (s): one array per agent."""
    out = []
    for s in instants:
        s = np.sort(np.asarray(s, float).ravel())
        out.append(np.diff(np.concatenate([s, [s[0] + period]])))
    return out


class _Network(NamedTuple):
    """What :func:`periodic_schedule_rate` needs of a network besides the schedule."""

    A: np.ndarray  # (2, 2): one agent's matrix
    W: np.ndarray  # (n, n): the weighted adjacency
    b: np.ndarray  # (2,): the broadcast vector
    Cq: np.ndarray  # (3n − 1, 3n): orthonormal rows spanning the complement of consensus
    L: np.ndarray  # (2n, 2n): the disagreement's projection of (x, v)


@functools.lru_cache(maxsize=32)
def _cached_network(adj_bytes: bytes, n: int, kp: float, kd: float, variant: str) -> _Network:
    adj = np.frombuffer(adj_bytes, dtype=float).reshape(n, n)
    fixed = np.concatenate([np.kron(np.ones(n), [1.0, 0.0]), np.full(n, float(kp))])
    deg = adj.sum(axis=1)
    net = _Network(np.array([[0.0, 1.0], [-kp, -kd]]), weighted_adjacency(adj),
                   broadcast_vector(kp, kd, variant), null_space(fixed[None]).T,
                   np.kron(np.eye(n) - np.outer(np.ones(n), deg / deg.sum()), np.eye(2)))
    for a in net:
        a.setflags(write=False)  # shared between calls
    return net


def _network(adj, kp, kd, variant) -> _Network:
    """The schedule-independent part of a rate, computed once per network and gains (the
    slowest-schedule searches evaluate thousands of schedules of one network)."""
    a = np.ascontiguousarray(adj, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"adjacency must be square, got shape {a.shape}")
    return _cached_network(a.tobytes(), a.shape[0], float(kp), float(kd), str(variant))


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
        generic initial conditions, ``≥ rate``); ``visibility``: the relative norm of the
        disagreement part of the eigenvector that sets ``disagreement_rate``;
        ``max_gap`` and ``min_gap``: the longest and shortest cyclic gap between an
        agent's broadcasts (s), the schedule is admissible for intervals in
        ``[h_min, τ̄]`` when ``h_min ≤ min_gap`` and ``max_gap ≤ τ̄``.
    """
    A, W, b, Cq, L = _network(adj, kp, kd, variant)
    n = W.shape[0]
    inst = [np.sort(np.asarray(s, float).ravel()) for s in instants]
    if len(inst) != n or any(s.size == 0 for s in inst):
        raise ValueError("need at least one broadcast instant per agent")
    if any(s[0] < 0 or s[-1] >= period for s in inst):
        raise ValueError("broadcast instants must lie in [0, period)")
    gaps = np.concatenate(cyclic_gaps(inst, period))
    Pi = _monodromy(A, W, b, inst, period)
    mu, vec = np.linalg.eig(Cq @ Pi @ Cq.T)
    order = np.argsort(-np.abs(mu))
    mu, vec = mu[order], vec[:, order]
    # which eigenvectors the disagreement (x − 1πᵀx, v − 1πᵀv) sees: a mode with none
    # (the consensus velocity of the synchronous full protocol) leaves it unaffected
    part = np.linalg.norm(L @ (Cq.T @ vec)[:2 * n], axis=0) / np.linalg.norm(vec, axis=0)
    seen = part > visible

    def to_rate(r):
        return float(-np.log(r) / period) if r > 0 else np.inf

    rho = float(np.abs(mu[0]))
    rho_d = float(np.abs(mu[seen][0])) if seen.any() else 0.0
    return {"rate": to_rate(rho), "rho": rho, "disagreement_rate": to_rate(rho_d),
            "visibility": float(part[seen][0]) if seen.any() else 0.0,
            "max_gap": float(gaps.max()), "min_gap": float(gaps.min())}
