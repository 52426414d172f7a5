"""Exact decay rates of constant sampling, the building blocks of every upper bound.

Constant sampling at ``h`` decays exactly at ``r(h) = −ln ρ(Φ(h))/h``; its infimum over
``[h_min, τ̄]`` (:func:`constant_sampling_bound`, with the continuous-time limit
``−max Re eig(A + B_d)`` when ``h_min = 0``) is the first of the bounds that
:mod:`sdconsensus.analysis.bounds` searches.  Interval maps on an equispaced grid of h
come from a semigroup (:func:`linspace_maps`), spectral radii of 2 × 2 stacks from their
characteristic polynomial (:func:`spectral_radius`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sdconsensus.matexp import expm
from sdconsensus.modes import sampled_generator
from sdconsensus.settings import SearchSettings

DEFAULT_GRID = SearchSettings().n_grid


@dataclasses.dataclass(frozen=True)
class RateBound:
    """An upper bound on the decay rate and the constant interval attaining it.

    ``h = 0.0`` means the continuous-time limit attains it.
    """

    upper_bound: float
    h: float


def spectral_radius(M):
    """Spectral radius of each matrix of a stack ``(..., m, m)``.

    2×2 matrices use the closed form of their characteristic polynomial (much faster
    than a batched eigenvalue routine; the sequence searches evaluate millions).
    """
    M = np.asarray(M, float)
    if M.shape[-1] != 2:
        return np.abs(np.linalg.eigvals(M)).max(axis=-1)
    return radius_2x2(M[..., 0, 0] + M[..., 1, 1],
                      M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0])


def radius_2x2(tr, det):
    """Spectral radius of 2×2 matrices from their traces and determinants (arrays)."""
    disc = tr * tr - 4.0 * det
    real = 0.5 * (np.abs(tr) + np.sqrt(np.abs(disc)))  # real roots: the larger modulus
    cplx = np.sqrt(np.abs(det))  # complex pair: |z|² = det
    return np.where(disc >= 0, real, cplx)


def _log_radius_near_identity(X):
    """``ln ρ(I + X)`` for a stack of ``X``, accurate when ``X`` is small.

    With ``μ`` the eigenvalues of ``X``, ``ln|1 + μ| = ½ log1p(2 Re μ + |μ|²)``: no
    cancellation when ``Φ = I + X`` is close to the identity (short intervals).
    """
    mu = np.linalg.eigvals(np.asarray(X, float))
    return 0.5 * np.log1p(2 * mu.real + np.abs(mu) ** 2).max(axis=-1)


def _exp_grid(M, start, step, count):
    """``e^{M (start + k·step)}`` for ``k = 0..count−1``, shape (count, n, n).

    Two matrix exponentials, then doubling: the first ``2^i`` terms times ``e^{M 2^i step}``
    give the next ``2^i``, so ``count`` terms take ``log₂ count`` batched products.
    """
    out = np.empty((count, *M.shape))
    out[0] = expm(start * M)
    S = expm(step * M)
    done = 1
    while done < count:
        take = min(done, count - done)
        out[done:done + take] = out[:take] @ S
        S = S @ S
        done += take
    return out


def _gamma_grid(A, start, step, count):
    """``Γ(start + k·step) = ∫₀ʰ e^{As} ds`` for ``k = 0..count−1``, shape (count, m, m).

    ``[[A, I], [0, 0]]`` generates ``[[e^{Ah}, Γ(h)], [0, I]]``, a semigroup in h.
    """
    A = np.asarray(A, float)
    m = A.shape[0]
    return _exp_grid(sampled_generator(A, np.eye(m)), start, step, count)[:, :m, m:]


def _grid_maps(A, Bd, start, step, count):
    """``Φ(start + k·step)`` for ``k = 0..count−1``, shape (count, m, m)."""
    m = np.asarray(A).shape[0]
    E = _exp_grid(sampled_generator(A, Bd), start, step, count)
    return E[:, :m, m:] + E[:, :m, :m]


def linspace_maps(A, Bd, h):
    """``Φ(h)`` on an equispaced grid ``h`` (as ``numpy.linspace`` makes it)."""
    step = (h[-1] - h[0]) / (h.size - 1) if h.size > 1 else 0.0
    return _grid_maps(A, Bd, h[0], step, h.size)


def _grid_rates(A, Bd, start, step, count):
    """Exact rates ``−ln ρ(Φ(h))/h`` on a grid of h, from ``Φ − I = Γ(h)(A + B_d)``."""
    Acl = np.asarray(A, float) + np.asarray(Bd, float)
    X = _gamma_grid(A, start, step, count) @ Acl
    h = start + step * np.arange(count)
    with np.errstate(divide="ignore", invalid="ignore"):
        return -_log_radius_near_identity(X) / h


def periodic_rate(A, Bd, h):
    """Exact decay rate ``−ln ρ(Φ(h)) / h`` of constant sampling at ``h`` (s).

    Evaluated from ``Φ(h) − I = Γ(h)(A + B_d)`` with ``log1p``, so it stays accurate for
    very short intervals (where ``Φ(h)`` rounds to the identity).

    Parameters
    ----------
    A, Bd : array_like, shape (m, m)
    h : float or array_like, shape (k,)
        Interval lengths, ``h > 0``.

    Returns
    -------
    float or ndarray, shape (k,)
        Rate in 1/s; ``+inf`` where ``Φ(h)`` is nilpotent, negative where unstable.
    """
    h_arr = np.atleast_1d(np.asarray(h, dtype=float))
    A = np.asarray(A, float)
    m = A.shape[0]
    E = expm(h_arr.reshape(-1, 1, 1) * sampled_generator(A, np.eye(m)))
    X = E[:, :m, m:] @ (A + np.asarray(Bd, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = -_log_radius_near_identity(X) / h_arr
    return float(r[0]) if np.ndim(h) == 0 else r


def continuous_rate(A, Bd) -> float:
    """``−max Re eig(A + B_d)``: the limit of :func:`periodic_rate` as ``h → 0``."""
    return float(-np.linalg.eigvals(np.asarray(A) + np.asarray(Bd)).real.max())


def constant_sampling_bound(A, Bd, tau_bar, n_grid=DEFAULT_GRID, refine=True,
                            h_min=0.0) -> RateBound:
    """Smallest exact rate over constant sampling intervals in ``[h_min, τ̄]``.

    Parameters
    ----------
    A, Bd : array_like, shape (m, m)
    tau_bar : float
        Maximal sampling interval (s).
    n_grid : int
        Grid points ``h_j = h_min + j (τ̄ − h_min) / n_grid``, ``j = 1..n_grid`` (and
        ``h_min`` itself when it is positive).
    refine : bool
        Refine the best grid point by zooming in on its two cells.
    h_min : float
        Smallest admissible interval (s); with 0 the continuous-time limit counts.

    Returns
    -------
    RateBound
    """
    step = (tau_bar - h_min) / n_grid
    first = h_min if h_min > 0 else step
    count = n_grid + 1 if h_min > 0 else n_grid
    h = first + step * np.arange(count)
    r = _grid_rates(A, Bd, first, step, count)
    j = int(np.argmin(r))
    best = RateBound(float(r[j]), float(h[j]))
    if refine:
        # zoom in on the best grid point: three vectorised rounds of 41 points,
        # each round narrowing to the two cells around the best point
        lo = h[j - 1] if j > 0 else max(0.5 * h[0], h_min)
        hi = h[j + 1] if j + 1 < count else h[j]
        for _ in range(3):
            if not hi > lo:
                break
            x = np.linspace(lo, hi, 41)
            rx = _grid_rates(A, Bd, lo, x[1] - x[0], x.size)
            k = int(np.argmin(rx))
            if rx[k] < best.upper_bound:
                best = RateBound(float(rx[k]), float(x[k]))
            lo, hi = x[max(k - 1, 0)], x[min(k + 1, x.size - 1)]
    if h_min == 0:
        limit = continuous_rate(A, Bd)
        if limit < best.upper_bound:
            best = RateBound(limit, 0.0)
    return best


def max_tau_bar_bound(A, Bd, alpha=0.0, h_max=None, n_grid=4000, h_min=0.0):
    """Largest τ̄ for which constant sampling still decays at rate ``alpha``.

    Any certificate of rate α valid up to τ̄ needs ``r(h) ≥ α`` for every admissible
    ``h ∈ [h_min, τ̄]``, so the first such ``h`` with ``r(h) < α`` bounds every
    certified τ̄.

    Parameters
    ----------
    A, Bd : array_like, shape (m, m)
    alpha : float
        Decay rate (1/s), ``≥ 0``.
    h_max : float, optional
        Search range ``[h_min, h_max]`` (s); default ``50 / ‖A + B_d‖`` (at least
        ``2 h_min``).
    n_grid : int
    h_min : float
        Smallest admissible interval (s); 0 admits the continuous-time limit.

    Returns
    -------
    RateBound
        ``upper_bound`` holds the largest τ̄ (s) and ``h`` the interval where the
        rate first drops below α (equal); ``inf`` if it never does within the range,
        ``0.0`` if even the continuous-time limit is below α, ``h_min`` if the rate at
        ``h_min`` is.
    """
    if h_min == 0 and continuous_rate(A, Bd) <= alpha:
        return RateBound(0.0, 0.0)
    if h_max is None:
        h_max = 50.0 / max(np.linalg.norm(np.asarray(A) + np.asarray(Bd), 2), 1e-12)
        h_max = max(h_max, 2.0 * h_min)
    if h_min > 0 and periodic_rate(A, Bd, h_min) < alpha:
        return RateBound(float(h_min), float(h_min))
    h = h_min + (h_max - h_min) * np.arange(1, n_grid + 1) / n_grid
    r = periodic_rate(A, Bd, h)
    bad = np.flatnonzero(r < alpha)
    if bad.size == 0:
        return RateBound(float("inf"), float("inf"))
    j = int(bad[0])
    lo = h[j - 1] if j > 0 else (h_min if h_min > 0 else 0.5 * h[0])
    if j == 0 and periodic_rate(A, Bd, lo) < alpha:
        lo = 1e-9 * h_max
    from scipy.optimize import brentq

    root = brentq(lambda x: periodic_rate(A, Bd, x) - alpha, lo, h[j], xtol=1e-12 * h_max)
    return RateBound(float(root), float(root))
