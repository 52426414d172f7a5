"""Exact rates of constant sampling (sdconsensus.analysis.rates): against iterated maps and
the continuous-time limit, the bound as the minimum over a dense grid, unstable modes, and the
grid of matrix exponentials by doubling."""
import numpy as np
import pytest

from sdconsensus.analysis import rates
from sdconsensus.analysis.rates import constant_sampling_bound, continuous_rate, periodic_rate
from sdconsensus.modes import system_matrices

LAM2 = 0.6234898018587336


def _simulated_rate(A, Bd, h, steps=20000):
    """Decay rate of ‖y_k‖ under constant sampling, from iterating the sampled map."""
    from scipy.linalg import expm

    m = A.shape[0]
    M = np.zeros((2 * m, 2 * m))
    M[:m, :m], M[:m, m:] = A, Bd
    E = expm(M * h)
    Phi = E[:m, :m] + E[:m, m:]
    y = np.ones(m)
    logs = []
    for _ in range(steps):
        y = Phi @ y
        n = np.linalg.norm(y)
        logs.append(np.log(n))
        y /= n
    # growth over the second half only: the transient (and, for a repeated
    # eigenvalue, the polynomial factor) fades as steps grow
    return -np.sum(logs[steps // 2:]) / ((steps - steps // 2) * h)


@pytest.mark.parametrize("lam", [0.62, -0.9, 0.3])
@pytest.mark.parametrize("h", [0.3, 1.0])
def test_periodic_rate_matches_iteration(lam, h):
    A, B = system_matrices(1.0, 2.0, "full")
    assert periodic_rate(A, lam * B, h) == pytest.approx(_simulated_rate(A, lam * B, h), abs=1e-3)


def test_small_h_tends_to_continuous_limit():
    A, B = system_matrices(1.0, 3.0, "position")
    Bd = 0.5 * B
    assert periodic_rate(A, Bd, 1e-5) == pytest.approx(continuous_rate(A, Bd), rel=1e-4)


def test_bound_is_minimum_over_dense_grid():
    A, B = system_matrices(1.0, 2.0, "full")
    Bd = 0.6234898 * B
    b = constant_sampling_bound(A, Bd, 1.0)
    dense = periodic_rate(A, Bd, np.linspace(1e-3, 1.0, 5000))
    assert b.upper_bound <= dense.min() + 1e-12
    assert 0 < b.h <= 1.0
    assert periodic_rate(A, Bd, b.h) == pytest.approx(b.upper_bound, abs=1e-12)
    # the paper's example: the worst constant interval is h = τ̄ for λ_2
    assert b.h == pytest.approx(1.0)
    assert b.upper_bound == pytest.approx(0.33697, abs=1e-4)


def test_unstable_mode_gives_negative_bound():
    A, B = system_matrices(1.0, 0.2, "position")
    b = constant_sampling_bound(A, -1.0 * B, 3.0)
    assert b.upper_bound < 0


def test_exp_grid_is_the_exponential_at_every_point():
    A, B = system_matrices(1.0, 2.0, "full")
    M = np.zeros((4, 4))
    M[:2, :2], M[:2, 2:] = A, LAM2 * B
    from scipy.linalg import expm

    for count in (1, 2, 7, 64):
        grid = rates._exp_grid(M, 0.1, 0.03, count)
        ref = np.stack([expm(M * (0.1 + 0.03 * k)) for k in range(count)])
        np.testing.assert_allclose(grid, ref, rtol=1e-11, atol=1e-13)

