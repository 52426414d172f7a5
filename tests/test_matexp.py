"""The stacked matrix exponential against an independent long-double Taylor series,
SciPy's, and closed forms."""

import math

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm

from sdconsensus import matexp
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
@pytest.mark.parametrize("kp, kd", [(1.0, 2.0), (100.0, 1.0), (1e3, 1.0), (1e4, 1.0),
                                    (1e-4, 1e4)])
def test_interval_generators_match_long_double_taylor(variant, kp, kd):
    """The matrices the project exponentiates, ``[[A, cB], [0, 0]] h``, over the gains'
    domain: non-normal at large gains, where scaling by the 1-norm alone would square
    needlessly often and lose accuracy past the lifted verification's 1e-12 inflation."""
    A, B = system_matrices(kp, kd, variant)
    h = np.linspace(1e-4, 1.0, 3 * BATCH_MIN)
    # at k_d = 10⁴, the domain's end, the generators are stiff (k_d h up to 10⁴) and the
    # error reaches 8e-13 by every scaling tried: within the 1e-12 but not by much
    bound = 1e-12 if kd >= 1e4 else 2e-13
    for c in (-1.0, 0.05, 1.0):
        M = h[:, None, None] * sampled_generator(A, c * B)
        ref = np.stack([taylor_reference(m) for m in M])
        assert relative_errors(expm(M), ref).max() < bound, (kp, kd, c)


@pytest.mark.parametrize("b", [1.0, 1e4, 1e8, 1e10])
def test_strongly_non_normal_triangular_matrices(b):
    """``e^[[a, b], [0, d]] = [[e^a, b (e^a − e^d)/(a − d)], [0, e^d]]``: the 1-norm grows
    with b, the exponential's conditioning does not."""
    a, d = np.linspace(-2.0, 1.5, BATCH_MIN), np.linspace(1.0, -3.0, BATCH_MIN)
    M = np.zeros((BATCH_MIN, 2, 2))
    M[:, 0, 0], M[:, 0, 1], M[:, 1, 1] = a, b, d
    E = expm(M)
    exact = np.zeros_like(M)
    exact[:, 0, 0], exact[:, 1, 1] = np.exp(a), np.exp(d)
    exact[:, 0, 1] = b * (np.exp(a) - np.exp(d)) / (a - d)
    assert relative_errors(E, exact).max() < 1e-14


def test_each_matrix_is_scaled_on_its_own():
    """A matrix's exponential does not depend on the other matrices of its stack."""
    rng = np.random.default_rng(5)
    small = rng.normal(size=(BATCH_MIN, 3, 3)) * 1e-2
    large = rng.normal(size=(1, 3, 3)) * 30.0
    alone = expm(small)
    together = expm(np.concatenate([small, large]))
    assert np.array_equal(together[:BATCH_MIN], alone)
    assert relative_errors(together[BATCH_MIN], taylor_reference(large[0])) < 1e-11


def test_closed_forms():
    h = np.linspace(0.0, 50.0, 3 * BATCH_MIN)
    # the double integrator's generator is nilpotent: e^{[[0, h], [0, 0]]} = [[1, h], [0, 1]]
    N = np.zeros((h.size, 2, 2))
    N[:, 0, 1] = h
    E = expm(N)
    # within a few ulps (η = 0 for a nilpotent matrix: no squaring at all)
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
    assert BATCH_MIN <= 4 * 6
    rng = np.random.default_rng(3)
    M = rng.normal(size=(4, 6, 3, 3))  # 24 matrices: the stacked path, shape kept
    E = expm(M)
    assert E.shape == M.shape
    for idx in np.ndindex(4, 6):
        assert relative_errors(E[idx], taylor_reference(M[idx])) < 1e-14
    one = rng.normal(size=(3, 3))
    assert np.array_equal(expm(one), scipy_expm(one))  # a single matrix: SciPy's
    few = rng.normal(size=(BATCH_MIN - 1, 3, 3))
    assert np.array_equal(expm(few), scipy_expm(few))


def test_scaling_boundary():
    """Matrices of 1-norm on either side of 5.37 (Higham 2005's θ₁₃; η, which decides
    here, lies below) and far above it, against the long-double reference."""
    base = np.array([[0.3, 1.0], [-0.7, -0.2]])
    base = base / np.abs(base).sum(axis=0).max()
    norms = np.array([THETA_13 * (1 - 1e-12), THETA_13 * (1 + 1e-12), 40.0, 700.0])
    M = np.repeat(norms, BATCH_MIN // 4 + 1)[:, None, None] * base
    E = expm(M)
    ref = np.stack([taylor_reference(m) for m in M])
    assert relative_errors(E, ref).max() < 1e-12


@pytest.mark.parametrize("bad", [np.zeros((BATCH_MIN, 2, 3)), np.zeros(3)])
def test_not_square(bad):
    with pytest.raises(ValueError, match="square"):
        expm(bad)


@pytest.mark.parametrize("count", [1, BATCH_MIN])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_not_finite(count, bad):
    """Refused on both paths (SciPy's would return NaN)."""
    M = np.zeros((count, 2, 2))
    M[count - 1, 0, 0] = bad
    with pytest.raises(ValueError, match="finite"):
        expm(M)


def test_overflowing_norms_and_complex_input():
    M = np.full((BATCH_MIN, 2, 2), 1e308)
    with pytest.raises(ValueError, match="overflow"):
        expm(M)
    with pytest.raises(TypeError, match="real"):
        expm(np.eye(2) * 1j)


def reference_squarings(m, with_ell=True):
    """The power of two of Al-Mohy and Higham (2009) for one matrix, from its definition:
    η = min(max(d₆, d₈), max(d₈, d₁₀)), ``d_k = ‖m^k‖₁^{1/k}``, ``s = ⌈log₂(η/θ₁₃)⌉₊``,
    then (``with_ell``) ``ℓ = ⌈log₂(|c₂₇| ‖|m 2^{−s}|^{27}‖₁ / (u ‖m 2^{−s}‖₁)) / 26⌉₊``."""
    norm1 = lambda x: float(np.abs(x).sum(axis=0).max())  # noqa: E731
    d = {k: norm1(np.linalg.matrix_power(m, k)) ** (1 / k) for k in (6, 8, 10)}
    eta = min(max(d[6], d[8]), max(d[8], d[10]))
    s = max(0, math.ceil(math.log2(eta / THETA_13))) if eta > 0 else 0
    if not with_ell:
        return s
    a = np.abs(m) * 2.0 ** -s
    c27 = math.factorial(13) ** 2 / (math.factorial(26) * math.factorial(27))
    alpha = c27 * norm1(np.linalg.matrix_power(a, 27)) / norm1(a)
    return s + max(0, math.ceil(math.log2(alpha / 2.0 ** -53) / 26))


def test_the_power_of_two_is_the_papers():
    """Each matrix's power of two against its definition, on matrices where η is far below
    the norm (non-normal), where ℓ adds squarings, and on normal ones."""
    rng = np.random.default_rng(9)
    mats = [rng.normal(size=(4, 4)) * 10.0 for _ in range(12)]
    mats += [np.array([[1.0, b], [0.0, -1.0]]) for b in (1e3, 1e6, 1e9)]
    mats += [np.array([[-1.0, b], [0.0, -1.01]]) for b in (1e2, 1e4)]
    mats += [np.diag([x, -0.5 * x]) for x in (1e-3, 3.0, 300.0)]
    M = np.zeros((len(mats), 4, 4))
    for i, m in enumerate(mats):
        M[i, :m.shape[0], :m.shape[1]] = m
    A2 = M @ M
    A4 = A2 @ A2
    got = matexp._squarings(M, matexp._norm1(M), A2, A4, A4 @ A2)
    want = [reference_squarings(m) for m in M]
    assert list(got) == want
    assert any(w > reference_squarings(m, with_ell=False)
               for w, m in zip(want, M, strict=True))


@pytest.mark.parametrize("x, s", [(THETA_13 * (1 - 1e-12), 0), (THETA_13 * (1 + 1e-12), 1),
                                  (THETA_13 * 48.0, 6)])
def test_scaling_of_normal_matrices_at_theta(x, s):
    """A diagonal matrix of spectral radius x is squared ⌈log₂(x/θ₁₃)⌉ times."""
    M = np.repeat(np.diag([x, -0.5 * x])[None], BATCH_MIN, axis=0)
    A2 = M @ M
    A4 = A2 @ A2
    assert set(matexp._squarings(M, matexp._norm1(M), A2, A4, A4 @ A2)) == {s}
    # exp is conditioned like x at x: each squaring doubles the relative error
    np.testing.assert_allclose(expm(M)[0], np.diag(np.exp([x, -0.5 * x])), rtol=1e-13)


def test_a_singular_denominator_fails_no_other_matrix(monkeypatch):
    """Where the batched solve fails, every other matrix gets its batched result and the
    failing one SciPy's."""
    rng = np.random.default_rng(2)
    M = rng.normal(size=(BATCH_MIN + 4, 3, 3))
    expected = expm(M)
    real_solve = np.linalg.solve
    bad = M[5].copy()

    def solve(Q, P):
        # the batched solve fails, and so does matrix 5's own
        if Q.ndim == 3 or np.array_equal(Q, failing.get("Q")):
            raise np.linalg.LinAlgError("Singular matrix")
        return real_solve(Q, P)

    calls = []
    monkeypatch.setattr(matexp, "_scipy_expm", lambda m: calls.append(m) or scipy_expm(m))
    failing = {}  # the denominator of matrix 5, taken as the one-by-one solve starts

    def one_by_one(Mi, Q, P, s):
        failing["Q"] = Q[5]
        return real_one_by_one(Mi, Q, P, s)

    real_one_by_one = matexp._solve_one_by_one
    monkeypatch.setattr(matexp, "_solve_one_by_one", one_by_one)
    monkeypatch.setattr(matexp.np.linalg, "solve", solve)
    got = expm(M)
    others = [i for i in range(M.shape[0]) if i != 5]
    assert np.array_equal(got[others], expected[others])
    assert len(calls) == 1 and np.array_equal(calls[0], bad)
    np.testing.assert_allclose(got[5], scipy_expm(bad), rtol=1e-13)
