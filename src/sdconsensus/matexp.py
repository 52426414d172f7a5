"""Matrix exponentials of stacks of small matrices.

``scipy.linalg.expm`` takes a stack, but treats its matrices one at a time in Python, and
the lifted verification, the bounds' grids and the interval maps ask for tens to
thousands at once.  :func:`expm` evaluates a stack in one pass: scaling and squaring with
the [13/13] Padé approximant, each matrix scaled by its own power of two, the power chosen
as in Al-Mohy and Higham (*A new scaling and squaring algorithm for the matrix
exponential*, SIAM J. Matrix Anal. Appl. 31, 2009): from ``η = min(max(d₆, d₈),
max(d₈, d₁₀))``, ``d_k = ‖M^k‖₁^{1/k}`` (computed exactly, the matrices being small), and
not from ``‖M‖₁``, which for a non-normal matrix such as the interval generators
``[[A h, B_d h], [0, 0]]`` at large gains can exceed ``η`` by orders of magnitude; every
needless squaring costs accuracy.  The power is then raised where the Padé error's
leading term, bounded with ``‖|M|^{27}‖₁``, would exceed the unit roundoff (the paper's
``ℓ``).  The [13/13] approximant is used at every norm: below θ₁₃ its backward error is
below the unit roundoff, so the lower degrees the paper adds for speed are not needed for
accuracy.  Stacks of fewer than :data:`BATCH_MIN` matrices go to SciPy (the same method,
faster there).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm as _scipy_expm

#: stacks of at least this many matrices are evaluated in one pass (SciPy is faster below:
#: 4 × 4 matrices, `benchmarks/bench_matexp.py`)
BATCH_MIN = 20
#: the [13/13] Padé coefficients b_0..b_13 (numerator of the approximant)
_B13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
        129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
        40840800.0, 960960.0, 16380.0, 182.0, 1.0)
#: the bound on ``η`` below which the [13/13] approximant's backward error is below 2⁻⁵³
#: (Al-Mohy and Higham 2009, Table 3.1)
THETA_13 = 4.25
#: ``1/|c₂₇|``, the leading coefficient of the [13/13] approximant's error series:
#: ``(2m)! (2m+1)! / (m!)²`` at m = 13
_PADE_ERROR_RECIP = math.factorial(26) * math.factorial(27) / math.factorial(13) ** 2
_UNIT_ROUNDOFF = 2.0 ** -53


def expm(M):
    """``e^M`` of a square matrix or of every matrix of a stack.

    Parameters
    ----------
    M : array_like, shape (n, n) or (..., n, n)
        Real matrices with finite entries.

    Returns
    -------
    ndarray of float, the shape of ``M``

    Raises
    ------
    TypeError
        For complex input (the project's matrices are real).
    ValueError
        For matrices that are not square, an entry that is not finite, or norms that
        overflow.
    """
    if np.iscomplexobj(M):
        raise TypeError("expm: real matrices only")
    M = np.asarray(M, dtype=float)
    if M.ndim < 2 or M.shape[-1] != M.shape[-2]:
        raise ValueError(f"expm: need square matrices, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError("expm: the matrices must have finite entries")
    if M.ndim == 2 or M.size // (M.shape[-1] ** 2 or 1) < BATCH_MIN:
        return _scipy_expm(M)
    shape = M.shape
    return _pade13_stack(M.reshape(-1, shape[-2], shape[-1])).reshape(shape)


def _norm1(X):
    """1-norms (largest column sums) of a stack, shape (N,)."""
    return np.abs(X).sum(axis=-2).max(axis=-1)


def _squarings(M, norm, A2, A4, A6):
    """Each matrix's power of two ``s`` (see the module docstring), shape (N,) of int;
    ``norm`` holds the matrices' 1-norms."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        # a power that overflows (inf, or nan from inf − inf) counts as inf, so that
        # η falls back to the norm itself
        d6, d8, d10 = (np.nan_to_num(_norm1(P) ** (1 / k), nan=np.inf)
                       for P, k in ((A6, 6), (A4 @ A4, 8), (A4 @ A6, 10)))
        eta = np.fmin(np.fmin(np.fmax(d6, d8), np.fmax(d8, d10)), norm)
        s = np.where(eta > 0, np.maximum(0.0, np.ceil(np.log2(eta / THETA_13))), 0.0)
        by_norm = np.where(norm > 0, np.maximum(0.0, np.ceil(np.log2(norm / THETA_13))), 0.0)
    s = s.astype(int)
    # ℓ: more squarings where the error series' leading term would exceed the roundoff
    A = np.abs(M * np.ldexp(1.0, -s)[:, None, None])
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        # ‖|A|^27‖₁ = max of 1ᵀ|A|^27 (|A| ≥ 0), with 27 = 1 + 2 + 8 + 16
        w = np.ones((M.shape[0], 1, M.shape[-1])) @ A
        P2 = A @ A
        P8 = (P2 @ P2) @ (P2 @ P2)
        w = ((w @ P2) @ P8) @ (P8 @ P8)
        alpha = w.max(axis=(-2, -1)) / (_norm1(A) * _PADE_ERROR_RECIP)
        ell = np.ceil(np.log2(alpha / _UNIT_ROUNDOFF) / 26.0)
    # |A|^27 overflowed (α = inf): ℓ is unknown but large; scale by the norm, as Higham
    # (2005) does.  α = nan only for A = 0, which needs no squaring
    out = np.where(np.isfinite(ell), s + np.maximum(ell, 0.0), np.fmax(s, by_norm))
    return np.where(np.isnan(ell), s, out).astype(int)


def _pade13_stack(M):
    """``e^M`` for a stack ``M`` of shape (N, n, n) (see the module docstring)."""
    n = M.shape[-1]
    with np.errstate(over="ignore"):
        norm = _norm1(M)
    if not np.all(np.isfinite(norm)):
        raise ValueError("expm: the matrices' norms overflow")
    with np.errstate(over="ignore", invalid="ignore"):  # overflowing powers: formed again
        A2 = M @ M
        A4 = A2 @ A2
        A6 = A4 @ A2
    s = _squarings(M, norm, A2, A4, A6)
    # scaling by powers of two is exact: the powers of the scaled matrix are these, scaled
    scale = np.ldexp(1.0, -s)[:, None, None]
    A, A2, A4, A6 = M * scale, A2 * scale ** 2, A4 * scale ** 4, A6 * scale ** 6
    if not np.all(np.isfinite(A6)):  # the unscaled powers overflowed
        A2 = A @ A
        A4 = A2 @ A2
        A6 = A4 @ A2
    b = [c / _B13[0] for c in _B13]  # V's constant term 1: e^0 = I exactly
    eye = np.eye(n)
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2)
             + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 \
        + b[0] * eye
    try:
        R = np.linalg.solve(V - U, V + U)
    except np.linalg.LinAlgError:
        R, s = _solve_one_by_one(M, V - U, V + U, s)
    for k in range(int(s.max(initial=0))):
        more = s > k
        R[more] = R[more] @ R[more]
    return R


def _solve_one_by_one(M, Q, P, s):
    """``Q⁻¹P`` matrix by matrix, after a denominator ``Q`` singular in floating point
    failed the batched solve: the other matrices get the same result as in the batch, the
    singular ones SciPy's ``e^M`` (and no squaring, ``s = 0``)."""
    R = np.empty_like(P)
    s = s.copy()
    for i in range(M.shape[0]):
        try:
            R[i] = np.linalg.solve(Q[i], P[i])
        except np.linalg.LinAlgError:
            R[i], s[i] = _scipy_expm(M[i]), 0
    return R, s
