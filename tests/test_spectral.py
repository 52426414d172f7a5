import numpy as np
import pytest
from scipy import sparse

from sdconsensus import families
from sdconsensus.analysis.bounds import constant_sampling_bound
from sdconsensus.families import intervals as spectral
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices


def test_triangle_encloses_the_parabola():
    for a, b in ((-1.0, 0.6), (0.2, 0.3), (-0.9, -0.5)):
        V = np.array(spectral.triangle(a, b))
        for lam in np.linspace(a, b, 50):
            # barycentric coordinates of (λ, λ²) are all ≥ 0
            M = np.vstack([V.T, np.ones(3)])
            w = np.linalg.solve(M, [lam, lam * lam, 1.0])
            assert np.all(w >= -1e-12)


@pytest.mark.parametrize("variant", ["full", "position"])
def test_interval_certificate_is_weaker_than_each_mode(variant):
    A, B = system_matrices(1.0, 2.0, variant)
    a, b = -0.9, 0.62
    res = spectral.max_alpha_interval(A, B, 1.0, a, b)
    assert res.alpha is not None and res.pieces[0][0] == a and res.pieces[-1][1] == b
    cert = families.make("derived", A, B, 1.0)
    for lam in np.linspace(a, b, 9):
        # every λ of the interval: its own certificate is at least as good, and the
        # interval rate never exceeds its exact bound
        assert cert.max_alpha(lam).alpha >= res.alpha - 1e-4
        assert res.alpha <= constant_sampling_bound(A, lam * B, 1.0).upper_bound
        assert cert.feasible(lam, res.alpha) is not None


def test_max_lambda2():
    A, B = system_matrices(1.0, 2.0, "full")
    b = spectral.max_lambda2(A, B, 1.0, 0.1, lower=-0.5)
    assert 0.6 < b < 0.7
    cert = families.make("derived", A, B, 1.0)
    assert spectral.certify_interval(cert, -0.5, b, 0.1)[0] is not None
    assert spectral.certify_interval(cert, -0.5, b + 0.01, 0.1)[0] is None
    assert spectral.max_lambda2(A, B, 1.0, 0.49) is None


def _er_graph(n, m, seed):
    import networkx as nx

    G = nx.gnm_random_graph(n, m, seed=seed)
    assert nx.is_connected(G)
    return nx.to_scipy_sparse_array(G, format="csr", dtype=float)


def test_spectrum_enclosure_matches_dense_eigensolver():
    adj = _er_graph(600, 3000, 3)
    lo, hi = spectral.spectrum_enclosure(adj)
    ev = spectrum(adj.toarray()).eigenvalues
    assert lo <= ev[-1] and ev[1] <= hi
    assert hi - ev[1] < 1e-6 and ev[-1] - lo < 1e-6
    ring = spectral.spectrum_enclosure(sparse.csr_matrix(from_spec("ring:8").adjacency))
    assert ring[0] == pytest.approx(-1.0, abs=1e-6)


@pytest.mark.slow
def test_5000_node_graph_certified_from_its_spectrum_enclosure():
    import time

    adj = _er_graph(5000, 50000, 1)
    start = time.perf_counter()
    lo, hi = spectral.spectrum_enclosure(adj)
    A, B = system_matrices(1.0, 2.0, "full")
    res = spectral.max_alpha_interval(A, B, 1.0, lo, hi)
    elapsed = time.perf_counter() - start
    assert elapsed < 60 and res.alpha > 0.3
    # sound for every eigenvalue: all lie in [lo, hi], each is certified at res.alpha,
    # and no eigenvalue's exact bound is below it
    ev = spectrum(adj.toarray()).eigenvalues[1:]
    assert lo <= ev.min() and ev.max() <= hi
    cert = families.make("derived", A, B, 1.0)
    for lam in np.quantile(ev, np.linspace(0, 1, 15)):
        assert res.alpha <= constant_sampling_bound(A, lam * B, 1.0).upper_bound
        assert cert.feasible(float(lam), res.alpha) is not None
