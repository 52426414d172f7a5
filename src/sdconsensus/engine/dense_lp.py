"""A dense primal-dual interior-point method for the engine's small linear programmes.

The polar family's margin problem is a linear programme with about twenty variables and
a thousand or more dense rows.  A sparse conic solver pays for a factorisation of the
whole KKT system at each iteration; here the rows are eliminated and each iteration
solves one normal-equation system of the size of the variables (Mehrotra's
predictor-corrector), which is several times faster for this shape.

The problem is Clarabel's form restricted to linear cones:

    minimise qᵀz  subject to  A z + s = b,  s_i ≥ 0 (inequality rows), s_i = 0 (equalities),

with duals ``y`` (``Aᵀy + q = 0``, ``y_i ≥ 0`` on inequality rows), so a solution can
be used exactly as Clarabel's (:func:`sdconsensus.engine.backends.solve_clarabel`).
There is no infeasibility detection: the engine's margin problems are always feasible
and bounded (``t`` free below, ``t ≤ 1``), and a solve that does not converge within
its iterations is reported as failed, which sends the engine on to its fallback chain.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class LPResult:
    """What :func:`solve` returns: status, primal ``z``, slacks ``s``, duals ``y``."""

    status: str  # "solved" or why not
    z: np.ndarray | None
    s: np.ndarray | None
    y: np.ndarray | None
    iterations: int


def solve(q, A, b, ineq, tol=1e-8, max_iter=60):
    """Solve ``min qᵀz, A z + s = b, s ≥ 0 on rows ``ineq``, s = 0 elsewhere``.

    Parameters
    ----------
    q : ndarray, shape (n,)
    A : ndarray, shape (m, n), dense
    b : ndarray, shape (m,)
    ineq : ndarray of bool, shape (m,)
        True for an inequality row, False for an equality row.
    tol : float
        Relative tolerance on the residuals and the duality gap.
    max_iter : int

    Returns
    -------
    LPResult
    """
    with np.errstate(all="ignore"):
        try:
            return _solve(q, A, b, ineq, tol, max_iter)
        except (np.linalg.LinAlgError, ValueError) as exc:  # non-finite or singular data
            return LPResult(f"numerical trouble: {exc}", None, None, None, 0)


def _solve(q, A, b, ineq, tol, max_iter):
    q, A, b = np.asarray(q, float), np.asarray(A, float), np.asarray(b, float)
    ineq = np.asarray(ineq, bool)
    Ai, bi = A[ineq], b[ineq]
    Ae, be = A[~ineq], b[~ineq]
    m, n, me = Ai.shape[0], A.shape[1], Ae.shape[0]
    scale_p = 1.0 + np.abs(b).max(initial=0.0)
    scale_d = 1.0 + np.abs(q).max(initial=0.0)
    AiT = np.ascontiguousarray(Ai.T)
    z, s, y = _start(Ai, AiT, bi, Ae, be, q)
    ye = np.zeros(me)
    for it in range(1, max_iter + 1):
        rd = AiT @ y + Ae.T @ ye + q  # dual residual
        rp = Ai @ z + s - bi  # primal residual (inequalities)
        re = Ae @ z - be  # primal residual (equalities)
        mu = float(s @ y) / m
        gap = abs(float(q @ z) + float(bi @ y) + float(be @ ye))
        if (np.abs(rd).max() <= tol * scale_d and np.abs(rp).max(initial=0) <= tol * scale_p
                and np.abs(re).max(initial=0) <= tol * scale_p
                and gap <= tol * (1.0 + abs(float(q @ z)))):
            return LPResult("solved", z, _slacks(ineq, s), _duals(ineq, y, ye), it)
        d = y / s
        M = AiT @ (d[:, None] * Ai)
        K = np.zeros((n + me, n + me))
        K[:n, :n], K[:n, n:], K[n:, :n] = M, Ae.T, Ae
        if not np.all(np.isfinite(K)):
            return LPResult("non-finite normal equations", None, None, None, it)

        def step(rc, K=K, d=d, rd=rd, rp=rp, re=re, s=s, y=y):
            # Δy = D(AΔz + rp) − S⁻¹rc on the inequalities; the normal equations in (Δz, Δy_e)
            rhs = np.concatenate([-rd - AiT @ (d * rp - rc / s), -re])
            sol = np.linalg.solve(K, rhs)  # 20 × 20: directly, twice an iteration
            dz, dye = sol[:n], sol[n:]
            dy = d * (Ai @ dz + rp) - rc / s
            ds = -(rc + s * dy) / y
            return dz, ds, dy, dye

        # predictor (affine scaling), then Mehrotra's corrector with centring σ
        dz, ds, dy, dye = step(s * y)
        a_aff = min(_max_step(s, ds), _max_step(y, dy))
        mu_aff = float((s + a_aff * ds) @ (y + a_aff * dy)) / m
        sigma = (mu_aff / mu) ** 3 if mu > 0 else 0.0
        dz, ds, dy, dye = step(s * y + ds * dy - sigma * mu)
        a = min(1.0, 0.99 * min(_max_step(s, ds), _max_step(y, dy)))
        z, s, y, ye = z + a * dz, s + a * ds, y + a * dy, ye + a * dye
        if not (np.all(np.isfinite(z)) and np.all(s > 0) and np.all(y > 0)):
            return LPResult("numerical trouble", None, None, None, it)
    return LPResult("max iterations", None, None, None, max_iter)


def _slacks(ineq, s):
    out = np.zeros(ineq.size)
    out[ineq] = s
    return out


def _duals(ineq, y, ye):
    out = np.zeros(ineq.size)
    out[ineq], out[~ineq] = y, ye
    return out


def _max_step(v, dv):
    """The largest step a ≤ 1/0.99 keeping ``v + a·dv ≥ 0`` (v > 0): ``1/max(−dv/v)``."""
    worst = float((-dv / v).max())
    return 1.0 / 0.99 if worst <= 0.99 else 1.0 / worst


def _start(Ai, AiT, bi, Ae, be, q):
    """Mehrotra's starting point: the least-squares ``z`` of ``A_i z = b_i`` (subject to
    the equalities), the least-norm ``y`` of ``A_iᵀy = −q``, both shifted into the
    positive orthant and then towards the centre; it saves a sixth of the iterations
    of a start at ``s = y = 1``."""
    n, me = Ai.shape[1], Ae.shape[0]
    G = AiT @ Ai
    G = G + 1e-12 * np.trace(G) / n * np.eye(n)
    K = np.zeros((n + me, n + me))
    K[:n, :n], K[:n, n:], K[n:, :n] = G, Ae.T, Ae
    z = np.linalg.solve(K, np.concatenate([AiT @ bi, be]))[:n]
    s = bi - Ai @ z
    y = -Ai @ np.linalg.solve(G, q)
    s = s + max(-1.5 * float(s.min()), 0.0)
    y = y + max(-1.5 * float(y.min()), 0.0)
    sy = float(s @ y)
    s, y = s + 0.5 * sy / max(float(y.sum()), 1e-300), y + 0.5 * sy / max(float(s.sum()), 1e-300)
    # a degenerate start (s or y all zero) falls back to the unit point
    if not (np.all(s > 0) and np.all(y > 0) and np.all(np.isfinite(z))):
        z = np.zeros(n) if not me else np.linalg.lstsq(Ae, be, rcond=None)[0]
        s, y = np.maximum(bi - Ai @ z, 1.0), np.ones(bi.size)
    return z, s, y
