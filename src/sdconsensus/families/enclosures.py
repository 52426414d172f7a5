"""Rigorous enclosures of a mode's interval map ``Φ(h) = e^{Ah} + Γ(h)B_d``.

The polar verification (:mod:`sdconsensus.families.polar_proof`) needs, at every node
``h`` of its subdivision, ``Φ(h)`` with a rigorous bound on its error and upper bounds
on ``‖Φ‖``, ``‖Φ − I‖ = ‖Γ A_cl‖``, ``‖Φ'‖ = ‖e^{Ah}A_cl‖`` and ``‖Φ''‖ = ‖A e^{Ah}A_cl‖``.

Only ``e^{Ah}`` and ``Γ(h) = ∫₀ʰ e^{As} ds`` need an exponential, and they do not depend
on the mode's feedback ``B_d = λB``: one interval-arithmetic exponential
``exp(h [[A, I], [0, 0]])`` per ``(A, h)`` (python-flint's arb, 96 bits) serves every
mode of a network, every candidate ``p`` and every call, and is kept in a module cache
(:func:`drift_enclosures`).  The products with ``B_d`` and ``A_cl = A + B_d`` are then
interval products in floating point (:func:`interval_product`), for all nodes at once:
a product of enclosures ``[X̃ ± X_r][Ỹ ± Y_r]`` lies within
``|X̃|Y_r + X_r|Ỹ| + X_rY_r + γ_m|X̃||Ỹ|`` of ``fl(X̃Ỹ)`` (``γ_m = mu/(1 − mu)`` the
rounding of an inner product of length ``m``, ``u = 2⁻⁵³``), and the radius, a sum of
nonnegative products computed in floating point, is inflated by a relative ``10⁻¹⁰`` and
an absolute ``10⁻³⁰⁰`` (underflow).  The entries of ``A``, ``B_d`` and ``h`` are the
exact values of their doubles.
"""

from __future__ import annotations

import numpy as np

#: unit round-off of IEEE double precision
_U = 2.0 ** -53
#: relative and absolute inflation of every radius computed in floating point
_GROW, _TINY = 1 + 1e-10, 1e-300
#: (A, h) pairs whose enclosures of e^{Ah} and Γ(h) are kept; the cache is emptied
#: when it is full (an entry is four m × m matrices)
CACHE_SIZE = 200_000
_CACHE: dict = {}


def clear_cache():
    """Forget every kept enclosure (benchmarks time a network's modes from nothing)."""
    _CACHE.clear()


def drift_enclosures(A, hs):
    """Enclosures of ``e^{Ah}`` and ``Γ(h)`` at each ``h``, shared through a cache.

    Parameters
    ----------
    A : ndarray, shape (m, m)
    hs : sequence of float
        Interval lengths (s), ``≥ 0``.

    Returns
    -------
    (E, E_r, G, G_r) : ndarray, each shape (n, m, m)
        ``e^{Ah}`` lies entrywise within ``E_r`` of ``E``, ``Γ(h)`` within ``G_r`` of
        ``G`` (doubles).
    """
    A = np.asarray(A, float)
    m = A.shape[0]
    key = (m, A.tobytes())
    hs = [float(h) for h in hs]
    missing = sorted({h for h in hs if (key, h) not in _CACHE})
    if missing:
        if len(_CACHE) + len(missing) > CACHE_SIZE:
            # emptied, the cache must then hold every h asked for, not only the new ones
            _CACHE.clear()
            missing = sorted(set(hs))
        for h, entry in zip(missing, _exponentials(A, missing), strict=True):
            _CACHE[key, h] = entry
    if not hs:
        empty = np.zeros((0, m, m))
        return empty, empty, empty, empty
    stacked = np.stack([_CACHE[key, h] for h in hs])  # (n, 4, m, m)
    return stacked[:, 0], stacked[:, 1], stacked[:, 2], stacked[:, 3]


def _exponentials(A, hs):
    """One arb exponential of ``h [[A, I], [0, 0]]`` per h: its first block row holds
    ``e^{Ah}`` and ``Γ(h)``; midpoints rounded to doubles, radii widened to cover it."""
    from flint import arb, arb_mat, ctx

    m = A.shape[0]
    old = ctx.prec
    ctx.prec = 96
    try:
        M = np.zeros((2 * m, 2 * m))
        M[:m, :m], M[:m, m:] = A, np.eye(m)
        Ma = arb_mat([[arb(float(x)) for x in row] for row in M])
        out = []
        for h in hs:
            top = (Ma * arb(h)).exp().entries()[:2 * m * m]
            mid = np.array([float(e.mid()) for e in top]).reshape(m, 2 * m)
            rad = np.array([float(e.rad()) for e in top]).reshape(m, 2 * m)
            # the distance from the rounded midpoint to the true value, rounded up
            rad = rad * (1 + 1e-6) + np.abs(mid) * 2 * _U + _TINY
            out.append(np.stack([mid[:, :m], rad[:, :m], mid[:, m:], rad[:, m:]]))
        return out
    finally:
        ctx.prec = old


def interval_product(X, Xr, Y, Yr):
    """``(Z, Z_r)`` with ``XY ⊂ [Z ± Z_r]`` for every ``X ∈ [X ± X_r]``, ``Y ∈ [Y ± Y_r]``
    (entrywise radii; shapes broadcast as in ``@``, inner dimension ``m``)."""
    m = np.shape(X)[-1]
    gamma = m * _U / (1 - m * _U)
    aX, aY = np.abs(X), np.abs(Y)
    rad = aX @ Yr + Xr @ aY + Xr @ Yr + gamma * (aX @ aY)
    return X @ Y, rad * _GROW + _TINY


def interval_sum(X, Xr, Y, Yr):
    """``(Z, Z_r)`` enclosing ``X + Y`` for ``X ∈ [X ± X_r]``, ``Y ∈ [Y ± Y_r]``."""
    Z = X + Y
    return Z, (Xr + Yr + _U * np.abs(Z)) * _GROW + _TINY


def _frobenius(M):
    """Frobenius norms of a stack of non-negative matrices, scaled by their largest entry
    first so that the squares neither underflow nor overflow."""
    top = M.max(axis=(-2, -1))
    safe = np.where(top > 0, top, 1.0)
    return top * np.sqrt(((M / safe[..., None, None]) ** 2).sum(axis=(-2, -1)))


def norm_bound(X, Xr):
    """Upper bounds on the spectral norms of ``[X ± X_r]`` (its Frobenius norm), per
    leading index: shape ``X.shape[:-2]``."""
    return _frobenius(np.abs(X) + Xr) * (1 + 8 * _U) * _GROW + _TINY


def map_enclosures(A, Bd, hs):
    """Rigorous data of ``Φ(h)`` at each h.

    Parameters
    ----------
    A, Bd : ndarray, shape (m, m)
        The mode's drift and its sampled feedback ``λB``.
    hs : sequence of float
        Interval lengths (s).

    Returns
    -------
    dict of ndarray
        ``mid`` and ``rad`` (shape (n, m, m)): ``Φ(h)`` lies entrywise within ``rad`` of
        ``mid``; ``err`` (shape (n,)), a bound on the spectral norm of ``Φ − mid``;
        ``phi``, ``xi``, ``d1``, ``d2`` (shape (n,)): upper bounds on ``‖Φ‖``,
        ``‖Φ − I‖``, ``‖Φ'‖`` and ``‖Φ''‖``.
    """
    A = np.asarray(A, float)
    Bd = np.asarray(Bd, float)
    zero = np.zeros_like(A)
    E, Er, G, Gr = drift_enclosures(A, hs)
    GB, GBr = interval_product(G, Gr, Bd, zero)
    mid, rad = interval_sum(E, Er, GB, GBr)
    # A_cl = A + B_d as doubles is within u|A_cl| of the exact sum
    Acl, Aclr = interval_sum(A, zero, Bd, zero)
    D1, D1r = interval_product(E, Er, Acl, Aclr)
    D2, D2r = interval_product(A, zero, D1, D1r)
    Xi, Xir = interval_product(G, Gr, Acl, Aclr)
    err = _frobenius(rad) * (1 + 8 * _U) * _GROW + _TINY
    return dict(mid=mid, rad=rad, err=err, phi=norm_bound(mid, rad), xi=norm_bound(Xi, Xir),
                d1=norm_bound(D1, D1r), d2=norm_bound(D2, D2r))
