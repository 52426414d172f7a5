import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sdconsensus.modes import (
    beta_closed_form,
    consensus_mode_map,
    distinct_modes,
    interval_map,
    system_matrices,
)


def _ivp_map(A, Bd, h):
    """Φ(h) column by column from solve_ivp with the held input B_d y(t_k)."""
    m = A.shape[0]
    cols = []
    for j in range(m):
        y0 = np.eye(m)[j]
        sol = solve_ivp(lambda t, y, y0=y0: A @ y + Bd @ y0, (0, h), y0, rtol=1e-11,
                        atol=1e-13)
        cols.append(sol.y[:, -1])
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("m", [2, 3])
def test_interval_map_matches_solve_ivp(rng, m):
    for _ in range(3):
        A = rng.normal(size=(m, m))
        Bd = rng.normal(size=(m, m))
        for h in (0.05, 0.7, 1.9):
            np.testing.assert_allclose(interval_map(A, Bd, h), _ivp_map(A, Bd, h),
                                       rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("variant", ["full", "position"])
@pytest.mark.parametrize("lam", [0.62, -0.9, 1.0])
def test_mode_map_matches_solve_ivp(variant, lam):
    A, B = system_matrices(1.0, 2.0, variant)
    hs = np.array([0.1, 0.5, 1.0])
    batch = interval_map(A, lam * B, hs)
    for k, h in enumerate(hs):
        np.testing.assert_allclose(batch[k], _ivp_map(A, lam * B, h), rtol=1e-8, atol=1e-10)


def test_interval_map_at_zero_is_identity():
    A, B = system_matrices(3.0, 0.5, "full")
    np.testing.assert_allclose(interval_map(A, 0.3 * B, 0.0), np.eye(2), atol=1e-15)


def test_system_matrices_values():
    A, B = system_matrices(1.5, 2.5, "full")
    np.testing.assert_array_equal(A, [[0, 1], [-1.5, -2.5]])
    np.testing.assert_array_equal(B, [[0, 0], [1.5, 2.5]])
    _, Bp = system_matrices(1.5, 2.5, "position")
    np.testing.assert_array_equal(Bp, [[0, 0], [1.5, 0]])
    with pytest.raises(ValueError, match="variant"):
        system_matrices(1, 2, "velocity")


@pytest.mark.parametrize("kp,kd", [(1.0, 3.0), (1.0, 2.0), (2.0, 1.0)])  # σ > 0, = 0, < 0
def test_consensus_mode_structure_and_beta(kp, kd):
    h = np.linspace(0.01, 3.0, 50)
    mu, beta = consensus_mode_map(kp, kd, "full", h)
    Phi = interval_map(*system_matrices(kp, kd, "full"), h)
    np.testing.assert_allclose(Phi[:, 0, 0], 1.0, atol=1e-12)
    np.testing.assert_allclose(Phi[:, 1, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(beta, beta_closed_form(kp, kd, h), rtol=1e-10, atol=1e-12)
    assert np.all(np.abs(beta) < 1)


def test_distinct_modes_merges_repeated_eigenvalues():
    lam, mult = distinct_modes([1.0, 0.5, 0.5 + 1e-12, -0.25, -1.0, -1.0])
    np.testing.assert_allclose(lam, [0.5, -0.25, -1.0])
    assert mult.tolist() == [2, 1, 2]
