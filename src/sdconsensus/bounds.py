"""Exact upper bounds on any certified decay rate.

Constant sampling with any ``h ∈ (0, τ̄]`` is an admissible sequence, and along it
the sampled state obeys ``y_{k+1} = Φ(h) y_k``.  Its exact decay rate
``r(h) = −ln ρ(Φ(h)) / h`` is therefore an upper bound on every sound certificate,
and so is its limit ``−max Re eig(A + B_d)`` as ``h → 0``.  The bound reported is
the smallest value found over a grid of ``h`` plus a local refinement around the
best grid point; every value it returns is attained at a stated ``h``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.linalg import expm

from .modes import interval_map, sampled_generator

DEFAULT_GRID = 400


@dataclasses.dataclass(frozen=True)
class RateBound:
    """An upper bound on the decay rate and the constant interval attaining it.

    ``h = 0.0`` means the continuous-time limit attains it.
    """

    upper_bound: float
    h: float


def _grid_maps(A, Bd, start, step, count):
    """``Φ(start + k·step)`` for ``k = 0..count−1``, shape (count, m, m).

    The block exponential of ``[[A, B_d], [0, 0]]`` is a semigroup in h, so the
    grid needs two matrix exponentials and ``count`` small products (a stacked
    ``expm`` costs one exponential per point).
    """
    m = np.asarray(A).shape[0]
    M = sampled_generator(A, Bd)
    E = expm(start * M)
    S = expm(step * M)
    out = np.empty((count, m, m))
    for k in range(count):
        out[k] = E[:m, :m] + E[:m, m:]
        E = E @ S
    return out


def _rates(Phi, h):
    with np.errstate(divide="ignore"):
        return -np.log(spectral_radius(Phi)) / h


def periodic_rate(A, Bd, h):
    """Exact decay rate ``−ln ρ(Φ(h)) / h`` of constant sampling at ``h`` (s).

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
    Phi = interval_map(A, Bd, h_arr)
    rho = np.abs(np.linalg.eigvals(Phi)).max(axis=1)
    with np.errstate(divide="ignore"):
        r = -np.log(rho) / h_arr
    return float(r[0]) if np.ndim(h) == 0 else r


def continuous_rate(A, Bd) -> float:
    """``−max Re eig(A + B_d)``: the limit of :func:`periodic_rate` as ``h → 0``."""
    return float(-np.linalg.eigvals(np.asarray(A) + np.asarray(Bd)).real.max())


def constant_sampling_bound(A, Bd, tau_bar, n_grid=DEFAULT_GRID, refine=True) -> RateBound:
    """Smallest exact rate over constant sampling intervals in ``(0, τ̄]``.

    Parameters
    ----------
    A, Bd : array_like, shape (m, m)
    tau_bar : float
        Maximal sampling interval (s).
    n_grid : int
        Grid points ``h_j = j τ̄ / n_grid``, ``j = 1..n_grid``.
    refine : bool
        Refine the best grid point by zooming in on its two cells.

    Returns
    -------
    RateBound
    """
    step = tau_bar / n_grid
    h = step * np.arange(1, n_grid + 1)
    r = _rates(_grid_maps(A, Bd, step, step, n_grid), h)
    j = int(np.argmin(r))
    best = RateBound(float(r[j]), float(h[j]))
    if refine:
        # zoom in on the best grid point: three vectorised rounds of 41 points,
        # each round narrowing to the two cells around the best point
        lo = h[j - 1] if j > 0 else 0.5 * h[0]
        hi = h[j + 1] if j + 1 < n_grid else h[j]
        for _ in range(3):
            if not hi > lo:
                break
            x = np.linspace(lo, hi, 41)
            rx = _rates(_grid_maps(A, Bd, lo, x[1] - x[0], x.size), x)
            k = int(np.argmin(rx))
            if rx[k] < best.upper_bound:
                best = RateBound(float(rx[k]), float(x[k]))
            lo, hi = x[max(k - 1, 0)], x[min(k + 1, x.size - 1)]
    limit = continuous_rate(A, Bd)
    if limit < best.upper_bound:
        best = RateBound(limit, 0.0)
    return best


def mode_bounds(A, B, tau_bar, lambdas, n_grid=DEFAULT_GRID, refine=True):
    """:func:`constant_sampling_bound` for each mode ``B_d = λ B``."""
    return [constant_sampling_bound(A, lam * np.asarray(B), tau_bar, n_grid, refine)
            for lam in lambdas]


def max_tau_bar_bound(A, Bd, alpha=0.0, h_max=None, n_grid=4000):
    """Largest τ̄ for which constant sampling still decays at rate ``alpha``.

    Any certificate of rate α valid up to τ̄ needs ``r(h) ≥ α`` for every
    ``h ∈ (0, τ̄]``, so the first ``h`` with ``r(h) < α`` bounds every certified τ̄.

    Parameters
    ----------
    A, Bd : array_like, shape (m, m)
    alpha : float
        Decay rate (1/s), ``≥ 0``.
    h_max : float, optional
        Search range ``(0, h_max]`` (s); default ``50 / ‖A + B_d‖``.
    n_grid : int

    Returns
    -------
    RateBound
        ``upper_bound`` holds the largest τ̄ (s) and ``h`` the interval where the
        rate first drops below α (equal); ``inf`` if it never does within the range,
        ``0.0`` if even the continuous-time limit is below α.
    """
    if continuous_rate(A, Bd) <= alpha:
        return RateBound(0.0, 0.0)
    if h_max is None:
        h_max = 50.0 / max(np.linalg.norm(np.asarray(A) + np.asarray(Bd), 2), 1e-12)
    h = h_max * np.arange(1, n_grid + 1) / n_grid
    r = periodic_rate(A, Bd, h)
    bad = np.flatnonzero(r < alpha)
    if bad.size == 0:
        return RateBound(float("inf"), float("inf"))
    j = int(bad[0])
    lo = h[j - 1] if j > 0 else 0.5 * h[0]
    if j == 0 and periodic_rate(A, Bd, lo) < alpha:
        lo = 1e-9 * h_max
    from scipy.optimize import brentq

    root = brentq(lambda x: periodic_rate(A, Bd, x) - alpha, lo, h[j], xtol=1e-12 * h_max)
    return RateBound(float(root), float(root))


@dataclasses.dataclass(frozen=True)
class SequenceBound:
    """Exact decay rate of a periodic sampling sequence: an upper bound on certificates."""

    upper_bound: float
    sequence: tuple  # interval lengths (s) of one period


def spectral_radius(M):
    """Spectral radius of each matrix of a stack ``(..., m, m)``.

    2×2 matrices use the closed form of their characteristic polynomial (much faster
    than a batched eigenvalue routine; the sequence search evaluates millions).
    """
    M = np.asarray(M, float)
    if M.shape[-1] != 2:
        return np.abs(np.linalg.eigvals(M)).max(axis=-1)
    tr = M[..., 0, 0] + M[..., 1, 1]
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    disc = tr * tr - 4.0 * det
    root = np.sqrt(np.abs(disc))
    real = 0.5 * (np.abs(tr) + root)  # real roots: the larger modulus
    cplx = np.sqrt(np.abs(det))  # complex pair: |z|² = det
    return np.where(disc >= 0, real, cplx)


def sequence_rate(A, Bd, seq) -> float:
    """Exact rate ``−ln ρ(Φ(h_p)…Φ(h_1)) / Σh`` of the periodic sequence ``seq``."""
    seq = np.atleast_1d(np.asarray(seq, float))
    M = np.eye(np.asarray(A).shape[0])
    for Phi in interval_map(A, Bd, seq):
        M = Phi @ M
    rho = np.abs(np.linalg.eigvals(M)).max()
    with np.errstate(divide="ignore"):
        return float(-np.log(rho) / seq.sum())


def _product_rates(maps, lengths, index):
    """Rates of the periodic sequences ``index`` (rows of grid indices), vectorised."""
    M = maps[index[:, 0]]
    for j in range(1, index.shape[1]):
        M = maps[index[:, j]] @ M
    with np.errstate(divide="ignore"):
        return -np.log(spectral_radius(M)) / lengths[index].sum(axis=1)


def _descend(maps, lengths, start, sweeps=6):
    """Coordinate descent over grid indices: each interval in turn takes its best value."""
    cur = np.array(start)
    best = _product_rates(maps, lengths, cur[None])[0]
    options = np.arange(lengths.size)
    for _ in range(sweeps):
        improved = False
        for j in range(cur.size):
            cand = np.repeat(cur[None], options.size, axis=0)
            cand[:, j] = options
            r = _product_rates(maps, lengths, cand)
            k = int(np.argmin(r))
            if r[k] < best - 1e-15:
                best, cur, improved = float(r[k]), cand[k], True
        if not improved:
            break
    return float(best), cur


def sequence_bound(A, Bd, tau_bar, max_len=3, n_grid=24, refine=True, fine=400) -> SequenceBound:
    """Smallest exact rate over periodic sequences of 1..``max_len`` intervals in (0, τ̄].

    All sequences on the grid ``h_j = j τ̄ / n_grid`` are tried (up to rotation); the
    best of each length is then refined by coordinate descent on the finer grid
    ``j τ̄ / fine`` (each interval in turn takes its best value, until none improves).
    Every rate is that of an actual sequence of exact maps, and the constant-sampling
    bound (with its ``h → 0`` limit) is included, so the result is never above
    :func:`constant_sampling_bound`.

    Returns
    -------
    SequenceBound
    """
    base = constant_sampling_bound(A, Bd, tau_bar)
    best = SequenceBound(base.upper_bound, (base.h,))
    if max_len < 2:
        return best
    h = tau_bar * np.arange(1, n_grid + 1) / n_grid
    Phi = interval_map(A, Bd, h)
    m = Phi.shape[-1]
    prods, lengths = Phi, h
    if refine:
        step = tau_bar / fine
        hf = step * np.arange(1, fine + 1)
        maps = _grid_maps(A, Bd, step, step, fine)
    for p in range(2, max_len + 1):
        # products Φ(h_p)…Φ(h_1) over the whole grid, one more factor per round
        prods = np.einsum("jab,ibc->ijac", Phi, prods).reshape(-1, m, m)
        lengths = (lengths[:, None] + h[None, :]).reshape(-1)
        with np.errstate(divide="ignore"):
            r = -np.log(spectral_radius(prods)) / lengths
        k = int(np.argmin(r))
        idx = np.unravel_index(k, (n_grid,) * p)[::-1]
        cand = SequenceBound(float(r[k]), tuple(float(h[i]) for i in idx))
        if refine:
            start = [int(round(h[i] / step)) - 1 for i in idx]
            val, cur = _descend(maps, hf, start)
            if val < cand.upper_bound:
                cand = SequenceBound(val, tuple(float(hf[i]) for i in cur))
        if cand.upper_bound < best.upper_bound - 1e-12:
            best = cand
    return best


def format_sequence(seq) -> str:
    """Interval lengths (s) as the tables store them: ``;``-separated, 6 digits."""
    return ";".join(f"{x:.6g}" for x in seq)


def mode_upper_bound(A, Bd, tau_bar, n_grid=DEFAULT_GRID, sequence_length=1,
                     sequence_grid=24) -> dict:
    """The best upper bound of one mode: constant sampling, then periodic sequences.

    Returns
    -------
    dict with ``upper_bound`` (1/s), ``h`` and ``constant_bound`` (the best constant
    interval, ``h = 0`` for the continuous-time limit) and ``worst_sequence`` (the
    intervals attaining ``upper_bound``, as :func:`format_sequence` writes them)
    """
    b = constant_sampling_bound(A, Bd, tau_bar, n_grid=n_grid)
    ub, seq = b.upper_bound, (b.h,)
    if sequence_length > 1:
        sb = sequence_bound(A, Bd, tau_bar, max_len=sequence_length, n_grid=sequence_grid)
        if sb.upper_bound < ub:
            ub, seq = sb.upper_bound, sb.sequence
    return {"upper_bound": float(ub), "h": b.h, "constant_bound": b.upper_bound,
            "worst_sequence": format_sequence(seq)}
