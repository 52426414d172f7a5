"""The clock-dependent certificate's event model, knots and eigenvalue bound
(sdconsensus.asynchronous.clocked_check, docs/asynchronous.md §3b): the model against the
simulator's exact maps, the supports keeping each clock to its own gap, and the bound on a
matrix polynomial's smallest eigenvalue against a fine grid.  The re-check itself is tested
on solved certificates in test_clocked.py."""

import numpy as np
import pytest
from helpers import all_broadcast, event_coordinates
from scipy.linalg import expm

from sdconsensus import graphs
from sdconsensus.asynchronous import clocked_check as clocked
from sdconsensus.asynchronous.functional import async_model
from sdconsensus.asynchronous.schedules import _monodromy

KP, KD = 1.0, 2.0
PATH3 = graphs.from_spec("path:3").adjacency
A = np.array([[0.0, 1.0], [-KP, -KD]])


def test_event_model_is_the_simulators_flow_and_broadcast():
    """One gap of the simulator's exact map (one agent broadcasts at its end) equals
    ``J_j e^{F t}`` in the event coordinates."""
    for variant in ("full", "position"):
        m = async_model(PATH3, KP, KD, variant)
        em = clocked.event_model(PATH3, KP, KD, variant)
        T, R = event_coordinates(m)
        # every agent at 0; agent 1 also at 0.3 (period 0.3 + 0.3 for the others)
        Pi = _monodromy(A, m.W, m.b, [np.array([0.0]), np.array([0.0, 0.3]),
                                      np.array([0.0])], 0.55)
        want = expm(em.F * 0.25) @ em.jump(1) @ expm(em.F * 0.3)
        np.testing.assert_allclose(T @ Pi @ R, want @ T @ all_broadcast(m) @ R, atol=1e-12)


def test_supports_keep_each_clock_to_its_own_gap():
    em = clocked.event_model(graphs.from_spec("paper").adjacency, KP, KD, "full")
    for j in range(em.n):
        E, U = em.E[j], em.U[j]
        np.testing.assert_allclose(E @ E.T, np.eye(E.shape[0]), atol=1e-13)
        np.testing.assert_allclose(U @ U.T, np.eye(U.shape[0]), atol=1e-13)
        assert E.shape == (4, em.d) and U.shape[0] <= 8
        # another agent's broadcast (r_k ← 0) does not touch agent j's term
        for k in range(em.n):
            if k != j:
                np.testing.assert_array_equal(E[:, em.de + k], 0.0)
        # U spans E^T and F^T E^T: projecting them onto U changes nothing
        for X in (E.T, em.F.T @ E.T):
            np.testing.assert_allclose(U.T @ (U @ X), X, atol=1e-12)


def test_knots():
    k = clocked.clock_knots(0.2, 1.0, 2)
    np.testing.assert_allclose(k, [0.0, 0.2, np.sqrt(0.2), 1.0])
    np.testing.assert_array_equal(clocked.clock_knots(1.0, 1.0, 3), [0.0, 1.0])
    for bad in (0.0, -0.1, 1.5):
        with pytest.raises(ValueError, match="h_min"):
            clocked.clock_knots(bad, 1.0, 2)


def test_poly_min_eig_is_a_lower_bound_and_close():
    rng = np.random.default_rng(4)
    for _ in range(20):
        C = rng.standard_normal((5, 3, 3))
        C = C + np.swapaxes(C, 1, 2)
        L = rng.uniform(0.1, 1.0)
        s = np.linspace(0, L, 20001)
        true = np.linalg.eigvalsh(np.tensordot(s[:, None] ** np.arange(5), C, axes=1))[:, 0].min()
        C[0] += (0.01 - true) * np.eye(3)  # smallest eigenvalue about 0.01
        bound = clocked.poly_min_eig(C, L)
        assert 0 < bound <= 0.01 + 1e-9 and bound > 0.01 - 1e-3
        C[0] -= 0.02 * np.eye(3)  # now about −0.01: never reported positive
        assert clocked.poly_min_eig(C, L) < 0
