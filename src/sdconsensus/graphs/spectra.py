"""Spectra of communication graphs: ``W = Δ⁻¹ A_d``, its eigen-decomposition, extremes.

:func:`spectrum` decomposes ``W`` through its symmetric similarity, :func:`known_extremes`
gives ``(λ_n, λ_2)`` in closed form for the families that have one, and :func:`record`
describes a built graph for the pipeline (adjacency, degrees, W, spectrum, π).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sdconsensus.graphs.builders import from_spec
from sdconsensus.graphs.specs import checked_spec, node_count, slug


@dataclasses.dataclass(frozen=True)
class Spectrum:
    """Eigen-decomposition of ``W = Δ⁻¹ A_d``.

    Attributes
    ----------
    eigenvalues : ndarray, shape (n,)
        ``λ_1 = 1 > λ_2 ≥ … ≥ λ_n ≥ −1``, sorted descending.
    T : ndarray, shape (n, n)
        Right eigenvectors of ``W`` as columns (``W T = T diag(λ)``), ``T = Δ^{-1/2} U``.
    pi : ndarray, shape (n,)
        Left eigenvector of λ_1 normalised to sum 1: ``π = δ / Σδ``.
    """

    eigenvalues: np.ndarray
    T: np.ndarray
    pi: np.ndarray


def weighted_adjacency(adj) -> np.ndarray:
    """``W = Δ⁻¹ A_d`` (rows sum to one)."""
    a = np.asarray(adj, dtype=float)
    return a / a.sum(axis=1, keepdims=True)


def spectrum(adj) -> Spectrum:
    """Eigenvalues and eigenvectors of ``W = Δ⁻¹ A_d`` via its symmetric similarity.

    ``W = Δ^{-1/2} N Δ^{1/2}`` with ``N = Δ^{-1/2} A_d Δ^{-1/2}`` symmetric, so the
    eigenvalues are real and computed with :func:`numpy.linalg.eigh` on ``N``.
    """
    a = np.asarray(adj, dtype=float)
    d = a.sum(axis=1)
    s = 1.0 / np.sqrt(d)
    N = s[:, None] * a * s[None, :]
    lam, U = np.linalg.eigh(0.5 * (N + N.T))
    order = np.argsort(lam)[::-1]
    lam, U = lam[order], U[:, order]
    # λ_1 = 1 exactly (W 1 = 1); pin it so round-off cannot make it look like a mode
    lam[0] = 1.0
    lam = np.clip(lam, -1.0, 1.0)
    # exact zeros (common by symmetry) print and deduplicate as 0, not as ±1e-17
    lam[np.abs(lam) < 1e-13] = 0.0
    T = s[:, None] * U
    return Spectrum(lam, T, d / d.sum())


def record(spec: str) -> dict:
    """JSON-ready description of a graph: adjacency, degrees, W, spectrum, π."""
    g = from_spec(spec)
    sp = spectrum(g.adjacency)
    return {"name": spec, "slug": slug(spec), "n": g.n,
            "edges": int(g.adjacency.sum() // 2),
            "adjacency": g.adjacency.astype(int).tolist(),
            "degrees": g.degrees.astype(int).tolist(),
            "W": weighted_adjacency(g.adjacency).tolist(),
            "eigenvalues": sp.eigenvalues.tolist(), "pi": sp.pi.tolist()}


def known_extremes(spec: str):
    """``(λ_n, λ_2)`` of ``W = Δ⁻¹A`` in closed form, for the families that have one.

    ring:N: ``cos(2πk/N)``; path:N: ``cos(πk/(N−1))``; star:N: ``{1, 0, −1}``;
    complete:N: ``{1, −1/(N−1)}``.  ``None`` for other specs.  Exact where Lanczos
    struggles: a long ring's λ_2 = cos(2π/N) lies within 2e-8 of 1 at N = 30 000.
    """
    spec = checked_spec(spec)
    fam, _, arg = spec.partition(":")
    if fam not in ("ring", "path", "star", "complete"):
        return None
    n = node_count(spec, arg, {"ring": 3, "path": 2, "star": 2, "complete": 2}[fam])
    if fam == "ring":
        lo, hi = (-1.0 if n % 2 == 0 else -np.cos(np.pi / n)), np.cos(2 * np.pi / n)
    elif fam == "path":
        lo, hi = -1.0, np.cos(np.pi / (n - 1))
    elif fam == "star":
        lo, hi = -1.0, (0.0 if n > 2 else -1.0)
    else:
        lo = hi = -1.0 / (n - 1)
    # widened by the cosine's round-off, so that the enclosure holds the exact values
    return max(-1.0, float(lo) - 1e-15), min(1.0, float(hi) + 1e-15)
