import numpy as np
import pytest

from sdconsensus import graphs

FAMILIES = ["paper", "ring:7", "path:5", "star:6", "complete:5", "grid:3x4", "path:2"]


@pytest.mark.parametrize("spec", FAMILIES)
def test_eigenvalues_match_unsymmetrised_W(spec):
    g = graphs.from_spec(spec)
    W = graphs.weighted_adjacency(g.adjacency)
    np.testing.assert_allclose(W.sum(axis=1), 1.0)
    sp = graphs.spectrum(g.adjacency)
    ref = np.sort(np.linalg.eigvals(W).real)[::-1]
    np.testing.assert_allclose(sp.eigenvalues, ref, atol=1e-10)
    assert sp.eigenvalues[0] == 1.0 and sp.eigenvalues[1] < 1 - 1e-9
    assert np.all(sp.eigenvalues >= -1) and np.all(sp.eigenvalues <= 1)
    # T holds right eigenvectors, π the left one of λ_1
    np.testing.assert_allclose(W @ sp.T, sp.T * sp.eigenvalues, atol=1e-10)
    np.testing.assert_allclose(sp.pi @ W, sp.pi, atol=1e-12)
    assert sp.pi.sum() == pytest.approx(1.0)


def test_paper_graph_spectrum():
    sp = graphs.spectrum(graphs.from_spec("paper").adjacency)
    # W of the paper's graph: λ = 1, 2cos(2π/7)/… — compare with an independent eig of W
    assert sp.eigenvalues.size == 6
    np.testing.assert_allclose(sp.eigenvalues[[0, 2, 4]], [1.0, 0.0, -0.5], atol=1e-12)


@pytest.mark.parametrize("spec,n,edges", [("ring:7", 7, 7), ("path:5", 5, 4),
                                          ("star:6", 6, 5), ("complete:5", 5, 10),
                                          ("grid:3x4", 12, 17), ("paper", 6, 7)])
def test_family_sizes(spec, n, edges):
    g = graphs.from_spec(spec)
    assert g.n == n and g.adjacency.sum() / 2 == edges


def test_bipartite_graph_has_minus_one():
    sp = graphs.spectrum(graphs.from_spec("ring:6").adjacency)
    assert sp.eigenvalues[-1] == pytest.approx(-1.0)


@pytest.mark.parametrize("adj,match", [
    ([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]], "disconnected"),
    ([[0, 1, 0], [1, 0, 0], [0, 0, 0]], "isolated"),
    ([[0, 1, 1], [0, 0, 1], [1, 1, 0]], "not symmetric"),
    ([[1, 1], [1, 0]], "self-loop"),
    ([[0, 2], [2, 0]], "0 or 1"),
    ([[0, 1, 1]], "square"),
])
def test_bad_adjacency_rejected(adj, match):
    with pytest.raises(graphs.GraphError, match=match) as exc:
        graphs.validate_adjacency(adj)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("spec,match", [("ring:2", "at least 3"), ("ring:x", "whole number"),
                                        ("hypercube:3", "unknown family"), ("grid:3", "RxC"),
                                        ("nope", "unknown name"),
                                        ("file:/no/such.csv", "does not exist"),
                                        ("", "non-empty")])
def test_bad_specs_rejected(spec, match):
    with pytest.raises(graphs.GraphError, match=match):
        graphs.from_spec(spec)


def test_adjacency_file(tmp_path):
    p = tmp_path / "tri.csv"
    p.write_text("0,1,1\n1,0,1\n1,1,0\n")
    g = graphs.from_spec(f"file:{p}")
    assert g.n == 3
    assert graphs.slug(f"file:{p}") == "file-tri"
    bad = tmp_path / "bad.csv"
    bad.write_text("0,1\n1,x\n")
    with pytest.raises(graphs.GraphError, match="numeric"):
        graphs.from_spec(f"file:{bad}")


def test_slugs():
    assert graphs.slug("ring:8") == "ring-8"
    assert graphs.slug("grid:3x4") == "grid-3x4"
    assert graphs.slug("paper") == "paper"
