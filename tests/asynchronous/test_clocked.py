"""The full protocol's certificate with a minimum broadcast interval
(sdconsensus.asynchronous.clocked, docs/asynchronous.md §3b): its search, its re-check on
solved certificates, and its certificates against exact periodic maps of admissible
schedules (no certificate algebra involved); the event model and the eigenvalue bound are
in test_clocked_check.py."""

import numpy as np
import pytest
from helpers import all_broadcast, event_coordinates, realigning_schedule
from scipy.linalg import expm

from sdconsensus import graphs
from sdconsensus.asynchronous import clocked
from sdconsensus.asynchronous.functional import async_model
from sdconsensus.asynchronous.schedules import _monodromy, periodic_schedule_rate
from sdconsensus.asynchronous.search import async_upper_bound

KP, KD = 1.0, 2.0
PATH3 = graphs.from_spec("path:3").adjacency
A = np.array([[0.0, 1.0], [-KP, -KD]])


@pytest.fixture(scope="module")
def path_certificate():
    """path:3, full protocol, intervals in [0.2, 1]: the search below the slowest schedule
    found (0.0814, every agent every 0.2 s with shifted phases)."""
    bound = async_upper_bound(PATH3, KP, KD, "full", 1.0, np.random.default_rng(0),
                              h_min=0.2, key="disagreement_rate")
    lkf = clocked.ClockedLKF(PATH3, KP, KD, "full", 1.0, 0.2)
    return lkf, bound, lkf.max_alpha(tol=2e-3, alpha_max=bound["rate"], guess=0.9 * bound["rate"])


def test_path_certificate_reaches_the_slowest_schedule(path_certificate):
    lkf, bound, res = path_certificate
    cert = res.certificate
    # 0.0788 of 0.0814 (docs/asynchronous.md §3b); the input-delay functionals prove nothing
    assert 0.9 * bound["rate"] <= res.alpha < bound["rate"] == pytest.approx(0.0814, abs=1e-3)
    assert res.solver_failures == 0 and cert.checked_margin > 0 and cert.margin > 0
    assert 1.0 <= cert.constant(lkf.model) < 100.0
    # above the slowest schedule's rate nothing may be certified
    assert lkf.test(1.05 * bound["rate"]).certificate is None


def test_the_margins_slope_from_the_duals_matches_a_difference(path_certificate):
    """dt*/dα from the duals (the search's Newton steps; an equality's dual enters with
    cvxpy's opposite sign) against a central difference of the margin over ±5e-3 (the
    solver's margins are good to about 1e-6); beyond the boundary the margin is flat near
    zero, and so is its slope."""
    lkf, bound, _ = path_certificate
    for alpha in (0.05, 0.07):
        r = lkf.test(alpha)
        diff = (lkf.test(alpha + 5e-3).margin - lkf.test(alpha - 5e-3).margin) / 1e-2
        assert r.slope < 0 and r.slope == pytest.approx(diff, rel=0.05)
    beyond = lkf.test(1.05 * bound["rate"])
    assert beyond.certificate is None and abs(beyond.slope) < 1e-3


def test_exact_periodic_maps_respect_the_path_certificate(path_certificate):
    """At an instant where every agent broadcasts, V = z̃ᵀP_0z̃; over a period T that starts
    and ends there the theorem gives ``ΦᵀP_0Φ ⪯ e^{−2αT}P_0`` with Φ the exact map (the
    simulator's monodromy).  Random schedules with gaps in [h_min, τ̄]."""
    lkf, _, res = path_certificate
    cert, m = res.certificate, async_model(PATH3, KP, KD, "full")
    T, R = event_coordinates(m)
    rng = np.random.default_rng(7)
    worst = -np.inf
    for period in (1.0, 1.3, 2.0, 2.9):
        for _ in range(8):
            inst = realigning_schedule(rng, 3, 1.0, 0.2, period, extra=4)
            Phi = T @ all_broadcast(m) @ _monodromy(A, m.W, m.b, inst, period) @ R
            D = Phi.T @ cert.P0 @ Phi - np.exp(-2 * cert.alpha * period) * cert.P0
            worst = max(worst, np.linalg.eigvalsh(0.5 * (D + D.T)).max())
    assert worst <= 1e-12 * np.linalg.norm(cert.P0, 2)


def test_the_slowest_schedule_respects_the_certificate_at_its_own_phase(path_certificate):
    """The slowest schedule (shifted phases, so the agents never broadcast together): at
    the instant after its first event the clocks are τ; the certificate's matrix P(τ) must
    satisfy ``ΦᵀP(τ)Φ ⪯ e^{−2αT}P(τ)`` for the exact map Φ of one period from there."""
    lkf, bound, res = path_certificate
    cert, em = res.certificate, lkf.model
    period, inst = bound["period"], [np.atleast_1d(i) % bound["period"] for i in bound["instants"]]
    events = sorted((float(t), j) for j in range(3) for t in inst[j])
    t0 = events[0][0]
    tau = np.array([t0 - max(t for t in inst[j] if t <= t0) if min(inst[j]) <= t0
                    else t0 - (max(inst[j]) - period) for j in range(3)])
    seq = [(t, j) for t, j in events if t > t0] + [(t + period, j) for t, j in events if t <= t0]
    Phi, t = np.eye(em.d), t0
    for te, j in seq:
        Phi = em.jump(j) @ expm(em.F * (te - t)) @ Phi
        t = te
    P = cert.matrix(em, tau)
    L = np.linalg.cholesky(P)
    Li = np.linalg.inv(L)
    top = np.linalg.eigvalsh(Li @ Phi.T @ P @ Phi @ Li.T).max()
    assert top <= np.exp(-2 * cert.alpha * period) * (1 + 1e-10)
    # and the schedule's rate is what the search said: the certificate is below it
    assert periodic_schedule_rate(PATH3, KP, KD, "full", bound["instants"], period)[
        "disagreement_rate"] == pytest.approx(bound["rate"], rel=1e-9)


def test_recheck_refuses_what_does_not_hold(path_certificate):
    _, _, res = path_certificate
    import dataclasses

    cert, em = res.certificate, clocked.event_model(PATH3, KP, KD, "full")
    assert clocked.check_clocked_certificate(em, cert) > 0
    # a faster rate with the same matrices
    assert clocked.check_clocked_certificate(
        em, dataclasses.replace(cert, alpha=1.5 * cert.alpha)) < 0
    # a coupling of a gap outside its agent's support: broadcasts would raise V
    P0 = cert.P0.copy()
    P0[em.de, em.de + 1] = P0[em.de + 1, em.de] = 1e-3
    assert clocked.check_clocked_certificate(em, dataclasses.replace(cert, P0=P0)) == -np.inf
    # knots that do not end at tau_bar, or pieces that do not match them
    assert clocked.check_clocked_certificate(
        em, dataclasses.replace(cert, knots=cert.knots * 0.9)) == -np.inf
    assert clocked.check_clocked_certificate(
        em, dataclasses.replace(cert, C=[c[:-1] for c in cert.C])) == -np.inf
    # a smaller minimum interval than the one solved for: the jumps must then hold on
    # the first piece [0, 0.2] too, where they do not
    assert clocked.check_clocked_certificate(em, dataclasses.replace(cert, h_min=0.05)) < 0


def test_each_solve_gets_the_programmes_solver_options(path_certificate, monkeypatch):
    """ClockedLKF.test hands cvxpy SOLVER_OPTIONS (a solver error is "failed", not
    certified)."""
    import cvxpy as cp

    lkf = path_certificate[0]
    seen = {}

    def fake_solve(**kw):
        seen.update(kw)
        raise cp.error.SolverError("stop here")

    monkeypatch.setattr(lkf.problem, "solve", fake_solve)
    r = lkf.test(0.01)
    assert r.certificate is None and r.failed
    assert seen["solver"] == "CLARABEL" and seen["iterative_refinement_enable"] is False
    assert seen["tol_feas"] == 1e-9 and seen["warm_start"] is False


def test_settings_and_errors():
    # the engine's options, without iterative refinement, at tolerances of 1e-9
    assert clocked.SOLVER_OPTIONS["iterative_refinement_enable"] is False
    assert clocked.SOLVER_OPTIONS["direct_solve_method"] == "faer"
    assert {clocked.SOLVER_OPTIONS[k] for k in ("tol_gap_abs", "tol_gap_rel", "tol_feas")} \
        == {1e-9}
    with pytest.raises(ValueError, match="degree"):
        clocked.ClockedLKF(PATH3, KP, KD, "full", 1.0, 0.2, degree=3)
    from sdconsensus.domains import DomainError
    from sdconsensus.settings import AsyncSettings

    with pytest.raises(DomainError, match="clocked_degree"):
        AsyncSettings(clocked_degree=5)
    with pytest.raises(DomainError, match="clocked_pieces"):
        AsyncSettings(clocked_pieces=0)


def test_periodic_broadcasting_with_unrelated_phases():
    """``h_min = τ̄``: every agent broadcasts every τ̄ at its own phase.  The broadcast
    condition then holds at τ̄ only; the certificate stays below the slowest phase pattern
    found, and the same matrices are refused for a shorter minimum interval."""
    import dataclasses

    bound = async_upper_bound(PATH3, KP, KD, "full", 1.0, np.random.default_rng(0),
                              h_min=1.0, key="disagreement_rate")
    lkf = clocked.ClockedLKF(PATH3, KP, KD, "full", 1.0, 1.0, pieces=1)
    np.testing.assert_array_equal(lkf.knots, [0.0, 1.0])
    res = lkf.max_alpha(tol=5e-3, alpha_max=bound["rate"], guess=0.9 * bound["rate"])
    assert 0.8 * bound["rate"] <= res.alpha < bound["rate"]
    cert = res.certificate
    assert clocked.check_clocked_certificate(
        lkf.model, dataclasses.replace(cert, h_min=0.5)) < 0


def _problem_data(lkf):
    """Clarabel's data (c, A, b) of the compiled programme at its parameters' values."""
    data, _, _ = lkf.problem.get_problem_data("CLARABEL")
    return data["c"], data["A"].toarray(), data["b"]


def test_a_programme_restated_for_another_h_min_is_the_one_compiled_for_it():
    """set_h_min changes the pieces' lengths (parameters) and nothing else: the data of
    a programme compiled at h_min = 0.2 and re-stated at 0.5 (at the same α) equal those
    of one compiled at 0.5, and its certificate carries the new knots and passes the
    solver-free re-check there."""
    reused = clocked.ClockedLKF(PATH3, KP, KD, "full", 1.0, 0.2)
    reused.test(0.05)  # compiled, and solved, at h_min = 0.2
    fresh = clocked.ClockedLKF(PATH3, KP, KD, "full", 1.0, 0.5)
    assert reused.accepts(0.5) and reused.accepts(0.05)
    reused.set_h_min(0.5)
    np.testing.assert_array_equal(reused.knots, fresh.knots)
    reused._set_alpha(0.1)
    fresh._set_alpha(0.1)
    for a, b in zip(_problem_data(reused), _problem_data(fresh), strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    r = reused.test(0.1)
    # every solve starts afresh: the margin does not depend on the solves before it
    assert r.margin == pytest.approx(fresh.test(0.1).margin, rel=1e-9, abs=1e-14)
    assert reused.test(0.1).margin == pytest.approx(r.margin, rel=1e-9, abs=1e-14)
    assert r.certificate is not None and r.certificate.h_min == 0.5
    np.testing.assert_array_equal(r.certificate.knots, fresh.knots)
    assert clocked.check_clocked_certificate(reused.model, r.certificate) > 0
    # h_min = tau_bar has a structure of its own: neither problem takes the other's
    top = clocked.ClockedLKF(PATH3, KP, KD, "full", 1.0, 1.0)
    assert not reused.accepts(1.0) and not top.accepts(0.5) and not reused.accepts(0.0)
    with pytest.raises(ValueError, match="changes the pieces"):
        reused.set_h_min(1.0)
    with pytest.raises(ValueError, match="h_min must lie in"):
        reused.set_h_min(0.0)


def test_certify_clocked_with_reuses_a_compiled_programme(monkeypatch):
    """``problems`` keeps one programme per structure: a second h_min below tau_bar
    re-states the first, h_min = tau_bar compiles its own."""
    from sdconsensus.settings import AsyncSettings

    built = []
    real = clocked.ClockedLKF

    class Counting(real):
        def __init__(self, *a, **kw):
            built.append(a[5])
            super().__init__(*a, **kw)

    monkeypatch.setattr(clocked, "ClockedLKF", Counting)
    s = AsyncSettings(clocked_degree=2, clocked_pieces=1, clocked_tol=1e-2)
    problems = []
    for h in (0.2, 0.5, 1.0):
        res = clocked.certify_clocked_with(PATH3, "full", s, h, 0.2, problems=problems)
        assert res.certificate is None or res.certificate.h_min == h
    assert built == [0.2, 1.0] and len(problems) == 2
