"""One certificate for an interval of λ (sdconsensus.families.intervals): the triangle that
encloses the parabola, interval certificates weaker than each mode's, the largest λ₂ for a
rate, the shifted factor of the self-sampled protocol, and graphs certified from the
enclosure of their spectrum, up to 3500 nodes."""
import numpy as np
import pytest
from scipy import sparse
from scipy.linalg import eigh

from sdconsensus import families
from sdconsensus.analysis import bounds
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.analysis.bounds import constant_sampling_bound
from sdconsensus.families import intervals as spectral
from sdconsensus.families.intervals import max_alpha_interval
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings

KP, KD = 1.0, 2.0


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
def test_3500_node_graph_certified_from_its_spectrum_enclosure():
    import time

    adj = _er_graph(3500, 35000, 1)
    start = time.perf_counter()
    lo, hi = spectral.spectrum_enclosure(adj)
    A, B = system_matrices(1.0, 2.0, "full")
    res = spectral.max_alpha_interval(A, B, 1.0, lo, hi)
    elapsed = time.perf_counter() - start
    assert elapsed < 60 and res.alpha > 0.3
    # sound for every eigenvalue: all lie in [lo, hi], each is certified at res.alpha,
    # and no eigenvalue's exact bound is below it.  The eigenvalues of W = D⁻¹A are those
    # of the symmetric D^-1/2 A D^-1/2: a dense symmetric solver, without eigenvectors,
    # computes them independently of the enclosure (in a third of spectrum()'s time)
    a = adj.toarray()
    d = 1.0 / np.sqrt(a.sum(axis=1))
    ev = np.sort(eigh(d[:, None] * a * d[None, :], eigvals_only=True, driver="evd",
                      overwrite_a=True, check_finite=False))[::-1][1:]
    assert lo <= ev.min() and ev.max() <= hi
    cert = families.make("derived", A, B, 1.0)
    for lam in np.quantile(ev, np.linspace(0, 1, 15)):
        assert res.alpha <= constant_sampling_bound(A, lam * B, 1.0).upper_bound
        assert cert.feasible(float(lam), res.alpha) is not None


def test_interval_certificate_maps_lambda_to_the_shifted_factor():
    A, B = system_matrices(KP, KD, "self_sampled_position")
    res = max_alpha_interval(A, B, 1.0, -0.5, 0.6, certification=CertificationSettings(tol=1e-3),
                             variant="self_sampled_position")
    assert res.alpha is not None and res.pieces[0][0] == -0.5 and res.pieces[-1][1] == 0.6
    fam_lo = certify.system_max_alpha(A, (0.6 - 1.0) * B, 1.0, "derived",
                                      CertificationSettings(tol=1e-3))
    assert res.alpha <= fam_lo.alpha + 1e-3
    bound = bounds.mode_upper_bound(A, (0.6 - 1.0) * B, 1.0, SearchSettings())
    assert res.alpha <= bound["upper_bound"]
