"""Monte Carlo decay (sdconsensus.analysis.decay): the fitted rate of a known decay, the
runs of each sampling law against sound certificates, the periodic runs' fit taken apart
mode by mode, the worst sequence the runs replay, and the decay table."""

import numpy as np
import pandas as pd
import pytest

from sdconsensus import families, graphs
from sdconsensus.analysis.bounds import parse_sequence, sequence_rate
from sdconsensus.analysis.decay import (
    DECAY_COLUMNS,
    LAWS,
    decay_table,
    fit_decay,
    monte_carlo,
    periodic_fit_modes,
    stored_worst_sequence,
    worst_network_sequence,
)
from sdconsensus.modes import system_matrices
from sdconsensus.settings import EvidenceSettings, SearchSettings


def test_fit_recovers_a_known_rate(rng):
    t = np.linspace(0, 40, 400)
    y = 3.0 * np.exp(-0.27 * t) * np.exp(0.01 * rng.standard_normal(t.size))
    y[300:] = 1e-14  # a floor the window must drop
    fit = fit_decay(t, y)
    assert fit["rate"] == pytest.approx(0.27, abs=3 * fit["stderr"] + 1e-4)
    assert fit["t_end"] < t[300] and fit["t_start"] > 0 and fit["residual"] < 0.05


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


def test_periodic_fit_taken_apart_reproduces_the_simulated_fit():
    """The mode-by-mode recomputation gives the Monte Carlo fit; a longer window tends to
    the exact rate of periodic sampling, which is the smallest mode rate."""
    from sdconsensus.modes import interval_map, system_matrices

    g = graphs.from_spec("paper")
    sp = graphs.spectrum(g.adjacency)
    seed, runs, horizon = 20140601, 2, 60.0
    ev = EvidenceSettings(runs=runs, seed=seed, horizon=horizon, low=0.1, high=1.0)
    lines = []
    rows = monte_carlo(g.adjacency, sp.pi, sp.eigenvalues, "full", ev, worst=(0.3, "1"),
                       progress=lines.append)
    # one progress line per run, with that run's fitted rates
    assert [line.split(":")[0] for line in lines] == ["run 1/2", "run 2/2"]
    assert f"{rows[-1]['rate']:.4f}" in lines[-1]
    per = [r for r in rows if r["law"] == "periodic"]
    fit = periodic_fit_modes(g.adjacency, 1.0, 2.0, 1.0, "full", runs, seed,
                             per[0]["t_start"], per[0]["t_end"])
    for r, f in zip(per, fit["runs"], strict=True):
        assert f["window_rate"] == pytest.approx(r["rate"], abs=1e-9)
        assert fit["slowest_rate"] < f["long_rate"] < f["window_rate"]
        assert f["long_rate"] == pytest.approx(fit["slowest_rate"], rel=5e-3)
        assert 0 < f["share_start"] < 1 and 0 < f["share_end"] <= 1
    A, B = system_matrices(1.0, 2.0, "full")
    exact = min(-np.log(max(abs(np.linalg.eigvals(interval_map(A, lam * B, 1.0))))) for lam
                in sp.eigenvalues[1:])
    assert fit["slowest_rate"] == pytest.approx(exact, abs=1e-12)
    assert fit["slowest_rate"] < fit["next_rate"]


def test_the_worst_stored_sequence_is_the_slowest_mode_of_its_gains():
    table = pd.DataFrame(dict(kp=[1.0, 1.0, 2.0], kd=2.0, tau_bar=1.0,
                              upper_bound=[0.3, 0.2, 0.1], worst_sequence=["1", "0.5*2;1", "1"]))
    assert stored_worst_sequence(table, 1.0, 2.0, 1.0) == (0.2, "0.5*2;1")
    assert stored_worst_sequence(table, 3.0, 2.0, 1.0) is None
    # searching instead: the smallest mode bound of the graph, with its sequence and mode
    lams = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues
    search = SearchSettings(n_grid=50, sequence_length=1, search_length=0)
    rate, text, lam = worst_network_sequence(lams, 1.0, 2.0, 1.0, "position", search)
    A, B = system_matrices(1.0, 2.0, "position")
    assert rate == pytest.approx(sequence_rate(A, lam * B, parse_sequence(text)), abs=1e-12)
    assert rate == pytest.approx(0.174546, abs=1e-5)  # the network bound at τ̄ = 1 s


def test_decay_table_is_sorted_and_has_its_columns():
    def frame(variant):
        rows = [dict({c: 0.0 for c in DECAY_COLUMNS}, graph="paper", variant=variant, law=law,
                     run=r, extra=1) for law in ("worst", "uniform") for r in (1, 0)]
        return pd.DataFrame(rows)

    df = decay_table([frame("position"), frame("full")])
    assert list(df.columns) == DECAY_COLUMNS  # the extra column is dropped
    assert list(zip(df["variant"], df["law"], df["run"], strict=True))[:3] == [
        ("full", "uniform", 0), ("full", "uniform", 1), ("full", "worst", 0)]


def test_the_limit_h_to_0_is_replayed_as_a_sequence_with_its_own_rate():
    """A stored worst sequence ``0`` (the limit h -> 0) is no sequence: the Monte Carlo
    replays constant sampling at tau_bar/1000 and reports that sequence's exact rate."""
    from sdconsensus import graphs
    from sdconsensus.analysis import bounds
    from sdconsensus.modes import distinct_modes, mode_parameter, system_matrices

    g = graphs.from_spec("paper")
    sp = graphs.spectrum(g.adjacency)
    ev = EvidenceSettings(runs=1, horizon=10.0, low=0.1, high=1.0)
    rows = monte_carlo(g.adjacency, sp.pi, sp.eigenvalues, "self_sampled_position", ev,
                       worst=(0.2103863, "0"))
    worst = [r for r in rows if r["law"] == "worst"][0]
    assert worst["sequence"] == "0.001" and worst["intervals"] >= 10000
    A, B = system_matrices(1.0, 2.0, "self_sampled_position")
    lams, _ = distinct_modes(sp.eigenvalues)
    want = min(bounds.sequence_rate(A, mode_parameter("self_sampled_position", x) * B, [1e-3])
               for x in lams)
    assert worst["exact_rate"] == pytest.approx(want, abs=1e-12)
    assert want > 0.2103863  # just above the limit it stands for
