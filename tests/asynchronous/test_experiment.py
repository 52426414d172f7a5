"""The asynchronous experiment (sdconsensus.asynchronous.experiment): Monte Carlo runs seeded
per law and run, the table's row counting runs below the certificate, and the fitted decay
of a run."""

import numpy as np
import pandas as pd
import pytest

from sdconsensus import asynchronous as asy
from sdconsensus import graphs
from sdconsensus.settings import AsyncSettings


def test_monte_carlo_is_seeded_per_law_and_run():
    """Same seed, same rates; adding a law leaves the other laws' draws unchanged."""
    g = graphs.from_spec("ring:4")
    s = AsyncSettings(laws=("uniform",), runs=2, seed=7, horizon=20.0, low=0.1, high=1.0)
    one = asy.async_monte_carlo(g.adjacency, "position", s, spec="ring:4")
    two = asy.async_monte_carlo(g.adjacency, "position", s.replace(laws=("uniform", "fast")),
                                spec="ring:4")
    assert [r["rate"] for r in one] == [r["rate"] for r in two if r["law"] == "uniform"]
    other = asy.async_monte_carlo(g.adjacency, "position", s.replace(seed=8), spec="ring:4")
    assert [r["rate"] for r in one] != [r["rate"] for r in other]
    assert all(r["events"] > 0 and np.isfinite(r["rate"]) for r in two)


def test_summary_row_counts_runs_below_the_certificate():
    runs = pd.DataFrame(dict(graph="g", variant="position", law=["uniform", "fast", "fast"],
                             rate=[0.20, 0.15, 0.30]))
    certs = pd.DataFrame(dict(graph=["g"], kp=[1.0], kd=[2.0], tau_bar=[1.0],
                              variant=["position"], best_alpha=[0.17], upper_bound=[0.18]))
    rec = dict(graph="g", variant="position", kp=1.0, kd=2.0, tau_bar=1.0, certified=0.16,
               slowest_schedule_rate=0.17)
    row = asy.summary_row(rec, runs, certs)
    assert row["below_certificate"] == 1 and row["empirical_min"] == 0.15
    assert row["empirical_min_law"] == "fast" and row["sync_best"] == 0.17
    assert asy.summary_row(dict(rec, certified=None), runs, certs)[
        "below_certificate"] is None


def test_disagreement_norm_ignores_the_consensus():
    rng = np.random.default_rng(1)
    pi = np.array([0.2, 0.3, 0.5])
    x, v = rng.standard_normal((7, 3)), rng.standard_normal((7, 3))
    # shifting every agent by the same amount (a consensus motion) changes nothing
    shifted = asy.disagreement_norm(x + rng.standard_normal((7, 1)), v + 2.0, pi)
    np.testing.assert_allclose(shifted, asy.disagreement_norm(x, v, pi), rtol=1e-12)
    # and it is the norms of the states less their π-weighted means, computed here
    ex, ev = x - (x @ pi)[:, None], v - (v @ pi)[:, None]
    np.testing.assert_allclose(asy.disagreement_norm(x, v, pi),
                               np.linalg.norm(ex, axis=1) + np.linalg.norm(ev, axis=1),
                               rtol=1e-12)


def test_experiment_attempts_the_certificate_only_on_small_graphs():
    adj = graphs.from_spec("ring:4").adjacency
    s = AsyncSettings(laws=("uniform",), runs=1, horizon=10.0, bound_starts=0,
                      certify_max_agents=3)
    lines = []
    exp = asy.async_experiment(adj, "position", s, spec="ring:4", progress=lines.append)
    assert exp["certified"] is None and exp["certified_attempted"] is False
    # progress: the Monte Carlo and the search, no certificate line (none attempted)
    assert len(lines) == 2 and lines[0].startswith("1 Monte Carlo runs")
    assert f"{exp['slowest_schedule_rate']:.6f}" in lines[1]
    assert [r["rate"] for r in exp["rows"]] == [
        r["rate"] for r in asy.async_monte_carlo(adj, "position", s, spec="ring:4")]
    # the slowest schedule found is periodic and no faster than the synchronous protocol at
    # τ̄ (every agent broadcasting together every τ̄ is one of the schedules)
    sync = asy.periodic_schedule_rate(adj, 1.0, 2.0, "position", [np.array([0.0])] * 4, 1.0)
    assert exp["slowest_schedule_rate"] <= sync["disagreement_rate"] + 1e-9
    assert 0 < exp["slowest_schedule_period"] <= 4.0


def test_experiment_reports_every_certificate_solve():
    """A certificate search takes seconds a solve on six agents: each solve is one progress
    line, and the largest α the lines call certified is the experiment's certificate."""
    adj = graphs.from_spec("path:3").adjacency
    s = AsyncSettings(laws=("uniform",), runs=1, horizon=10.0, bound_starts=0, tol=1e-2)
    lines = []
    exp = asy.async_experiment(adj, "position", s, spec="path:3", progress=lines.append)
    assert exp["certified_attempted"] and exp["certified"] is not None
    solves = [ln for ln in lines if ln.startswith("  alpha=")]
    assert len(solves) >= 2  # started below the slowest schedule, bracketed to 1e-2
    certified = [float(ln.split("=")[1].split(":")[0]) for ln in solves
                 if ": certified" in ln]
    assert max(certified) == pytest.approx(exp["certified"], abs=5e-7)
    assert any("not certified" in ln for ln in solves)
    assert lines[-1].startswith("certificate: ") and lines.index(solves[-1]) == len(lines) - 2
