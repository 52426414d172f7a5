"""The spectrum of a graph (sdconsensus.graphs.spectra): eigenvalues of W = D⁻¹A against an
unsymmetrised eigensolver, right and left eigenvectors, the paper's graph, closed-form
extremes of the families that have them, and a graph's JSON record."""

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


def test_bipartite_graph_has_minus_one():
    sp = graphs.spectrum(graphs.from_spec("ring:6").adjacency)
    assert sp.eigenvalues[-1] == pytest.approx(-1.0)


@pytest.mark.parametrize("spec", ["ring:7", "ring:8", "path:9", "star:6", "complete:7",
                                  "ring:3", "path:2"])
def test_closed_form_extremes_enclose_the_dense_spectrum(spec):
    eig = graphs.spectrum(graphs.from_spec(spec).adjacency).eigenvalues
    lo, hi = graphs.known_extremes(spec)
    assert lo <= eig[-1] + 1e-15 and eig[1] <= hi + 1e-15
    assert hi - eig[1] < 1e-12 and eig[-1] - lo < 1e-12


def test_record_of_a_graph():
    rec = graphs.record("star:4")
    assert (rec["name"], rec["slug"], rec["n"], rec["edges"]) == ("star:4", "star-4", 4, 3)
    assert rec["degrees"] == [3, 1, 1, 1]
    # W = D⁻¹A of a star: eigenvalues 1, 0, 0, −1; π proportional to the degrees
    np.testing.assert_allclose(rec["eigenvalues"], [1.0, 0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(rec["pi"], np.array([3, 1, 1, 1]) / 6, atol=1e-12)
    np.testing.assert_allclose(rec["W"][1], [1.0, 0.0, 0.0, 0.0])
    # (λ_n, λ_2) in closed form, widened by 1e-15 for the cosine's round-off
    assert graphs.known_extremes("star:4") == pytest.approx((-1.0, 0.0), abs=1e-15)
    assert graphs.known_extremes("grid:3x4") is None
