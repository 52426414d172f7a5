"""The asynchronous protocol and its exact event-driven simulator.

Agent ``j`` broadcasts ``(x_j, v_j)`` at its own instants ``0 = t^j_0 < t^j_1 < …`` with
intervals in ``(0, τ̄]``, independently of the other agents; agent ``i`` uses, for each
neighbour ``j``, the value ``j`` broadcast last (own state continuous, as in the paper's
synchronous protocol).

* :func:`simulate_async` — exact event-driven simulation.  Between two consecutive
  *events* (the union of all agents' broadcast instants) every agent's input is constant,
  so the state evolves in the closed form of :func:`sdconsensus.simulate.input_maps` (one
  3×3 matrix exponential per distinct gap, one sparse product with ``W`` per event).
* :func:`broadcast_instants` and :func:`broadcast_events` — the instants of each agent
  and their union.
* :func:`check_async_variant` and :func:`broadcast_vector` — the protocol variants this
  model covers, and what a neighbour uses of a broadcast.

Coordinates: ``y = (x_1, v_1, …, x_n, v_n)`` (agent-major), ``y_j = (x_j, v_j)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import sparse

from sdconsensus.graphs import weighted_adjacency
from sdconsensus.modes import PAPER_VARIANTS
from sdconsensus.simulate import input_maps

#: the paper's two variants only: the self-sampled protocol (modes.SELF_SAMPLED_VARIANTS)
#: has no asynchronous model here
VARIANTS = PAPER_VARIANTS


def check_async_variant(variant):
    """Refuse a variant that has no asynchronous model (:data:`VARIANTS` only).

    Raises
    ------
    ValueError
        For the self-sampled variants and for unknown names.
    """
    from sdconsensus.modes import SELF_SAMPLED_VARIANTS

    if variant in SELF_SAMPLED_VARIANTS:
        raise ValueError(f"variant {variant!r}: asynchronous exchange is modelled for the "
                         f"paper's protocol only ({', '.join(VARIANTS)})")
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")


def broadcast_vector(kp, kd, variant):
    """``b`` with ``B = e_2 bᵀ``: the scalar ``bᵀ y_j`` is all a neighbour uses of ``y_j``.

    Returns
    -------
    ndarray, shape (2,)
        ``(k_p, k_d)`` for ``full``, ``(k_p, 0)`` for ``position``.
    """
    check_async_variant(variant)
    return np.array([float(kp), float(kd) if variant == "full" else 0.0])


def _weights(adj):
    """``W = Δ⁻¹ A_d`` as CSR, built as :func:`sdconsensus.simulate.simulate` builds it."""
    if sparse.issparse(adj):
        a = sparse.csr_matrix(adj, dtype=float)
        deg = np.asarray(a.sum(axis=1)).ravel()
        return sparse.csr_matrix(sparse.diags(1.0 / deg) @ a)
    return sparse.csr_matrix(weighted_adjacency(adj))


@dataclasses.dataclass
class AsyncSimulation:
    """A simulated asynchronous run.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Dense output times (s): ``dense`` points per gap between events, and the horizon.
    x, v : ndarray, shape (T, n)
        Positions and velocities at ``t``.
    t_events : ndarray, shape (K + 1,)
        Event instants ``0 = e_0 < e_1 < … < e_{K−1} < horizon`` (the union of all
        broadcast instants in ``[0, horizon)``), then the horizon.
    x_events, v_events : ndarray, shape (K + 1, n)
        States at ``t_events`` (the state is continuous, so there is one value).
    broadcasts : list of ndarray
        Agent ``j``'s broadcast instants in ``[0, horizon)`` (s), ``broadcasts[j][0] = 0``.
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    t_events: np.ndarray
    x_events: np.ndarray
    v_events: np.ndarray
    broadcasts: list

    def arrays(self) -> dict:
        out = {k: getattr(self, k) for k in ("t", "x", "v", "t_events", "x_events",
                                             "v_events")}
        for j, b in enumerate(self.broadcasts):
            out[f"broadcasts_{j}"] = b
        return out


def broadcast_instants(intervals_per_agent, horizon):
    """Each agent's broadcast instants in ``[0, horizon)`` from its intervals.

    Parameters
    ----------
    intervals_per_agent : sequence of n array_like, or ndarray of shape (n, K)
        Agent ``j``'s intervals (s), each ``> 0``; its instants are 0 and their partial
        sums.
    horizon : float
        End of the run (s); instants at or after it are dropped.

    Returns
    -------
    list of ndarray
    """
    out = []
    for j, h in enumerate(intervals_per_agent):
        h = np.asarray(h, float).ravel()
        if h.size and not np.all(h > 0):
            raise ValueError(f"agent {j}: every interval must be > 0")
        inst = np.concatenate([[0.0], np.cumsum(h)])
        out.append(inst[inst < horizon])
    return out


def broadcast_events(broadcasts):
    """Event instants and, per event, the agents that broadcast there.

    Parameters
    ----------
    broadcasts : sequence of n ndarray
        Each agent's broadcast instants (s), as :func:`broadcast_instants` returns them.

    Returns
    -------
    t_events : ndarray, shape (K,)
        The distinct instants (s), increasing.
    agents : list of K ndarray of int
        The agents broadcasting at each of them.

    Instants of different agents that are equal as floats are one event (identical
    per-agent sequences give the synchronous protocol exactly).
    """
    times = np.concatenate(broadcasts)
    agents = np.concatenate([np.full(b.size, j) for j, b in enumerate(broadcasts)])
    order = np.argsort(times, kind="stable")
    times, agents = times[order], agents[order]
    t_ev, start = np.unique(times, return_index=True)
    return t_ev, np.split(agents, start[1:])


def simulate_async(adj, kp: float, kd: float, variant: str, x0, v0, intervals_per_agent,
                   horizon: float, dense: int = 1) -> AsyncSimulation:
    """Simulate the asynchronous network exactly.

    All agents broadcast at ``t = 0``.  On the gap between two consecutive events, agent
    ``i`` sees the constant input ``u_i = k_p (W x̂)_i + k_d (W v̂)_i`` (``x̂, v̂`` the last
    broadcast values; no ``k_d`` term in the ``position`` variant) and
    ``y_i(e + s) = e^{As} y_i(e) + g(s) u_i`` exactly
    (:func:`sdconsensus.simulate.input_maps`).

    Parameters
    ----------
    adj : array_like or scipy.sparse matrix, shape (n, n)
        Adjacency of an undirected connected graph (validated elsewhere).
    kp, kd : float
        Gains.
    variant : {"full", "position"}
    x0, v0 : array_like, shape (n,)
        Initial positions (m) and velocities (m/s).
    intervals_per_agent : sequence of n array_like
        Each agent's broadcast intervals (s), see :func:`broadcast_instants`.  An agent
        whose instants end before the horizon keeps its last value.
    horizon : float
        Length of the run (s), > 0.
    dense : int
        Output points per gap between events (its left end included), ``≥ 1``;
        ``dense = 1`` records the events only.

    Returns
    -------
    AsyncSimulation
    """
    check_async_variant(variant)
    if not horizon > 0:
        raise ValueError(f"horizon must be > 0, got {horizon}")
    dense = int(dense)
    if dense < 1:
        raise ValueError(f"dense must be >= 1, got {dense}")
    W = _weights(adj)
    x = np.array(x0, float)
    v = np.array(v0, float)
    n = x.size
    if len(intervals_per_agent) != n:
        raise ValueError(f"need one interval sequence per agent ({n}), got "
                         f"{len(intervals_per_agent)}")
    A = np.array([[0.0, 1.0], [-kp, -kd]])
    kd_send = kd if variant == "full" else 0.0
    broadcasts = broadcast_instants(intervals_per_agent, horizon)
    t_ev, who = broadcast_events(broadcasts)
    K = t_ev.size
    t_events = np.concatenate([t_ev, [float(horizon)]])
    gaps = np.diff(t_events)
    frac = np.arange(dense) / dense
    # offsets of every output point and of every gap's end; one exponential per
    # distinct offset (periodic schedules repeat a handful of gaps)
    offsets = np.concatenate([(gaps[:, None] * frac[None, :]).ravel(), gaps])
    uniq, inverse = np.unique(offsets, return_inverse=True)
    E_u, g_u = input_maps(A, uniq)
    idx_dense = inverse[:K * dense].reshape(K, dense)
    idx_end = inverse[K * dense:]
    T = K * dense + 1
    t_out = np.empty(T)
    x_out = np.empty((T, n))
    v_out = np.empty((T, n))
    x_ev = np.empty((K + 1, n))
    v_ev = np.empty((K + 1, n))
    held = np.empty((n, 2))  # last broadcast (x̂_j, v̂_j), one row per agent
    for k in range(K):
        J = who[k]
        held[J, 0], held[J, 1] = x[J], v[J]
        x_ev[k], v_ev[k] = x, v
        Wh = W @ held  # one sparse product per event: both columns at once
        u = kp * Wh[:, 0] + kd_send * Wh[:, 1]
        sl = slice(k * dense, (k + 1) * dense)
        E, g = E_u[idx_dense[k]], g_u[idx_dense[k]]
        t_out[sl] = t_ev[k] + frac * gaps[k]
        x_out[sl] = E[:, 0, 0, None] * x + E[:, 0, 1, None] * v + g[:, 0, None] * u
        v_out[sl] = E[:, 1, 0, None] * x + E[:, 1, 1, None] * v + g[:, 1, None] * u
        E1, g1 = E_u[idx_end[k]], g_u[idx_end[k]]
        x, v = (E1[0, 0] * x + E1[0, 1] * v + g1[0] * u,
                E1[1, 0] * x + E1[1, 1] * v + g1[1] * u)
    x_ev[K], v_ev[K] = x, v
    t_out[-1], x_out[-1], v_out[-1] = t_events[-1], x, v
    return AsyncSimulation(t_out, x_out, v_out, t_events, x_ev, v_ev, broadcasts)
