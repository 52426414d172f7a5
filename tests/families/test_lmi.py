"""The paper's LMIs (sdconsensus.families.lmi), printed and derived: their blocks, the
certificates re-checked from their own matrices, the paper's example values, both backends,
the derived LMI never above the exact bound, the printed one above it, and the derived
functional decaying along trajectories."""
import numpy as np
import pytest

from sdconsensus import families
from sdconsensus.analysis.bounds import constant_sampling_bound
from sdconsensus.families import lmi
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import interval_map, system_matrices
from sdconsensus.settings import CertificationSettings

PAPER_LAMBDAS = spectrum(from_spec("paper").adjacency).eigenvalues[1:]


def _random_psd(rng, m):
    X = rng.normal(size=(m, m))
    return X @ X.T + 0.1 * np.eye(m)


def test_printed_and_derived_blocks_coincide_at_alpha_zero(rng):
    A, B = system_matrices(1.0, 2.0, "full")
    for _ in range(5):
        P, R, S = (_random_psd(rng, 2) for _ in range(3))
        Q = rng.normal(size=(4, 2))
        Bd = 0.4 * B
        args = (P, R, S, Q[:2], Q[2:], A, Bd, Bd.T @ R @ Bd)
        a = lmi.lmi_blocks(*args, 0.0, 1.0, "printed", np.block)
        b = lmi.lmi_blocks(*args, 0.0, 1.0, "derived", np.block)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        # ... and differ by exactly 4ασ̄S in the (2,2) block of LMI 1 when α > 0
        a = lmi.lmi_blocks(*args, 0.1, 1.0, "printed", np.block)
        b = lmi.lmi_blocks(*args, 0.1, 1.0, "derived", np.block)
        np.testing.assert_allclose(b[0][2:, 2:] - a[0][2:, 2:], 4 * 0.1 * 1.0 * S, atol=1e-12)
        np.testing.assert_array_equal(a[1], b[1])


def test_max_alpha_equal_for_both_methods_at_alpha_zero_feasibility():
    A, B = system_matrices(1.0, 2.0, "full")
    for method in lmi.METHODS:
        cert = families.make(method, A, B, 1.0)
        assert cert.feasible(0.62, 0.0) is not None
    # an unstable mode: neither reading certifies even α = 0
    A, B = system_matrices(1.0, 0.2, "position")
    for method in lmi.METHODS:
        res = families.make(method, A, B, 3.0).max_alpha(-1.0)
        assert res.alpha is None and res.certificate is None


@pytest.mark.parametrize("method", lmi.METHODS)
@pytest.mark.parametrize("variant", ["full", "position"])
def test_certificate_recheck_from_its_own_matrices(method, variant):
    A, B = system_matrices(1.0, 2.0, variant)
    cert = families.make(method, A, B, 1.0)
    res = cert.max_alpha(PAPER_LAMBDAS[0])
    c = res.certificate
    assert res.alpha is not None and c.alpha == res.alpha
    # an independent reconstruction of the LMIs from the returned matrices
    Bd = c.lam * B
    L1, L2 = lmi.lmi_blocks(c.P, c.R, c.S, c.Q[:2], c.Q[2:], A, Bd, Bd.T @ c.R @ Bd,
                            c.alpha, 1.0, method, np.block)
    for X in (c.P, c.R, c.S):
        assert np.linalg.eigvalsh(X).min() > 0
    for L in (L1, L2):
        np.testing.assert_allclose(L, L.T, atol=1e-9)
        assert np.linalg.eigvalsh(L).max() < 0
    assert c.checked_margin > 0.5 * cert.margin
    # bisection bracket: tol-close to infeasibility
    assert cert.feasible(c.lam, res.alpha + 2e-4) is None or res.alpha + 2e-4 >= cert.cap(c.lam)


def test_paper_example_values():
    """Our certified values for the paper's example (k_p=1, k_d=2, τ̄=1), per mode λ_2."""
    lam2 = PAPER_LAMBDAS[0]
    got = {}
    for variant in ("full", "position"):
        A, B = system_matrices(1.0, 2.0, variant)
        for method in lmi.METHODS:
            got[variant, method] = families.make(method, A, B, 1.0).max_alpha(lam2).alpha
    assert got["full", "printed"] == pytest.approx(0.3757, abs=3e-4)
    assert got["full", "derived"] == pytest.approx(0.1418, abs=3e-4)
    assert got["position", "printed"] == pytest.approx(0.2102, abs=3e-4)
    assert got["position", "derived"] == pytest.approx(0.1719, abs=3e-4)


def test_backends_agree():
    A, B = system_matrices(1.0, 2.0, "full")
    for method in lmi.METHODS:
        a = families.make(method, A, B, 1.0, CertificationSettings(backend="clarabel"))
        b = families.make(method, A, B, 1.0, CertificationSettings(backend="cvxpy"))
        for lam in (PAPER_LAMBDAS[0], PAPER_LAMBDAS[-1]):
            assert a.max_alpha(lam).alpha == pytest.approx(b.max_alpha(lam).alpha, abs=2e-4)
            ta = a.program.solve(a.points(lam, 0.1)).t
            tb = b.program.solve(b.points(lam, 0.1)).t
            assert ta == pytest.approx(tb, rel=1e-4, abs=1e-9)


@pytest.mark.parametrize("kp,kd,tau", [(1.0, 2.0, 1.0), (2.0, 1.0, 0.5), (0.5, 1.5, 1.5),
                                       (1.0, 3.0, 0.8)])
@pytest.mark.parametrize("variant", ["full", "position"])
def test_derived_never_exceeds_exact_bound(kp, kd, tau, variant):
    A, B = system_matrices(kp, kd, variant)
    cert = families.make("derived", A, B, tau)
    for lam in (0.9, 0.62, 0.0, -0.5, -1.0):
        res = cert.max_alpha(lam)
        bound = constant_sampling_bound(A, lam * B, tau)
        if res.alpha is not None:
            assert res.alpha <= bound.upper_bound + 1e-6


def test_printed_exceeds_exact_bound_on_paper_example():
    """The printed sign certifies more than constant sampling at h = τ̄ achieves."""
    for variant in ("full", "position"):
        A, B = system_matrices(1.0, 2.0, variant)
        lam2 = PAPER_LAMBDAS[0]
        alpha = families.make("printed", A, B, 1.0).max_alpha(lam2).alpha
        rho = np.abs(np.linalg.eigvals(interval_map(A, lam2 * B, 1.0))).max()
        assert alpha > -np.log(rho) + 0.01


def _functional(c, A, Bd, tau_bar, t_grid, y_grid, yk, tk):
    """V of the paper's functional along one interval, integral by the trapezoid rule."""
    tau = t_grid - tk
    ydot = y_grid @ A.T + yk @ Bd.T
    q = np.einsum("ti,ij,tj->t", ydot, c.R, ydot)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(t_grid))])
    xi = y_grid - yk
    return (np.einsum("ti,ij,tj->t", y_grid, c.P, y_grid)
            + (tau_bar - tau) * (np.einsum("ti,ij,tj->t", xi, c.S, xi) + integral))


@pytest.mark.parametrize("variant", ["full", "position"])
def test_derived_functional_decays_along_trajectories(rng, variant):
    """e^{2αt} V(t) is non-increasing for a derived certificate, under random sampling."""
    tau_bar = 1.0
    A, B = system_matrices(1.0, 2.0, variant)
    lam = PAPER_LAMBDAS[0]
    c = families.make("derived", A, B, tau_bar).max_alpha(lam).certificate
    Bd = lam * B
    for _ in range(3):
        y = rng.normal(size=2)
        t0 = 0.0
        prev = np.inf
        for h in rng.uniform(0.05, tau_bar, size=12):
            s = np.linspace(0.0, h, 400)
            ys = np.stack([interval_map(A, Bd, si) @ y for si in s])
            V = _functional(c, A, Bd, tau_bar, t0 + s, ys, y, t0)
            Wv = np.exp(2 * c.alpha * (t0 + s)) * V
            assert Wv[0] <= prev * (1 + 1e-9)
            assert np.all(np.diff(Wv) <= 1e-7 * Wv[0])
            prev = Wv[-1]
            y, t0 = ys[-1], t0 + h
