"""Stage ``graphs`` (sdconsensus.stages.graph_jobs): a graph's JSON record and its drawing."""

import numpy as np
import pytest

from sdconsensus import io
from sdconsensus.stages import graph_jobs


def test_graph_job_writes_the_record_of_its_spec(tmp_path):
    path = tmp_path / "ring-5.json"
    graph_jobs.graph(sources=[], graph_json=str(path), spec="ring:5", graph="ring-5")
    rec = io.read_json(path)
    assert rec["name"] == "ring:5" and rec["slug"] == "ring-5"
    assert rec["n"] == 5 and rec["edges"] == 5 and rec["degrees"] == [2] * 5
    # W = A/2 of a ring: eigenvalues cos(2πk/5), independently of the library's spectrum
    expected = np.sort(np.cos(2 * np.pi * np.arange(5) / 5))[::-1]
    np.testing.assert_allclose(rec["eigenvalues"], expected, atol=1e-12)
    np.testing.assert_allclose(rec["pi"], np.full(5, 0.2), atol=1e-12)
    np.testing.assert_allclose(np.array(rec["W"]), np.array(rec["adjacency"]) / 2)


def test_graph_job_reads_an_adjacency_file(tmp_path):
    csv = tmp_path / "tri.csv"
    csv.write_text("0,1,1\n1,0,1\n1,1,0\n")
    graph_jobs.graph(sources=[str(csv)], graph_json=str(tmp_path / "g.json"),
                     spec=f"file:{csv}", graph="file-tri")
    rec = io.read_json(tmp_path / "g.json")
    # the complete graph on three nodes: W has eigenvalues 1, -1/2, -1/2
    assert rec["adjacency"] == [[0, 1, 1], [1, 0, 1], [1, 1, 0]]
    np.testing.assert_allclose(rec["eigenvalues"], [1.0, -0.5, -0.5], atol=1e-12)


def test_graph_figure_job_draws_the_stored_graph(tmp_path, saved):
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="path:4",
                     graph="path-4")
    pdf, png = str(tmp_path / "g.pdf"), str(tmp_path / "g.png")
    graph_jobs.graph_figure(graph_json=str(tmp_path / "g.json"), pdf=pdf, png=png,
                            style={"dpi": 40}, graph="path-4")
    assert set(saved) == {pdf, png}
    assert saved[pdf] is saved[png]  # one drawing, both formats
    assert saved[pdf].axes[0].get_title() == "graph path:4 (n = 4)"
    with pytest.raises(FileNotFoundError):
        graph_jobs.graph_figure(graph_json=str(tmp_path / "none.json"), pdf=pdf, png=png,
                                style={}, graph="none")
