import numpy as np
import pandas as pd
import pytest

from sdconsensus import families, graphs
from sdconsensus.analysis.consensus import (
    case1_interval_check,
    case2_check,
    case_b_check,
    consensus_prediction,
    lemma1_check,
)
from sdconsensus.analysis.decay import LAWS, fit_decay, monte_carlo
from sdconsensus.modes import system_matrices
from sdconsensus.settings import EvidenceSettings
from sdconsensus.simulate import initial_conditions, sampling_intervals, simulate


def test_fit_recovers_a_known_rate(rng):
    t = np.linspace(0, 40, 400)
    y = 3.0 * np.exp(-0.27 * t) * np.exp(0.01 * rng.standard_normal(t.size))
    y[300:] = 1e-14  # a floor the window must drop
    fit = fit_decay(t, y)
    assert fit["rate"] == pytest.approx(0.27, abs=3 * fit["stderr"] + 1e-4)
    assert fit["t_end"] < t[300] and fit["t_start"] > 0 and fit["residual"] < 0.05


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


def test_no_sound_certificate_beats_monte_carlo():
    adj = graphs.from_spec("paper").adjacency
    sp = graphs.spectrum(adj)
    for variant in ("full", "position"):
        ev = EvidenceSettings(runs=2, seed=5, horizon=60.0, low=0.1, high=1.0)
        rows = pd.DataFrame(monte_carlo(adj, sp.pi, sp.eigenvalues, variant, ev))
        assert set(rows["law"]) == set(LAWS) and len(rows) == 6
        A, B = system_matrices(1.0, 2.0, variant)
        derived = families.make("derived", A, B, 1.0)
        alpha = min(derived.max_alpha(lam).alpha for lam in sp.eigenvalues[1:])
        lifted_fam = families.make("lifted", A, B, 1.0)
        lifted = min(lifted_fam.max_alpha(lam).alpha for lam in sp.eigenvalues[[1, -1]])
        floor = (rows["rate"] + 3 * rows["stderr"]).min()
        assert alpha <= floor and lifted <= floor
        worst = rows[rows["law"] == "worst"]
        assert np.all(np.abs(worst["rate"] - worst["exact_rate"]) < 0.02)
