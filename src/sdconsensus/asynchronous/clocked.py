"""A certificate with a minimum broadcast interval: a quadratic form of the event state
whose matrix depends on every agent's clock.

The event state is ``z = (e, r)``: ``e = C y`` (the distance to consensus, as in
:mod:`sdconsensus.asynchronous.functional`) and ``r_j = q̂_j − bᵀy_j``, the gap between the
value agent j last broadcast and the one it would broadcast now.  Between events
``ż = F z``; agent j's broadcast sets ``r_j = 0`` and changes nothing else.  With
``τ_j`` the time since j's last broadcast,

    V = zᵀ (P_0 + Σ_j E_jᵀ p_j(τ_j) E_j) z,

where ``E_j`` (orthonormal rows) spans the consensus velocity, agent j's own position and
velocity (in ``e``-coordinates) and ``r_j``, and ``p_j`` is a continuous piecewise
polynomial with ``p_j(0) = 0``.  Because agent k's term never touches ``r_j``, j's
broadcast leaves every other term unchanged, and each condition involves one clock: every
one is a univariate matrix polynomial on an interval, stated as a sum of squares.

* :func:`event_model` — ``F``, the supports ``E_j`` and the flow bases ``U_j``.
* :func:`clock_knots` — the pieces of ``p_j``: ``[0, h_min]`` and a geometric split of
  ``[h_min, τ̄]``.
* :func:`poly_min_eig` — a lower bound on the smallest eigenvalue of a matrix polynomial
  on an interval (grid values, concavity of ``λ_min``, a bound on the second derivative).
* :func:`check_clocked_certificate` — the solver-free re-check of every condition.
* :class:`ClockedLKF` — the conditions as one cvxpy problem with α a parameter (compiled
  once, re-solved along the search); :func:`certify_clocked` searches the largest rate.

The argument is in ``docs/asynchronous.md`` §3b.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from scipy.linalg import orth

from sdconsensus import domains
from sdconsensus.asynchronous.functional import async_model
from sdconsensus.engine import (
    CLARABEL_OPTIONS,
    DEFAULT_MARGIN,
    ModeCertificate,
    Test,
    max_alpha,
    search_from_guess,
)

#: Clarabel's options here: the engine's, with gap and feasibility tolerances of 1e-9.
#: The margins of this programme are small (the clock terms are of order h_min²) and at
#: Clarabel's default 1e-8 its margin came out 20 times too small (1.5e-7 against 2.9e-6
#: at h_min = 0.05, α = 0.0225 on the paper's example), below the 1e-7 that counts: that
#: search took 8 solves to reach 90 % of the slowest schedule, with 1e-9 two or three to
#: reach 94–96 %
SOLVER_OPTIONS = dict(CLARABEL_OPTIONS, tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9)
#: polynomial degrees of the clock dependence the search accepts
DEGREES = (2, 4, 6)
#: the search's bracket starts at this fraction of its cap (the slowest schedule's rate;
#: on the paper's example the certificate is 94–97 % of it), and again at 0 if not certified
GUESS_FRACTION = 0.9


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


# -- the search ----------------------------------------------------------------------
def _sos(cp, coefs, length, m, cons):
    """``Σ_q s^q coefs[q] ⪰ 0`` on ``[0, L]`` (even degree ``2r``) as
    ``v_rᵀ Z v_r + s (L − s) v_{r−1}ᵀ Y v_{r−1}``, ``v_r = (I, sI, …, s^r I)``, ``Z, Y ⪰ 0``
    (for a univariate matrix polynomial this form is known to lose nothing; soundness does
    not rest on it, as :func:`check_clocked_certificate` tests the polynomials)."""
    r = (len(coefs) - 1) // 2
    Z = cp.Variable(((r + 1) * m, (r + 1) * m), symmetric=True)
    Y = cp.Variable((r * m, r * m), symmetric=True)
    cons += [Z >> 0, Y >> 0]

    def blk(X, i, k):
        return X[i * m:(i + 1) * m, k * m:(k + 1) * m]

    for q in range(2 * r + 1):
        expr = 0
        for i in range(max(0, q - r), min(r, q) + 1):
            expr = expr + blk(Z, i, q - i)
        for i in range(r):
            # s(L − s) = L s − s²
            for shift, c in ((1, length), (2, -1.0)):
                k = q - shift - i
                if 0 <= k < r:
                    expr = expr + c * blk(Y, i, k)
        cons.append(expr == coefs[q])


class ClockedLKF:
    """The conditions of §3b for one network, ``τ̄`` and ``h_min``, compiled once.

    Maximise ``t`` subject to ``P_0 − Σ E_jᵀG_jE_j ⪰ tI``, ``G_j + p_j ⪰ tI``,
    ``−He_α(P_0) − Σ U_jᵀH_jU_j ⪰ tI``, ``H_j − U_jΦ_jU_jᵀ ⪰ tI`` (every piece), the jump
    conditions ``⪰ tI`` on the pieces above ``h_min``, ``tr P_0 = d`` and the broadcast
    gaps uncoupled in ``P_0`` (``P_0[r_j, r_k] = 0``, ``P_0[r_j, e]`` inside ``E_j``).  α is a
    cvxpy parameter: cvxpy compiles the problem on the first solve and re-uses it.  (The
    engine's dense coefficient rows would need about 1 GB for six agents; cvxpy keeps them
    sparse.)

    Parameters
    ----------
    adj : array_like, shape (n, n)
    kp, kd : float
    variant : {"full", "position"}
    tau_bar, h_min : float
        Broadcast intervals lie in ``[h_min, τ̄]`` (s), ``0 < h_min ≤ τ̄``.
    degree : int
        Degree of ``p_j`` on each piece (one of :data:`DEGREES`).
    pieces : int
        Pieces of ``[h_min, τ̄]`` (:func:`clock_knots`).
    margin : float
        Smallest solver margin that counts as strictly feasible.
    """

    name = "async-clocked"
    valid = True

    def __init__(self, adj, kp, kd, variant, tau_bar=1.0, h_min=0.1, degree=4, pieces=2,
                 margin=DEFAULT_MARGIN):
        import cvxpy as cp

        if degree not in DEGREES:
            raise ValueError(f"degree must be one of {DEGREES}, got {degree!r}")
        model = self.model = event_model(adj, kp, kd, variant)
        domains.check("async_certify_agents", model.n, "async_certify_agents")
        self.variant, self.tau_bar, self.h_min = variant, float(tau_bar), float(h_min)
        self.degree, self.margin = int(degree), float(margin)
        knots = self.knots = clock_knots(self.h_min, self.tau_bar, pieces)
        n, de, d, F = model.n, model.de, model.d, model.F
        alpha = self.alpha = cp.Parameter(nonneg=True)
        t = self.t = cp.Variable()
        P0 = self.P0 = cp.Variable((d, d), symmetric=True)
        cons = [cp.trace(P0) == d]
        cons += [P0[de + j, de + k] == 0 for j in range(n) for k in range(j + 1, n)]
        self.C, self.G, self.H = [], [], []
        for j in range(n):
            E, U = model.E[j], model.U[j]
            k, u = E.shape[0], U.shape[0]
            Ik, Iu = np.eye(k), np.eye(u)
            Gj = cp.Variable((k, k), symmetric=True)
            Hj = cp.Variable((u, u), symmetric=True)
            D = P0 - model.jump(j) @ P0 @ model.jump(j)
            Dj = E @ D @ E.T
            cons.append(E.T @ Dj @ E == D)
            T = U @ E.T

            def phi(X, E=E, U=U):
                return U @ _he(E.T @ X @ E, F, alpha) @ U.T

            A, Cj = np.zeros((k, k)), []
            for i in range(len(knots) - 1):
                Li = knots[i + 1] - knots[i]
                Cs = [cp.Variable((k, k), symmetric=True) for _ in range(self.degree)]
                Cj.append(Cs)
                _sos(cp, [Gj + A - t * Ik] + Cs, Li, k, cons)
                flow = [Hj - phi(A) - t * Iu] + [np.zeros((u, u))] * self.degree
                for q in range(1, self.degree + 1):
                    flow[q - 1] = flow[q - 1] - q * (T @ Cs[q - 1] @ T.T)
                    flow[q] = flow[q] - phi(Cs[q - 1])
                _sos(cp, flow, Li, u, cons)
                if knots[i] >= self.h_min:  # h_min is a knot: the pieces above it
                    _sos(cp, [Dj + A - t * Ik] + Cs, Li, k, cons)
                A = A + sum(Li ** (q + 1) * Cs[q] for q in range(self.degree))
            if self.h_min >= knots[-1]:
                # h_min = τ̄: every interval is τ̄, the broadcast condition holds at τ̄ only
                cons.append(Dj + A - t * Ik >> 0)
            self.C.append(Cj)
            self.G.append(Gj)
            self.H.append(Hj)
        cons.append(P0 - sum(E.T @ G @ E for E, G in zip(model.E, self.G, strict=True))
                    >> t * np.eye(d))
        cons.append(-_he(P0, F, alpha) - sum(U.T @ H @ U
                                             for U, H in zip(model.U, self.H, strict=True))
                    >> t * np.eye(d))
        cons.append(t <= 1)
        self.problem = cp.Problem(cp.Maximize(t), cons)
        # the constraints α enters (the flow conditions): their duals give dt*/dα
        self._with_alpha = [c for c in cons if c.parameters()]

    def _slope(self, alpha):
        """``dt*/dα`` at the solution just found: by the envelope theorem, the sum over the
        constraints ``g_c(x, α) ⪰ 0`` (or ``= 0``) of ``⟨Y_c, ∂g_c/∂α⟩``, ``Y_c`` their duals
        (with cvxpy's signs for a maximisation); each ``g_c`` is affine in α, so ``∂g_c/∂α`` is
        ``g_c(x, α + 1) − g_c(x, α)`` at the solution's ``x``.  None where a dual is missing."""
        import cvxpy as cp

        duals = [c.dual_value for c in self._with_alpha]
        if any(d is None for d in duals):
            return None
        # cvxpy's duals of a maximisation: ⟨Y, ∂g⟩ for a PSD constraint, −⟨ν, ∂g⟩ for
        # an equality (a finite difference of the margin agrees only so)
        signs = [-1.0 if isinstance(c, cp.constraints.Equality) else 1.0
                 for c in self._with_alpha]
        now = [np.asarray(c.expr.value, float) for c in self._with_alpha]
        self.alpha.value = float(alpha) + 1.0
        try:
            later = [np.asarray(c.expr.value, float) for c in self._with_alpha]
        finally:
            self.alpha.value = float(alpha)
        slope = sum(sg * float(np.sum(np.asarray(d, float) * (b - a)))
                    for sg, d, a, b in zip(signs, duals, now, later, strict=True))
        return slope if np.isfinite(slope) else None

    def _certificate(self, alpha, t):
        """The solution as a :class:`ClockedCertificate`, ``P_0``'s gaps projected onto
        the structure the theorem needs (the solver meets it to its tolerance only)."""
        model, de = self.model, self.model.de
        P0 = 0.5 * (self.P0.value + self.P0.value.T)
        for j in range(model.n):
            for k in range(model.n):
                if k != j:
                    P0[de + j, de + k] = 0.0
            Ee = model.E[j][:-1, :de]
            c = Ee.T @ (Ee @ P0[:de, de + j])
            P0[:de, de + j] = c
            P0[de + j, :de] = c
        C = [np.array([[X.value for X in Cs] for Cs in Cj]) for Cj in self.C]
        G = [0.5 * (X.value + X.value.T) for X in self.G]
        H = [0.5 * (X.value + X.value.T) for X in self.H]
        cert = ClockedCertificate(float(alpha), self.tau_bar, self.h_min, self.variant,
                                  self.knots.copy(), P0, C, G, H, float(t), 0.0)
        cert.checked_margin = check_clocked_certificate(model, cert)
        return cert

    def test(self, alpha) -> Test:
        """Solve at α and re-check the result."""
        import cvxpy as cp

        if not 0 <= alpha < np.inf:
            return Test(None, None, False)
        self.alpha.value = float(alpha)
        try:
            with warnings.catch_warnings():
                # "solution may be inaccurate": the status says so, and the re-check decides
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver="CLARABEL", **SOLVER_OPTIONS)
        except cp.error.SolverError:
            return Test(None, None, True)
        t = self.t.value
        if self.problem.status not in ("optimal", "optimal_inaccurate") or t is None:
            return Test(None, None, True)
        slope = self._slope(alpha)
        if not t > self.margin:
            return Test(None, float(t), False, slope)
        cert = self._certificate(alpha, t)
        if not cert.checked_margin > 0.5 * self.margin:
            return Test(None, float(t), True)
        return Test(cert, float(t), False, slope)

    def max_alpha(self, tol=1e-3, alpha_max=1.0, guess=None, progress=None) -> ModeCertificate:
        """Largest certified α below ``alpha_max``; ``guess`` as in
        :meth:`sdconsensus.asynchronous.forward.ForwardLKF.max_alpha`; ``progress``
        (optional) is called with ``(α, Test)`` after every solve."""

        def test(alpha):
            r = self.test(alpha)
            if progress is not None:
                progress(alpha, r)
            return r

        def search(lo):
            return max_alpha(test, float(alpha_max), tol, lo=lo, margin=self.margin,
                             lam=self.h_min, probe=False)

        return search_from_guess(search, float(alpha_max), guess)


def certify_clocked(adj, kp: float, kd: float, variant: str, tau_bar: float, h_min: float,
                    tol: float = 1e-3, alpha_max: float = 1.0, guess=None, progress=None,
                    **kw) -> ModeCertificate:
    """Largest rate certified by :class:`ClockedLKF` (``lam`` holds ``h_min``)."""
    return ClockedLKF(adj, kp, kd, variant, tau_bar, h_min, **kw).max_alpha(
        tol, alpha_max, guess=guess, progress=progress)


def certify_clocked_with(adj, variant: str, settings, h_min: float, cap: float,
                         progress=None) -> ModeCertificate:
    """:func:`certify_clocked` with the gains, τ̄ and ``clocked_*`` of an
    :class:`~sdconsensus.settings.AsyncSettings`, below ``cap`` (1/s, the slowest admissible
    schedule's rate) from :data:`GUESS_FRACTION` of it: the pipeline's job and the
    command line search the same way."""
    s = settings
    return certify_clocked(adj, s.kp, s.kd, variant, s.tau_bar, h_min, tol=s.clocked_tol,
                           alpha_max=cap, guess=GUESS_FRACTION * cap, degree=s.clocked_degree,
                           pieces=s.clocked_pieces, progress=progress)
