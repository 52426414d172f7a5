"""Asynchronous exchange: exact event-driven simulation and the network certificate."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from sdconsensus import asynchronous as asy
from sdconsensus import graphs
from sdconsensus.settings import AsyncSettings
from sdconsensus.simulate import initial_conditions, sampling_intervals, simulate

KP, KD = 1.0, 2.0
PAPER = graphs.from_spec("paper").adjacency
PI = graphs.spectrum(PAPER).pi


def _ivp_reference(adj, variant, x0, v0, intervals, horizon):
    """solve_ivp between events, each neighbour's last broadcast held (the definition)."""
    W = graphs.weighted_adjacency(adj)
    n = W.shape[0]
    inst = asy.broadcast_instants(intervals, horizon)
    events = np.unique(np.concatenate(inst + [[horizon]]))
    y = np.concatenate([x0, v0])
    held = np.zeros((n, 2))
    out = [y.copy()]
    kd_send = KD if variant == "full" else 0.0
    for a, b in zip(events[:-1], events[1:], strict=True):
        for j in range(n):
            if np.any(inst[j] == a):
                held[j] = y[j], y[n + j]
        u = KP * (W @ held[:, 0]) + kd_send * (W @ held[:, 1])

        def rhs(_t, z, u=u):
            return np.concatenate([z[n:], -KP * z[:n] - KD * z[n:] + u])

        y = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
        out.append(y.copy())
    return events, np.array(out)


@pytest.mark.parametrize("variant", ["full", "position"])
def test_simulator_matches_solve_ivp(variant):
    adj = graphs.from_spec("ring:4").adjacency
    rng = np.random.default_rng(7)
    x0, v0 = initial_conditions(rng, 4)
    iv = asy.async_intervals(rng, 4, 1.0, 6.0, "uniform")
    sim = asy.simulate_async(adj, KP, KD, variant, x0, v0, iv, 6.0, dense=1)
    t_ref, y_ref = _ivp_reference(adj, variant, x0, v0, iv, 6.0)
    assert sim.t_events.size == t_ref.size > 12  # the agents' instants are interleaved
    np.testing.assert_allclose(sim.t_events, t_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(sim.x_events, y_ref[:, :4], rtol=0, atol=1e-8)
    np.testing.assert_allclose(sim.v_events, y_ref[:, 4:], rtol=0, atol=1e-8)


@pytest.mark.parametrize("variant", ["full", "position"])
def test_identical_sequences_are_the_synchronous_protocol(variant):
    rng = np.random.default_rng(3)
    x0, v0 = initial_conditions(rng, 6)
    h = sampling_intervals(rng, 1.0, 25.0)
    ref = simulate(PAPER, KP, KD, variant, x0, v0, h, dense=3)
    sim = asy.simulate_async(PAPER, KP, KD, variant, x0, v0, [h] * 6, 25.0, dense=3)
    np.testing.assert_allclose(sim.t, ref.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.x, ref.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.v, ref.v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.t_events, ref.t_samples, rtol=0, atol=1e-12)


def test_same_seed_same_arrays():
    def run(seed):
        rng = np.random.default_rng(seed)
        x0, v0 = initial_conditions(rng, 6)
        iv = asy.async_intervals(rng, 6, 1.0, 20.0, "uniform")
        return asy.simulate_async(PAPER, KP, KD, "full", x0, v0, iv, 20.0, dense=2)

    a, b, c = run(11), run(11), run(12)
    for key, val in a.arrays().items():
        np.testing.assert_array_equal(val, b.arrays()[key])
    assert not np.array_equal(a.t_events, c.t_events)


@settings(max_examples=40, deadline=None)
@given(law=st.sampled_from(asy.ASYNC_LAWS), n=st.integers(1, 7),
       tau_bar=st.floats(0.05, 3.0), horizon=st.floats(0.1, 30.0), seed=st.integers(0, 2**31),
       low_frac=st.floats(0.05, 1.0))
def test_intervals_admissible_and_cover_the_horizon(law, n, tau_bar, horizon, seed, low_frac):
    iv = asy.async_intervals(np.random.default_rng(seed), n, tau_bar, horizon, law,
                             low=low_frac * tau_bar)
    assert len(iv) == n
    for h in iv:
        assert np.all(h > 0) and np.all(h <= tau_bar * (1 + 1e-12))
        ends = np.cumsum(h)  # the instants, as the simulator forms them
        assert ends[-1] >= horizon and (h.size == 1 or ends[-2] < horizon)
    if law == "periodic":  # all in phase: one shared sequence
        assert all(np.array_equal(h, iv[0]) for h in iv)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), law=st.sampled_from(asy.ASYNC_LAWS),
       variant=st.sampled_from(asy.VARIANTS), shift=st.floats(-10.0, 10.0),
       scale=st.floats(-3.0, 3.0))
def test_linear_and_invariant_under_a_common_shift(seed, law, variant, shift, scale):
    """The map is linear and consensus equilibria (x = c·1, v = 0) are fixed."""
    adj = graphs.from_spec("path:4").adjacency
    rng = np.random.default_rng(seed)
    x1, v1 = initial_conditions(rng, 4)
    x2, v2 = initial_conditions(rng, 4)
    iv = asy.async_intervals(rng, 4, 1.0, 8.0, law)

    def run(x, v):
        return asy.simulate_async(adj, KP, KD, variant, x, v, iv, 8.0, dense=2)

    s1, s2 = run(x1, v1), run(x2, v2)
    combo = run(scale * x1 + x2, scale * v1 + v2)
    np.testing.assert_allclose(combo.x, scale * s1.x + s2.x, atol=1e-10)
    np.testing.assert_allclose(combo.v, scale * s1.v + s2.v, atol=1e-10)
    shifted = run(x1 + shift, v1)
    np.testing.assert_allclose(shifted.x, s1.x + shift, atol=1e-10)
    np.testing.assert_allclose(shifted.v, s1.v, atol=1e-10)
    # every agent's broadcasts are events, and nothing else is
    ev = set(sim_t for sim_t in s1.t_events[:-1])
    assert ev == set(np.concatenate(s1.broadcasts))


# -- exact rates of periodic schedules --------------------------------------------------
def test_periodic_schedule_rate_reproduces_the_synchronous_bounds():
    sync = [np.array([0.0])] * 6
    pos = asy.periodic_schedule_rate(PAPER, KP, KD, "position", sync, 1.0)
    # the exact synchronous network bound at tau_bar = 1 (binding mode lambda_2, h = 1)
    assert pos["rate"] == pytest.approx(0.174546, abs=2e-6)
    full = asy.periodic_schedule_rate(PAPER, KP, KD, "full", sync, 1.0)
    # synchronous full: the consensus velocity decays like beta(1) = 2/e, unseen by the
    # disagreement, whose slowest mode at h = 1 is lambda = -0.90 (0.3218)
    assert full["rate"] == pytest.approx(-np.log(2 / np.e), abs=1e-9)
    assert full["disagreement_rate"] == pytest.approx(0.32182, abs=1e-4)


def test_full_variant_decays_arbitrarily_slowly_under_fast_unequal_broadcasts():
    """Periods h and 2h: the rate falls like k_p πᵀh/2 and the disagreement sees it."""
    rates = []
    for h in (0.1, 0.02):
        inst = [np.array([0.0, h]) if j % 2 == 0 else np.array([0.0]) for j in range(6)]
        r = asy.periodic_schedule_rate(PAPER, KP, KD, "full", inst, 2 * h)
        periods = np.array([h if j % 2 == 0 else 2 * h for j in range(6)])
        assert r["max_gap"] == pytest.approx(2 * h)
        assert r["disagreement_rate"] == pytest.approx(r["rate"], rel=1e-9)
        assert r["rate"] == pytest.approx(KP * PI @ periods / 2, rel=0.12)
        rates.append(r["rate"])
    assert rates[1] < 0.016 < 0.06 < rates[0]


# -- the certificate ----------------------------------------------------------------------
def _assert_proves(model, cert):
    """Independent re-check: P, S_j, R_j > 0 and Ω < 0 at all 2^n vertices."""
    assert np.linalg.eigvalsh(cert.P).min() > 0
    assert np.linalg.eigvalsh(cert.S).min() > 0 and np.linalg.eigvalsh(cert.R).min() > 0
    Om = asy.vertex_matrices(model, cert.alpha, cert.tau_bar, cert.P, cert.S, cert.R, cert.Y)
    assert Om.shape == (2 ** model.n, model.dz, model.dz)
    assert np.linalg.eigvalsh(0.5 * (Om + np.swapaxes(Om, 1, 2))).max() < 0
    assert cert.checked_margin > 0


def test_certificate_small_graph_both_relaxations():
    adj = graphs.from_spec("path:3").adjacency
    sep = asy.AsyncLKF(adj, KP, KD, "position", 1.0).max_alpha(tol=1e-3)
    vert = asy.AsyncLKF(adj, KP, KD, "position", 1.0, relaxation="vertices").max_alpha(tol=1e-3)
    model = asy.async_model(adj, KP, KD, "position")
    for res in (sep, vert):
        _assert_proves(model, res.certificate)
        assert res.solver_failures == 0
    assert vert.alpha >= sep.alpha - 1e-3  # the exact vertex form is never worse
    # below every exact rate of an admissible schedule
    ub = asy.async_upper_bound(adj, KP, KD, "position", 1.0, np.random.default_rng(0),
                               starts=1, grid=4, sweeps=1)
    sync = asy.periodic_schedule_rate(adj, KP, KD, "position", [np.array([0.0])] * 3, 1.0)
    assert 0.15 < sep.alpha <= min(ub["rate"], sync["rate"])


def test_full_variant_is_never_certified():
    """The consensus velocity w = C(1 ⊗ e₂) makes wᵀΩw ≥ 0 at the vertex τ = 0."""
    adj = graphs.from_spec("path:3").adjacency
    model = asy.async_model(adj, KP, KD, "full")
    rng = np.random.default_rng(0)
    n, de, dz = model.n, model.de, model.dz
    w = np.zeros(dz)
    w[:de] = model.C @ np.kron(np.ones(n), [0.0, 1.0])
    for _ in range(5):
        G = rng.standard_normal((de, de))
        S = np.array([np.eye(2) + 0.1 * rng.standard_normal((2, 2)) for _ in range(n)])
        S = 0.5 * (S + np.swapaxes(S, 1, 2))
        Y = rng.standard_normal((n, dz, 2))
        Om = asy.vertex_matrices(model, 0.0, 1.0, G @ G.T + np.eye(de), S, S, Y,
                                 vertices=np.zeros((1, n)))[0]
        assert w @ Om @ w >= -1e-12
    assert asy.AsyncLKF(adj, KP, KD, "full", 1.0).test(0.0).certificate is None


@pytest.fixture(scope="module")
def paper_certificate():
    """The paper's example, position variant, tau_bar = 1 s: the largest certified rate."""
    fam = asy.AsyncLKF(PAPER, KP, KD, "position", 1.0)
    res = fam.max_alpha(tol=2e-3)
    return fam, res


def test_paper_certificate(paper_certificate):
    fam, res = paper_certificate
    cert = res.certificate
    # 0.1671 at tol 1e-3; synchronous: 0.1745 certified, 0.17455 exact
    assert 0.165 <= res.alpha == cert.alpha <= 0.1675
    assert res.solver_failures == 0
    _assert_proves(fam.model, cert)
    assert 1.0 < cert.constant(fam.model) < 10.0  # overshoot of the disagreement bound
    # above the slowest asynchronous schedule found (0.17453): must be refused
    assert fam.feasible(0.175) is None


ADVERSARIAL = [("uniform", 0), ("uniform", 1), ("uniform", 2), ("periodic", 0),
               ("staggered", 0), ("phases", 3), ("mixed", 0), ("fast", 0), ("worst", 0)]


@pytest.mark.parametrize("law,seed", ADVERSARIAL)
def test_certificate_sound_against_simulation(paper_certificate, law, seed):
    """No run beats the certificate: exactly for eᵀPe, and for the fitted rate.

    ``eᵀPe ≤ e^{−2αt} e(0)ᵀPe(0)`` is what the proof gives (docs/asynchronous.md), checked
    at every output point with round-off slack only.  The fitted rate is a least-squares
    slope of log‖disagreement‖ over [24, 120] s; log‖·‖ oscillates within each broadcast
    interval by a bounded amount and the fit window is finite, so the slope can differ
    from the asymptotic rate by O(oscillation/window) — about 1e-3 here; we allow
    0.005 + 3 standard errors.
    """
    fam, res = paper_certificate
    cert = res.certificate
    horizon = 120.0
    rng = np.random.default_rng([seed, 99])
    x0, v0 = initial_conditions(rng, 6)
    if law == "worst":  # the slowest periodic schedule async_upper_bound found (0.17453)
        phase = [0.0, 0.0, 0.5, 0.0, 0.5, 0.5]
        iv = [np.concatenate([[p if p > 0 else 1.0], np.ones(int(horizon) + 1)]) for p in phase]
    else:
        iv = asy.async_intervals(rng, 6, 1.0, horizon, law)
    sim = asy.simulate_async(PAPER, KP, KD, "position", x0, v0, iv, horizon, dense=2)
    e = fam.model.coordinates(sim.x, sim.v)
    V = np.einsum("ti,ij,tj->t", e, cert.P, e)
    bound = np.exp(-2 * cert.alpha * sim.t) * V[0] * (1 + 1e-9) + 1e-24 * V[0]
    assert np.all(bound >= V)
    fit = asy.async_decay(sim, PI)
    assert fit["rate"] >= cert.alpha - (0.005 + 3 * fit["stderr"])
    assert fit["rate"] > 0.17  # every run observed decays faster than 0.17 (exact >= 0.1745)


def test_monte_carlo_is_seeded_per_law_and_run():
    """Same seed, same rates; adding a law leaves the other laws' draws unchanged."""
    g = graphs.from_spec("ring:4")
    s = AsyncSettings(laws=("uniform",), runs=2, seed=7, horizon=20.0, low=0.1, high=1.0)
    one = asy.async_monte_carlo(g.adjacency, "position", s, spec="ring:4")
    two = asy.async_monte_carlo(g.adjacency, "position", s.replace(laws=("uniform", "fast")),
                                spec="ring:4")
    assert [r["rate"] for r in one] == [r["rate"] for r in two if r["law"] == "uniform"]
    other = asy.async_monte_carlo(g.adjacency, "position", s.replace(seed=8), spec="ring:4")
    assert [r["rate"] for r in one] != [r["rate"] for r in other]
    assert all(r["events"] > 0 and np.isfinite(r["rate"]) for r in two)


def test_summary_row_counts_runs_below_the_certificate():
    import pandas as pd

    runs = pd.DataFrame(dict(graph="g", variant="position", law=["uniform", "fast", "fast"],
                             rate=[0.20, 0.15, 0.30]))
    certs = pd.DataFrame(dict(graph=["g"], kp=[1.0], kd=[2.0], tau_bar=[1.0],
                              variant=["position"], best_alpha=[0.17], upper_bound=[0.18]))
    rec = dict(graph="g", variant="position", kp=1.0, kd=2.0, tau_bar=1.0, certified=0.16,
               slowest_schedule_rate=0.17)
    row = asy.summary_row(rec, runs, certs)
    assert row["below_certificate"] == 1 and row["empirical_min"] == 0.15
    assert row["empirical_min_law"] == "fast" and row["sync_best"] == 0.17
    assert asy.summary_row(dict(rec, certified=None), runs, certs)[
        "below_certificate"] is None
