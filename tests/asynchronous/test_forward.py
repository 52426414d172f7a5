"""The forward-weighted asynchronous certificate (sdconsensus.asynchronous.forward): its
corners, its re-check, exact periodic maps of schedules with intervals in [h_min, τ̄], the
obstruction for the full protocol, and the paper's example against simulations."""

import numpy as np
import pytest
from helpers import realigning_schedule

from sdconsensus import asynchronous as asy
from sdconsensus import graphs
from sdconsensus.asynchronous.schedules import _monodromy
from sdconsensus.simulate import initial_conditions

KP, KD = 1.0, 2.0
PAPER = graphs.from_spec("paper").adjacency
PI = graphs.spectrum(PAPER).pi
PATH3 = graphs.from_spec("path:3").adjacency


def test_corners_of_the_delay_polygon():
    np.testing.assert_array_equal(asy.forward_vertices(0.0, 1.0), [[0, 0], [1, 0], [0, 1]])
    v = asy.forward_vertices(0.5, 1.0, 0.25)
    assert v.shape == (4, 2)
    np.testing.assert_allclose(v[3], [0.0, np.e - 1.0], rtol=1e-15)  # f(1) at α = 1/2
    assert 0 < v[0, 0] < 0.25 and v[1, 1] == pytest.approx(np.expm1(0.25), rel=1e-15)


@pytest.mark.parametrize("alpha,h_min", [(0.0, 0.0), (0.17, 0.0), (0.6, 0.0), (0.17, 0.3),
                                         (1.5, 0.5), (0.0, 0.4)])
def test_every_delay_and_weight_lies_in_the_polygon(alpha, h_min):
    """(τ, f(w)) for τ, w ≥ 0, h_min ≤ τ + w ≤ τ̄ lies in the convex hull of the corners:
    the argument of docs/asynchronous.md §3a(c), sampled densely."""
    from scipy.spatial import Delaunay

    tau_bar = 1.0
    hull = Delaunay(asy.forward_vertices(alpha, tau_bar, h_min))
    rng = np.random.default_rng(3)
    h = rng.uniform(h_min, tau_bar, 20000)
    tau = rng.uniform(0, 1, h.size) * h
    pts = np.column_stack([tau, asy.forward.weight(alpha, h - tau)])
    # the boundary curves themselves, where the polygon is tightest
    w = np.linspace(0, tau_bar, 201)
    pts = np.vstack([pts, np.column_stack([tau_bar - w, asy.forward.weight(alpha, w)])])
    if h_min > 0:
        w = np.linspace(0, h_min, 201)
        pts = np.vstack([pts, np.column_stack([h_min - w, asy.forward.weight(alpha, w)])])
    # shrink towards the centroid by 1e-9 so that points on an edge count as inside
    c = hull.points.mean(axis=0)
    assert np.all(hull.find_simplex(c + (pts - c) * (1 - 1e-9)) >= 0)


def test_weight_and_parameter_slopes_match_finite_differences():
    from sdconsensus.asynchronous import forward

    for alpha in (0.0, 1e-5, 0.17, 0.8):
        for w in (0.0, 0.3, 1.0, 2.0):
            d = 1e-6
            fd = (forward.weight(alpha + d, w) - forward.weight(max(alpha - d, 0), w)) / (
                alpha + d - max(alpha - d, 0))
            assert forward._weight_slope(alpha, w) == pytest.approx(fd, rel=1e-5, abs=1e-9)
    for alpha, tau_bar, h_min in ((0.17, 1.0, 0.0), (0.4, 1.3, 0.2), (1e-5, 0.5, 0.1)):
        for wrt, i in (("alpha", 0), ("tau_bar", 1)):
            x = np.array([alpha, tau_bar])
            d = 1e-6
            up, dn = x.copy(), x.copy()
            up[i] += d
            dn[i] -= d
            fd = (forward._params(*up, h_min) - forward._params(*dn, h_min)) / (2 * d)
            np.testing.assert_allclose(forward._param_slopes(alpha, tau_bar, h_min, wrt), fd,
                                       rtol=1e-5, atol=1e-8)


def test_bad_h_min_is_refused():
    with pytest.raises(ValueError, match="h_min"):
        asy.ForwardLKF(PATH3, KP, KD, "position", 1.0, h_min=1.5)
    assert asy.check_forward_certificate(asy.async_model(PATH3, KP, KD, "position"), 1.0, 2.0,
                                         0.1, *([np.eye(2)] * 5)) == -np.inf


@pytest.fixture(scope="module", params=[0.0, 0.4])
def small_certificate(request):
    fam = asy.ForwardLKF(PATH3, KP, KD, "position", 1.0, h_min=request.param)
    # the cap is the synchronous schedule's exact rate (0.6534), above any sound certificate
    return fam, fam.max_alpha(tol=1e-3, alpha_max=0.66)


def test_small_graph_certificate_rechecked_and_below_exact_rates(small_certificate):
    fam, res = small_certificate
    cert, model = res.certificate, fam.model
    assert res.solver_failures == 0 and cert.checked_margin > 0
    # every corner combination, rebuilt from the matrices alone
    flow, pos = asy.forward_matrices(model, cert.alpha, 1.0, cert.h_min, cert.P, cert.S,
                                     cert.R, cert.X, cert.Y)
    vert = asy.forward_vertices(cert.alpha, 1.0, cert.h_min)
    assert flow.shape[0] == len(vert) ** 3
    assert np.linalg.eigvalsh(flow).max() < 0 and np.linalg.eigvalsh(pos).min() > 0
    # Ω at admissible (τ_j, f(w_j)) drawn per agent, from its definition (not the corners)
    from sdconsensus.asynchronous import forward

    base0, baseP, Od = forward._terms(model, cert.P, cert.S, cert.R, cert.X, cert.Y)
    Z = [Y @ np.linalg.solve(R, Y.T) for Y, R in zip(cert.Y, cert.R, strict=True)]
    rng = np.random.default_rng(4)
    for _ in range(200):
        h = rng.uniform(cert.h_min, 1.0, 3)
        tau = rng.uniform(0, 1, 3) * h
        phi = forward.weight(cert.alpha, h - tau)
        Om = base0 + 2 * cert.alpha * baseP + sum(
            tau[j] * Z[j] + phi[j] * Od[j] for j in range(3))
        assert np.linalg.eigvalsh(Om).max() < 0
    assert np.linalg.eigvalsh(cert.lower_matrix()).min() > 0
    # below the exact rate of synchronous sampling at τ̄ (an admissible schedule)
    sync = asy.periodic_schedule_rate(PATH3, KP, KD, "position", [np.array([0.0])] * 3, 1.0)
    # 0.5685 (the slowest asynchronous schedule found on path:3 decays at 0.6486)
    assert 0.56 < cert.alpha <= sync["rate"]


def test_sharper_than_the_sawtooth_certificate(small_certificate):
    fam, res = small_certificate
    saw = asy.AsyncLKF(PATH3, KP, KD, "position", 1.0).max_alpha(tol=1e-3)
    assert res.alpha > saw.alpha


def test_exact_corner_form_is_never_worse(small_certificate):
    """The separable slack form implies the condition at every corner combination, so the
    exact form (3ⁿ or 4ⁿ blocks) is feasible wherever the separable one is."""
    fam, res = small_certificate
    exact = asy.ForwardLKF(PATH3, KP, KD, "position", 1.0, h_min=fam.h_min,
                           relaxation="corners")
    cert = exact.feasible(res.alpha)
    assert cert is not None and cert.checked_margin > 0
    with pytest.raises(ValueError, match="relaxation"):
        asy.ForwardLKF(PATH3, KP, KD, "position", 1.0, relaxation="vertices")


def test_a_guess_narrows_the_search_and_a_wrong_one_costs_a_solve(small_certificate):
    fam, res = small_certificate
    good = fam.max_alpha(tol=1e-3, alpha_max=0.66, guess=0.5)
    assert good.alpha == pytest.approx(res.alpha, abs=1e-3) and good.n_solves < res.n_solves
    wrong = fam.max_alpha(tol=1e-3, alpha_max=0.66, guess=0.62)  # above what it certifies
    assert wrong.alpha == pytest.approx(res.alpha, abs=1e-3)
    assert wrong.certificate.checked_margin > 0


def test_exact_periodic_maps_respect_the_certificate(small_certificate):
    """At an instant where every agent broadcasts, V = eᵀPe; the theorem gives
    ``e(T)ᵀPe(T) ≤ e^{−2αT} e(0)ᵀPe(0)`` over any period T that starts and ends there, for
    every schedule with intervals in [h_min, τ̄].  The exact map of such a period (the
    simulator's monodromy, no certificate involved) must satisfy it."""
    fam, res = small_certificate
    cert, model = res.certificate, fam.model
    rng = np.random.default_rng(11)
    A = np.array([[0.0, 1.0], [-KP, -KD]])
    worst = -np.inf
    for period in (1.0, 1.7, 2.0, 3.1):
        for _ in range(6):
            inst = realigning_schedule(rng, 3, 1.0, cert.h_min, period)
            Pi = _monodromy(A, model.W, model.b, inst, period)
            G = model.C @ Pi[:6, :6] @ model.C.T
            D = G.T @ cert.P @ G - np.exp(-2 * cert.alpha * period) * cert.P
            worst = max(worst, np.linalg.eigvalsh(0.5 * (D + D.T)).max())
    assert worst <= 1e-12 * np.linalg.norm(cert.P, 2)


def test_full_protocol_is_never_certified_even_with_a_minimum_interval():
    """At the corner (τ₀, 0) of every agent, ζ = (w, 0) with w the consensus velocity has
    Fζ = ε, so ζᵀΩζ = 2α wᵀPw + Σ τ₀|R⁻½Yᵀζ|² ≥ 0 whatever the matrices."""
    model = asy.async_model(PATH3, KP, KD, "full")
    rng = np.random.default_rng(0)
    n, de, dz = model.n, model.de, model.dz
    z = np.zeros(dz)
    z[:de] = model.C @ np.kron(np.ones(n), [0.0, 1.0])
    for _ in range(5):
        G = rng.standard_normal((de, de))
        S = rng.standard_normal((n, 2, 2))
        R = np.array([np.eye(2) + 0.1 * (s @ s.T) for s in S])
        flow, _ = asy.forward_matrices(model, 0.05, 1.0, 0.5, G @ G.T + np.eye(de),
                                       S + np.swapaxes(S, 1, 2), R,
                                       rng.standard_normal((n, 2, de)),
                                       rng.standard_normal((n, dz, 2)),
                                       corners=np.zeros((1, n), int))
        assert z @ flow[0] @ z >= -1e-12
    assert asy.ForwardLKF(PATH3, KP, KD, "full", 1.0, h_min=0.5).test(0.0).certificate is None


@pytest.mark.xdist_group("async_paper")
def test_paper_certificate(async_paper_certificate):
    res = async_paper_certificate
    cert = res.certificate
    fam = asy.ForwardLKF(PAPER, KP, KD, "position", 1.0)
    # a large programme: Clarabel without iterative refinement (engine.backends)
    assert fam.program.options == {"iterative_refinement_enable": False}
    # 0.1730 at tol 1e-4 (docs/asynchronous.md §3a); the sawtooth functional proves 0.1671
    assert 0.1720 <= res.alpha == cert.alpha <= 0.17453
    assert res.alpha >= 0.99 * 0.174527 - 1e-3  # the slowest schedule found, less the tol
    assert res.solver_failures == 0 and cert.checked_margin > 0
    assert 1.0 < cert.constant(fam.model) < 50.0
    # the slowest asynchronous schedule found decays at 0.174527: above it must be refused
    assert fam.feasible(0.1746) is None


ADVERSARIAL = [("uniform", 0), ("uniform", 1), ("periodic", 0), ("staggered", 0),
               ("phases", 3), ("mixed", 0), ("fast", 0), ("worst", 0)]


@pytest.mark.xdist_group("async_paper")
@pytest.mark.parametrize("law,seed", ADVERSARIAL)
def test_certificate_sound_against_simulation(async_paper_certificate, law, seed):
    """No run beats the certificate: exactly for ``eᵀP_low e ≤ e^{−2αt} e(0)ᵀPe(0)`` (the
    theorem's conclusion, with round-off slack only) at every output point, and for the
    fitted rate (a least-squares slope over [24, 120] s, which may differ from the
    asymptotic rate by O(oscillation/window), about 1e-3: 0.005 + 3 standard errors)."""
    cert = async_paper_certificate.certificate
    model = asy.async_model(PAPER, KP, KD, "position")
    horizon = 120.0
    rng = np.random.default_rng([seed, 99])
    x0, v0 = initial_conditions(rng, 6)
    if law == "worst":  # the slowest periodic schedule the search found (0.17453)
        phase = [0.0, 0.0, 0.5, 0.0, 0.5, 0.5]
        iv = [np.concatenate([[p if p > 0 else 1.0], np.ones(int(horizon) + 1)]) for p in phase]
    else:
        iv = asy.async_intervals(rng, 6, 1.0, horizon, law)
    sim = asy.simulate_async(PAPER, KP, KD, "position", x0, v0, iv, horizon, dense=2)
    e = model.coordinates(sim.x, sim.v)
    low = np.einsum("ti,ij,tj->t", e, cert.lower_matrix(), e)
    start = e[0] @ cert.P @ e[0]
    bound = np.exp(-2 * cert.alpha * sim.t) * start * (1 + 1e-9) + 1e-24 * start
    assert np.all(bound >= low)
    fit = asy.async_decay(sim, PI)
    assert fit["rate"] >= cert.alpha - (0.005 + 3 * fit["stderr"])
