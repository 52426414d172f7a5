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
    certify_jobs.certify(graph_json=str(tmp_path / "g.json"), tables=[str(table)], kp=[1.0],
                         kd=[2.0], tau_bar=[0.5, 1.0], methods=["derived"],
                         certification=cert, graph="ring-4", variant="position")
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


def test_one_job_writes_one_table_per_method(tmp_path):
    """The job certifies every method of its graph and variant, each into its own table
    (in the order of the methods), as a job per method would."""
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="ring:3",
                     graph="ring-3")
    cert = CertificationSettings(tol=1e-3)
    tables = [str(tmp_path / f"{m}.csv") for m in ("lifted", "derived")]
    certify_jobs.certify(graph_json=str(tmp_path / "g.json"), tables=tables, kp=[1.0],
                         kd=[2.0], tau_bar=[1.0], methods=["lifted", "derived"],
                         certification=cert, graph="ring-3", variant="full")
    alone = str(tmp_path / "alone.csv")
    certify_jobs.certify(graph_json=str(tmp_path / "g.json"), tables=[alone], kp=[1.0],
                         kd=[2.0], tau_bar=[1.0], methods=["derived"], certification=cert,
                         graph="ring-3", variant="full")
    lifted, derived = (io.read_records(t) for t in tables)
    assert {r["method"] for r in lifted} == {"lifted"}
    assert {r["method"] for r in derived} == {"derived"}
    assert derived == io.read_records(alone)
    # lifted certifies more than derived on this mode (docs/lifted.md)
    assert lifted[0]["alpha"] > derived[0]["alpha"] > 0
    with pytest.raises(ValueError):  # a table per method, no fewer
        certify_jobs.certify(graph_json=str(tmp_path / "g.json"), tables=tables[:1],
                             kp=[1.0], kd=[2.0], tau_bar=[1.0], methods=["lifted", "derived"],
                             certification=cert, graph="ring-3", variant="full")
