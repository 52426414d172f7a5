"""The network in input-delay form and its Lyapunov–Krasovskii certificate.

* :class:`AsyncModel` (:func:`async_model`) — the network as a system with one sawtooth
  delay per agent.
* :func:`vertex_matrices`, :func:`separable_blocks` — the conditions of the functional
  at the vertices of the delay box, and the separable sufficient condition.
* :class:`AsyncLKF` — a Lyapunov–Krasovskii certificate for the network, searched as an
  affine conic program on :mod:`sdconsensus.engine`; :func:`check_async_certificate`
  re-checks a candidate by the eigenvalues of every vertex matrix, with no solver
  involved; :func:`certify_async` is the search for the largest rate.

The argument is in ``docs/asynchronous.md``.  Coordinates:
``y = (x_1, v_1, …, x_n, v_n)`` (agent-major), ``y_j = (x_j, v_j)``.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
from scipy.linalg import null_space

from sdconsensus import domains
from sdconsensus.asynchronous.simulator import broadcast_vector
from sdconsensus.engine import (
    DEFAULT_FALLBACK,
    DEFAULT_MARGIN,
    LARGE_PROGRAMME_OPTIONS,
    AffineConicProgram,
    Layout,
    ModeCertificate,
    Test,
    max_alpha,
)
from sdconsensus.graphs import validate_adjacency, weighted_adjacency
from sdconsensus.settings import AsyncSettings

RELAXATIONS = ("separable", "vertices")
#: a choice of checking method, not an input rule: up to this many agents
#: :func:`check_async_certificate` enumerates the 2^n vertices, beyond it it checks the
#: separable bound instead
VERTEX_CHECK_LIMIT = 14


# -- the network in input-delay form ---------------------------------------------------
@dataclasses.dataclass
class AsyncModel:
    """The network as a system with one sawtooth delay per agent.

    With ``ξ_j = y_j(t) − y_j(s_j(t))`` (``s_j(t)`` agent j's last broadcast) the
    network is ``ẏ = M y − (W ⊗ B) ξ``, ``M = I ⊗ A + W ⊗ B``, ``B = e_2 bᵀ``.
    ``M`` annihilates ``ε = 1 ⊗ e_1`` (equal positions, zero velocities: the consensus
    equilibria), so with ``C`` an orthonormal basis of ``ε^⊥`` (rows) and ``e = C y``,
    ``ẏ = F ζ`` with ``ζ = (e, ξ)`` and ``F = [M Cᵀ, −(W ⊗ B)]``.

    Attributes
    ----------
    n : int
    A, B : ndarray, shape (2, 2)
    b : ndarray, shape (2,)
    W : ndarray, shape (n, n)
    M : ndarray, shape (2n, 2n)
    C : ndarray, shape (2n − 1, 2n)
    F : ndarray, shape (2n, 4n − 1)
    pi : ndarray, shape (n,)
        Left eigenvector of ``W`` (``πᵀ W = πᵀ``, sums to 1).
    """

    n: int
    A: np.ndarray
    B: np.ndarray
    b: np.ndarray
    W: np.ndarray
    M: np.ndarray
    C: np.ndarray
    F: np.ndarray
    pi: np.ndarray

    @property
    def de(self) -> int:
        """Dimension of ``e``."""
        return 2 * self.n - 1

    @property
    def dz(self) -> int:
        """Dimension of ``ζ = (e, ξ)``."""
        return 4 * self.n - 1

    def coordinates(self, x, v):
        """``e = C y`` for states ``x, v`` of shape (T, n) (or (n,)), shape (T, 2n − 1)."""
        x = np.atleast_2d(x)
        v = np.atleast_2d(v)
        y = np.empty((x.shape[0], 2 * self.n))
        y[:, 0::2], y[:, 1::2] = x, v
        return y @ self.C.T

    def disagreement_gain(self) -> float:
        """``‖((I − 1πᵀ) ⊗ I₂) Cᵀ‖``: the disagreement is at most this times ``‖e‖``."""
        L = np.kron(np.eye(self.n) - np.outer(np.ones(self.n), self.pi), np.eye(2))
        return float(np.linalg.norm(L @ self.C.T, 2))


def async_model(adj, kp: float, kd: float, variant: str) -> AsyncModel:
    """The input-delay model of :class:`AsyncModel` for a (dense) adjacency."""
    b = broadcast_vector(kp, kd, variant)
    adj = validate_adjacency(adj, name="asynchronous network")
    W = weighted_adjacency(adj)
    n = W.shape[0]
    A = np.array([[0.0, 1.0], [-float(kp), -float(kd)]])
    B = np.outer([0.0, 1.0], b)
    M = np.kron(np.eye(n), A) + np.kron(W, B)
    eps = np.kron(np.ones(n), [1.0, 0.0])
    C = null_space(eps[None]).T
    F = np.hstack([M @ C.T, -np.kron(W, B)])
    deg = adj.sum(axis=1)
    return AsyncModel(n, A, B, b, W, M, C, F, deg / deg.sum())


def _selectors(model):
    """``E_e`` (rows of e in ζ) and ``Ξ_j`` (rows of ξ_j in ζ), ``F_j`` (rows of ẏ_j)."""
    de, dz = model.de, model.dz
    Ee = np.eye(de, dz)
    Xi = np.zeros((model.n, 2, dz))
    for j in range(model.n):
        Xi[j, :, de + 2 * j:de + 2 * j + 2] = np.eye(2)
    Fj = model.F.reshape(model.n, 2, dz)
    return Ee, Xi, Fj


def _tr(X):
    return np.swapaxes(X, -1, -2)


def _sym(X):
    return 0.5 * (X + _tr(X))


def corner_combinations(n, k, step=1024):
    """Every choice of one of ``k`` corners per agent (``kⁿ`` of them), in chunks.

    Yields index arrays of shape (≤ ``step``, n), combination ``i`` holding agent j's
    corner ``(i // kʲ) mod k``; the chunks keep the stacks of matrices built from them
    small.
    """
    count = k ** n
    powers = k ** np.arange(n)
    for start in range(0, count, step):
        i = np.arange(start, min(start + step, count))
        yield (i[:, None] // powers[None, :]) % k


def _parts(model, alpha, tau_bar, P, S, R, Y):
    """The pieces of ``Ω(σ)`` (docs/asynchronous.md, eq. (Ω)), for arrays or batches.

    ``Ω(σ) = base + Σ_j [σ_j O_j + (τ_j / c) Y_j R_j⁻¹ Y_jᵀ]`` with ``σ_j = τ̄ − τ_j``;
    returns ``base`` and ``τ̄ O_j`` (a list over j).  ``P`` has shape ``(…, de, de)``,
    ``S[j], R[j]`` ``(…, 2, 2)``, ``Y[j]`` ``(…, dz, 2)``.
    """
    Ee, Xi, Fj = _selectors(model)
    CF = model.C @ model.F
    PCF = Ee.T @ P @ CF
    base = PCF + _tr(PCF) + 2.0 * alpha * (Ee.T @ P @ Ee)
    tauO = []
    for j in range(model.n):
        XSX = Xi[j].T @ S[j] @ Xi[j]
        XSF = Xi[j].T @ S[j] @ Fj[j]
        YX = Y[j] @ Xi[j]
        base = base - XSX - YX - _tr(YX)
        tauO.append(tau_bar * (XSF + _tr(XSF) + Fj[j].T @ R[j] @ Fj[j])
                    + (2.0 * alpha * tau_bar) * XSX)
    return base, tauO


def vertex_matrices(model, alpha, tau_bar, P, S, R, Y, vertices=None):
    """``Ω`` at vertices of the delay box, from the certificate's matrices alone.

    ``Ω(σ)`` is affine in ``σ ∈ [0, τ̄]^n``, so it is negative definite on the whole box
    iff it is at the ``2^n`` vertices.  A vertex is a 0/1 vector ``m``: ``m_j = 1`` puts
    agent ``j`` at ``τ_j = τ̄`` (``σ_j = 0``, term ``(τ̄/c) Y_j R_j⁻¹ Y_jᵀ``), ``m_j = 0`` at
    ``τ_j = 0`` (term ``τ̄ O_j``).

    Parameters
    ----------
    vertices : ndarray of 0/1, shape (k, n), optional
        Default: all ``2^n``.

    Returns
    -------
    ndarray, shape (k, dz, dz)
    """
    c = 1.0 - 2.0 * alpha * tau_bar
    base, tauO = _parts(model, alpha, tau_bar, P, S, R, Y)
    tauO = np.asarray(tauO)
    Z = np.array([(tau_bar / c) * Y[j] @ np.linalg.solve(R[j], Y[j].T)
                  for j in range(model.n)])
    if vertices is None:
        vertices = next(corner_combinations(model.n, 2, step=2 ** model.n))
    m = np.asarray(vertices, float)
    return base + tauO.sum(axis=0) + np.einsum("kj,jab->kab", m, Z - tauO)


@dataclasses.dataclass
class AsyncCertificate:
    """A re-checked solution of the asynchronous LMIs: decay at rate ``alpha``.

    ``V = eᵀPe + Σ_j (τ̄ − τ_j)[ξ_jᵀ S_j ξ_j + ∫_{s_j}^t ẏ_jᵀ R_j ẏ_j]`` satisfies
    ``V̇ + 2αV ≤ 0`` between events and does not increase at events, so
    ``eᵀPe ≤ e^{−2αt} e(0)ᵀPe(0)`` for every admissible asynchronous schedule.
    """

    alpha: float  # 1/s
    tau_bar: float  # s
    variant: str
    P: np.ndarray  # (2n − 1, 2n − 1)
    S: np.ndarray  # (n, 2, 2)
    R: np.ndarray  # (n, 2, 2)
    Y: np.ndarray  # (n, 4n − 1, 2)
    margin: float  # the solver's margin t
    #: min eigenvalue of P, S_j, R_j and −(max eigenvalue of Ω at every vertex)
    checked_margin: float
    relaxation: str

    def constant(self, model: AsyncModel) -> float:
        """``K`` with ``‖disagreement(t)‖₂ ≤ K e^{−αt} ‖e(0)‖`` (``y`` stacked per agent)."""
        ev = np.linalg.eigvalsh(self.P)
        return float(model.disagreement_gain() * np.sqrt(ev[-1] / ev[0]))


def check_async_certificate(model, tau_bar, alpha, P, S, R, Y, H=None):
    """Smallest eigenvalue margin of a candidate certificate; positive proves rate α.

    ``min(eig P, eig S_j, eig R_j, −eig Ω(vertex))`` over every vertex of the delay box
    (:func:`vertex_matrices`, rebuilt from ``P, S, R, Y`` with
    :func:`numpy.linalg.eigvalsh`; no solver and no slack matrix is trusted).  Beyond
    :data:`VERTEX_CHECK_LIMIT` agents the vertex count is prohibitive and the separable
    slack matrices ``H`` are checked instead (:func:`separable_blocks`), a sufficient
    condition.  ``−inf`` when ``α`` is outside ``[0, 1/(2τ̄))``.
    """
    if not (alpha >= 0 and 2 * alpha * tau_bar < 1):
        return -np.inf
    P, S, R = (_sym(np.asarray(X, float)) for X in (P, S, R))
    eigs = [np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(S).min(),
            np.linalg.eigvalsh(R).min()]
    if min(eigs) <= 0:
        return float(min(eigs))
    if model.n <= VERTEX_CHECK_LIMIT:
        for m in corner_combinations(model.n, 2):
            Om = vertex_matrices(model, alpha, tau_bar, P, S, R, Y, vertices=m)
            eigs.append(-np.linalg.eigvalsh(_sym(Om)).max())
        return float(min(eigs))
    if H is None:
        return -np.inf
    blocks = separable_blocks(model, alpha, tau_bar, P, S, R, Y, H)
    eigs += [-np.linalg.eigvalsh(_sym(L)).max() for L in blocks]
    return float(min(eigs))


def separable_blocks(model, alpha, tau_bar, P, S, R, Y, H):
    """The separable sufficient condition, every matrix required ``≺ 0`` (or ``⪯ 0``).

    ``base + Σ_j H_j ≺ 0``, ``τ̄ O_j − H_j ⪯ 0`` and
    ``[[−H_j, τ̄Y_j], [τ̄Y_jᵀ, −τ̄cR_j]] ⪯ 0``: the two ends of each agent's term are
    below ``H_j``, so (affine in ``σ_j``) the whole term is, and
    ``Ω(σ) ⪯ base + Σ H_j`` on the box.
    """
    c = 1.0 - 2.0 * alpha * tau_bar
    base, tauO = _parts(model, alpha, tau_bar, P, S, R, Y)
    out = [base + sum(H[j] for j in range(model.n))]
    for j in range(model.n):
        out.append(tauO[j] - H[j])
        Yc = tau_bar * Y[j]
        out.append(np.block([[-H[j], Yc], [Yc.T, -(tau_bar * c) * R[j]]]))
    return out


# -- the search ---------------------------------------------------------------------
def _params(alpha, tau_bar):
    """The engine's parameter vector: every term is affine in these four numbers."""
    return np.array([alpha, tau_bar, alpha * tau_bar, alpha * tau_bar * tau_bar])


class AsyncLKF:
    """The asynchronous Lyapunov–Krasovskii LMIs of a network, compiled once.

    The margin problem (as in :mod:`sdconsensus.families.lmi`): maximise ``t`` subject to
    ``P, S_j, R_j ⪰ tI``, the vertex or separable LMIs ``⪯ −tI`` and
    ``tr P + Σ_j (tr S_j + tr R_j) = 1``.  The data are affine in
    ``(α, τ̄, ατ̄, ατ̄²)``, so one programme serves the search in α at fixed τ̄ and the
    search in τ̄ at fixed α.

    Parameters
    ----------
    adj : array_like, shape (n, n)
        Dense adjacency of an undirected connected graph with at most the upper end of
        the domain ``async_certify_agents`` of :data:`sdconsensus.domains.DOMAINS` agents
        (larger graphs are refused with a :class:`~sdconsensus.domains.DomainError`).
    kp, kd : float
    variant : {"full", "position"}
    tau_bar : float
        Maximal broadcast interval (s) of :meth:`max_alpha` and :meth:`feasible`.
    relaxation : {"separable", "vertices"}
        How the ``2^n`` vertex conditions are imposed in the search: ``vertices`` states
        them all (exact for the functional, slow beyond 4 agents), ``separable`` bounds
        each agent's term by a slack ``H_j`` (2n + 1 LMIs).  Either way, the returned
        matrices are re-checked at every vertex (:func:`check_async_certificate`).
    margin : float
        Minimum solver margin; the eigenvalue re-check must clear half of it.
    backend, fallback
        The engine's solver protocol (:class:`~sdconsensus.engine.AffineConicProgram`).
    """

    name = "async-lkf"
    valid = True

    def __init__(self, adj, kp, kd, variant, tau_bar=1.0, relaxation="separable",
                 margin=DEFAULT_MARGIN, backend="clarabel", fallback=DEFAULT_FALLBACK):
        if relaxation not in RELAXATIONS:
            raise ValueError(f"relaxation must be one of {RELAXATIONS}, got {relaxation!r}")
        if not tau_bar > 0:
            raise ValueError(f"tau_bar must be > 0, got {tau_bar!r}")
        model = self.model = async_model(adj, kp, kd, variant)
        domains.check("async_certify_agents", model.n, "async_certify_agents")
        self.variant = variant
        self.tau_bar = float(tau_bar)
        self.relaxation = relaxation
        self.margin = float(margin)
        n, de, dz = model.n, model.de, model.dz
        spec = [("P", "sym", de)]
        spec += [(f"S{j}", "sym", 2) for j in range(n)] + [(f"R{j}", "sym", 2) for j in range(n)]
        spec += [(f"Y{j}", "mat", (dz, 2)) for j in range(n)]
        if relaxation == "separable":
            spec += [(f"H{j}", "sym", dz) for j in range(n)]
        self.layout = Layout(spec)
        Ee, Xi, Fj = _selectors(model)
        CF = model.C @ model.F

        def blocks(V, p):
            # p = (α, τ̄, ατ̄, ατ̄²): every product of α and τ̄ below is one of them
            a, tb, atb, atb2 = p
            P = V["P"]
            S = [V[f"S{j}"] for j in range(n)]
            R = [V[f"R{j}"] for j in range(n)]
            Y = [V[f"Y{j}"] for j in range(n)]
            PCF = Ee.T @ P @ CF
            base = PCF + _tr(PCF) + 2.0 * a * (Ee.T @ P @ Ee)
            tauO, Ycol, Rcol = [], [], []
            for j in range(n):
                XSX = Xi[j].T @ S[j] @ Xi[j]
                XSF = Xi[j].T @ S[j] @ Fj[j]
                YX = Y[j] @ Xi[j]
                base = base - XSX - YX - _tr(YX)
                tauO.append(tb * (XSF + _tr(XSF) + Fj[j].T @ R[j] @ Fj[j]) + 2.0 * atb * XSX)
                Ycol.append(tb * Y[j])
                Rcol.append(-tb * R[j] + 2.0 * atb2 * R[j])  # −τ̄ c R_j
            out = [P] + S + R
            if relaxation == "separable":
                H = [V[f"H{j}"] for j in range(n)]
                out.append(-(base + sum(H)))
                for j in range(n):
                    out.append(H[j] - tauO[j])
                    out.append(-_stack2(-H[j], Ycol[j], Rcol[j]))
            else:
                for m in itertools.product((0, 1), repeat=n):
                    Om = base + sum(tauO[j] for j in range(n) if not m[j])
                    on = [j for j in range(n) if m[j]]
                    if not on:
                        out.append(-Om)
                        continue
                    Yc = np.concatenate([Ycol[j] for j in on], axis=-1)
                    Rd = _block_diag([Rcol[j] for j in on])
                    out.append(-_stack2(Om, Yc, Rd))
            return out

        def normalisation(V):
            s = np.trace(V["P"], axis1=-2, axis2=-1)
            for j in range(n):
                s = s + np.trace(V[f"S{j}"], axis1=-2, axis2=-1)
                s = s + np.trace(V[f"R{j}"], axis1=-2, axis2=-1)
            return s

        self.program = AffineConicProgram(self.layout, blocks, 4, normalisation,
                                          backend=backend, fallback=fallback,
                                          options=LARGE_PROGRAMME_OPTIONS)

    # -- one test ---------------------------------------------------------------------
    def unpack(self, x):
        """``(P, S, R, Y, H)`` from a solution vector (``H`` None for ``vertices``)."""
        V = self.layout.unpack(x)
        n = self.model.n
        S = np.array([V[f"S{j}"] for j in range(n)])
        R = np.array([V[f"R{j}"] for j in range(n)])
        Y = np.array([V[f"Y{j}"] for j in range(n)])
        H = (np.array([V[f"H{j}"] for j in range(n)]) if self.relaxation == "separable"
             else None)
        return V["P"], S, R, Y, H

    def test(self, alpha, tau_bar=None, wrt="alpha") -> Test:
        """Solve at ``(α, τ̄)`` and re-check what came back.

        ``wrt`` names the searched parameter, for the slope ``dt*/dα`` or ``dt*/dτ̄``
        that :func:`sdconsensus.engine.max_alpha` uses to place its next point.
        """
        tau_bar = self.tau_bar if tau_bar is None else float(tau_bar)
        if not (alpha >= 0 and tau_bar > 0 and 2 * alpha * tau_bar < 1):
            return Test(None, None, False)
        sol = self.program.solve([_params(alpha, tau_bar)])
        if sol.x is None:
            return Test(None, None, True)
        if not sol.t > self.margin:
            return Test(None, sol.t, False)
        P, S, R, Y, H = self.unpack(sol.x)
        checked = check_async_certificate(self.model, tau_bar, alpha, P, S, R, Y, H)
        if not checked > 0.5 * self.margin:
            return Test(None, sol.t, True)
        cert = AsyncCertificate(float(alpha), tau_bar, self.variant, P, S, R, Y, float(sol.t),
                                checked, self.relaxation)
        slope = None
        if sol.grad is not None:
            g = np.asarray(sol.grad, float).reshape(-1)
            if wrt == "alpha":
                slope = float(g[0] + g[2] * tau_bar + g[3] * tau_bar ** 2)
            else:
                slope = float(g[1] + g[2] * alpha + 2.0 * g[3] * alpha * tau_bar)
        return Test(cert, sol.t, False, slope)

    def feasible(self, alpha, tau_bar=None):
        """A re-checked :class:`AsyncCertificate` of rate ``α`` at ``τ̄``, or None."""
        return self.test(alpha, tau_bar).certificate

    # -- searches ---------------------------------------------------------------------
    def max_alpha(self, tol=AsyncSettings.tol, alpha_max=None, tau_bar=None) -> ModeCertificate:
        """Largest certified α at ``τ̄`` (default: the constructor's), by
        :func:`sdconsensus.engine.max_alpha`; ``alpha`` is None if not even α = 0 is."""
        tau_bar = self.tau_bar if tau_bar is None else float(tau_bar)
        hi = 1.0 / (2.0 * tau_bar)
        if alpha_max is not None:
            hi = min(hi, float(alpha_max))
        return max_alpha(lambda a: self.test(a, tau_bar), hi, tol, margin=self.margin,
                         lam=tau_bar)

    def max_tau_bar(self, alpha=0.0, tau_lo=1e-3, tau_hi=10.0, tol=1e-3) -> ModeCertificate:
        """Largest τ̄ in ``[tau_lo, tau_hi)`` certified at rate α (``alpha`` of the result
        holds that τ̄; None if ``tau_lo`` is not certified)."""
        tau_hi = min(float(tau_hi), np.inf if alpha <= 0 else 1.0 / (2.0 * alpha))
        return max_alpha(lambda tb: self.test(alpha, tb, wrt="tau_bar"), tau_hi, tol,
                         lo=float(tau_lo), margin=self.margin, lam=float(alpha))


def _stack2(X11, X12, X22):
    """``[[X11, X12], [X12ᵀ, X22]]`` for arrays or batches."""
    top = np.concatenate([X11, X12], axis=-1)
    bottom = np.concatenate([_tr(X12), X22], axis=-1)
    return np.concatenate([top, bottom], axis=-2)


def _block_diag(blocks):
    """Block-diagonal stack of square (batched) matrices."""
    size = sum(b.shape[-1] for b in blocks)
    out = np.zeros(blocks[0].shape[:-2] + (size, size))
    k = 0
    for b in blocks:
        m = b.shape[-1]
        out[..., k:k + m, k:k + m] = b
        k += m
    return out


def certify_async(adj, kp: float, kd: float, variant: str, tau_bar: float,
                  tol: float = AsyncSettings.tol,
                  relaxation: str = "separable", **kw) -> ModeCertificate:
    """Largest certified asynchronous rate of a network (:meth:`AsyncLKF.max_alpha`).

    ``ModeCertificate.lam`` holds τ̄; ``alpha`` is None when nothing is certified (always
    so for the ``full`` variant, see docs/asynchronous.md §5).
    """
    return AsyncLKF(adj, kp, kd, variant, tau_bar, relaxation=relaxation, **kw).max_alpha(tol)
