"""Asynchronous exchange: every agent broadcasts at its own instants.

Agent ``j`` broadcasts ``(x_j, v_j)`` at its own instants ``0 = t^j_0 < t^j_1 < …`` with
intervals in ``(0, τ̄]``, independently of the other agents; agent ``i`` uses, for each
neighbour ``j``, the value ``j`` broadcast last (own state continuous, as in the paper's
synchronous protocol).  The modes of :mod:`sdconsensus.modes` no longer decouple, so this
module works with the whole network.  The argument is in ``docs/asynchronous.md``.

* :func:`simulate_async` — exact event-driven simulation.  Between two consecutive
  *events* (the union of all agents' broadcast instants) every agent's input is constant,
  so the state evolves in the closed form of :mod:`sdconsensus.simulate` (one 3×3 matrix
  exponential per distinct gap, one sparse product with ``W`` per event).
* :func:`async_intervals` — seeded per-agent sampling sequences, random and adversarial.
* :func:`async_decay` — the empirical decay rate of the disagreement
  (:func:`sdconsensus.analysis.evidence.fit_decay`, as the project's Monte Carlo does).
* :func:`periodic_schedule_rate` and :func:`async_upper_bound` — the exact decay rate of a
  periodic asynchronous schedule (monodromy of the sampled network), and the slowest one
  a small search finds: no sound certificate may exceed them.
* :class:`AsyncLKF` — a Lyapunov–Krasovskii certificate for the network with one
  sawtooth delay per agent, searched as an affine conic program on
  :mod:`sdconsensus.engine`; :func:`check_async_certificate` re-checks a candidate by the
  eigenvalues of every vertex matrix, with no solver involved.

Coordinates: ``y = (x_1, v_1, …, x_n, v_n)`` (agent-major), ``y_j = (x_j, v_j)``.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
from scipy import sparse
from scipy.linalg import null_space

from sdconsensus.analysis.evidence import fit_decay
from sdconsensus.engine import (
    DEFAULT_FALLBACK,
    DEFAULT_MARGIN,
    AffineConicProgram,
    Layout,
    ModeCertificate,
    Test,
    max_alpha,
)
from sdconsensus.graphs import validate_adjacency, weighted_adjacency
from sdconsensus.simulate import _input_maps, disagreement, law_bounds

#: the paper's two variants only: the self-sampled protocol (modes.SELF_SAMPLED_VARIANTS)
#: has no asynchronous model here
VARIANTS = ("full", "position")
ASYNC_LAWS = ("uniform", "periodic", "staggered", "phases", "mixed", "fast")
#: the certificate's LMI has 2^n vertices and n delay blocks: attempted up to this many agents
CERTIFY_MAX_AGENTS = 10
#: a run must cover this many τ̄ for its decay rate to be fitted
MIN_HORIZON_TAU_BARS = 10
RELAXATIONS = ("separable", "vertices")
#: largest network the certificate accepts by default (its size grows like n³ variables)
MAX_AGENTS = 12
#: the vertex re-check enumerates 2^n vertices up to this many agents
VERTEX_CHECK_LIMIT = 14


def _check_variant(variant):
    from sdconsensus.modes import SELF_SAMPLED_VARIANTS

    if variant in SELF_SAMPLED_VARIANTS:
        raise ValueError(f"variant {variant!r}: asynchronous exchange is modelled for the "
                         f"paper's protocol only ({', '.join(VARIANTS)})")
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")


def _broadcast_vector(kp, kd, variant):
    """``b`` with ``B = e_2 bᵀ``: the scalar ``bᵀ y_j`` is all a neighbour uses of ``y_j``."""
    _check_variant(variant)
    return np.array([float(kp), float(kd) if variant == "full" else 0.0])


def _weights(adj):
    """``W = Δ⁻¹ A_d`` as CSR, built as :func:`sdconsensus.simulate.simulate` builds it."""
    if sparse.issparse(adj):
        a = sparse.csr_matrix(adj, dtype=float)
        deg = np.asarray(a.sum(axis=1)).ravel()
        return sparse.csr_matrix(sparse.diags(1.0 / deg) @ a)
    return sparse.csr_matrix(weighted_adjacency(adj))


# -- simulation -------------------------------------------------------------------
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


def _events(broadcasts):
    """Event instants and, per event, the agents that broadcast there.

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
    (:func:`sdconsensus.simulate._input_maps`).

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
    _check_variant(variant)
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
    t_ev, who = _events(broadcasts)
    K = t_ev.size
    t_events = np.concatenate([t_ev, [float(horizon)]])
    gaps = np.diff(t_events)
    frac = np.arange(dense) / dense
    # offsets of every output point and of every gap's end; one exponential per
    # distinct offset (periodic schedules repeat a handful of gaps)
    offsets = np.concatenate([(gaps[:, None] * frac[None, :]).ravel(), gaps])
    uniq, inverse = np.unique(offsets, return_inverse=True)
    E_u, g_u = _input_maps(A, uniq)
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


# -- sampling sequences -----------------------------------------------------------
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


# -- empirical decay ----------------------------------------------------------------
def disagreement_norm(x, v, pi):
    """``‖x − 1πᵀx‖ + ‖v − 1πᵀv‖`` per row (the quantity the project's fits use)."""
    return (np.linalg.norm(disagreement(x, pi), axis=1)
            + np.linalg.norm(disagreement(v, pi), axis=1))


def async_decay(sim: AsyncSimulation, pi, skip: float = 0.2, max_points: int = 4000):
    """Empirical decay rate of the disagreement of a run.

    The norm is taken at the events and fitted by :func:`sdconsensus.analysis.evidence.fit_decay`
    on at most ``max_points`` events spread evenly in time (as
    :func:`sdconsensus.analysis.evidence.monte_carlo` does, so fast agents do not weigh more).

    Returns
    -------
    dict
        The fit (``rate`` in 1/s, ``stderr``, ``residual``, ``t_start``, ``t_end``,
        ``points``).
    """
    t = sim.t_events
    d = disagreement_norm(sim.x_events, sim.v_events, pi)
    grid = np.linspace(t[0], t[-1], min(t.size, int(max_points)))
    keep = np.unique(np.minimum(np.searchsorted(t, grid), t.size - 1))
    return fit_decay(t[keep], d[keep], skip=skip)


# -- exact rates of periodic schedules -------------------------------------------------
def _flow_matrix(A, W, gap):
    """Map of ``(y, q̂)`` over a gap with the held values ``q̂`` fixed, shape (3n, 3n)."""
    n = W.shape[0]
    E, g = _input_maps(A, [gap])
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
    b = _broadcast_vector(kp, kd, variant)
    W = weighted_adjacency(adj)
    n = W.shape[0]
    A = np.array([[0.0, 1.0], [-kp, -kd]])
    inst = [np.sort(np.asarray(s, float).ravel()) for s in instants]
    if len(inst) != n or any(s.size == 0 for s in inst):
        raise ValueError("need at least one broadcast instant per agent")
    if any(s[0] < 0 or s[-1] >= period for s in inst):
        raise ValueError("broadcast instants must lie in [0, period)")
    max_gap = max(float(np.max(np.diff(np.concatenate([s, [s[0] + period]])))) for s in inst)
    t_ev, who = _events(inst)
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
                      rng: np.random.Generator, starts: int = 4, grid: int = 8,
                      sweeps: int = 2, fast: int = 8, key: str = "rate"):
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


# -- the network in input-delay form ---------------------------------------------------
@dataclasses.dataclass
class AsyncModel:
    """The network as a system with one sawtooth delay per agent.

    With ``ξ_j = y_j(t) − y_j(s_j(t))`` (``s_j(t)`` agent j's last broadcast) the
    network is ``ẏ = M y − (W ⊗ B) ξ``, ``M = I ⊗ A + W ⊗ B``, ``B = e_2 bᵀ``.
    ``M`` annihilates ``ε = 1 ⊗ e_1`` (equal positions, zero velocities: the consensus
    equilibria), so with ``C`` an orthonormal basis of ``ε^⊥`` (rows) and ``e = C y``,
    ``ẏ = F ζ`` with ``ζ = (e, ξ)`` and ``F = [M Cᵀ, −(W ⊗ B)]``.

    Attributes
    ----------
    n : int
    A, B : ndarray, shape (2, 2)
    b : ndarray, shape (2,)
    W : ndarray, shape (n, n)
    M : ndarray, shape (2n, 2n)
    C : ndarray, shape (2n − 1, 2n)
    F : ndarray, shape (2n, 4n − 1)
    pi : ndarray, shape (n,)
        Left eigenvector of ``W`` (``πᵀ W = πᵀ``, sums to 1).
    """

    n: int
    A: np.ndarray
    B: np.ndarray
    b: np.ndarray
    W: np.ndarray
    M: np.ndarray
    C: np.ndarray
    F: np.ndarray
    pi: np.ndarray

    @property
    def de(self) -> int:
        """Dimension of ``e``."""
        return 2 * self.n - 1

    @property
    def dz(self) -> int:
        """Dimension of ``ζ = (e, ξ)``."""
        return 4 * self.n - 1

    def coordinates(self, x, v):
        """``e = C y`` for states ``x, v`` of shape (T, n) (or (n,)), shape (T, 2n − 1)."""
        x = np.atleast_2d(x)
        v = np.atleast_2d(v)
        y = np.empty((x.shape[0], 2 * self.n))
        y[:, 0::2], y[:, 1::2] = x, v
        return y @ self.C.T

    def disagreement_gain(self) -> float:
        """``‖((I − 1πᵀ) ⊗ I₂) Cᵀ‖``: the disagreement is at most this times ``‖e‖``."""
        L = np.kron(np.eye(self.n) - np.outer(np.ones(self.n), self.pi), np.eye(2))
        return float(np.linalg.norm(L @ self.C.T, 2))


def async_model(adj, kp: float, kd: float, variant: str) -> AsyncModel:
    """The input-delay model of :class:`AsyncModel` for a (dense) adjacency."""
    b = _broadcast_vector(kp, kd, variant)
    adj = validate_adjacency(adj, name="asynchronous network")
    W = weighted_adjacency(adj)
    n = W.shape[0]
    A = np.array([[0.0, 1.0], [-float(kp), -float(kd)]])
    B = np.outer([0.0, 1.0], b)
    M = np.kron(np.eye(n), A) + np.kron(W, B)
    eps = np.kron(np.ones(n), [1.0, 0.0])
    C = null_space(eps[None]).T
    F = np.hstack([M @ C.T, -np.kron(W, B)])
    deg = adj.sum(axis=1)
    return AsyncModel(n, A, B, b, W, M, C, F, deg / deg.sum())


def _selectors(model):
    """``E_e`` (rows of e in ζ) and ``Ξ_j`` (rows of ξ_j in ζ), ``F_j`` (rows of ẏ_j)."""
    de, dz = model.de, model.dz
    Ee = np.eye(de, dz)
    Xi = np.zeros((model.n, 2, dz))
    for j in range(model.n):
        Xi[j, :, de + 2 * j:de + 2 * j + 2] = np.eye(2)
    Fj = model.F.reshape(model.n, 2, dz)
    return Ee, Xi, Fj


def _tr(X):
    return np.swapaxes(X, -1, -2)


def _parts(model, alpha, tau_bar, P, S, R, Y):
    """The pieces of ``Ω(σ)`` (docs/asynchronous.md, eq. (Ω)), for arrays or batches.

    ``Ω(σ) = base + Σ_j [σ_j O_j + (τ_j / c) Y_j R_j⁻¹ Y_jᵀ]`` with ``σ_j = τ̄ − τ_j``;
    returns ``base`` and ``τ̄ O_j`` (a list over j).  ``P`` has shape ``(…, de, de)``,
    ``S[j], R[j]`` ``(…, 2, 2)``, ``Y[j]`` ``(…, dz, 2)``.
    """
    Ee, Xi, Fj = _selectors(model)
    CF = model.C @ model.F
    PCF = Ee.T @ P @ CF
    base = PCF + _tr(PCF) + 2.0 * alpha * (Ee.T @ P @ Ee)
    tauO = []
    for j in range(model.n):
        XSX = Xi[j].T @ S[j] @ Xi[j]
        XSF = Xi[j].T @ S[j] @ Fj[j]
        YX = Y[j] @ Xi[j]
        base = base - XSX - YX - _tr(YX)
        tauO.append(tau_bar * (XSF + _tr(XSF) + Fj[j].T @ R[j] @ Fj[j])
                    + (2.0 * alpha * tau_bar) * XSX)
    return base, tauO


def vertex_matrices(model, alpha, tau_bar, P, S, R, Y, vertices=None):
    """``Ω`` at vertices of the delay box, from the certificate's matrices alone.

    ``Ω(σ)`` is affine in ``σ ∈ [0, τ̄]^n``, so it is negative definite on the whole box
    iff it is at the ``2^n`` vertices.  A vertex is a 0/1 vector ``m``: ``m_j = 1`` puts
    agent ``j`` at ``τ_j = τ̄`` (``σ_j = 0``, term ``(τ̄/c) Y_j R_j⁻¹ Y_jᵀ``), ``m_j = 0`` at
    ``τ_j = 0`` (term ``τ̄ O_j``).

    Parameters
    ----------
    vertices : ndarray of 0/1, shape (k, n), optional
        Default: all ``2^n``.

    Returns
    -------
    ndarray, shape (k, dz, dz)
    """
    c = 1.0 - 2.0 * alpha * tau_bar
    base, tauO = _parts(model, alpha, tau_bar, P, S, R, Y)
    tauO = np.asarray(tauO)
    Z = np.array([(tau_bar / c) * Y[j] @ np.linalg.solve(R[j], Y[j].T)
                  for j in range(model.n)])
    if vertices is None:
        vertices = np.array(list(itertools.product((0, 1), repeat=model.n)), float)
    m = np.asarray(vertices, float)
    return base + tauO.sum(axis=0) + np.einsum("kj,jab->kab", m, Z - tauO)


@dataclasses.dataclass
class AsyncCertificate:
    """A re-checked solution of the asynchronous LMIs: decay at rate ``alpha``.

    ``V = eᵀPe + Σ_j (τ̄ − τ_j)[ξ_jᵀ S_j ξ_j + ∫_{s_j}^t ẏ_jᵀ R_j ẏ_j]`` satisfies
    ``V̇ + 2αV ≤ 0`` between events and does not increase at events, so
    ``eᵀPe ≤ e^{−2αt} e(0)ᵀPe(0)`` for every admissible asynchronous schedule.
    """

    alpha: float  # 1/s
    tau_bar: float  # s
    variant: str
    P: np.ndarray  # (2n − 1, 2n − 1)
    S: np.ndarray  # (n, 2, 2)
    R: np.ndarray  # (n, 2, 2)
    Y: np.ndarray  # (n, 4n − 1, 2)
    margin: float  # the solver's margin t
    #: min eigenvalue of P, S_j, R_j and −(max eigenvalue of Ω at every vertex)
    checked_margin: float
    relaxation: str

    def constant(self, model: AsyncModel) -> float:
        """``K`` with ``‖disagreement(t)‖₂ ≤ K e^{−αt} ‖e(0)‖`` (``y`` stacked per agent)."""
        ev = np.linalg.eigvalsh(self.P)
        return float(model.disagreement_gain() * np.sqrt(ev[-1] / ev[0]))


def check_async_certificate(model, tau_bar, alpha, P, S, R, Y, H=None):
    """Smallest eigenvalue margin of a candidate certificate; positive proves rate α.

    ``min(eig P, eig S_j, eig R_j, −eig Ω(vertex))`` over every vertex of the delay box
    (:func:`vertex_matrices`, rebuilt from ``P, S, R, Y`` with
    :func:`numpy.linalg.eigvalsh`; no solver and no slack matrix is trusted).  Beyond
    :data:`VERTEX_CHECK_LIMIT` agents the vertex count is prohibitive and the separable
    slack matrices ``H`` are checked instead (:func:`separable_blocks`), a sufficient
    condition.  ``−inf`` when ``α`` is outside ``[0, 1/(2τ̄))``.
    """
    if not (alpha >= 0 and 2 * alpha * tau_bar < 1):
        return -np.inf
    sym = lambda X: 0.5 * (X + _tr(X))  # noqa: E731
    P, S, R = sym(np.asarray(P, float)), sym(np.asarray(S, float)), sym(np.asarray(R, float))
    eigs = [np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(S).min(),
            np.linalg.eigvalsh(R).min()]
    if min(eigs) <= 0:
        return float(min(eigs))
    if model.n <= VERTEX_CHECK_LIMIT:
        count = 2 ** model.n
        step = 1024
        for start in range(0, count, step):  # in chunks of (dz × dz) matrices
            m = (np.arange(start, min(start + step, count))[:, None]
                 >> np.arange(model.n)[None, :]) & 1
            Om = vertex_matrices(model, alpha, tau_bar, P, S, R, Y, vertices=m)
            eigs.append(-np.linalg.eigvalsh(sym(Om)).max())
        return float(min(eigs))
    if H is None:
        return -np.inf
    blocks = separable_blocks(model, alpha, tau_bar, P, S, R, Y, H)
    eigs += [-np.linalg.eigvalsh(sym(L)).max() for L in blocks]
    return float(min(eigs))


def separable_blocks(model, alpha, tau_bar, P, S, R, Y, H):
    """The separable sufficient condition, every matrix required ``≺ 0`` (or ``⪯ 0``).

    ``base + Σ_j H_j ≺ 0``, ``τ̄ O_j − H_j ⪯ 0`` and
    ``[[−H_j, τ̄Y_j], [τ̄Y_jᵀ, −τ̄cR_j]] ⪯ 0``: the two ends of each agent's term are
    below ``H_j``, so (affine in ``σ_j``) the whole term is, and
    ``Ω(σ) ⪯ base + Σ H_j`` on the box.
    """
    c = 1.0 - 2.0 * alpha * tau_bar
    base, tauO = _parts(model, alpha, tau_bar, P, S, R, Y)
    out = [base + sum(H[j] for j in range(model.n))]
    for j in range(model.n):
        out.append(tauO[j] - H[j])
        Yc = tau_bar * Y[j]
        out.append(np.block([[-H[j], Yc], [Yc.T, -(tau_bar * c) * R[j]]]))
    return out


# -- the search ---------------------------------------------------------------------
def _params(alpha, tau_bar):
    """The engine's parameter vector: every term is affine in these four numbers."""
    return np.array([alpha, tau_bar, alpha * tau_bar, alpha * tau_bar * tau_bar])


class AsyncLKF:
    """The asynchronous Lyapunov–Krasovskii LMIs of a network, compiled once.

    The margin problem (as in :mod:`sdconsensus.families.lmi`): maximise ``t`` subject to
    ``P, S_j, R_j ⪰ tI``, the vertex or separable LMIs ``⪯ −tI`` and
    ``tr P + Σ_j (tr S_j + tr R_j) = 1``.  The data are affine in
    ``(α, τ̄, ατ̄, ατ̄²)``, so one programme serves the search in α at fixed τ̄ and the
    search in τ̄ at fixed α.

    Parameters
    ----------
    adj : array_like, shape (n, n)
        Dense adjacency of an undirected connected graph, ``n ≤ max_agents``.
    kp, kd : float
    variant : {"full", "position"}
    tau_bar : float
        Maximal broadcast interval (s) of :meth:`max_alpha` and :meth:`feasible`.
    relaxation : {"separable", "vertices"}
        How the ``2^n`` vertex conditions are imposed in the search: ``vertices`` states
        them all (exact for the functional, slow beyond 4 agents), ``separable`` bounds
        each agent's term by a slack ``H_j`` (2n + 1 LMIs).  Either way, the returned
        matrices are re-checked at every vertex (:func:`check_async_certificate`).
    margin : float
        Minimum solver margin; the eigenvalue re-check must clear half of it.
    backend, fallback
        The engine's solver protocol (:class:`~sdconsensus.engine.AffineConicProgram`).
    max_agents : int
    """

    name = "async-lkf"
    valid = True

    def __init__(self, adj, kp, kd, variant, tau_bar=1.0, relaxation="separable",
                 margin=DEFAULT_MARGIN, backend="clarabel", fallback=DEFAULT_FALLBACK,
                 max_agents=MAX_AGENTS):
        if relaxation not in RELAXATIONS:
            raise ValueError(f"relaxation must be one of {RELAXATIONS}, got {relaxation!r}")
        if not tau_bar > 0:
            raise ValueError(f"tau_bar must be > 0, got {tau_bar!r}")
        model = self.model = async_model(adj, kp, kd, variant)
        if model.n > max_agents:
            raise ValueError(f"{model.n} agents: the asynchronous certificate is meant for "
                             f"small graphs (max_agents={max_agents})")
        self.variant = variant
        self.tau_bar = float(tau_bar)
        self.relaxation = relaxation
        self.margin = float(margin)
        n, de, dz = model.n, model.de, model.dz
        spec = [("P", "sym", de)]
        spec += [(f"S{j}", "sym", 2) for j in range(n)] + [(f"R{j}", "sym", 2) for j in range(n)]
        spec += [(f"Y{j}", "mat", (dz, 2)) for j in range(n)]
        if relaxation == "separable":
            spec += [(f"H{j}", "sym", dz) for j in range(n)]
        self.layout = Layout(spec)
        Ee, Xi, Fj = _selectors(model)
        CF = model.C @ model.F

        def blocks(V, p):
            # p = (α, τ̄, ατ̄, ατ̄²): every product of α and τ̄ below is one of them
            a, tb, atb, atb2 = p
            P = V["P"]
            S = [V[f"S{j}"] for j in range(n)]
            R = [V[f"R{j}"] for j in range(n)]
            Y = [V[f"Y{j}"] for j in range(n)]
            PCF = Ee.T @ P @ CF
            base = PCF + _tr(PCF) + 2.0 * a * (Ee.T @ P @ Ee)
            tauO, Ycol, Rcol = [], [], []
            for j in range(n):
                XSX = Xi[j].T @ S[j] @ Xi[j]
                XSF = Xi[j].T @ S[j] @ Fj[j]
                YX = Y[j] @ Xi[j]
                base = base - XSX - YX - _tr(YX)
                tauO.append(tb * (XSF + _tr(XSF) + Fj[j].T @ R[j] @ Fj[j]) + 2.0 * atb * XSX)
                Ycol.append(tb * Y[j])
                Rcol.append(-tb * R[j] + 2.0 * atb2 * R[j])  # −τ̄ c R_j
            out = [P] + S + R
            if relaxation == "separable":
                H = [V[f"H{j}"] for j in range(n)]
                out.append(-(base + sum(H)))
                for j in range(n):
                    out.append(H[j] - tauO[j])
                    out.append(-_stack2(-H[j], Ycol[j], Rcol[j]))
            else:
                for m in itertools.product((0, 1), repeat=n):
                    Om = base + sum(tauO[j] for j in range(n) if not m[j])
                    on = [j for j in range(n) if m[j]]
                    if not on:
                        out.append(-Om)
                        continue
                    Yc = np.concatenate([Ycol[j] for j in on], axis=-1)
                    Rd = _block_diag([Rcol[j] for j in on])
                    out.append(-_stack2(Om, Yc, Rd))
            return out

        def normalisation(V):
            s = np.trace(V["P"], axis1=-2, axis2=-1)
            for j in range(n):
                s = s + np.trace(V[f"S{j}"], axis1=-2, axis2=-1)
                s = s + np.trace(V[f"R{j}"], axis1=-2, axis2=-1)
            return s

        self.program = AffineConicProgram(self.layout, blocks, 4, normalisation,
                                          backend=backend, fallback=fallback)

    # -- one test ---------------------------------------------------------------------
    def unpack(self, x):
        """``(P, S, R, Y, H)`` from a solution vector (``H`` None for ``vertices``)."""
        V = self.layout.unpack(x)
        n = self.model.n
        S = np.array([V[f"S{j}"] for j in range(n)])
        R = np.array([V[f"R{j}"] for j in range(n)])
        Y = np.array([V[f"Y{j}"] for j in range(n)])
        H = (np.array([V[f"H{j}"] for j in range(n)]) if self.relaxation == "separable"
             else None)
        return V["P"], S, R, Y, H

    def test(self, alpha, tau_bar=None, wrt="alpha") -> Test:
        """Solve at ``(α, τ̄)`` and re-check what came back.

        ``wrt`` names the searched parameter, for the slope ``dt*/dα`` or ``dt*/dτ̄``
        that :func:`sdconsensus.engine.max_alpha` uses to place its next point.
        """
        tau_bar = self.tau_bar if tau_bar is None else float(tau_bar)
        if not (alpha >= 0 and tau_bar > 0 and 2 * alpha * tau_bar < 1):
            return Test(None, None, False)
        sol = self.program.solve([_params(alpha, tau_bar)])
        if sol.x is None:
            return Test(None, None, True)
        if not sol.t > self.margin:
            return Test(None, sol.t, False)
        P, S, R, Y, H = self.unpack(sol.x)
        checked = check_async_certificate(self.model, tau_bar, alpha, P, S, R, Y, H)
        if not checked > 0.5 * self.margin:
            return Test(None, sol.t, True)
        cert = AsyncCertificate(float(alpha), tau_bar, self.variant, P, S, R, Y, float(sol.t),
                                checked, self.relaxation)
        slope = None
        if sol.grad is not None:
            g = np.asarray(sol.grad, float).reshape(-1)
            if wrt == "alpha":
                slope = float(g[0] + g[2] * tau_bar + g[3] * tau_bar ** 2)
            else:
                slope = float(g[1] + g[2] * alpha + 2.0 * g[3] * alpha * tau_bar)
        return Test(cert, sol.t, False, slope)

    def feasible(self, alpha, tau_bar=None):
        """A re-checked :class:`AsyncCertificate` of rate ``α`` at ``τ̄``, or None."""
        return self.test(alpha, tau_bar).certificate

    # -- searches ---------------------------------------------------------------------
    def max_alpha(self, tol=1e-3, alpha_max=None, tau_bar=None) -> ModeCertificate:
        """Largest certified α at ``τ̄`` (default: the constructor's), by
        :func:`sdconsensus.engine.max_alpha`; ``alpha`` is None if not even α = 0 is."""
        tau_bar = self.tau_bar if tau_bar is None else float(tau_bar)
        hi = 1.0 / (2.0 * tau_bar)
        if alpha_max is not None:
            hi = min(hi, float(alpha_max))
        return max_alpha(lambda a: self.test(a, tau_bar), hi, tol, margin=self.margin,
                         lam=tau_bar)

    def max_tau_bar(self, alpha=0.0, tau_lo=1e-3, tau_hi=10.0, tol=1e-3) -> ModeCertificate:
        """Largest τ̄ in ``[tau_lo, tau_hi)`` certified at rate α (``alpha`` of the result
        holds that τ̄; None if ``tau_lo`` is not certified)."""
        tau_hi = min(float(tau_hi), np.inf if alpha <= 0 else 1.0 / (2.0 * alpha))
        return max_alpha(lambda tb: self.test(alpha, tb, wrt="tau_bar"), tau_hi, tol,
                         lo=float(tau_lo), margin=self.margin, lam=float(alpha))


def _stack2(X11, X12, X22):
    """``[[X11, X12], [X12ᵀ, X22]]`` for arrays or batches."""
    top = np.concatenate([X11, X12], axis=-1)
    bottom = np.concatenate([_tr(X12), X22], axis=-1)
    return np.concatenate([top, bottom], axis=-2)


def _block_diag(blocks):
    """Block-diagonal stack of square (batched) matrices."""
    size = sum(b.shape[-1] for b in blocks)
    out = np.zeros(blocks[0].shape[:-2] + (size, size))
    k = 0
    for b in blocks:
        m = b.shape[-1]
        out[..., k:k + m, k:k + m] = b
        k += m
    return out


def certify_async(adj, kp: float, kd: float, variant: str, tau_bar: float, tol: float = 1e-3,
                  relaxation: str = "separable", **kw) -> ModeCertificate:
    """Largest certified asynchronous rate of a network (:meth:`AsyncLKF.max_alpha`).

    ``ModeCertificate.lam`` holds τ̄; ``alpha`` is None when nothing is certified (always
    so for the ``full`` variant, see docs/asynchronous.md §5).
    """
    return AsyncLKF(adj, kp, kd, variant, tau_bar, relaxation=relaxation, **kw).max_alpha(tol)


# -- Monte Carlo and the pipeline's experiment ------------------------------------------
def async_monte_carlo(adj, kp: float, kd: float, variant: str, tau_bar: float, laws, runs: int,
                      seed: int, horizon: float, low=None, high=None, spec: str = ""):
    """Fitted decay rates of seeded asynchronous runs, per law and run.

    Run ``r`` of law ``ℓ`` draws its initial conditions and every agent's intervals from
    ``numpy.random.default_rng([seed, crc32(spec), r, index of ℓ])``, so adding a law or a
    run leaves the others' draws unchanged.

    Returns
    -------
    list of dict with ``law, run, events`` and the fit of :func:`async_decay`
    """
    import zlib

    from sdconsensus.simulate import initial_conditions

    a = np.asarray(adj, float)
    n = a.shape[0]
    deg = a.sum(axis=1)
    pi = deg / deg.sum()
    rows = []
    for li, law in enumerate(laws):
        if law not in ASYNC_LAWS:
            raise ValueError(f"law must be one of {ASYNC_LAWS}, got {law!r}")
        for run in range(int(runs)):
            rng = np.random.default_rng([int(seed), zlib.crc32(spec.encode()), run, li])
            x0, v0 = initial_conditions(rng, n)
            h = async_intervals(rng, n, tau_bar, horizon, law, low, high)
            sim = simulate_async(a, kp, kd, variant, x0, v0, h, horizon)
            rows.append(dict(law=law, run=run, events=int(sim.t_events.size - 1),
                             **async_decay(sim, pi)))
    return rows


def async_experiment(adj, kp: float, kd: float, variant: str, tau_bar: float, laws, runs: int,
                     seed: int, horizon: float, low=None, high=None, tol: float = 1e-3,
                     certify: bool = True, bound_starts: int = 4, spec: str = "") -> dict:
    """What the pipeline and the CLI report for one graph and variant.

    The Monte Carlo runs of :func:`async_monte_carlo`, the slowest periodic asynchronous
    schedule that :func:`async_upper_bound` finds for the disagreement (its starts drawn
    from ``default_rng([seed, 1])``), and, with ``certify``, :func:`certify_async`.

    Returns
    -------
    dict with ``rows`` (the runs), ``slowest_schedule_rate`` (1/s),
    ``slowest_schedule_period`` (s), ``certified`` (1/s, or None) and
    ``certified_attempted``
    """
    rows = async_monte_carlo(adj, kp, kd, variant, tau_bar, laws, runs, seed, horizon, low,
                             high, spec=spec)
    bound = async_upper_bound(adj, kp, kd, variant, tau_bar,
                              np.random.default_rng([int(seed), 1]), starts=bound_starts,
                              key="disagreement_rate")
    cert = certify_async(adj, kp, kd, variant, tau_bar, tol=tol).alpha if certify else None
    return dict(rows=rows, slowest_schedule_rate=float(bound["rate"]),
                slowest_schedule_period=float(bound["period"]), certified=cert,
                certified_attempted=bool(certify), evaluations=int(bound["evaluations"]))


def summary_row(record, runs, certs) -> dict:
    """One row of the asynchronous table: certificate, bound, Monte Carlo, synchronous.

    ``runs`` are the Monte Carlo rows of every (graph, variant), ``certs`` the synchronous
    certificate table; ``below_certificate`` counts runs whose fitted rate falls below the
    asynchronous certificate (a sound certificate leaves none).
    """
    d = runs[(runs["graph"] == record["graph"]) & (runs["variant"] == record["variant"])]
    slowest = d.loc[d["rate"].idxmin()]
    c = certs[(certs["graph"] == record["graph"]) & (certs["kp"] == record["kp"])
              & (certs["kd"] == record["kd"]) & (certs["tau_bar"] == record["tau_bar"])
              & (certs["variant"] == record["variant"])]
    cert = record.get("certified")
    return dict(graph=record["graph"], variant=record["variant"], kp=record["kp"],
                kd=record["kd"], tau_bar=record["tau_bar"], certified=cert,
                certified_attempted=bool(record.get("certified_attempted", True)),
                slowest_schedule=record["slowest_schedule_rate"],
                empirical_min=float(slowest["rate"]), empirical_min_law=slowest["law"],
                runs=int(len(d)),
                below_certificate=None if cert is None else int((d["rate"] < cert).sum()),
                sync_best=float(c["best_alpha"].iloc[0]) if len(c) else None,
                sync_bound=float(c["upper_bound"].iloc[0]) if len(c) else None)
