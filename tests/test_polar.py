"""The polar certificate V(y) = |y|² p(θ): its pieces, its verification, and its soundness."""
import numpy as np
import pytest

from sdconsensus import families
from sdconsensus.analysis import bounds
from sdconsensus.families import polar_proof as polar
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import interval_map, system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings

LAM = spectrum(from_spec("paper").adjacency).eigenvalues[1:]
HS = np.unique(np.concatenate([np.geomspace(1e-7, 1.0, 5000), np.linspace(1e-4, 1.0, 5000)]))


@pytest.fixture(scope="module")
def full_lam2():
    A, B = system_matrices(1.0, 2.0, "full")
    res = families.make("polar", A, B, 1.0).max_alpha(LAM[0])
    return A, LAM[0] * B, res


def _worst_log_ratio(cert, A, Bd, hs, n_theta=256):
    """max over (h, θ) of ln(V(Φ(h)u_θ)/p(θ)) + 2αh: ≤ 0 means V shrinks by e^{−2αh}."""
    th = np.linspace(0, np.pi, n_theta, endpoint=False)
    U = np.stack([np.cos(th), np.sin(th)], -1)
    p = cert.p(th)
    worst = -np.inf
    for chunk in np.array_split(hs, max(1, hs.size // 1000)):
        Y = np.einsum("hab,ib->hia", interval_map(A, Bd, chunk), U)
        worst = max(worst, float((np.log(cert.value(Y) / p[None])
                                  + 2 * cert.alpha * chunk[:, None]).max()))
    return worst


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


def test_paper_lambda2_reaches_the_bound(full_lam2):
    """The full protocol's slowest mode: within 5 % of the best upper bound (here 1.1 %)."""
    A, Bd, res = full_lam2
    ub = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings())["upper_bound"]
    assert res.alpha == pytest.approx(0.2929, abs=1e-3)
    assert ub == pytest.approx(0.2961, abs=5e-4)
    assert 0.95 * ub <= res.alpha <= ub
    # better than any quadratic function of the sampled state
    lifted = families.make("lifted", A, Bd, 1.0).max_alpha(1.0).alpha
    assert res.alpha > lifted + 0.02


def test_certificate_holds_densely(full_lam2):
    """V(Φ(h)u_θ) ≤ e^{−2αh}V(u_θ) on 10⁴ values of h down to 1e-7 s and 256 of θ."""
    A, Bd, res = full_lam2
    assert _worst_log_ratio(res.certificate, A, Bd, HS) <= 0.0


def test_certificate_decays_along_the_worst_and_random_sequences(full_lam2, rng):
    A, Bd, res = full_lam2
    c = res.certificate
    worst = bounds.parse_sequence(
        bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings())["worst_sequence"])
    assert worst.size > 100  # a burst of short intervals
    seqs = [np.tile(worst, 3), rng.uniform(1e-3, 1.0, 300),
            np.where(rng.random(300) < 0.5, 1.0, 1e-3)]
    steps = {h: interval_map(A, Bd, h) for h in np.unique(np.concatenate(seqs))}
    for seq in seqs:
        for y0 in (np.array([1.0, 0.0]), np.array([0.3, -1.0])):
            y, t, V0 = y0, 0.0, c.value(y0)
            for h in seq:
                y = steps[h] @ y
                t += h
                assert c.value(y) <= V0 * np.exp(-2 * c.alpha * t) * (1 + 1e-9)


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


def test_interval_arithmetic_encloses_the_maps(rng):
    A, B = system_matrices(1.0, 2.0, "full")
    Bd = LAM[0] * B
    hs = list(rng.uniform(1e-6, 2.0, 8))
    nodes = polar.map_enclosures(A, Bd, hs)
    for h, n in zip(hs, nodes, strict=True):
        Phi = interval_map(A, Bd, h)
        assert np.all(np.abs(Phi - n["mid"]) <= n["rad"] + 1e-15)
        assert np.linalg.norm(Phi, 2) <= n["phi"]
        assert np.linalg.norm(Phi - np.eye(2), 2) <= n["xi"] * (1 + 1e-9)


def test_minimum_interval_certifies_more_and_holds_on_its_range():
    A, B = system_matrices(1.0, 2.0, "full")
    Bd = LAM[0] * B
    h_min = 0.5
    res = families.make("polar", A, B, 1.0, CertificationSettings(h_min=h_min)).max_alpha(LAM[0])
    free = families.make("polar", A, B, 1.0).max_alpha(LAM[0])
    ub = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings(h_min=h_min))
    assert res.alpha > free.alpha
    assert res.alpha <= ub["upper_bound"]
    assert _worst_log_ratio(res.certificate, A, Bd, np.linspace(h_min, 1.0, 2000)) <= 0.0


def test_only_two_dimensional_systems():
    with pytest.raises(ValueError, match="2-dimensional"):
        families.make("polar", np.eye(3), np.eye(3), 1.0)
