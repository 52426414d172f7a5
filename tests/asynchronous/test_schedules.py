"""Per-agent sampling laws and periodic schedules (sdconsensus.asynchronous.schedules): the
intervals are admissible and cover the horizon, and the exact rate of a periodic schedule
reproduces the synchronous bounds and decays arbitrarily slowly for unequal fast periods."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sdconsensus import asynchronous as asy
from sdconsensus import graphs

KP, KD = 1.0, 2.0
PAPER = graphs.from_spec("paper").adjacency
PI = graphs.spectrum(PAPER).pi


@settings(max_examples=40, deadline=None)
@given(law=st.sampled_from(asy.ASYNC_LAWS), n=st.integers(1, 7),
       tau_bar=st.floats(0.05, 3.0), horizon=st.floats(0.1, 30.0), seed=st.integers(0, 2**31),
       low_frac=st.floats(0.05, 1.0))
def test_intervals_admissible_and_cover_the_horizon(law, n, tau_bar, horizon, seed, low_frac):
    iv = asy.async_intervals(np.random.default_rng(seed), n, tau_bar, horizon, law,
                             low=low_frac * tau_bar)
    assert len(iv) == n
    for h in iv:
        assert np.all(h > 0) and np.all(h <= tau_bar * (1 + 1e-12))
        ends = np.cumsum(h)  # the instants, as the simulator forms them
        assert ends[-1] >= horizon and (h.size == 1 or ends[-2] < horizon)
    if law == "periodic":  # all in phase: one shared sequence
        assert all(np.array_equal(h, iv[0]) for h in iv)


def test_periodic_schedule_rate_reproduces_the_synchronous_bounds():
    sync = [np.array([0.0])] * 6
    pos = asy.periodic_schedule_rate(PAPER, KP, KD, "position", sync, 1.0)
    # the exact synchronous network bound at tau_bar = 1 (binding mode lambda_2, h = 1)
    assert pos["rate"] == pytest.approx(0.174546, abs=2e-6)
    full = asy.periodic_schedule_rate(PAPER, KP, KD, "full", sync, 1.0)
    # synchronous full: the consensus velocity decays like beta(1) = 2/e, unseen by the
    # disagreement, whose slowest mode at h = 1 is lambda = -0.90 (0.3218)
    assert full["rate"] == pytest.approx(-np.log(2 / np.e), abs=1e-9)
    assert full["disagreement_rate"] == pytest.approx(0.32182, abs=1e-4)


def test_full_variant_decays_arbitrarily_slowly_under_fast_unequal_broadcasts():
    """Periods h and 2h: the rate falls like k_p πᵀh/2 and the disagreement sees it."""
    rates = []
    for h in (0.1, 0.02):
        inst = [np.array([0.0, h]) if j % 2 == 0 else np.array([0.0]) for j in range(6)]
        r = asy.periodic_schedule_rate(PAPER, KP, KD, "full", inst, 2 * h)
        periods = np.array([h if j % 2 == 0 else 2 * h for j in range(6)])
        assert r["max_gap"] == pytest.approx(2 * h)
        assert r["disagreement_rate"] == pytest.approx(r["rate"], rel=1e-9)
        assert r["rate"] == pytest.approx(KP * PI @ periods / 2, rel=0.12)
        rates.append(r["rate"])
    assert rates[1] < 0.016 < 0.06 < rates[0]


def test_the_networks_part_of_a_rate_is_shared_only_by_its_own_network():
    """The schedule-independent part (consensus complement, disagreement projection,
    broadcast vector) is computed once per network and gains: interleaving two graphs,
    two gains and both variants gives the rates of each computed on its own, it is
    read-only, and the consensus complement is orthonormal and orthogonal to consensus."""
    from sdconsensus.asynchronous import schedules

    ring = graphs.from_spec("ring:6").adjacency
    inst = [np.array([0.0, 0.3 + 0.05 * j]) for j in range(6)]
    cases = [(PAPER, 1.0, 2.0, "full"), (ring, 1.0, 2.0, "full"), (PAPER, 2.0, 1.0, "full"),
             (PAPER, 1.0, 2.0, "position"), (ring, 2.0, 1.0, "position")]
    alone = []
    for case in cases:
        schedules._cached_network.cache_clear()
        alone.append(asy.periodic_schedule_rate(*case, inst, 1.2))
    schedules._cached_network.cache_clear()
    for _ in range(2):
        for case, want in zip(cases, alone, strict=True):
            assert asy.periodic_schedule_rate(*case, inst, 1.2) == want
    assert schedules._cached_network.cache_info().currsize == len(cases)
    net = schedules._network(PAPER, 1.0, 2.0, "full")
    with pytest.raises(ValueError, match="read-only"):
        net.Cq[0, 0] = 1.0
    fixed = np.concatenate([np.tile([1.0, 0.0], 6), np.full(6, 1.0)])
    np.testing.assert_allclose(net.Cq @ net.Cq.T, np.eye(17), atol=1e-12)
    np.testing.assert_allclose(net.Cq @ fixed, 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="square"):
        schedules._network(np.ones((2, 3)), 1.0, 2.0, "full")
