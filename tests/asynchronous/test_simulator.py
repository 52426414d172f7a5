"""The asynchronous protocol's exact event-driven simulator (sdconsensus.asynchronous.simulator):
against solve_ivp between events, the synchronous protocol when every agent samples alike,
seeded, linear and invariant under a common shift."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from sdconsensus import asynchronous as asy
from sdconsensus import graphs
from sdconsensus.simulate import initial_conditions, sampling_intervals, simulate

KP, KD = 1.0, 2.0
PAPER = graphs.from_spec("paper").adjacency


def _ivp_reference(adj, variant, x0, v0, intervals, horizon):
    """solve_ivp between events, each neighbour's last broadcast held (the definition)."""
    W = graphs.weighted_adjacency(adj)
    n = W.shape[0]
    inst = asy.broadcast_instants(intervals, horizon)
    events = np.unique(np.concatenate(inst + [[horizon]]))
    y = np.concatenate([x0, v0])
    held = np.zeros((n, 2))
    out = [y.copy()]
    kd_send = KD if variant == "full" else 0.0
    for a, b in zip(events[:-1], events[1:], strict=True):
        for j in range(n):
            if np.any(inst[j] == a):
                held[j] = y[j], y[n + j]
        u = KP * (W @ held[:, 0]) + kd_send * (W @ held[:, 1])

        def rhs(_t, z, u=u):
            return np.concatenate([z[n:], -KP * z[:n] - KD * z[n:] + u])

        y = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
        out.append(y.copy())
    return events, np.array(out)


@pytest.mark.parametrize("variant", ["full", "position"])
def test_simulator_matches_solve_ivp(variant):
    adj = graphs.from_spec("ring:4").adjacency
    rng = np.random.default_rng(7)
    x0, v0 = initial_conditions(rng, 4)
    iv = asy.async_intervals(rng, 4, 1.0, 6.0, "uniform")
    sim = asy.simulate_async(adj, KP, KD, variant, x0, v0, iv, 6.0, dense=1)
    t_ref, y_ref = _ivp_reference(adj, variant, x0, v0, iv, 6.0)
    assert sim.t_events.size == t_ref.size > 12  # the agents' instants are interleaved
    np.testing.assert_allclose(sim.t_events, t_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(sim.x_events, y_ref[:, :4], rtol=0, atol=1e-8)
    np.testing.assert_allclose(sim.v_events, y_ref[:, 4:], rtol=0, atol=1e-8)


@pytest.mark.parametrize("variant", ["full", "position"])
def test_identical_sequences_are_the_synchronous_protocol(variant):
    rng = np.random.default_rng(3)
    x0, v0 = initial_conditions(rng, 6)
    h = sampling_intervals(rng, 1.0, 25.0)
    ref = simulate(PAPER, KP, KD, variant, x0, v0, h, dense=3)
    sim = asy.simulate_async(PAPER, KP, KD, variant, x0, v0, [h] * 6, 25.0, dense=3)
    np.testing.assert_allclose(sim.t, ref.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.x, ref.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.v, ref.v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.t_events, ref.t_samples, rtol=0, atol=1e-12)


def test_same_seed_same_arrays():
    def run(seed):
        rng = np.random.default_rng(seed)
        x0, v0 = initial_conditions(rng, 6)
        iv = asy.async_intervals(rng, 6, 1.0, 20.0, "uniform")
        return asy.simulate_async(PAPER, KP, KD, "full", x0, v0, iv, 20.0, dense=2)

    a, b, c = run(11), run(11), run(12)
    for key, val in a.arrays().items():
        np.testing.assert_array_equal(val, b.arrays()[key])
    assert not np.array_equal(a.t_events, c.t_events)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), law=st.sampled_from(asy.ASYNC_LAWS),
       variant=st.sampled_from(asy.VARIANTS), shift=st.floats(-10.0, 10.0),
       scale=st.floats(-3.0, 3.0))
def test_linear_and_invariant_under_a_common_shift(seed, law, variant, shift, scale):
    """The map is linear and consensus equilibria (x = c·1, v = 0) are fixed."""
    adj = graphs.from_spec("path:4").adjacency
    rng = np.random.default_rng(seed)
    x1, v1 = initial_conditions(rng, 4)
    x2, v2 = initial_conditions(rng, 4)
    iv = asy.async_intervals(rng, 4, 1.0, 8.0, law)

    def run(x, v):
        return asy.simulate_async(adj, KP, KD, variant, x, v, iv, 8.0, dense=2)

    s1, s2 = run(x1, v1), run(x2, v2)
    combo = run(scale * x1 + x2, scale * v1 + v2)
    np.testing.assert_allclose(combo.x, scale * s1.x + s2.x, atol=1e-10)
    np.testing.assert_allclose(combo.v, scale * s1.v + s2.v, atol=1e-10)
    shifted = run(x1 + shift, v1)
    np.testing.assert_allclose(shifted.x, s1.x + shift, atol=1e-10)
    np.testing.assert_allclose(shifted.v, s1.v, atol=1e-10)
    # every agent's broadcasts are events, and nothing else is
    ev = set(sim_t for sim_t in s1.t_events[:-1])
    assert ev == set(np.concatenate(s1.broadcasts))
