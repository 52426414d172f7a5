"""The stacked matrix exponential against an independent long-double Taylor series,
SciPy's, and closed forms."""

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm

from sdconsensus.matexp import BATCH_MIN, THETA_13, expm
from sdconsensus.modes import sampled_generator, system_matrices


def taylor_reference(m):
    """``e^m`` in long double: scaled below 1/4, 40 Taylor terms, squared back."""
    m = np.asarray(m, np.longdouble)
    norm = float(np.abs(m).sum(axis=0).max())
    s = max(0, int(np.ceil(np.log2(norm / 0.25)))) if norm > 0 else 0
    a = m / np.longdouble(2) ** s
    out = term = np.eye(len(m), dtype=np.longdouble)
    for k in range(1, 40):
        term = term @ a / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def relative_errors(E, ref):
    ref = np.asarray(ref, np.longdouble)
    return (np.abs(E - ref).max(axis=(-2, -1)) / np.abs(ref).max(axis=(-2, -1))).astype(float)


@pytest.mark.parametrize("scale", [1e-12, 1e-4, 0.1, 1.0, 5.0, 30.0])
def test_stack_matches_long_double_taylor(scale):
    rng = np.random.default_rng(7)
    M = rng.normal(size=(60, 4, 4)) * scale
    E = expm(M)
    ref = np.stack([taylor_reference(m) for m in M])
    err = relative_errors(E, ref)
    # exp's own conditioning grows with the norm; SciPy's errors on the same matrices
    # are larger (the test below), so this is not a loose bound for our method
    assert err.max() < 2e-15 * max(1.0, scale) ** 1.5 + 1e-15


def test_at_least_as_accurate_as_scipy_on_random_matrices():
    rng = np.random.default_rng(11)
    M = rng.normal(size=(80, 4, 4)) * 10.0
    ref = np.stack([taylor_reference(m) for m in M])
    ours = relative_errors(expm(M), ref)
    theirs = relative_errors(np.stack([scipy_expm(m) for m in M]), ref)
    assert np.median(ours) <= np.median(theirs)
    assert ours.max() <= theirs.max()


@pytest.mark.parametrize("variant", ["full", "position", "self_sampled",
                                     "self_sampled_position"])
def test_interval_generators_agree_with_scipy(variant):
    """The matrices the project exponentiates: ``[[A, λB], [0, 0]] h`` over h and λ."""
    A, B = system_matrices(1.0, 2.0, variant)
    h = np.linspace(1e-5, 6.0, 97)
    for lam in (0.05, 1.0, 4.0, 30.0):
        M = h[:, None, None] * sampled_generator(A, lam * B)
        E = expm(M)
        S = np.stack([scipy_expm(m) for m in M])
        assert relative_errors(E, S).max() < 5e-14


def test_closed_forms():
    h = np.linspace(0.0, 50.0, 3 * BATCH_MIN)
    # the double integrator's generator is nilpotent: e^{[[0, h], [0, 0]]} = [[1, h], [0, 1]]
    N = np.zeros((h.size, 2, 2))
    N[:, 0, 1] = h
    E = expm(N)
    # each squaring of the scaled matrix may add an ulp (h = 50 takes four)
    np.testing.assert_allclose(E[:, 0, 0], 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(E[:, 0, 1], h, rtol=1e-14, atol=0)
    assert np.all(E[:, 1, 0] == 0)
    np.testing.assert_allclose(E[:, 1, 1], 1.0, rtol=0, atol=1e-14)
    # a rotation generator: cos and sin
    R = np.zeros((h.size, 2, 2))
    R[:, 0, 1], R[:, 1, 0] = -h, h
    E = expm(R)
    np.testing.assert_allclose(E[:, 0, 0], np.cos(h), atol=1e-13 * max(1, h.max()))
    np.testing.assert_allclose(E[:, 1, 0], np.sin(h), atol=1e-13 * max(1, h.max()))
    # zero matrices (no scaling at all) give the identity exactly
    Z = expm(np.zeros((BATCH_MIN, 3, 3)))
    assert np.array_equal(Z, np.broadcast_to(np.eye(3), Z.shape))


def test_small_stacks_and_shapes():
    rng = np.random.default_rng(3)
    M = rng.normal(size=(2, 5, 3, 3))  # 10 matrices: the stacked path, shape kept
    E = expm(M)
    assert E.shape == M.shape
    for idx in np.ndindex(2, 5):
        assert relative_errors(E[idx], taylor_reference(M[idx])) < 1e-14
    one = rng.normal(size=(3, 3))
    assert np.array_equal(expm(one), scipy_expm(one))  # a single matrix: SciPy's
    few = rng.normal(size=(BATCH_MIN - 1, 3, 3))
    assert np.array_equal(expm(few), scipy_expm(few))


def test_scaling_boundary():
    """Norms on either side of θ₁₃ (no scaling, one squaring) and far above it."""
    base = np.array([[0.3, 1.0], [-0.7, -0.2]])
    base = base / np.abs(base).sum(axis=0).max()
    norms = np.array([THETA_13 * (1 - 1e-12), THETA_13 * (1 + 1e-12), 40.0, 700.0])
    M = np.repeat(norms, 2)[:, None, None] * base
    E = expm(M)
    ref = np.stack([taylor_reference(m) for m in M])
    assert relative_errors(E, ref).max() < 1e-12


@pytest.mark.parametrize("bad", [np.zeros((BATCH_MIN, 2, 3)), np.zeros(3)])
def test_not_square(bad):
    with pytest.raises(ValueError, match="square"):
        expm(bad)


def test_not_finite():
    M = np.zeros((BATCH_MIN, 2, 2))
    M[3, 0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        expm(M)
