"""The dense interior-point method for linear margin problems (sdconsensus.engine.dense_lp):
its optima against HiGHS and Clarabel, its duals against the KKT conditions and Clarabel's
sensitivities, and failure (never a wrong answer) where it cannot converge."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from sdconsensus import families
from sdconsensus.engine import dense_lp
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices

LAMS = spectrum(from_spec("paper").adjacency).eigenvalues


def _random_lp(seed, m, n):
    """A feasible, bounded LP: random rows through an interior point, plus a box."""
    rng = np.random.default_rng(seed)
    x0 = rng.normal(size=n)
    G = rng.normal(size=(m, n))
    h = G @ x0 + rng.uniform(0.1, 2.0, size=m)
    A = np.vstack([G, np.eye(n), -np.eye(n), rng.normal(size=(1, n))])
    b = np.concatenate([h, x0 + 5, 5 - x0, [0.0]])
    b[-1] = A[-1] @ x0  # one equality through x0
    ineq = np.ones(b.size, bool)
    ineq[-1] = False
    return rng.normal(size=n), A, b, ineq


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 31 - 1), m=st.integers(1, 200), n=st.integers(1, 20))
def test_optimum_and_kkt_match_highs(seed, m, n):
    q, A, b, ineq = _random_lp(seed, m, n)
    res = dense_lp.solve(q, A, b, ineq, tol=1e-9)
    assert res.status == "solved"
    ref = linprog(q, A_ub=A[ineq], b_ub=b[ineq], A_eq=A[~ineq], b_eq=b[~ineq],
                  bounds=[(None, None)] * n, method="highs")
    assert ref.status == 0
    assert q @ res.z == pytest.approx(ref.fun, rel=1e-6, abs=1e-6)
    # KKT: stationarity, primal feasibility, dual sign, complementarity
    assert np.abs(A.T @ res.y + q).max() < 1e-6 * (1 + np.abs(q).max())
    assert np.abs(A @ res.z + res.s - b).max() < 1e-6 * (1 + np.abs(b).max())
    assert res.s[ineq].min() >= 0 and res.y[ineq].min() >= 0
    assert np.all(res.s[~ineq] == 0)
    assert res.s[ineq] @ res.y[ineq] < 1e-5 * (1 + abs(ref.fun))


def test_infeasible_programme_fails_rather_than_answers():
    # x ≤ −1 and x ≥ 1: no point; the method has no infeasibility detection and must fail
    A = np.array([[1.0], [-1.0]])
    b = np.array([-1.0, -1.0])
    res = dense_lp.solve(np.array([1.0]), A, b, np.array([True, True]))
    assert res.status != "solved" and res.z is None


@pytest.mark.parametrize("variant", ["full", "position"])
@pytest.mark.parametrize("alpha", [0.0, 0.1, 0.15])
def test_polar_margin_problem_matches_clarabel(variant, alpha):
    A, B = system_matrices(1.0, 2.0, variant)
    fam = families.make("polar", A, B, 1.0)
    lam = float(LAMS[1])
    prog = fam.program_for(lam)
    pts = fam.points(lam, alpha)
    ours = prog._solve_dense_lp(pts)
    ref = prog._solve_clarabel(pts)
    assert ours.solver == "dense-lp" and ours.x is not None
    assert ours.t == pytest.approx(ref.t, abs=1e-7)
    # the slope dt*/dα the search steps by comes from the duals: it agrees with Clarabel's
    # and with a finite difference of the optimum
    eps = 1e-4
    dp = (np.asarray(pts) - np.asarray(fam.points(lam, alpha + eps))) / -eps
    slope, slope_ref = float(np.sum(ours.grad * dp)), float(np.sum(ref.grad * dp))
    assert slope == pytest.approx(slope_ref, rel=1e-3)
    t_eps = prog._solve_dense_lp(fam.points(lam, alpha + eps)).t
    assert slope == pytest.approx((t_eps - ours.t) / eps, rel=2e-2, abs=1e-4)
    # the solve the engine runs goes to the dense method first
    assert prog.solve(pts).solver == "dense-lp"


def test_psd_programme_never_goes_to_the_lp_method():
    A, B = system_matrices(1.0, 2.0, "full")
    fam = families.make("lifted", A, B, 1.0)
    prog = fam.program_for(float(LAMS[1]))
    assert not prog.is_linear
    assert prog.solve(fam.points(float(LAMS[1]), 0.1)).solver == "clarabel"
