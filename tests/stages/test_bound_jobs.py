"""Stage ``bounds`` (sdconsensus.stages.bound_jobs): the exact upper bound of every mode of
a graph, one row per distinct mode and configuration."""

import numpy as np
import pytest

from sdconsensus import io
from sdconsensus.analysis import bounds
from sdconsensus.modes import system_matrices
from sdconsensus.settings import SearchSettings
from sdconsensus.stages import bound_jobs, graph_jobs

#: a cheap search (constant and short periodic sequences, no bursts): what the job writes
#: does not depend on how long the search is
SEARCH = SearchSettings(n_grid=50, sequence_length=1, search_length=0)


def test_bound_rows_are_the_exact_rates_of_their_sequences(tmp_path):
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="ring:4",
                     graph="ring-4")
    table = tmp_path / "bounds.csv"
    bound_jobs.bounds(graph_json=str(tmp_path / "g.json"), table=str(table), kp=[1.0, 2.0],
                      kd=[2.0], tau_bar=[1.0], search=SEARCH, graph="ring-4", variant="full")
    rows = io.read_records(table)
    # ring:4: W has eigenvalues 1, 0, 0, -1; distinct non-consensus modes 0 and -1, per kp
    assert len(rows) == 2 * 2
    assert sorted({r["lambda"] for r in rows}) == pytest.approx([-1.0, 0.0])
    assert {r["kp"] for r in rows} == {1.0, 2.0}
    for r in rows:
        A, B = system_matrices(r["kp"], r["kd"], "full")
        seq = bounds.parse_sequence(r["worst_sequence"])
        assert np.all((seq > 0) & (seq <= 1.0))
        # the stored sequence attains the stored bound (independent spectral radius)
        M = np.eye(2)
        for h in seq:
            M = bounds.interval_map(A, r["lambda"] * B, h) @ M
        rate = -np.log(np.abs(np.linalg.eigvals(M)).max()) / seq.sum()
        assert rate == pytest.approx(r["upper_bound"], rel=1e-9, abs=1e-12)
        assert 0 <= r["h"] <= 1.0
