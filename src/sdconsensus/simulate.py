"""Exact simulation of the sampled-data consensus network.

On ``[t_k, t_{k+1})`` agent ``i`` sees the constant input
``u_i = k_p (M x(t_k))_i + k_d (M v(t_k))_i`` (the ``k_d`` term is dropped in the
position-only variants) and evolves as ``ẏ_i = A y_i + [0, u_i]ᵀ``, with ``A`` and the
gains of :func:`modes.system_matrices` and ``M`` the matrix whose eigenvalues are the
modes' factors (:func:`modes.mode_parameter`): ``M = W`` in the paper's protocol,
``M = W − I`` in the self-sampled one (the agent's own sampled state enters).  This is solved
in closed form: ``y_i(t_k + s) = e^{As} y_i(t_k) + g(s) u_i`` with
``g(s) = ∫_0^s e^{Ar} dr [0, 1]ᵀ``, both read off one 3×3 matrix exponential, so
``W`` enters only through one sparse matrix–vector product per interval.  A small network
(:data:`DENSE_NETWORK_MAX` agents, maps of at most :data:`DENSE_MAP_ENTRIES` entries)
instead steps by the dense map of its whole state, built from the same exponentials.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import sparse

from sdconsensus.graphs import weighted_adjacency
from sdconsensus.matexp import expm
from sdconsensus.modes import check_variant, mode_parameter, system_matrices
from sdconsensus.settings import SimulationSettings

SAMPLING_LAWS = ("uniform", "periodic")
#: distinct sampling intervals whose exact maps one simulation keeps
MAPS_CACHE = 4096
#: networks of at most this many agents step by one dense map of the whole state
#: ``(x, v)`` per interval (one matrix product a step instead of a sparse product and a
#: dozen small array operations; about ten times faster on a replayed burst sequence)
DENSE_NETWORK_MAX = 32
#: as long as one interval's maps, (dense + 1) × (2n)² entries, stay this small (larger
#: ones cost more to build and apply than the per-agent step, e.g. 32 agents at dense = 20)
DENSE_MAP_ENTRIES = 16384
#: and keep those maps up to this many bytes in all
NETWORK_MAPS_BYTES = 64 * 2**20


@dataclasses.dataclass
class Simulation:
    """A simulated run.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Dense output times (s), including every sampling instant and the horizon.
    x, v : ndarray, shape (T, n)
        Positions and velocities at ``t``.
    t_samples : ndarray, shape (K + 1,)
        Sampling instants ``t_0 = 0 < t_1 < … < t_K = horizon``.
    x_held, v_held : ndarray, shape (K + 1, n)
        The states sent to neighbours at each sampling instant.
    intervals : ndarray, shape (K,)
        ``t_{k+1} − t_k``.
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    t_samples: np.ndarray
    x_held: np.ndarray
    v_held: np.ndarray
    intervals: np.ndarray

    def arrays(self) -> dict:
        return dataclasses.asdict(self)


def sampling_intervals(rng: np.random.Generator, tau_bar: float, horizon: float,
                       law: str = "uniform", low: float | None = None,
                       high: float | None = None) -> np.ndarray:
    """Draw sampling intervals until they cover ``horizon`` seconds.

    Parameters
    ----------
    rng : numpy.random.Generator
    tau_bar : float
        Maximal interval (s); every interval lies in ``(0, τ̄]``.
    horizon : float
        Total time (s); the last interval is shortened so the intervals sum to it.
    law : {"uniform", "periodic"}
        ``uniform`` draws from ``U[low, high]`` (default ``[τ̄/10, τ̄]``);
        ``periodic`` uses ``high`` (default ``τ̄``) every time.
    low, high : float, optional
        Bounds of the law in seconds, ``0 < low ≤ high ≤ τ̄``.

    Returns
    -------
    ndarray, shape (K,)
    """
    if law not in SAMPLING_LAWS:
        raise ValueError(f"sampling law must be one of {SAMPLING_LAWS}, got {law!r}")
    low, high = law_bounds(tau_bar, horizon, low, high)
    n_max = int(np.ceil(horizon / low)) + 1
    h = rng.uniform(low, high, size=n_max) if law == "uniform" else np.full(n_max, high)
    ends = np.cumsum(h)
    k = int(np.searchsorted(ends, horizon)) + 1
    h = h[:k].copy()
    h[-1] -= ends[k - 1] - horizon
    if h[-1] <= 1e-12 * horizon:  # an interval of (numerically) zero length: merge
        h = h[:-1]
        h[-1] += horizon - h.sum()
    return h


def law_bounds(tau_bar, horizon, low=None, high=None):
    """``(low, high)`` of a sampling law (defaults τ̄/10 and τ̄), checked with the horizon."""
    low = tau_bar / 10 if low is None else float(low)
    high = tau_bar if high is None else float(high)
    if not (0 < low <= high <= tau_bar):
        raise ValueError(f"sampling law needs 0 < low <= high <= tau_bar, got "
                         f"low={low}, high={high}, tau_bar={tau_bar}")
    if not horizon > 0:
        raise ValueError(f"horizon must be > 0, got {horizon}")
    return low, high


def input_maps(A, s):
    """The exact maps of one agent's state over offsets ``s`` with its input held.

    ``y(t + s) = e^{As} y(t) + g(s) u`` for a constant scalar input ``u`` entering the
    velocity, with ``g(s) = ∫_0^s e^{Ar} e_2 dr``; both come from one exponential of the
    augmented 3×3 matrix per offset.

    Parameters
    ----------
    A : array_like, shape (2, 2)
        The agent's matrix (position, velocity), in 1/s.
    s : array_like, shape (k,)
        Offsets (s), ``≥ 0``.

    Returns
    -------
    E : ndarray, shape (k, 2, 2)
        ``e^{A s_i}``.
    g : ndarray, shape (k, 2)
        ``g(s_i)`` (s² and s per unit of input).
    """
    M = np.zeros((3, 3))
    M[:2, :2] = A
    M[1, 2] = 1.0
    E = expm(np.asarray(s, float).reshape(-1, 1, 1) * M)
    return E[:, :2, :2], E[:, :2, 2]


def simulate(adj, kp: float, kd: float, variant: str, x0, v0, intervals,
             dense: int = SimulationSettings.dense, store: str = "dense") -> Simulation:
    """Simulate the network exactly over the given sampling intervals.

    Parameters
    ----------
    adj : array_like or scipy.sparse matrix, shape (n, n)
        Adjacency (validated elsewhere).
    kp, kd : float
        Gains.
    variant : {"full", "position", "self_sampled", "self_sampled_position"}
    x0, v0 : array_like, shape (n,)
        Initial positions and velocities.
    intervals : array_like, shape (K,)
        Sampling intervals (s).
    dense : int
        Output points per interval (the left end included), ``≥ 1``; ``dense = 1``
        records the sampling instants only.
    store : {"dense", "final"}
        ``final`` keeps only the initial and final states (``t``, ``x``, ``v``,
        ``x_held``, ``v_held`` have 2 rows), so memory is that of the graph and a few
        state vectors, for large networks.

    Returns
    -------
    Simulation
    """
    if store not in ("dense", "final"):
        raise ValueError(f"store must be 'dense' or 'final', got {store!r}")
    check_variant(variant)
    if sparse.issparse(adj):
        a = sparse.csr_matrix(adj, dtype=float)
        deg = np.asarray(a.sum(axis=1)).ravel()
        W = sparse.diags(1.0 / deg) @ a
    else:
        W = sparse.csr_matrix(weighted_adjacency(adj))
    A, B = system_matrices(kp, kd, variant)
    # the held input is M q with M = slope W + shift I, read off mode_parameter (affine
    # in λ) so that the simulation and the modes cannot disagree on the protocol
    shift = float(mode_parameter(variant, 0.0))
    slope = float(mode_parameter(variant, 1.0)) - shift
    kp_send, kd_send = B[1, 0], B[1, 1]

    def held_input(x, v):
        q = kp_send * x + kd_send * v
        return slope * (W @ q) + shift * q

    intervals = np.asarray(intervals, float)
    frac = np.arange(dense) / dense if store == "dense" else np.zeros(0)
    n = np.shape(x0)[0]
    cache = {}
    if n <= DENSE_NETWORK_MAX and (frac.size + 1) * 4 * n * n <= DENSE_MAP_ENTRIES:
        # u = Q z for the stacked state z = (x, v): Q = M [k_p I, k_d I]
        Mq = slope * W.toarray() + shift * np.eye(n)
        Q = np.hstack([kp_send * Mq, kd_send * Mq])
        eye = np.eye(n)
        keep = max(1, NETWORK_MAPS_BYTES // (8 * (frac.size + 1) * 4 * n * n))
    else:
        Q = None
        keep = MAPS_CACHE

    def maps(h):
        # a replayed sequence repeats a few intervals tens of thousands of times: one
        # exponential per distinct interval (at most MAPS_CACHE kept), the same call as
        # without the cache
        hit = cache.get(h)
        if hit is None:
            E, g = input_maps(A, np.concatenate([frac * h, [h]]))
            hit = (E, g) if Q is None else _network_maps(E, g, Q, eye)
            if len(cache) < min(MAPS_CACHE, keep):
                cache[h] = hit
        return hit

    if Q is not None:
        return _simulate_dense(maps, x0, v0, intervals, frac, store)
    x = np.array(x0, float)
    v = np.array(v0, float)
    n, K = x.size, intervals.size
    t_samples = np.concatenate([[0.0], np.cumsum(intervals)])
    if store == "final":
        x_first, v_first = x.copy(), v.copy()
        for h in intervals:
            u = held_input(x, v)
            E, g = maps(h)
            x, v = (E[0, 0, 0] * x + E[0, 0, 1] * v + g[0, 0] * u,
                    E[0, 1, 0] * x + E[0, 1, 1] * v + g[0, 1] * u)
        t2 = t_samples[[0, -1]]
        xs, vs = np.stack([x_first, x]), np.stack([v_first, v])
        return Simulation(t2, xs, vs, t2, xs, vs, intervals)
    x_held = np.empty((K + 1, n))
    v_held = np.empty((K + 1, n))
    T = K * dense + 1
    t_out = np.empty(T)
    x_out = np.empty((T, n))
    v_out = np.empty((T, n))
    for k, h in enumerate(intervals):
        x_held[k], v_held[k] = x, v
        u = held_input(x, v)
        E, g = maps(h)
        # rows: offsets; each agent's [x, v] mapped by the same 2×2 E and g
        xs = E[:, 0, 0, None] * x + E[:, 0, 1, None] * v + g[:, 0, None] * u
        vs = E[:, 1, 0, None] * x + E[:, 1, 1, None] * v + g[:, 1, None] * u
        sl = slice(k * dense, (k + 1) * dense)
        t_out[sl] = t_samples[k] + frac * h
        x_out[sl], v_out[sl] = xs[:-1], vs[:-1]
        x, v = xs[-1], vs[-1]
    x_held[K], v_held[K] = x, v
    t_out[-1], x_out[-1], v_out[-1] = t_samples[-1], x, v
    return Simulation(t_out, x_out, v_out, t_samples, x_held, v_held, intervals)


def _network_maps(E, g, Q, eye):
    """The maps ``z ↦ F_s z`` of the stacked network state ``z = (x, v)`` over the
    offsets of ``E`` (shape (k, 2, 2)) and ``g`` (shape (k, 2)) with the input ``u = Q z``
    held: ``F_s = E_s ⊗ I + g_s ⊗ Q`` (shape (k, 2n, 2n))."""
    n = eye.shape[0]
    F = np.empty((E.shape[0], 2 * n, 2 * n))
    for a in range(2):
        for b in range(2):
            F[:, a * n:(a + 1) * n, b * n:(b + 1) * n] = E[:, a, b, None, None] * eye
        F[:, a * n:(a + 1) * n, :] += g[:, a, None, None] * Q
    return F


def _simulate_dense(maps, x0, v0, intervals, frac, store):
    """:func:`simulate` for small networks: one product of a dense ``(k, 2n, 2n)`` map
    with the stacked state per interval (``maps(h)``, cached by the caller)."""
    z = np.concatenate([np.asarray(x0, float), np.asarray(v0, float)])
    n, K, dense = z.size // 2, intervals.size, frac.size
    t_samples = np.concatenate([[0.0], np.cumsum(intervals)])
    if store == "final":
        first = z.copy()
        for h in intervals:
            z = maps(h)[-1] @ z
        t2 = t_samples[[0, -1]]
        zs = np.stack([first, z])
        return Simulation(t2, zs[:, :n], zs[:, n:], t2, zs[:, :n], zs[:, n:], intervals)
    held = np.empty((K + 1, 2 * n))
    out = np.empty((K * dense + 1, 2 * n))
    for k, h in enumerate(intervals):
        held[k] = z
        zs = maps(h) @ z
        out[k * dense:(k + 1) * dense] = zs[:-1]
        z = zs[-1]
    held[K] = out[-1] = z
    t_out = np.empty(K * dense + 1)
    t_out[:-1] = (t_samples[:-1, None] + frac[None, :] * intervals[:, None]).ravel()
    t_out[-1] = t_samples[-1]
    return Simulation(t_out, out[:, :n], out[:, n:], t_samples, held[:, :n], held[:, n:],
                      intervals)


def disagreement(states, pi):
    """``s − 1 πᵀ s`` for each row of ``states`` (shape (T, n))."""
    states = np.asarray(states)
    return states - (states @ np.asarray(pi))[:, None]


def initial_conditions(rng: np.random.Generator, n: int, x_range=(-5.0, 5.0),
                       v_range=(-1.0, 1.0)):
    """Uniformly drawn initial positions and velocities, shape (n,) each."""
    x0 = rng.uniform(*x_range, size=n)
    v0 = rng.uniform(*v_range, size=n)
    return x0, v0


def simulation_rng(seed: int, spec: str) -> np.random.Generator:
    """Generator for one graph's simulation: every variant shares its draws."""
    import zlib

    return np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(spec.encode())]))
