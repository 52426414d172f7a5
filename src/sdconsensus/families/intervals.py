"""Spectrum-free certificates: every mode λ in an interval ``[a, b]`` at once.

With ``B_d = λB`` substituted, the LMIs of :mod:`sdconsensus.families.lmi` are affine in
``(λ, μ)`` where ``μ = λ²`` enters only through ``B_dᵀRB_d`` (any family with
``supports_vertices`` has this form).  On ``[a, b]`` the curve
``(λ, λ²)`` lies in the triangle with vertices ``(a, a²)``, ``(b, b²)`` and
``((a + b)/2, ab)`` (the chord and the two end tangents of a convex curve), so one
``(P, Q, R, S)`` feasible at the three vertices certifies every λ of the interval.
Where that fails the interval is split in halves, each with its own certificate,
up to a depth limit.  A graph is then certified from an enclosure of its
non-unit spectrum, ``[λ_n, λ_2]``, without its eigenvalues one by one.

Intervals are of eigenvalues λ of ``W``.  With ``variant`` given, the family's parameter
is ``modes.mode_parameter(variant, λ)`` (``λ − 1`` for the self-sampled protocol); the
map is increasing and affine, so the parameters of ``[a, b]`` form the interval
``[c(a), c(b)]`` and the triangle is built there.  Nothing here assumes the parameter
lies in ``[−1, 1]``: the triangle encloses the curve ``(c, c²)`` on any interval.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sdconsensus import families
from sdconsensus.engine import ConicFamily
from sdconsensus.modes import mode_parameter
from sdconsensus.settings import CertificationSettings


@dataclasses.dataclass
class IntervalCertificate:
    """Pieces ``[(a, b), …]`` covering an interval, each certified at rate ``alpha``."""

    alpha: float | None
    pieces: list
    n_solves: int
    solver_failures: int


def triangle(a: float, b: float):
    """The ``(λ, μ)`` vertices enclosing ``{(λ, λ²) : λ ∈ [a, b]}``."""
    if a == b:
        return [(a, a * a)]
    return [(a, a * a), (b, b * b), (0.5 * (a + b), a * b)]


def _parameter(variant):
    """λ ↦ the family's parameter (the identity without a variant)."""
    if variant is None:
        return float
    return lambda lam: float(mode_parameter(variant, float(lam)))


def certify_interval(family: ConicFamily, a, b, alpha, max_depth=4, variant=None):
    """Certify rate ``alpha`` for every λ in ``[a, b]``.

    ``variant`` (optional): λ is certified at ``modes.mode_parameter(variant, λ)``.

    Returns
    -------
    (pieces, solves, failures)
        ``pieces`` is a list of ``(a_i, b_i)`` of λ covering ``[a, b]``, each with a
        re-checked certificate, or ``None`` if some piece at the depth limit fails.
    """
    solves = failures = 0
    par = _parameter(variant)

    def rec(lo, hi, depth):
        nonlocal solves, failures
        r = family.test(triangle(par(lo), par(hi)), alpha)
        c = r.certificate
        solves += 1
        failures += r.failed
        if c is not None:
            return [(lo, hi)]
        if depth >= max_depth:
            return None
        mid = 0.5 * (lo + hi)
        left = rec(lo, mid, depth + 1)
        if left is None:
            return None
        right = rec(mid, hi, depth + 1)
        return None if right is None else left + right

    if not family.supports_vertices:
        raise ValueError(f"the {family.name} family certifies one mode at a time")
    ca = par(a)
    if not 0 <= alpha < family.cap([(ca, ca * ca)]):
        return None, 0, 0
    return rec(float(a), float(b), 0), solves, failures


def max_alpha_interval(A, B, tau_bar, a, b, method="derived",
                       certification: CertificationSettings | None = None, max_depth=4,
                       variant=None):
    """Largest α certified for every λ ∈ ``[a, b]`` (bisection over α, to the tolerance of
    ``certification``, default ``CertificationSettings()``).

    ``variant`` (optional): λ is certified at ``modes.mode_parameter(variant, λ)``.

    Returns
    -------
    IntervalCertificate
    """
    c = CertificationSettings() if certification is None else certification
    tol = c.tol
    fam = families.make(method, A, B, tau_bar, c)
    solves = failures = 0
    ca = _parameter(variant)(a)
    lo, hi, best = 0.0, fam.cap([(ca, ca * ca)]), None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        pieces, s, f = certify_interval(fam, a, b, mid, max_depth, variant)
        solves, failures = solves + s, failures + f
        if pieces is None:
            hi = mid
        else:
            lo, best = mid, pieces
    if best is None:
        best, s, f = certify_interval(fam, a, b, 0.0, max_depth, variant)
        solves, failures = solves + s, failures + f
        if best is None:
            return IntervalCertificate(None, [], solves, failures)
    return IntervalCertificate(float(lo), best, solves, failures)


def max_lambda2(A, B, tau_bar, alpha, method="derived", lower=-1.0, tol=1e-4, max_depth=4,
                variant=None):
    """Largest ``b < 1`` such that every λ ∈ ``[lower, b]`` is certified at rate α.

    Answers "how close to 1 may λ_2 be" for given gains, τ̄ and rate.  ``variant``
    (optional): λ is certified at ``modes.mode_parameter(variant, λ)``; the search stays
    in λ (below the consensus eigenvalue 1).

    Returns
    -------
    float or None
        ``None`` if not even ``[lower, lower]`` is certified.
    """
    fam = families.make(method, A, B, tau_bar)
    if certify_interval(fam, lower, lower, alpha, max_depth, variant)[0] is None:
        return None
    lo, hi = float(lower), 1.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if certify_interval(fam, lower, mid, alpha, max_depth, variant)[0] is not None:
            lo = mid
        else:
            hi = mid
    return lo


def spectrum_enclosure(adj, k=1):
    """``(λ_n, λ_2)`` of ``W = Δ⁻¹A_d`` for a (sparse) graph, by Lanczos iterations.

    The symmetric similarity ``Δ^{-1/2} A_d Δ^{-1/2}`` has the known eigenvector
    ``√δ`` for λ_1 = 1; it is deflated so that the largest remaining eigenvalue is
    λ_2.  Each end is widened by the residual norm of its Ritz pair (an eigenvalue
    lies within it); that the pairs are the extreme ones rests on the Lanczos
    iterations converging, which the tests check against a dense eigensolver.
    """
    from scipy import sparse
    from scipy.sparse.linalg import LinearOperator, eigsh

    a = sparse.csr_matrix(adj, dtype=float)
    d = np.asarray(a.sum(axis=1)).ravel()
    s = 1.0 / np.sqrt(d)
    N = sparse.diags(s) @ a @ sparse.diags(s)
    u = np.sqrt(d) / np.linalg.norm(np.sqrt(d))
    n = a.shape[0]

    def mv(x):
        x = np.ravel(x)
        y = N @ x
        return y - 3.0 * u * (u @ x)  # N − 3uuᵀ: λ_1 = 1 moves to −2, below λ_n

    op = LinearOperator((n, n), matvec=mv, dtype=float)
    rng = np.random.default_rng(0)
    v0 = rng.standard_normal(n)
    from scipy.sparse.linalg import ArpackNoConvergence

    # a bounded number of iterations: eigenvalues clustered at an end (a long ring has
    # λ_2 = cos(2π/n) ≈ 1) converge slowly, and an unbounded search would not end
    maxiter = max(300, min(10 * n, 1000))
    try:
        top_vals, top_vecs = eigsh(op, k=1, which="LA", v0=v0, tol=1e-10, maxiter=maxiter)
        # smallest eigenvalue of N itself (λ_1 sits at +1, out of the way)
        low_vals, low_vecs = eigsh(N, k=1, which="SA", v0=v0, tol=1e-10, maxiter=maxiter)
    except ArpackNoConvergence:
        raise ValueError(f"the spectrum enclosure of this {n:,}-node graph did not converge "
                         f"in {maxiter} Lanczos iterations (its extreme eigenvalues are "
                         "too clustered); try a smaller graph") from None

    def resid(M, val, vec):
        vec = vec[:, 0] / np.linalg.norm(vec[:, 0])
        return float(np.linalg.norm(M(vec) - val * vec))

    r_top = resid(mv, top_vals[0], top_vecs)
    r_low = resid(lambda x: N @ x, low_vals[0], low_vecs)
    lam2 = min(1.0, float(top_vals[0]) + r_top + 1e-12)
    lamn = max(-1.0, float(low_vals[0]) - r_low - 1e-12)
    return lamn, lam2
