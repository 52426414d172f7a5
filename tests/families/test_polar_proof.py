"""The polar certificate V(y) = |y|² p(θ) proved without a solver
(sdconsensus.families.polar_proof): the trigonometric basis and its coefficient bounds, the
quadratic form of order one, the verification refusing what does not hold, and the interval
enclosures it keeps per mode (the enclosures themselves: test_enclosures.py).
``full_lam2`` (tests/conftest.py) is the polar certificate of the paper's slowest mode."""
import numpy as np
import pytest
from helpers import worst_log_ratio as _worst_log_ratio

from sdconsensus.families import polar_proof as polar
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import interval_map

LAM = spectrum(from_spec("paper").adjacency).eigenvalues[1:]
HS = np.unique(np.concatenate([np.geomspace(1e-7, 1.0, 5000), np.linspace(1e-4, 1.0, 5000)]))


def test_basis_derivatives_and_coefficient_bounds(rng):
    K = 5
    c = rng.normal(size=2 * K + 1)
    th = np.linspace(0, np.pi, 20001)
    p = polar.basis(th, K) @ c
    P = polar.derivative_sums(c, K)
    for n in range(4):
        exact = polar.basis(th, K, n) @ c
        if n < 3:  # the derivative of the n-th is the (n+1)-th
            fd = np.gradient(exact, th)
            np.testing.assert_allclose(fd[5:-5], (polar.basis(th, K, n + 1) @ c)[5:-5],
                                       rtol=1e-3, atol=1e-3 * (1 + np.abs(fd).max()))
        assert np.abs(exact).max() <= P[n]
    assert p.min() >= -P[0]


def test_order_one_is_a_quadratic_form(rng):
    """K = 1: |y|²(c0 + c1 cos 2θ + c2 sin 2θ) = yᵀPy with P = [[c0+c1, c2], [c2, c0−c1]]."""
    c = np.array([1.0, 0.3, -0.2])
    cert = polar.PolarCertificate(0.0, 0.0, c, 1, 0.0, 0.0)
    P = np.array([[c[0] + c[1], c[2]], [c[2], c[0] - c[1]]])
    y = rng.normal(size=(50, 2))
    np.testing.assert_allclose(cert.value(y), np.einsum("ni,ij,nj->n", y, P, y), rtol=1e-12)


@pytest.mark.xdist_group("polar")
def test_verification_refuses_what_does_not_hold(full_lam2):
    A, Bd, res = full_lam2
    c = res.certificate
    # a bump in p: the verified rate drops, and what it proves still holds densely
    bumped = c.coef.copy()
    bumped[5] += 0.05
    rate, _ = polar.polar_rate(bumped, c.order, A, Bd, 1.0)
    assert rate < c.alpha - 1e-3
    weaker = polar.PolarCertificate(rate, c.lam, bumped, c.order, rate, 0.0)
    assert _worst_log_ratio(weaker, A, Bd, HS[::5]) <= 0.0
    # a p that is negative somewhere proves nothing
    bad = c.coef.copy()
    bad[0] = -0.1
    assert polar.polar_rate(bad, c.order, A, Bd, 1.0)[0] == -np.inf
    # an unstable system: nothing
    rate, _ = polar.polar_rate(np.array([1.0, 0.0, 0.0]), 1, np.array([[0.1, 1.0], [0.0, 0.1]]),
                               np.zeros((2, 2)), 1.0)
    assert rate == -np.inf or rate < 0


@pytest.mark.xdist_group("polar")
def test_a_floor_stops_only_verifications_that_cannot_reach_it(full_lam2):
    """With a floor below the rate the pass proves, the same rate and boxes; above it, a
    refusal (-inf) after fewer boxes than the full pass."""
    A, Bd, res = full_lam2
    c = res.certificate
    rate, boxes = polar.polar_rate(c.coef, c.order, A, Bd, 1.0)
    assert rate > 0.29
    assert polar.polar_rate(c.coef, c.order, A, Bd, 1.0, floor=rate - 1e-3) == (rate, boxes)
    assert polar.polar_rate(c.coef, c.order, A, Bd, 1.0, floor=rate) == (rate, boxes)
    stopped, counted = polar.polar_rate(c.coef, c.order, A, Bd, 1.0, floor=rate + 1e-3)
    assert stopped == -np.inf and counted < boxes


@pytest.mark.xdist_group("polar")
def test_shared_enclosures_and_the_subdivision(full_lam2):
    """Enclosures kept between verifications of one mode change nothing; the subdivision
    finishes most boxes at the first resolution, so it proves with fewer boxes than a
    uniform grid at its finest resolution would hold; and the rate proved never exceeds
    the rate ``p`` attains on a dense grid (the verification can only lose)."""
    A, Bd, res = full_lam2
    c = res.certificate
    alone = polar.polar_rate(c.coef, c.order, A, Bd, 1.0, tol=1e-4)
    nodes = {}
    first = polar.polar_rate(c.coef, c.order, A, Bd, 1.0, tol=1e-4, nodes=nodes)
    assert first == alone and len(nodes) > 30
    kept = dict(nodes)
    again = polar.polar_rate(c.coef, c.order, A, Bd, 1.0, tol=1e-4, nodes=nodes)
    assert again == alone and all(nodes[h] is kept[h] for h in kept)
    # the enclosures of one mode never serve another (they would prove a wrong rate)
    with pytest.raises(ValueError, match="another mode"):
        polar.polar_rate(c.coef, c.order, A, 0.99 * Bd, 1.0, tol=1e-4, nodes=nodes)
    rate, boxes = alone
    dense = polar.PolarCertificate(0.0, 0.0, c.coef, c.order, 0.0, 0.0)
    assert 0.2935 < rate <= _attained_rate(dense, A, Bd)
    # 2049 θ nodes on each of ~50 cells would be the uniform grid of the finest boxes
    assert boxes < 50 * 2048 / 2


def _attained_rate(cert, A, Bd):
    """min over a dense (h, θ) grid of −ln(V(Φ(h)u_θ)/p(θ))/(2h): what p attains."""
    th = np.linspace(0, np.pi, 1024, endpoint=False)
    U = np.stack([np.cos(th), np.sin(th)], -1)
    hs = np.linspace(1e-3, 1.0, 2000)
    Y = np.einsum("hab,ib->hia", interval_map(A, Bd, hs), U)
    return float((-np.log(cert.value(Y) / cert.p(th)[None]) / (2 * hs[:, None])).min())
