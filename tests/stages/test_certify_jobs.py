"""Stage ``certify`` (sdconsensus.stages.certify_jobs): the maximal certified α of every
mode of a graph, for one variant and method."""

import pytest

from sdconsensus import families, io
from sdconsensus.modes import system_matrices
from sdconsensus.settings import CertificationSettings
from sdconsensus.stages import certify_jobs, graph_jobs


def test_certificate_rows_are_each_modes_certified_rate(tmp_path):
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="ring:4",
                     graph="ring-4")
    table = tmp_path / "cert.csv"
    cert = CertificationSettings(tol=1e-3)
    certify_jobs.certify(graph_json=str(tmp_path / "g.json"), table=str(table), kp=[1.0],
                         kd=[2.0], tau_bar=[0.5, 1.0], certification=cert, graph="ring-4",
                         variant="position", method="derived")
    rows = io.read_records(table)
    assert [r["tau_bar"] for r in rows] == [0.5, 0.5, 1.0, 1.0]
    assert [r["lambda"] for r in rows] == pytest.approx([0.0, -1.0, 0.0, -1.0], abs=1e-12)
    # ring:4: the eigenvalue 0 twice, -1 once
    assert [r["multiplicity"] for r in rows] == [2, 1, 2, 1]
    A, B = system_matrices(1.0, 2.0, "position")
    for r in rows:
        assert r["graph"] == "ring:4" and r["variant"] == "position"
        direct = families.make("derived", A, B, r["tau_bar"], cert).max_alpha(r["lambda"],
                                                                           tol=1e-3)
        # one family serves every mode in the job: the same rate to the bisection's tolerance
        assert r["alpha"] == pytest.approx(direct.alpha, abs=1e-3)
        assert r["solver_failures"] == 0 and r["n_solves"] >= 1
    # a longer maximal interval certifies less
    assert rows[2]["alpha"] < rows[0]["alpha"]
