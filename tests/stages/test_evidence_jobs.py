"""Stage ``evidence`` (sdconsensus.stages.evidence_jobs): the Monte Carlo decay runs of one
graph and variant, the decay table and figure, the consensus value against simulations and
the claims audit table."""

import json

import numpy as np
import pandas as pd
import pytest
from helpers import table_paths

from sdconsensus import io
from sdconsensus.analysis.bounds import parse_sequence, sequence_rate
from sdconsensus.analysis.decay import DECAY_COLUMNS, LAWS
from sdconsensus.modes import system_matrices
from sdconsensus.settings import EvidenceSettings, SearchSettings, SimulationSettings
from sdconsensus.stages import bound_jobs, evidence_jobs, graph_jobs, simulation_jobs

#: constant and short periodic sequences only: the worst sequence the runs replay is the
#: bounds table's, whatever the search that found it
SEARCH = SearchSettings(n_grid=50, sequence_length=1, search_length=0)
EVIDENCE = EvidenceSettings(runs=1, horizon=10.0)


@pytest.fixture
def graph(tmp_path):
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="paper",
                     graph="paper")
    return str(tmp_path / "g.json")


def test_decay_runs_replay_the_stored_worst_sequence(graph, tmp_path, saved):
    bounds_table = str(tmp_path / "bounds.csv")
    bound_jobs.bounds(graph_json=graph, table=bounds_table, kp=[1.0], kd=[2.0], tau_bar=[1.0],
                      search=SEARCH, graph="paper", variant="full")
    table = tmp_path / "decay.csv"
    evidence_jobs.decay(graph_json=graph, bounds_table=bounds_table, table=str(table),
                        evidence=EVIDENCE, search=SEARCH, graph="paper", variant="full")
    df = pd.read_csv(table, dtype={"sequence": str})
    assert list(df["law"]) == list(LAWS) and set(df["run"]) == {0}
    assert (df["graph"] == "paper").all() and (df["variant"] == "full").all()
    worst = df.set_index("law").loc["worst"]
    # the exact rate of the replayed sequence is the network bound of the stored table
    stored = pd.read_csv(bounds_table, dtype={"worst_sequence": str})
    lowest = stored.loc[stored["upper_bound"].idxmin()]
    assert worst["sequence"] == lowest["worst_sequence"]
    A, B = system_matrices(1.0, 2.0, "full")
    assert worst["exact_rate"] == pytest.approx(
        sequence_rate(A, lowest["lambda"] * B, parse_sequence(worst["sequence"])), abs=1e-9)

    tables_out = table_paths(tmp_path, "decay_table")
    figure = [str(tmp_path / "decay.pdf"), str(tmp_path / "decay.png")]
    certs = tmp_path / "certs.csv"
    pd.DataFrame([dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, variant="full", method=m,
                       alpha=a, upper_bound=0.3) for m, a in (("derived", 0.14),
                                                              ("lifted", 0.26))]).to_csv(
        certs, index=False)
    evidence_jobs.decay_table(decay=[str(table)], certificates=str(certs),
                              tables_out=tables_out, figure=figure, style={"dpi": 40})
    assert list(pd.read_csv(tables_out[0]).columns) == DECAY_COLUMNS
    assert set(saved) == set(figure)


def test_consensus_value_is_the_lambda_one_recursion(graph, tmp_path, saved):
    sims = []
    for variant in ("full", "position"):
        sims.append(str(tmp_path / f"{variant}.npz"))
        simulation_jobs.simulate(graph_json=graph, npz=sims[-1],
                                 simulation=SimulationSettings(horizon=10.0, dense=1),
                                 graph="paper", variant=variant)
    tables_out = table_paths(tmp_path, "consensus")
    figure = [str(tmp_path / "beta.pdf"), str(tmp_path / "beta.png")]
    evidence_jobs.consensus_value(sims=sims, variants=["full", "position"],
                                  tables_out=tables_out, figure=figure, kp=1.0, kd=2.0,
                                  tau_bar=1.0, style={"dpi": 40})
    df = pd.read_csv(tables_out[0]).set_index("variant")
    for variant, path in zip(("full", "position"), sims, strict=True):
        z = io.read_npz(path)
        # the π-weighted mean of the final positions, computed here from the arrays
        assert df.loc[variant, "simulated_position"] == pytest.approx(z["x"][-1] @ z["pi"],
                                                                      rel=1e-6)
        assert df.loc[variant, "intervals"] == z["intervals"].size
    assert (df["position_error"] < 1e-9).all()
    assert set(saved) == set(figure)


@pytest.mark.xdist_group("paper_tables")
def test_claims_job_writes_one_row_per_claim(paper_tables, shared_lemma1, tmp_path):
    d, _, _ = paper_tables
    decay = tmp_path / "decay.csv"
    pd.DataFrame(dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0,
                      variant=["full", "position"], law="uniform", run=0, rate=[0.33, 0.1746],
                      stderr=[1e-3, 1e-6])).to_csv(decay, index=False)
    out = table_paths(tmp_path, "claims")
    evidence_jobs.claims(certificates=str(d / "certificates.csv"), modes=str(d / "modes.csv"),
                         decay=str(decay), tables_out=out)
    df = pd.read_csv(out[0])
    assert list(df.columns) == ["id", "claim", "computed", "how", "verdict", "values"]
    assert df["id"].is_unique and {"alpha_full", "lemma1_beta"} <= set(df["id"])
    assert set(df["verdict"]) <= {"holds", "fails", "holds only under a stated reading"}
    # the values behind each verdict, as sorted JSON
    for text in df["values"]:
        assert json.dumps(json.loads(text), sort_keys=True) == text
    full = json.loads(df.set_index("id").loc["alpha_full", "values"])
    certs = pd.read_csv(d / "certificates.csv").set_index(["variant", "method"])
    assert full["claimed"] == 0.38  # the paper's number (paper_facts)
    assert full["bound"] == pytest.approx(certs.loc[("full", "derived"), "upper_bound"])
    assert np.isfinite(full["best"]) and full["best"] < full["claimed"]
