"""The consensus value (sdconsensus.analysis.consensus): the λ = 1 mode's recursion against
simulations, its dependence on the sequence, and the checks of Lemma 1 and the paper's
closed forms of β."""

import numpy as np
import pytest

from sdconsensus import graphs
from sdconsensus.analysis.consensus import (
    case1_interval_check,
    case2_check,
    case_b_check,
    consensus_prediction,
    lemma1_check,
)
from sdconsensus.simulate import initial_conditions, sampling_intervals, simulate


@pytest.mark.parametrize("variant", ["full", "position"])
def test_consensus_value_recursion_matches_simulation(rng, variant):
    adj = graphs.from_spec("paper").adjacency
    pi = graphs.spectrum(adj).pi
    x0, v0 = initial_conditions(rng, 6)
    h = sampling_intervals(rng, 1.0, 25.0)
    sim = simulate(adj, 1.0, 2.0, variant, x0, v0, h, dense=1)
    z, zd = consensus_prediction(1.0, 2.0, variant, h, x0 @ pi, v0 @ pi)
    assert z == pytest.approx(sim.x[-1] @ pi, abs=1e-12)
    assert zd == pytest.approx(sim.v[-1] @ pi, abs=1e-12)
    # and it is where the agents end up
    assert np.abs(sim.x[-1] - z).max() < 1e-2


def test_the_consensus_value_depends_on_the_sequence(rng):
    x0, v0 = initial_conditions(rng, 6)
    pi = graphs.spectrum(graphs.from_spec("paper").adjacency).pi
    a = consensus_prediction(1.0, 2.0, "full", np.full(40, 1.0), x0 @ pi, v0 @ pi)[0]
    b = consensus_prediction(1.0, 2.0, "full", np.full(80, 0.5), x0 @ pi, v0 @ pi)[0]
    assert abs(a - b) > 1e-4


def test_audit_computations():
    worst, _ = lemma1_check()
    assert 0.99 < worst < 1
    err, ours = case_b_check()
    assert err > 1.5 and ours < 1e-12  # the printed Case B value is wrong, ours is exact
    assert case2_check() > 0.5
    bmin, lower, _ = case1_interval_check()
    assert bmin < lower
