"""Stage ``design`` (sdconsensus.stages.design_jobs): the gain design of one graph as a
JSON record without its wall time, and the design table and figures."""

import json

import pandas as pd
import pytest
from helpers import table_paths

from sdconsensus import io
from sdconsensus.analysis.network_rate import network_rate
from sdconsensus.settings import (
    BracketSettings,
    CertificationSettings,
    DesignSettings,
    SearchSettings,
)
from sdconsensus.stages import design_jobs, graph_jobs

#: a 2 × 2 grid without refinement or polish, coarse tolerance: the job's record, not the
#: optimum, is under test (the design itself: tests/analysis/test_design.py)
DESIGN = DesignSettings(methods=("derived",), grid=(2, 2), refine=False, compare=(1.0, 2.0),
                        polish=0)
CERT = CertificationSettings(tol=1e-2)
SEARCH = SearchSettings(n_grid=50, sequence_length=1, search_length=0)
#: a wide target: the tight comparison is assembled, not refined (tests/analysis)
WIDE = BracketSettings(target=0.9)


def test_design_record_and_table(tmp_path, saved):
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="paper",
                     graph="paper")
    out = tmp_path / "design.json"
    design_jobs.design(graph_json=str(tmp_path / "g.json"), json=str(out), design=DESIGN,
                       certification=CERT, search=SEARCH, bracket=WIDE, graph="paper",
                       variant="full")
    rec = io.read_json(out)
    assert rec["graph"] == "paper" and "wall_time" not in rec
    assert rec["kp_grid"] == pytest.approx([0.1, 10.0]) and len(rec["landscape"]) == 2
    # the chosen gains are the best grid point (no refinement), and their rate rechecks
    best = max((a, i, j) for i, row in enumerate(rec["landscape"])
               for j, a in enumerate(row) if a is not None)
    assert rec["alpha"] == pytest.approx(best[0])
    again = network_rate("paper", rec["kp"], rec["kd"], 1.0, "full", "derived", CERT)
    assert again.alpha == pytest.approx(rec["alpha"], abs=1e-12)
    assert rec["compare"]["kp"] == 1.0 and rec["compare"]["kd"] == 2.0
    first = out.read_bytes()  # no clock in the record: a rerun gives the same bytes
    design_jobs.design(graph_json=str(tmp_path / "g.json"), json=str(out), design=DESIGN,
                       certification=CERT, search=SEARCH, bracket=WIDE, graph="paper",
                       variant="full")
    assert out.read_bytes() == first

    tables_out = table_paths(tmp_path, "design")
    figures = [str(tmp_path / "design_paper.pdf"), str(tmp_path / "design_paper.png")]
    design_jobs.design_table(designs=[str(out)], tables_out=tables_out, figures=figures,
                             style={"dpi": 40})
    row = pd.read_csv(tables_out[0]).iloc[0]
    # the table keeps 6 significant digits
    assert row["kp"] == pytest.approx(rec["kp"], rel=1e-5)
    assert row["alpha"] == pytest.approx(rec["alpha"], rel=1e-5)
    assert row["compare_alpha"] == pytest.approx(rec["compare"]["alpha"], rel=1e-5)
    # the tight footing: here the cheap brackets themselves (a 90 % target)
    assert rec["tight"]["lower"] == pytest.approx(rec["alpha"])
    assert rec["compare_tight"]["lower"] == pytest.approx(rec["compare"]["alpha"])
    assert row["tight_speedup"] == pytest.approx(rec["alpha"] / rec["compare"]["alpha"],
                                                 rel=1e-5)
    assert set(saved) == set(figures)
    json.dumps(rec, allow_nan=False)
