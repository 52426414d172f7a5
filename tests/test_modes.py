"""The mode matrices and the exact interval map (sdconsensus.modes): Φ(h) against solve_ivp,
the protocol variants' matrices, labels and mode parameters, the consensus mode's structure
and closed forms, and the modes of a network evolving by their interval maps.

The self-sampled protocol: the agent's own state is sampled too.  On [t_k, t_{k+1}) agent
i applies
    v̇_i = k_p Σ_j (x_j(t_k) − x_i(t_k))/δ_i + k_d Σ_j (v_j(t_k) − v_i(t_k))/δ_i
(``self_sampled``) or k_p Σ_j (x_j(t_k) − x_i(t_k))/δ_i − k_d v_i
(``self_sampled_position``); each mode obeys ẏ = A y + (λ − 1) B y(t_k).
"""
import numpy as np
import pytest
from helpers import agents_ivp as _agents_ivp
from scipy.integrate import solve_ivp

from sdconsensus import graphs
from sdconsensus.modes import (
    SELF_SAMPLED_VARIANTS,
    VARIANT_LABELS,
    VARIANTS,
    beta_closed_form,
    check_variant,
    consensus_mode_map,
    distinct_modes,
    interval_map,
    mode_parameter,
    system_matrices,
    variant_label,
    variant_prose_name,
)
from sdconsensus.simulate import initial_conditions

KP, KD = 1.0, 2.0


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


def test_matrices_and_mode_parameter():
    A, B = system_matrices(1.5, 2.5, "self_sampled")
    np.testing.assert_array_equal(A, [[0, 1], [0, 0]])
    np.testing.assert_array_equal(B, [[0, 0], [1.5, 2.5]])
    A, B = system_matrices(1.5, 2.5, "self_sampled_position")
    np.testing.assert_array_equal(A, [[0, 1], [0, -2.5]])
    np.testing.assert_array_equal(B, [[0, 0], [1.5, 0]])
    assert mode_parameter("self_sampled", 0.25) == -0.75
    assert mode_parameter("self_sampled_position", 1.0) == 0.0
    assert mode_parameter("full", 0.25) == 0.25
    np.testing.assert_allclose(mode_parameter("self_sampled", np.array([-1.0, 1.0])), [-2, 0])
    with pytest.raises(ValueError, match="variant must be one of"):
        mode_parameter("self", 0.5)


@pytest.mark.parametrize("spec", ["ring:4", "paper"])
@pytest.mark.parametrize("variant", SELF_SAMPLED_VARIANTS)
def test_modes_follow_the_agent_equations(rng, spec, variant):
    """Every mode z_i = (T⁻¹x)_i evolves by the interval map at factor λ_i − 1."""
    adj = graphs.from_spec(spec).adjacency
    sp = graphs.spectrum(adj)
    n = adj.shape[0]
    x0, v0 = initial_conditions(rng, n)
    h = rng.uniform(0.1, 1.0, 6)
    x, v = _agents_ivp(adj, KP, KD, variant, x0, v0, h)
    Tinv = np.linalg.inv(sp.T)
    A, B = system_matrices(KP, KD, variant)
    for i, lam in enumerate(sp.eigenvalues):
        y = np.array([(Tinv @ x0)[i], (Tinv @ v0)[i]])
        for hk in h:
            y = interval_map(A, (lam - 1.0) * B, hk) @ y
        np.testing.assert_allclose(y, [(Tinv @ x)[i], (Tinv @ v)[i]], atol=1e-8)


def test_consensus_mode_closed_forms():
    h = np.array([1e-3, 0.3, 1.0, 2.5])
    mu, beta = consensus_mode_map(KP, KD, "self_sampled", h)
    np.testing.assert_allclose(mu, h, rtol=1e-12)
    np.testing.assert_allclose(beta, 1.0, rtol=1e-12)
    mu, beta = consensus_mode_map(KP, 3.0, "self_sampled_position", h)
    np.testing.assert_allclose(mu, (1 - np.exp(-3.0 * h)) / 3.0, rtol=1e-10)
    np.testing.assert_allclose(beta, np.exp(-3.0 * h), rtol=1e-10)


def test_every_variant_has_its_labels():
    assert set(VARIANT_LABELS) == set(VARIANTS)
    assert variant_label("full") == "full" and variant_prose_name("position") == "position-only"
    assert variant_label("self_sampled") == "self-sampled (full)"
    assert check_variant("position") == "position"
    with pytest.raises(ValueError, match="variant must be one of"):
        check_variant("velocity")
