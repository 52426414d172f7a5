"""The exact synchronous simulation (sdconsensus.simulate): against solve_ivp, the modes
evolving by their interval maps, consensus reached, admissible seeded sampling, sparse and
final-only runs equal to dense ones, and the self-sampled protocol's agent equations."""
import numpy as np
import pytest
from helpers import agents_ivp as _agents_ivp
from helpers import spy
from scipy.integrate import solve_ivp

from sdconsensus import graphs
from sdconsensus.modes import SELF_SAMPLED_VARIANTS, interval_map, system_matrices
from sdconsensus.simulate import (
    disagreement,
    initial_conditions,
    sampling_intervals,
    simulate,
    simulation_rng,
)

KP, KD = 1.0, 2.0


def _network_ivp(adj, kp, kd, variant, x0, v0, intervals):
    """The sampled-data network integrated by solve_ivp, interval by interval."""
    W = graphs.weighted_adjacency(adj)
    n = len(x0)
    y = np.concatenate([x0, v0])
    for h in intervals:
        xk, vk = y[:n].copy(), y[n:].copy()
        u = kp * W @ xk + (kd * W @ vk if variant == "full" else 0)

        def f(t, z, u=u):
            return np.concatenate([z[n:], u - kp * z[:n] - kd * z[n:]])

        y = solve_ivp(f, (0, h), y, rtol=1e-11, atol=1e-12).y[:, -1]
    return y[:n], y[n:]


@pytest.mark.parametrize("variant", ["full", "position"])
def test_network_simulation_matches_solve_ivp(rng, variant):
    adj = graphs.from_spec("paper").adjacency
    x0, v0 = initial_conditions(rng, 6)
    h = sampling_intervals(rng, 1.0, 6.0)
    sim = simulate(adj, 1.0, 2.0, variant, x0, v0, h, dense=5)
    xe, ve = _network_ivp(adj, 1.0, 2.0, variant, x0, v0, h)
    np.testing.assert_allclose(sim.x[-1], xe, atol=1e-8)
    np.testing.assert_allclose(sim.v[-1], ve, atol=1e-8)
    np.testing.assert_allclose(sim.x_held[-1], xe, atol=1e-8)
    # dense output passes through the sampling instants
    np.testing.assert_allclose(sim.t[::5], sim.t_samples, atol=1e-12)
    np.testing.assert_allclose(sim.x[::5], sim.x_held, atol=1e-12)


def test_modes_evolve_by_their_interval_maps(rng):
    adj = graphs.from_spec("paper").adjacency
    sp = graphs.spectrum(adj)
    x0, v0 = initial_conditions(rng, 6)
    h = sampling_intervals(rng, 1.0, 5.0)
    sim = simulate(adj, 1.0, 2.0, "full", x0, v0, h, dense=1)
    Tinv = np.linalg.inv(sp.T)
    z, zd = Tinv @ x0, Tinv @ v0
    A, B = system_matrices(1.0, 2.0, "full")
    for i, lam in enumerate(sp.eigenvalues):
        y = np.array([z[i], zd[i]])
        for hk in h:
            y = interval_map(A, lam * B, hk) @ y
        np.testing.assert_allclose([(Tinv @ sim.x[-1])[i], (Tinv @ sim.v[-1])[i]], y, atol=1e-9)


@pytest.mark.parametrize("variant", ["full", "position"])
def test_consensus_is_reached(rng, variant):
    adj = graphs.from_spec("paper").adjacency
    pi = graphs.spectrum(adj).pi
    x0, v0 = initial_conditions(rng, 6)
    h = sampling_intervals(rng, 1.0, 60.0)
    sim = simulate(adj, 1.0, 2.0, variant, x0, v0, h, dense=1)
    dx, dv = disagreement(sim.x, pi), disagreement(sim.v, pi)
    assert np.abs(dx[0]).max() > 0.5
    assert np.abs(dx[-1]).max() < 1e-3 * np.abs(dx[0]).max()
    assert np.abs(dv[-1]).max() < 1e-3
    assert np.abs(sim.v[-1]).max() < 1e-3  # velocities go to zero


def test_sampling_intervals_are_admissible(rng):
    for law, low, high in [("uniform", 0.1, 1.0), ("uniform", 0.5, 0.5), ("periodic", None, 0.7)]:
        h = sampling_intervals(rng, 1.0, 13.3, law, low, high)
        assert np.all(h > 0) and np.all(h <= 1.0)
        assert h.sum() == pytest.approx(13.3, abs=1e-12)
    h = sampling_intervals(rng, 2.0, 100.0)
    assert h[:-1].min() >= 0.2 and h.max() <= 2.0
    with pytest.raises(ValueError, match="low <= high <= tau_bar"):
        sampling_intervals(rng, 1.0, 5.0, "uniform", 0.1, 1.5)
    with pytest.raises(ValueError, match="sampling law"):
        sampling_intervals(rng, 1.0, 5.0, "poisson")


def test_simulation_seeded_and_shared_by_variants():
    a, b = simulation_rng(7, "paper"), simulation_rng(7, "paper")
    assert np.array_equal(a.uniform(size=5), b.uniform(size=5))
    c = simulation_rng(8, "paper")
    assert not np.array_equal(simulation_rng(7, "paper").uniform(size=5), c.uniform(size=5))


def test_sparse_adjacency_gives_same_result(rng):
    from scipy import sparse

    adj = graphs.from_spec("grid:4x5").adjacency
    x0, v0 = initial_conditions(rng, 20)
    h = sampling_intervals(rng, 1.0, 4.0)
    a = simulate(adj, 1.0, 2.0, "full", x0, v0, h, dense=1)
    b = simulate(sparse.csr_matrix(adj), 1.0, 2.0, "full", x0, v0, h, dense=1)
    np.testing.assert_allclose(a.x, b.x, atol=1e-13)


@pytest.mark.parametrize("variant", SELF_SAMPLED_VARIANTS)
def test_network_simulation_matches_the_agent_equations(rng, variant):
    adj = graphs.from_spec("paper").adjacency
    x0, v0 = initial_conditions(rng, 6)
    h = sampling_intervals(rng, 1.0, 6.0)
    sim = simulate(adj, KP, KD, variant, x0, v0, h, dense=4)
    xe, ve = _agents_ivp(adj, KP, KD, variant, x0, v0, h)
    np.testing.assert_allclose(sim.x[-1], xe, atol=1e-8)
    np.testing.assert_allclose(sim.v[-1], ve, atol=1e-8)
    # the paper's protocol on the same run differs: the own state enters differently
    other = simulate(adj, KP, KD, "full" if variant == "self_sampled" else "position",
                     x0, v0, h, dense=1)
    assert np.abs(other.x[-1] - xe).max() > 1e-3
    final = simulate(adj, KP, KD, variant, x0, v0, h, store="final")
    np.testing.assert_allclose(final.x[-1], xe, atol=1e-8)


def test_the_weighted_average_follows_the_self_sampled_consensus_mode(rng):
    """The closed form of the self-sampled consensus mode (tests/test_modes.py):
    μ(h) = h, β(h) = 1."""
    # the π-weighted average of the simulation follows it
    adj = graphs.from_spec("paper").adjacency
    pi = graphs.spectrum(adj).pi
    x0, v0 = initial_conditions(rng, 6)
    iv = sampling_intervals(rng, 1.0, 5.0)
    sim = simulate(adj, KP, KD, "self_sampled", x0, v0, iv, dense=1)
    assert sim.v[-1] @ pi == pytest.approx(v0 @ pi, abs=1e-9)
    assert sim.x[-1] @ pi == pytest.approx(x0 @ pi + 5.0 * (v0 @ pi), abs=1e-8)


def test_final_only_simulation_matches_dense(rng):
    adj = graphs.sparse_from_spec("watts_strogatz:300:6:0.1:1")
    x0, v0 = initial_conditions(rng, 300)
    h = sampling_intervals(rng, 1.0, 30.0)
    full = simulate(adj, 1.0, 2.0, "full", x0, v0, h, dense=1)
    final = simulate(adj, 1.0, 2.0, "full", x0, v0, h, store="final")
    np.testing.assert_allclose(final.x[-1], full.x[-1], atol=1e-12)
    np.testing.assert_allclose(final.v[-1], full.v[-1], atol=1e-12)
    assert final.x.shape == (2, 300)


@pytest.mark.parametrize("store", ["dense", "final"])
def test_repeated_intervals_use_kept_maps_with_unchanged_results(monkeypatch, rng, store):
    """A replayed sequence (few distinct intervals, many times over) takes each interval's
    maps from the simulation's cache: the states are bit for bit those computed without
    it, and a full cache only stops keeping new intervals."""
    import sdconsensus.simulate as sim

    adj = graphs.from_spec("paper").adjacency
    x0, v0 = initial_conditions(rng, 6)
    h = np.tile([0.9, 0.01, 0.01, 0.3], 50)
    calls = spy(monkeypatch, sim, "input_maps", lambda A, s: len(s))
    kept = simulate(adj, KP, KD, "position", x0, v0, h, dense=3, store=store)
    assert len(calls) == 3  # one per distinct interval
    monkeypatch.setattr(sim, "MAPS_CACHE", 0)
    calls.clear()
    fresh = simulate(adj, KP, KD, "position", x0, v0, h, dense=3, store=store)
    assert len(calls) == h.size
    for a, b in [(kept.x, fresh.x), (kept.v, fresh.v), (kept.t, fresh.t)]:
        assert np.array_equal(a, b)
    assert calls[0] == (1 if store == "final" else 4)  # offsets: dense points and the end


@pytest.mark.parametrize("store", ["dense", "final"])
@pytest.mark.parametrize("variant", ["full", "position", "self_sampled",
                                     "self_sampled_position"])
def test_small_network_dense_maps_agree_with_the_per_agent_path(monkeypatch, rng, variant,
                                                                store):
    """A network of at most DENSE_NETWORK_MAX agents steps by one dense map of its whole
    state; with the threshold at 0 the same run takes the per-agent path (sparse product,
    2 × 2 maps): the two agree to rounding, times and held states included."""
    import sdconsensus.simulate as sim

    adj = graphs.from_spec("ring:7").adjacency
    x0, v0 = initial_conditions(rng, 7)
    h = np.concatenate([sampling_intervals(rng, 1.0, 10.0), np.tile([0.4, 1e-3], 300)])
    built = spy(monkeypatch, sim, "_network_maps")
    dense = sim.simulate(adj, KP, KD, variant, x0, v0, h, dense=4, store=store)
    assert len(built) == np.unique(h).size  # the dense path, one map per interval
    monkeypatch.setattr(sim, "DENSE_NETWORK_MAX", 0)
    agents = sim.simulate(adj, KP, KD, variant, x0, v0, h, dense=4, store=store)
    assert len(built) == np.unique(h).size  # and not on the per-agent path
    assert dense.x.shape == agents.x.shape == ((h.size * 4 + 1, 7) if store == "dense"
                                               else (2, 7))
    for a, b in [(dense.x, agents.x), (dense.v, agents.v), (dense.x_held, agents.x_held),
                 (dense.v_held, agents.v_held)]:
        scale = np.abs(b).max()
        assert scale > 0.1  # not a run that decayed to nothing
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale)
    assert np.array_equal(dense.t, agents.t)
    assert np.array_equal(dense.t_samples, agents.t_samples)



def test_large_maps_take_the_per_agent_path(monkeypatch, rng):
    """32 agents recorded at 20 points an interval would need maps of 21 × 64 × 64 entries
    per interval: above DENSE_MAP_ENTRIES, so the per-agent path runs."""
    import sdconsensus.simulate as sim

    built = spy(monkeypatch, sim, "_network_maps")
    adj = graphs.from_spec("ring:32").adjacency
    x0, v0 = initial_conditions(rng, 32)
    h = sampling_intervals(rng, 1.0, 5.0)
    sim.simulate(adj, KP, KD, "full", x0, v0, h, dense=20)
    assert built == []
    sim.simulate(adj, KP, KD, "full", x0, v0, h, dense=1)
    assert len(built) == np.unique(h).size


def test_dense_network_maps_kept_within_their_byte_budget(monkeypatch, rng):
    """The dense maps are kept up to NETWORK_MAPS_BYTES: with room for one interval's
    maps only, a sequence of two distinct intervals recomputes the second one each time
    and gives the same states bit for bit."""
    import sdconsensus.simulate as sim

    adj = graphs.from_spec("paper").adjacency
    x0, v0 = initial_conditions(rng, 6)
    h = np.tile([0.9, 0.01], 20)
    calls = spy(monkeypatch, sim, "input_maps", lambda A, s: len(s))
    roomy = sim.simulate(adj, KP, KD, "full", x0, v0, h, dense=2)
    assert len(calls) == 2
    calls.clear()
    one_map = 8 * 3 * 4 * 6 * 6  # offsets (2 dense points and the end) × (2n)² doubles
    monkeypatch.setattr(sim, "NETWORK_MAPS_BYTES", one_map)
    tight = sim.simulate(adj, KP, KD, "full", x0, v0, h, dense=2)
    assert len(calls) == 1 + 20  # the first interval kept, the second recomputed
    assert np.array_equal(roomy.x, tight.x) and np.array_equal(roomy.v, tight.v)
