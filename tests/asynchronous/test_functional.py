"""The sawtooth-weighted asynchronous certificate (sdconsensus.asynchronous.functional):
re-checked at every vertex, both relaxations, never for the full protocol.  The pipeline's
certificate on the paper's example is the forward-weighted one (test_forward.py)."""

import numpy as np
import pytest

from sdconsensus import asynchronous, graphs
from sdconsensus import asynchronous as asy

KP, KD = 1.0, 2.0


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
                               starts=1, budget=60)
    sync = asy.periodic_schedule_rate(adj, KP, KD, "position", [np.array([0.0])] * 3, 1.0)
    assert 0.15 < sep.alpha <= min(ub["rate"], sync["rate"])


def test_the_programme_runs_clarabel_without_iterative_refinement():
    """A large programme: Clarabel without iterative refinement (engine.backends), with
    either relaxation."""
    adj = graphs.from_spec("path:3").adjacency
    for relaxation in ("separable", "vertices"):
        lkf = asy.AsyncLKF(adj, KP, KD, "position", 1.0, relaxation=relaxation)
        assert dict(lkf.program.options) == {"iterative_refinement_enable": False}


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


def test_asynchronous_refuses_the_self_sampled_protocol():
    adj = graphs.from_spec("ring:4").adjacency
    with pytest.raises(ValueError, match="paper's protocol only"):
        asynchronous.async_model(adj, KP, KD, "self_sampled")
