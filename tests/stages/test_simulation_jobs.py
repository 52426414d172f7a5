"""Stage ``simulate`` (sdconsensus.stages.simulation_jobs): one seeded simulation of a graph
and variant, its arrays byte-identical for the same seed."""

import numpy as np
import pytest

from sdconsensus import io
from sdconsensus.settings import SimulationSettings
from sdconsensus.stages import simulation_jobs as simulate

# one worker computes the shared tables (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("paper_tables")


def test_simulation_job_is_deterministic(tmp_path, paper_tables):
    d, _, _ = paper_tables
    sim = SimulationSettings(horizon=10.0, dense=5, low=0.1, high=1.0)
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        simulate.simulate(graph_json=str(d / "paper.json"), npz=str(tmp_path / f"{name}.npz"),
                          simulation=sim.replace(seed=seed), graph="paper", variant="full")
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    a, c = io.read_npz(tmp_path / "a.npz"), io.read_npz(tmp_path / "c.npz")
    assert not np.array_equal(a["x"][0], c["x"][0])
    assert np.all(np.diff(a["t_samples"]) <= 1.0) and np.all(np.diff(a["t_samples"]) > 0)


def test_simulation_job_is_the_seeded_library_run(tmp_path, paper_tables):
    """The stored arrays are those of the library's run from the graph's own seeded stream
    (initial states, then intervals), with the graph's π beside them."""
    from sdconsensus import simulate as sim_lib

    d, _, _ = paper_tables
    g = io.read_json(d / "paper.json")
    s = SimulationSettings(horizon=10.0, dense=2, seed=7)
    simulate.simulate(graph_json=str(d / "paper.json"), npz=str(tmp_path / "s.npz"),
                      simulation=s, graph="paper", variant="position")
    z = io.read_npz(tmp_path / "s.npz")
    rng = sim_lib.simulation_rng(7, "paper")
    x0, v0 = sim_lib.initial_conditions(rng, 6, s.x_range, s.v_range)
    h = sim_lib.sampling_intervals(rng, 1.0, 10.0, "uniform", 0.1, 1.0)
    ref = sim_lib.simulate(np.array(g["adjacency"], float), 1.0, 2.0, "position", x0, v0, h,
                           dense=2).arrays()
    assert set(z) == set(ref) | {"pi"}
    for key, value in ref.items():
        np.testing.assert_array_equal(z[key], value)
    np.testing.assert_array_equal(z["pi"], g["pi"])
    assert z["intervals"].sum() == pytest.approx(10.0) and z["intervals"].max() <= 1.0
