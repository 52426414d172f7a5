"""The clock-dependent certificate's objects and its solver-free re-check.

The event state ``z = (e, r)`` and its flow (:class:`EventModel`, :func:`event_model`), the
pieces of the clock dependence (:func:`clock_knots`), a solved certificate
(:class:`ClockedCertificate`) and the re-check of every condition of
``docs/asynchronous.md`` §3b from the certificate's matrices alone
(:func:`check_clocked_certificate`, with :func:`poly_min_eig` bounding each matrix
polynomial).  The programme that finds a certificate is
:class:`sdconsensus.asynchronous.clocked.ClockedLKF`; nothing here depends on a solver.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.linalg import orth

from sdconsensus.asynchronous.functional import async_model


def _he(X, F, alpha):
    """``X F + Fᵀ X + 2α X``: the flow's action on a quadratic form."""
    return X @ F + F.T @ X + 2.0 * alpha * X


@dataclasses.dataclass
class EventModel:
    """The network as a linear flow of the event state ``z = (e, r)``, dimension ``3n − 1``.

    Attributes
    ----------
    n, de : int
        Agents and the dimension of ``e`` (``2n − 1``).
    F : ndarray, shape (3n − 1, 3n − 1)
        ``ż = F z`` between events.
    E : list of ndarray, shape (k_j, 3n − 1)
        Orthonormal rows: the coordinates agent j's clock term acts on.
    U : list of ndarray, shape (u_j, 3n − 1)
        Orthonormal rows spanning ``E_jᵀ`` and ``FᵀE_jᵀ``: every matrix the flow makes of
        j's term lives there.
    """

    n: int
    de: int
    F: np.ndarray
    E: list
    U: list

    @property
    def d(self) -> int:
        """Dimension of ``z``."""
        return self.de + self.n

    def jump(self, j):
        """The broadcast of agent j: ``r_j ← 0``, shape (d, d)."""
        J = np.eye(self.d)
        J[self.de + j, self.de + j] = 0.0
        return J


def event_model(adj, kp: float, kd: float, variant: str) -> EventModel:
    """:class:`EventModel` of a (dense) adjacency.

    ``ė = C M Cᵀ e + C (W ⊗ e₂) r`` and ``ṙ = −(I ⊗ bᵀ)(M Cᵀ e + (W ⊗ e₂) r)``, with ``M``,
    ``C``, ``W`` and ``b`` of :func:`~sdconsensus.asynchronous.functional.async_model`.
    """
    m = async_model(adj, kp, kd, variant)
    n, de = m.n, m.de
    We2 = np.kron(m.W, np.array([[0.0], [1.0]]))
    Bst = np.kron(np.eye(n), m.b[None, :])
    F = np.zeros((de + n, de + n))
    F[:de, :de] = m.C @ m.M @ m.C.T
    F[:de, de:] = m.C @ We2
    F[de:, :de] = -Bst @ m.M @ m.C.T
    F[de:, de:] = -Bst @ We2
    w = m.C @ np.kron(np.ones(n), [0.0, 1.0])
    E, U = [], []
    for j in range(n):
        cols = np.column_stack([w, m.C[:, 2 * j], m.C[:, 2 * j + 1]])
        Ee = orth(cols)
        Ej = np.zeros((Ee.shape[1] + 1, de + n))
        Ej[:-1, :de] = Ee.T
        Ej[-1, de + j] = 1.0
        E.append(Ej)
        U.append(orth(np.hstack([Ej.T, F.T @ Ej.T])).T)
    return EventModel(n, de, F, E, U)


def clock_knots(h_min: float, tau_bar: float, pieces: int) -> np.ndarray:
    """Knots of the clock dependence: ``0``, ``h_min``, then ``pieces`` geometric pieces
    up to ``τ̄`` (the jump conditions start at ``h_min``, so it must be a knot)."""
    if not 0 < h_min <= tau_bar:
        raise ValueError(f"h_min must lie in (0, tau_bar = {tau_bar!r}], got {h_min!r}")
    upper = np.geomspace(h_min, tau_bar, int(pieces) + 1) if h_min < tau_bar else [tau_bar]
    return np.unique(np.concatenate([[0.0, h_min], upper, [tau_bar]]))


# -- the certificate and its re-check ---------------------------------------------------
@dataclasses.dataclass
class ClockedCertificate:
    """A solved clock-dependent functional (``docs/asynchronous.md`` §3b).

    ``C[j]`` has shape ``(pieces, degree, k_j, k_j)``: on piece ``i`` (``s = τ − knots[i]``)
    ``p_j = A_{j,i} + Σ_q s^q C[j][i, q−1]`` with ``A_{j,0} = 0`` and ``A_{j,i+1}`` its value
    at the piece's end (continuity by construction).  ``G`` and ``H`` are the slacks of
    the positivity and flow conditions.
    """

    alpha: float
    tau_bar: float
    h_min: float
    variant: str
    knots: np.ndarray
    P0: np.ndarray
    C: list
    G: list
    H: list
    margin: float  # the solver's
    checked_margin: float  # the re-check's smallest verified eigenvalue bound

    def starts(self, j):
        """``A_{j,i}``: the value of ``p_j`` at each piece's start, shape (pieces, k, k)."""
        Cj = self.C[j]
        L = np.diff(self.knots)
        out = np.zeros((Cj.shape[0],) + Cj.shape[2:])
        for i in range(1, Cj.shape[0]):
            q = np.arange(1, Cj.shape[1] + 1)
            out[i] = out[i - 1] + np.tensordot(L[i - 1] ** q, Cj[i - 1], axes=1)
        return out

    def matrix(self, model: EventModel, tau):
        """``P(τ)`` for clocks ``tau`` (shape (n,), s), shape (d, d)."""
        P = self.P0.copy()
        for j, t in enumerate(np.asarray(tau, float)):
            i = int(np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0,
                            len(self.knots) - 2))
            s = t - self.knots[i]
            pj = self.starts(j)[i] + sum(s ** (q + 1) * self.C[j][i, q]
                                         for q in range(self.C[j].shape[1]))
            P += model.E[j].T @ pj @ model.E[j]
        return P

    def lower(self, model: EventModel) -> float:
        """``μ``: ``P(τ) ⪰ μ I`` at every clock vector (from the positivity slacks)."""
        M = self.P0 - sum(E.T @ G @ E for E, G in zip(model.E, self.G, strict=True))
        return float(np.linalg.eigvalsh(M)[0])

    def constant(self, model: EventModel) -> float:
        """``K`` in ``‖e(t)‖ ≤ K e^{−αt} ‖e(0)‖`` (every agent broadcasts at 0)."""
        de = model.de
        return float(np.sqrt(np.linalg.eigvalsh(self.P0[:de, :de])[-1] / self.lower(model)))


def poly_min_eig(coefs, length: float, points: int = 257, max_points: int = 16385) -> float:
    """A lower bound on ``min_{s ∈ [0, L]} λ_min(Σ_q s^q M_q)``.

    On each grid cell the polynomial is the chord between its end values plus a remainder
    of norm at most ``h²/8 · max‖M''‖``; ``λ_min`` is concave, so on the chord it is at
    least the smaller end value.  The grid is refined (×4) while the bound is negative
    and the grid values are not, up to ``max_points``.

    Parameters
    ----------
    coefs : array_like, shape (q + 1, m, m)
        Symmetric coefficients, constant first.
    length : float
        ``L`` (the variable runs over ``[0, L]``).
    """
    M = np.asarray(coefs, float)
    M = 0.5 * (M + np.swapaxes(M, 1, 2))
    q = np.arange(M.shape[0])
    norms = np.linalg.norm(M, 2, axis=(1, 2))
    second = float(np.sum(q * (q - 1) * length ** np.maximum(q - 2, 0) * norms))
    n_pts = int(points)
    while True:
        s = np.linspace(0.0, length, n_pts)
        vals = np.tensordot(s[:, None] ** q[None, :], M, axes=1)
        lam = np.linalg.eigvalsh(vals)[:, 0]
        h = length / (n_pts - 1) if n_pts > 1 else 0.0
        bound = float(min(lam.min(), np.minimum(lam[:-1], lam[1:]).min()
                          if lam.size > 1 else lam.min()) - h * h / 8.0 * second)
        if bound > 0 or lam.min() <= 0 or n_pts >= max_points:
            return bound
        n_pts = 4 * (n_pts - 1) + 1


def _flow_coefs(model, j, A, Cs, alpha):
    """Coefficients of ``Φ_j(s) = E_jᵀ p_j'(s) E_j + He_α(E_jᵀ p_j(s) E_j)`` (d × d)."""
    E, F = model.E[j], model.F
    deg = Cs.shape[0]
    out = np.zeros((deg + 1, model.d, model.d))
    out[0] = _he(E.T @ A @ E, F, alpha)
    for q in range(1, deg + 1):
        X = E.T @ Cs[q - 1] @ E
        out[q - 1] += q * X
        out[q] += _he(X, F, alpha)
    return out


def check_clocked_certificate(model: EventModel, cert: ClockedCertificate) -> float:
    """The smallest verified eigenvalue margin of every condition of §3b (> 0: valid).

    Recomputes, from ``(P_0, C, G, H)`` alone: ``P_0 − Σ E_jᵀG_jE_j ≻ 0``;
    ``G_j + p_j(τ) ⪰ 0`` on ``[0, τ̄]``; ``−He_α(P_0) − Σ U_jᵀH_jU_j ≻ 0``;
    ``H_j − U_jΦ_j(τ)U_jᵀ ⪰ 0`` on ``[0, τ̄]`` (what floating point puts of ``Φ_j``
    outside ``U_j`` is taken off the margin of the one before); and at every broadcast
    ``P(τ) − J_jᵀP(τ|τ_j=0)J_j = D_j + E_jᵀp_j(τ_j)E_j ⪰ 0`` for ``τ_j ∈ [h_min, τ̄]``
    (at ``τ̄`` alone when ``h_min = τ̄``), with ``D_j = P_0 − J_jP_0J_j``, whose part outside
    ``E_j`` must be round-off.  The knots, ``h_min`` and the shapes are checked first.
    Each polynomial condition is bounded by :func:`poly_min_eig`.
    Floating point, like the other re-checks: careful evaluation, not interval arithmetic.
    """
    a, P0, knots = cert.alpha, cert.P0, np.asarray(cert.knots, float)
    d, n = model.d, model.n
    shapes_ok = (P0.shape == (d, d) and knots.ndim == 1 and knots.size >= 2
                 and knots[0] == 0.0 and knots[-1] == cert.tau_bar
                 and np.all(np.diff(knots) > 0) and 0 < cert.h_min <= cert.tau_bar
                 and len(cert.C) == len(cert.G) == len(cert.H) == n
                 and all(Cj.shape[0] == knots.size - 1 and Cj.shape[2:] == 2 * (E.shape[0],)
                         for Cj, E in zip(cert.C, model.E, strict=True)))
    if not shapes_ok:
        return -np.inf
    if not np.allclose(P0, P0.T, rtol=0, atol=1e-12 * max(1.0, np.abs(P0).max())):
        return -np.inf
    L = np.diff(knots)
    worst = [np.linalg.eigvalsh(P0 - sum(E.T @ G @ E
                                         for E, G in zip(model.E, cert.G, strict=True)))[0]]
    # what floating point puts of Φ_j outside U_j is added to the flow's one LMI
    leak_total = 0.0
    for j in range(n):
        E, U, Cj, starts = model.E[j], model.U[j], cert.C[j], cert.starts(j)
        D = P0 - model.jump(j) @ P0 @ model.jump(j)
        Dj = E @ D @ E.T
        # the broadcast's matrix must lie inside E_j exactly (a part outside, however
        # small, is indefinite there): the certificate's projection leaves round-off only
        if np.linalg.norm(D - E.T @ Dj @ E, 2) > 1e-12 * max(1.0, np.abs(P0).max()):
            return -np.inf
        leak = 0.0
        for i in range(Cj.shape[0]):
            Cs, A = Cj[i], starts[i]
            worst.append(poly_min_eig(np.concatenate([[cert.G[j] + A], Cs]), L[i]))
            Phi = _flow_coefs(model, j, A, Cs, a)
            leak = max(leak, sum(np.linalg.norm(P - U.T @ (U @ P @ U.T) @ U, 2) * L[i] ** q
                                 for q, P in enumerate(Phi)))
            flow = -np.einsum("ua,qab,vb->quv", U, Phi, U)
            flow[0] += cert.H[j]
            worst.append(poly_min_eig(flow, L[i]))
            if knots[i + 1] > cert.h_min:  # every piece that meets [h_min, τ̄]
                worst.append(poly_min_eig(np.concatenate([[Dj + A], Cs]), L[i]))
        leak_total += leak
        if cert.h_min >= knots[-1]:
            end = starts[-1] + np.tensordot(L[-1] ** np.arange(1, Cj.shape[1] + 1), Cj[-1],
                                            axes=1)
            worst.append(np.linalg.eigvalsh(Dj + end)[0])
    worst.append(np.linalg.eigvalsh(-_he(P0, model.F, a)
                                    - sum(U.T @ H @ U
                                          for U, H in zip(model.U, cert.H, strict=True)))[0]
                 - leak_total)
    return float(min(worst))
