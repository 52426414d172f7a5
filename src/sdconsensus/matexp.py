"""Matrix exponentials of stacks of small matrices.

``scipy.linalg.expm`` takes a stack, but treats its matrices one at a time in Python (about
10 µs each for 4 × 4), and the lifted verification, the bounds' grids and the interval maps
ask for tens to thousands at once.  :func:`expm` evaluates a stack in one pass: Higham's
scaling and squaring with the [13/13] Padé approximant (N. J. Higham, *The scaling and
squaring method for the matrix exponential revisited*, SIAM J. Matrix Anal. Appl. 26,
2005), every matrix scaled by its own power of two.  The [13/13] approximant is used
at every norm: on a matrix scaled below θ₁₃ its backward error is below the unit roundoff
(the paper's Table 2.3), which holds *a fortiori* for smaller norms, so the lower-degree
approximants the paper adds for speed are not needed for accuracy.  Small stacks go to
SciPy, which is faster there.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm as _scipy_expm

#: stacks of at least this many matrices are evaluated in one pass
BATCH_MIN = 8
#: the [13/13] Padé coefficients b_0..b_13 (Higham 2005, eq. 2.8's numerators)
_B13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
        129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
        40840800.0, 960960.0, 16380.0, 182.0, 1.0)
#: the largest 1-norm at which the [13/13] approximant's backward error is below 2⁻⁵³
THETA_13 = 5.371920351148152


def expm(M):
    """``e^M`` of a square matrix or of every matrix of a stack.

    Parameters
    ----------
    M : array_like, shape (n, n) or (..., n, n)
        Real matrices with finite entries.

    Returns
    -------
    ndarray, the shape of ``M``
    """
    M = np.asarray(M, dtype=float)
    if M.ndim < 2 or M.shape[-1] != M.shape[-2]:
        raise ValueError(f"expm: need square matrices, got shape {M.shape}")
    if M.ndim == 2 or M.size // (M.shape[-1] ** 2 or 1) < BATCH_MIN:
        return _scipy_expm(M)
    shape = M.shape
    return _pade13_stack(M.reshape(-1, shape[-2], shape[-1])).reshape(shape)


def _pade13_stack(M):
    """``e^M`` for a stack ``M`` of shape (N, n, n) (see the module docstring)."""
    n = M.shape[-1]
    norm = np.abs(M).sum(axis=-2).max(axis=-1)
    if not np.all(np.isfinite(norm)):
        raise ValueError("expm: the matrices must have finite entries")
    with np.errstate(divide="ignore"):
        s = np.maximum(0, np.ceil(np.log2(norm / THETA_13))).astype(int)
    s[norm == 0] = 0
    A = M * np.ldexp(1.0, -s)[:, None, None]
    b = [c / _B13[0] for c in _B13]  # V's constant term 1: e^0 = I exactly
    eye = np.eye(n)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2)
             + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 \
        + b[0] * eye
    R = np.linalg.solve(V - U, V + U)
    for k in range(int(s.max(initial=0))):
        more = s > k
        R[more] = R[more] @ R[more]
    return R
