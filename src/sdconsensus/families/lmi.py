"""LMI certificates of exponential decay for ``ẏ = A y + B_d y(t_k)``.

The certificate is the Lyapunov–Krasovskii argument of the paper: with
``σ = τ̄ − τ(t)`` and the functional
``V = yᵀPy + σ ξᵀSξ + σ ∫_{t_k}^t ẏᵀRẏ``, ``ξ = y − y(t_k)``, two LMIs in
``(P, R, S, Q)`` (one at each end of the interval, σ = τ̄ and σ = 0) imply
``V̇ + 2αV < 0`` and hence decay at rate α for every sampling sequence with
intervals in ``(0, τ̄]``.

Two readings of the (2,2) block are implemented:

``derived``
    the block that follows from the functional: ``... − σ(B_dᵀS + S B_d − B_dᵀRB_d − 2αS)``;
``printed``
    the block as the paper prints it: ``... − σ(B_dᵀS + S B_d − B_dᵀRB_d + 2αS)``.

They coincide at α = 0.  Only ``derived`` follows from the argument; the upper
bounds of :mod:`sdconsensus.analysis.bounds` judge both.

Both are formulations on :mod:`sdconsensus.engine`: the blocks are affine in
``(α, λ, μ)`` with ``μ = λ²`` (``B_d = λ B``), so one problem is assembled per
``(A, B, τ̄, method)`` and re-solved for every mode and search step; a list of
``(λ, μ)`` vertices certifies a whole interval of λ at once
(:mod:`sdconsensus.families.intervals`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sdconsensus.engine import (
    DEFAULT_FALLBACK,
    DEFAULT_MARGIN,
    AffineConicProgram,
    ConicFamily,
    Layout,
)

#: the two readings of the (2,2) block; :data:`sdconsensus.families.FAMILIES` registers
#: them under these names, as :class:`PrintedLMI` and :class:`DerivedLMI`
METHODS = ("printed", "derived")


def lmi_blocks(P, R, S, Q1, Q2, A, Bd, BdRBd, alpha, tau_bar, method, bmat):
    """The two LMI matrices of the certificate, for cvxpy expressions or arrays.

    Parameters
    ----------
    P, R, S : (m, m) symmetric
    Q1, Q2 : (m, m)
    A, Bd : (m, m)
        System matrices, ``B_d = λ B`` for a consensus mode.
    BdRBd : (m, m)
        ``B_dᵀ R B_d``, passed separately so that cvxpy sees it as
        ``λ² · (BᵀRB)`` (a parameter times an affine expression: DPP).
    alpha : float or cvxpy Parameter
        Decay rate, ``0 ≤ α < 1/(2τ̄)``.
    tau_bar : float
        Maximal sampling interval ``τ̄`` in seconds.
    method : {"printed", "derived"}
    bmat : callable
        ``cvxpy.bmat`` or ``numpy.block``.

    Returns
    -------
    L1 : (2m, 2m)
        LMI at σ = τ̄ (must be ≺ 0).
    L2 : (3m, 3m)
        LMI at σ = 0 with the Schur complement of the integral bound (must be ≺ 0).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    sign = 1.0 if method == "printed" else -1.0

    def psi(sig):
        p11 = (P @ A + A.T @ P - S - Q1 - Q1.T + 2 * alpha * P - 2 * alpha * R)
        p12 = P @ Bd + S + 2 * alpha * R + Q1 - Q2.T
        p22 = -S - 2 * alpha * R + Q2 + Q2.T
        if sig:
            p11 = p11 + sig * (S @ A + A.T @ S + A.T @ R @ A) + (2 * sig) * alpha * S
            p12 = p12 + sig * (-(A.T @ S) + S @ Bd + A.T @ R @ Bd) - (2 * sig) * alpha * S
            p22 = (p22 - sig * (Bd.T @ S + S @ Bd) + sig * BdRBd
                   - (2 * sign * sig) * alpha * S)
        return p11, p12, p22

    a11, a12, a22 = psi(tau_bar)
    L1 = bmat([[a11, a12], [a12.T, a22]])
    b11, b12, b22 = psi(0.0)
    r33 = -tau_bar * R + (2 * tau_bar * tau_bar) * alpha * R
    L2 = bmat([[b11, b12, tau_bar * Q1],
               [b12.T, b22, tau_bar * Q2],
               [tau_bar * Q1.T, tau_bar * Q2.T, r33]])
    return L1, L2


@dataclasses.dataclass
class Certificate:
    """A feasible point of the LMIs, re-checked from its own matrices."""

    alpha: float
    #: the mode λ, or the ``(λ, μ)`` vertices certified together
    lam: float | list
    P: np.ndarray
    R: np.ndarray
    S: np.ndarray
    Q: np.ndarray
    margin: float
    #: min eigenvalue of P, R, S and −(max eigenvalue of L1, L2), from eigvalsh
    checked_margin: float


def vertices(lam):
    """``[(λ, μ), …]`` parameter points: a scalar λ means the single point (λ, λ²)."""
    if np.ndim(lam) == 0:
        return [(float(lam), float(lam) ** 2)]
    return [(float(a), float(b)) for a, b in lam]


def check_certificate(A, B, lam, tau_bar, method, alpha, P, R, S, Q):
    """Smallest eigenvalue margin of a candidate certificate.

    Returns ``min(eig P, eig R, eig S, −eig L1, −eig L2)`` computed with
    :func:`numpy.linalg.eigvalsh` on the matrices rebuilt from ``(P, R, S, Q)``,
    at the mode ``λ`` or, for a list of ``(λ, μ)`` vertices, at every vertex (with
    ``μ`` in place of ``λ²``).  A positive value proves strict feasibility.
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    m = A.shape[0]
    P, R, S = (0.5 * (X + X.T) for X in (P, R, S))
    Q1, Q2 = Q[:m], Q[m:]
    eigs = [np.linalg.eigvalsh(X).min() for X in (P, R, S)]
    for lv, l2 in vertices(lam):
        L1, L2 = lmi_blocks(P, R, S, Q1, Q2, A, lv * B, l2 * (B.T @ R @ B), alpha, tau_bar,
                            method, np.block)
        eigs += [-np.linalg.eigvalsh(0.5 * (L + L.T)).max() for L in (L1, L2)]
    return float(min(eigs))


class LKFFamily(ConicFamily):
    """The paper's Lyapunov–Krasovskii LMIs for ``ẏ = A y + λ B y(t_k)``, every λ.

    The margin problem maximises ``t`` subject to ``P, R, S ⪰ tI``, both LMIs
    ``⪯ −tI`` and ``tr P + tr R + tr S ≤ 1``; it is always feasible (everything zero,
    ``t ≤ 0``), so its optimum ``t*(λ, α)`` measures how strictly the LMIs hold.

    Parameters
    ----------
    A, B : array_like, shape (m, m)
        Mode dynamics ``ẏ = A y + λ B y(t_k)``; for a plain sampled-data system pass
        ``B = B_d`` and use ``λ = 1``.
    tau_bar : float
        Maximal sampling interval (s), > 0.
    method : {"printed", "derived"}
    margin : float
        A solution counts as feasible only if its margin ``t`` exceeds this and the
        eigenvalue re-check of the returned matrices exceeds half of it.
    backend, solver, fallback
        The engine's solver protocol (:class:`~sdconsensus.engine.AffineConicProgram`).
    """

    supports_vertices = True

    def __init__(self, A, B, tau_bar, method="derived", margin=DEFAULT_MARGIN,
                 backend="clarabel", solver="CLARABEL", fallback=DEFAULT_FALLBACK):
        super().__init__(margin)
        if not tau_bar > 0:
            raise ValueError(f"tau_bar must be > 0, got {tau_bar!r}")
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        self.name = method
        self.A = np.asarray(A, float)
        self.B = np.asarray(B, float)
        self.tau_bar = float(tau_bar)
        self.method = method
        self.alpha_sup = 1.0 / (2.0 * self.tau_bar)
        m = self.m = self.A.shape[0]
        layout = Layout([("P", "sym", m), ("R", "sym", m), ("S", "sym", m),
                         ("Q", "mat", (2 * m, m))])
        A_, B_ = self.A, self.B

        def blocks(V, p):
            alpha, lam, mu = p
            P, R, S, Q = V["P"], V["R"], V["S"], V["Q"]
            L1, L2 = lmi_blocks(P, R, S, Q[..., :m, :], Q[..., m:, :], A_, lam * B_,
                                mu * (B_.T @ R @ B_), alpha, self.tau_bar, method, np.block)
            return [P, R, S, -L1, -L2]

        def normalisation(V):
            return sum(np.trace(V[k], axis1=-2, axis2=-1) for k in ("P", "R", "S"))

        self.program = AffineConicProgram(layout, blocks, 3, normalisation, backend=backend,
                                          solver=solver, fallback=fallback)
        self.layout = layout

    def points(self, lam, alpha):
        if not 0 <= alpha < self.alpha_sup:
            return None
        return [(alpha, lv, mu) for lv, mu in vertices(lam)]

    def cap(self, lam):
        return self.alpha_sup

    def accept(self, lam, alpha, solution):
        V = self.layout.unpack(solution.x)
        checked = check_certificate(self.A, self.B, lam, self.tau_bar, self.method, alpha,
                                    V["P"], V["R"], V["S"], V["Q"])
        if not checked > 0.5 * self.margin:
            return None
        lv = float(lam) if np.ndim(lam) == 0 else [tuple(map(float, v)) for v in lam]
        return Certificate(float(alpha), lv, V["P"], V["R"], V["S"], V["Q"], solution.t,
                           checked)


class PrintedLMI(LKFFamily):
    """The LMI as the paper prints it: computed and judged, but no proof (``valid`` False)."""

    valid = False

    def __init__(self, A, B, tau_bar, **kw):
        super().__init__(A, B, tau_bar, method="printed", **kw)


class DerivedLMI(LKFFamily):
    """The LMI that follows from the paper's functional (docs/methods.md): a proof."""

    valid = True

    def __init__(self, A, B, tau_bar, **kw):
        super().__init__(A, B, tau_bar, method="derived", **kw)
