"""Stage ``sweeps`` (sdconsensus.stages.sweep_jobs): one chunk of a sweep, the sweep's table
from its chunks with its summary line, and the sweep's figure."""

import pandas as pd
import pytest

from sdconsensus import families, graphs, io
from sdconsensus.analysis import sweeps
from sdconsensus.modes import system_matrices
from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings
from sdconsensus.stages import sweep_jobs

CERT = CertificationSettings(tol=1e-3)


def test_chunks_aggregate_and_figure(tmp_path, capsys, saved):
    chunk_paths, bracket_paths = [], []
    for tau in (0.5, 1.0):
        values = {"sweep": "s", "graph": "paper", "variant": "full", "methods": ["derived"],
                  "tau_bar": tau, "kp": 1.0, "kd": [2.0]}
        name = sweeps.chunk_name("paper", "full", tau, 1.0)
        chunk_paths.append(str(tmp_path / f"{name}.csv"))
        bracket_paths.append(str(tmp_path / f"brackets_{name}.csv"))
        sweep_jobs.sweep_chunk(table=chunk_paths[-1], brackets=bracket_paths[-1],
                               values=values, certification=CERT,
                               search=SearchSettings(n_grid=50, search_length=2,
                                                     search_starts=2),
                               bracket=BracketSettings(search_length=8, search_starts=12),
                               sweep="s", chunk=name)
    first = pd.read_csv(chunk_paths[0])
    assert list(first.columns) == sweeps.COLUMNS and len(first) == 1
    # the chunk's rate is the network minimum of the derived LMI over the paper's modes
    lams = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues[1:]
    fam = families.make("derived", *system_matrices(1.0, 2.0, "full"), 0.5, CERT)
    direct = min(fam.max_alpha(lam, tol=1e-3).alpha for lam in lams)
    assert first["alpha"].iloc[0] == pytest.approx(direct, abs=2e-3)

    # the same job refined each τ̄'s bracket
    refined = pd.read_csv(bracket_paths[1])
    assert list(refined.columns) == sweeps.BRACKET_COLUMNS and len(refined) == 1
    # derived alone leaves the paper point far from its bound; polar of order 8 brings the
    # lower side to 0.293-0.294, still 9 % below the chunk's bound (a short search): the
    # longer search then brings the upper side down to the slowest sequence's 0.29615
    chunk = pd.read_csv(chunk_paths[1])
    assert refined["lower_method"].iloc[0] == "polar:8"
    assert 0.2929 <= refined["lower"].iloc[0] <= 0.2940
    assert chunk["upper_bound"].iloc[0] > 0.32
    assert refined["upper"].iloc[0] == pytest.approx(0.29615, abs=1e-5)
    assert refined["refined"].iloc[0] in ("met", "budget")
    # and wrote what refine_chunk makes of the table as written
    again = sweeps.refine_chunk(io.read_records(chunk_paths[1]),
                                BracketSettings(search_length=8, search_starts=12), CERT,
                                SearchSettings(n_grid=50, search_length=2, search_starts=2))
    assert again == io.read_records(bracket_paths[1])

    table = tmp_path / "s.csv"
    sweep_jobs.sweep_aggregate(chunks=chunk_paths[::-1], brackets=bracket_paths, table=str(table),
                               bracket=BracketSettings(), sweep="s")
    df = pd.read_csv(table)
    assert list(df["tau_bar"]) == [0.5, 1.0]  # sorted, whatever the order of the chunks
    assert df["lower"].iloc[1] == pytest.approx(refined["lower"].iloc[0], abs=1e-9)
    line = capsys.readouterr().out.strip()
    assert line.startswith("sweep s: 2 configurations, 2 certified")

    figure = [str(tmp_path / "t.pdf"), str(tmp_path / "t.png")]
    sweep_jobs.sweep_figure(table=str(table), figure=figure, style={"dpi": 40}, sweep="s",
                            kind="tau")
    assert set(saved) == set(figure)
    assert saved[figure[0]]._suptitle.get_text().startswith("Sweep s: certified network rate")
