"""Stage ``asynchronous`` (sdconsensus.stages.async_jobs): the asynchronous experiment of one
graph and variant (runs, slowest schedule, certificate when attempted, one dense run for the
figure), and the asynchronous table and figures."""

import numpy as np
import pandas as pd
import pytest
from helpers import table_paths

from sdconsensus import io
from sdconsensus.asynchronous import async_monte_carlo, async_upper_bound
from sdconsensus.settings import AsyncSettings
from sdconsensus.stages import async_jobs, graph_jobs

#: one short run per law, the schedule search without extra starts, no certificate: the
#: job's files, not the experiment (tests/asynchronous/test_experiment.py), are under test
SETTINGS = AsyncSettings(laws=("uniform", "fast"), runs=1, horizon=10.0, bound_starts=0,
                         certify=False)


def test_experiment_files_and_table(tmp_path, saved):
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="ring:4",
                     graph="ring-4")
    out = {k: str(tmp_path / f"a.{k}") for k in ("csv", "json", "npz")}
    async_jobs.asynchronous(graph_json=str(tmp_path / "g.json"), table=out["csv"],
                            json=out["json"], npz=out["npz"], asynchronous=SETTINGS,
                            graph="ring-4", variant="position")
    runs = pd.read_csv(out["csv"])
    rec = io.read_json(out["json"])
    adj = np.array(io.read_json(tmp_path / "g.json")["adjacency"], float)
    # the stored runs and schedule are the library's, seeded the same way
    assert list(runs["law"]) == ["uniform", "fast"]
    mc = async_monte_carlo(adj, "position", SETTINGS, spec="ring:4")
    np.testing.assert_allclose(runs["rate"], [r["rate"] for r in mc], rtol=1e-12)
    slowest = async_upper_bound(adj, 1.0, 2.0, "position", 1.0, np.random.default_rng(
        [SETTINGS.seed, 1]), starts=0, key="disagreement_rate")
    assert rec["slowest_schedule_rate"] == pytest.approx(slowest["rate"])
    assert rec["certified"] is None and rec["certified_attempted"] is False
    assert rec["empirical_min"] == pytest.approx(runs["rate"].min())
    sim = io.read_npz(out["npz"])
    assert sim["x"].shape[1] == 4 and sim["t"][-1] == pytest.approx(10.0)

    certs = tmp_path / "certs.csv"
    pd.DataFrame(dict(graph=["ring:4"], kp=[1.0], kd=[2.0], tau_bar=[1.0],
                      variant=["position"], best_alpha=[0.3], upper_bound=[0.4])).to_csv(
        certs, index=False)
    tables_out = table_paths(tmp_path, "asynchronous")
    decay_fig = [str(tmp_path / "d.pdf"), str(tmp_path / "d.png")]
    states = [str(tmp_path / "s.pdf"), str(tmp_path / "s.png")]
    async_jobs.asynchronous_table(tables=[out["csv"]], records=[out["json"]], npz=[out["npz"]],
                                  certificates=str(certs), tables_out=tables_out,
                                  decay_figure=decay_fig, states_figures=states,
                                  style={"dpi": 40})
    row = pd.read_csv(tables_out[0]).iloc[0]
    assert row["runs"] == 2 and row["sync_best"] == 0.3
    assert row["empirical_min"] == pytest.approx(runs["rate"].min())
    assert set(saved) == set(decay_fig + states)
    assert "graph ring:4" in saved[states[0]]._suptitle.get_text()
