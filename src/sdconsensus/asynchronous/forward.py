"""The asynchronous certificate with delay terms weighted forward, and a minimum interval.

Each agent's delay term is weighted by ``f(w_j)``, a function of the time to that agent's
*next* broadcast ``w_j(t) = t_{k+1}^j − t``, with ``f(w) = (e^{2αw} − 1)/(2α)`` (``w`` at
α = 0).  The weight is 0 just before the broadcast and the term itself is 0 just after it, so
the functional is continuous at every event whatever the term's sign; that frees a cross term
``2 ξ_jᵀ X_j e`` and an indefinite ``S_j``.  ``f′ = 1 + 2αf`` makes the term's own decay
exactly cancel ``2α`` times it, so no factor ``1 − 2ατ̄`` or ``e^{−2ατ̄}`` weakens the
dissipation, and any α ≥ 0 may be tried.

* :func:`forward_vertices` — the corners ``(τ, f)`` of the region one agent's delay and
  weight fill, for intervals in ``[h_min, τ̄]``.
* :func:`forward_matrices` — the flow condition at combinations of corners, and the
  positivity matrix, from the certificate's matrices alone.
* :func:`check_forward_certificate` — the solver-free re-check.
* :class:`ForwardLKF` — the conditions as one affine conic programme on
  :mod:`sdconsensus.engine`, re-solved along the searches in α and in τ̄;
  :func:`certify_forward` is the search for the largest rate.

The argument is in ``docs/asynchronous.md`` §3a.  Coordinates as in
:mod:`sdconsensus.asynchronous.functional`: ``ζ = (e, ξ_1, …, ξ_n)``.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from sdconsensus import domains
from sdconsensus.asynchronous.functional import (
    _block_diag,
    _selectors,
    _stack2,
    _sym,
    _tr,
    async_model,
    corner_combinations,
)
from sdconsensus.engine import (
    DEFAULT_FALLBACK,
    DEFAULT_MARGIN,
    LARGE_PROGRAMME_OPTIONS,
    AffineConicProgram,
    Layout,
    ModeCertificate,
    Test,
    max_alpha,
    search_from_guess,
)
from sdconsensus.settings import AsyncSettings

RELAXATIONS = ("separable", "corners")
#: up to this many corner combinations the re-check enumerates them all; beyond it, it
#: checks the separable slack matrices instead (a sufficient condition)
CORNER_CHECK_LIMIT = 4 ** 8


def weight(alpha: float, w):
    """``f(w) = (e^{2αw} − 1)/(2α)`` (``w`` at α = 0), the delay terms' weight (s)."""
    w = np.asarray(w, float)
    return w if alpha == 0 else np.expm1(2.0 * alpha * w) / (2.0 * alpha)


def _weight_slope(alpha: float, w: float) -> float:
    """``∂f/∂α`` at ``w`` (s²); the series where ``2αw`` is small, to avoid cancellation."""
    x = 2.0 * alpha * w
    if abs(x) < 1e-3:
        return w * w * (1.0 + 2.0 * x / 3.0 + x * x / 4.0)
    return float(w * np.exp(x) / alpha - np.expm1(x) / (2.0 * alpha * alpha))


def forward_vertices(alpha: float, tau_bar: float, h_min: float = 0.0) -> np.ndarray:
    """Corners ``(τ, f)`` of a polygon holding every ``(τ_j, f(w_j))``, shape (3 or 4, 2).

    ``τ`` is the time since the agent's last broadcast, ``w`` the time to its next one, and
    ``h_min ≤ τ + w ≤ τ̄``.  ``f`` is convex with ``f(0) = 0``, so ``f(w) ≤ (w/τ̄) f(τ̄)``
    and the points lie in the triangle ``(0, 0), (τ̄, 0), (0, f(τ̄))``.  For ``h_min > 0``
    the tangent to the boundary ``τ + f⁻¹(f) = h_min`` at ``(0, f(h_min))`` (the set
    ``τ + f⁻¹(f) ≥ h_min`` is convex, ``f⁻¹`` being concave) cuts the corner ``(0, 0)``
    off: ``τ + e^{−2αh_min} f ≥ e^{−2αh_min} f(h_min)``, which meets ``f = 0`` at
    ``τ₀ = (1 − e^{−2αh_min})/(2α)`` (``h_min`` at α = 0).
    """
    top = float(weight(alpha, tau_bar))
    if h_min > 0:
        tau0 = h_min if alpha == 0 else -np.expm1(-2.0 * alpha * h_min) / (2.0 * alpha)
        return np.array([[tau0, 0.0], [0.0, float(weight(alpha, h_min))], [tau_bar, 0.0],
                         [0.0, top]])
    return np.array([[0.0, 0.0], [tau_bar, 0.0], [0.0, top]])


def _terms(model, P, S, R, X, Y):
    """The pieces of ``Ω`` (docs/asynchronous.md §3a), for arrays or batches.

    ``Ω(τ, f) = base0 + 2α baseP + Σ_j [τ_j Y_j R_j⁻¹ Y_jᵀ + f_j O_j]``; returns
    ``base0, baseP, Od`` (``Od`` a list over the agents).
    """
    Ee, Xi, Fj = _selectors(model)
    CF = model.C @ model.F
    PCF = Ee.T @ P @ CF
    base0 = PCF + _tr(PCF)
    baseP = Ee.T @ P @ Ee
    Od = []
    for j in range(model.n):
        XSX = Xi[j].T @ S[j] @ Xi[j]
        XXE = Xi[j].T @ X[j] @ Ee
        YX = Y[j] @ Xi[j]
        base0 = base0 - XSX - XXE - _tr(XXE) - YX - _tr(YX)
        XSF = Xi[j].T @ S[j] @ Fj[j]
        FXE = Fj[j].T @ X[j] @ Ee
        XXF = Xi[j].T @ X[j] @ CF
        Od.append(XSF + _tr(XSF) + FXE + _tr(FXE) + XXF + _tr(XXF) + Fj[j].T @ R[j] @ Fj[j])
    return base0, baseP, Od


def forward_matrices(model, alpha, tau_bar, h_min, P, S, R, X, Y, corners=None):
    """The flow condition at corner combinations, and the positivity matrix.

    Parameters
    ----------
    corners : ndarray of int, shape (k, n), optional
        Per agent an index into :func:`forward_vertices`; default every combination.

    Returns
    -------
    flow : ndarray, shape (k, 4n − 1, 4n − 1)
        ``Ω`` at each combination (required ``≺ 0``, :func:`flow_matrices`).
    positivity : ndarray, shape (2n − 1 + 2n, 2n − 1 + 2n)
        ``Π`` (required ``≻ 0``, :func:`positivity_matrix`).
    """
    return (flow_matrices(model, alpha, tau_bar, h_min, P, S, R, X, Y, corners),
            positivity_matrix(model, alpha, tau_bar, P, S, R, X))


def flow_matrices(model, alpha, tau_bar, h_min, P, S, R, X, Y, corners=None):
    """``Ω`` at corner combinations (``corners`` as in :func:`forward_matrices`),
    shape (k, 4n − 1, 4n − 1)."""
    base0, baseP, Od = _terms(model, P, S, R, X, Y)
    base = base0 + 2.0 * alpha * baseP
    Z = np.array([Y[j] @ np.linalg.solve(R[j], Y[j].T) for j in range(model.n)])
    vert = forward_vertices(alpha, tau_bar, h_min)
    if corners is None:
        corners = next(corner_combinations(model.n, len(vert), step=len(vert) ** model.n))
    tf = vert[np.asarray(corners)]  # (k, n, 2)
    return (base + np.einsum("kj,jab->kab", tf[..., 0], Z)
            + np.einsum("kj,jab->kab", tf[..., 1], np.asarray(Od)))


def positivity_matrix(model, alpha, tau_bar, P, S, R, X):
    """``Π = [[P, F̄X_jᵀ …], [F̄X_j, F̄S_j + (F̄/τ̄)R_j] …]`` with ``F̄ = f(τ̄)``, shape
    (2n − 1 + 2n, 2n − 1 + 2n): ``Π ≻ 0`` gives ``V ≥ eᵀ(P − F̄ Σ X_jᵀ T_j⁻¹ X_j) e``,
    ``T_j = S_j + R_j/τ̄``."""
    top = float(weight(alpha, tau_bar))
    n, de = model.n, model.de
    pos = np.zeros((de + 2 * n, de + 2 * n))
    pos[:de, :de] = P
    for j in range(n):
        r = slice(de + 2 * j, de + 2 * j + 2)
        pos[r, :de] = top * X[j]
        pos[:de, r] = top * X[j].T
        pos[r, r] = top * S[j] + (top / tau_bar) * R[j]
    return pos


@dataclasses.dataclass
class ForwardCertificate:
    """A re-checked solution of the forward-weighted LMIs: decay at rate ``alpha``.

    ``V = eᵀPe + Σ_j f(w_j) [ξ_jᵀS_jξ_j + 2ξ_jᵀX_j e + ∫_{s_j}^t ẏ_jᵀR_jẏ_j ds]`` satisfies
    ``V̇ + 2αV ≤ 0`` between events, is continuous at events, and ``V ≥ eᵀ P_low e``, so
    ``eᵀP_low e ≤ e^{−2αt} e(0)ᵀPe(0)`` for every schedule whose per-agent intervals lie
    in ``[h_min, τ̄]``.
    """

    alpha: float  # 1/s
    tau_bar: float  # s
    h_min: float  # s
    variant: str
    P: np.ndarray  # (2n − 1, 2n − 1)
    S: np.ndarray  # (n, 2, 2), not necessarily definite
    R: np.ndarray  # (n, 2, 2)
    X: np.ndarray  # (n, 2, 2n − 1)
    Y: np.ndarray  # (n, 4n − 1, 2)
    margin: float  # the solver's margin t
    checked_margin: float

    def lower_matrix(self) -> np.ndarray:
        """``P_low = P − F̄ Σ_j X_jᵀ T_j⁻¹ X_j``, ``T_j = S_j + R_j/τ̄``, ``F̄ = f(τ̄)``."""
        top = float(weight(self.alpha, self.tau_bar))
        out = np.array(self.P, float)
        for S, R, X in zip(self.S, self.R, self.X, strict=True):
            out -= top * X.T @ np.linalg.solve(S + R / self.tau_bar, X)
        return 0.5 * (out + out.T)

    def constant(self, model) -> float:
        """``K`` with ``‖disagreement(t)‖₂ ≤ K e^{−αt} ‖e(0)‖``."""
        hi = np.linalg.eigvalsh(self.P)[-1]
        lo = np.linalg.eigvalsh(self.lower_matrix())[0]
        return float(model.disagreement_gain() * np.sqrt(hi / lo))


def check_forward_certificate(model, tau_bar, h_min, alpha, P, S, R, X, Y, H=None):
    """Smallest eigenvalue margin of a candidate; positive proves rate α on ``[h_min, τ̄]``.

    ``min(eig R_j, eig Π, −eig Ω(corners))`` over every combination of the agents' corners
    (:func:`forward_matrices`, rebuilt from ``P, S, R, X, Y`` with
    :func:`numpy.linalg.eigvalsh`; no solver and no slack matrix trusted).  Beyond
    :data:`CORNER_CHECK_LIMIT` combinations the separable slack matrices ``H`` are
    checked instead.  ``−inf`` for ``α < 0``, ``τ̄ ≤ 0`` or ``h_min`` outside ``[0, τ̄]``.
    """
    if not (alpha >= 0 and tau_bar > 0 and 0 <= h_min <= tau_bar):
        return -np.inf
    P, S, R = (_sym(np.asarray(M, float)) for M in (P, S, R))
    eigs = [np.linalg.eigvalsh(R).min()]
    if min(eigs) <= 0:
        return float(min(eigs))
    pos = positivity_matrix(model, alpha, tau_bar, P, S, R, X)
    eigs.append(np.linalg.eigvalsh(_sym(pos)).min())
    nv = len(forward_vertices(alpha, tau_bar, h_min))
    if nv ** model.n <= CORNER_CHECK_LIMIT:
        for corners in corner_combinations(model.n, nv):
            flow = flow_matrices(model, alpha, tau_bar, h_min, P, S, R, X, Y, corners)
            eigs.append(-np.linalg.eigvalsh(_sym(flow)).max())
        return float(min(eigs))
    if H is None:
        return -np.inf
    for M in forward_separable_blocks(model, alpha, tau_bar, h_min, P, S, R, X, Y, H):
        eigs.append(-np.linalg.eigvalsh(_sym(M)).max())
    return float(min(eigs))


def forward_separable_blocks(model, alpha, tau_bar, h_min, P, S, R, X, Y, H):
    """The separable sufficient condition, every matrix required ``⪯ 0``.

    ``base + Σ_j H_j ≺ 0`` and, at every corner ``(τ, f)`` of :func:`forward_vertices`,
    agent j's term ``τ Y_jR_j⁻¹Y_jᵀ + f O_j ⪯ H_j``: ``(0, f(τ̄))`` and ``(0, f(h_min))``
    directly, ``(τ̄, 0)`` by a Schur complement; ``(τ₀, 0)`` follows from it.  The term is
    affine in ``(τ, f)``, so it is below ``H_j`` on the polygon.
    """
    base0, baseP, Od = _terms(model, P, S, R, X, Y)
    top, low = float(weight(alpha, tau_bar)), float(weight(alpha, h_min))
    out = [base0 + 2.0 * alpha * baseP + sum(H[j] for j in range(model.n))]
    for j in range(model.n):
        out.append(top * Od[j] - H[j])
        out.append(low * Od[j] - H[j])
        out.append(_stack2(-H[j], tau_bar * Y[j], -tau_bar * R[j]))
    return out


# -- the search ---------------------------------------------------------------------
#: the entries of the parameter vector, in order
PARAMETERS = ("alpha", "tau_bar", "f(tau_bar)", "f(tau_bar)/tau_bar", "f(h_min)", "tau0")


def _params(alpha, tau_bar, h_min):
    """The parameter vector (:data:`PARAMETERS`): the data are affine in these numbers."""
    corners = forward_vertices(alpha, tau_bar, h_min)
    top = float(weight(alpha, tau_bar))
    low = float(weight(alpha, h_min))
    tau0 = corners[0, 0]
    return np.array([alpha, tau_bar, top, top / tau_bar, low, tau0])


def _param_slopes(alpha, tau_bar, h_min, wrt):
    """``∂p/∂α`` or ``∂p/∂τ̄`` (for the search's slope from the duals)."""
    if wrt == "alpha":
        d_top = _weight_slope(alpha, tau_bar)
        d_tau0 = (-h_min * h_min * (1.0 - 4.0 * alpha * h_min / 3.0) if 2 * alpha * h_min < 1e-3
                  else h_min * np.exp(-2 * alpha * h_min) / alpha
                  + np.expm1(-2 * alpha * h_min) / (2 * alpha * alpha))
        return np.array([1.0, 0.0, d_top, d_top / tau_bar, _weight_slope(alpha, h_min),
                         d_tau0])
    top = float(weight(alpha, tau_bar))
    e = float(np.exp(2.0 * alpha * tau_bar))
    return np.array([0.0, 1.0, e, (e * tau_bar - top) / tau_bar ** 2, 0.0, 0.0])


class ForwardLKF:
    """The forward-weighted asynchronous LMIs of a network, compiled once.

    Maximise ``t`` subject to ``R_j ⪰ tI``, ``Π ⪰ tI``, the flow conditions (negated)
    ``⪰ tI`` and ``tr P + Σ_j tr R_j = 1``; the data are affine in :data:`PARAMETERS`
    (``f`` of :func:`weight`), so one programme serves every α, τ̄ and h_min.

    Parameters
    ----------
    adj : array_like, shape (n, n)
        Dense adjacency of an undirected connected graph (at most the upper end of the
        domain ``async_certify_agents`` agents).
    kp, kd : float
    variant : {"full", "position"}
    tau_bar : float
        Maximal broadcast interval (s).
    h_min : float
        Minimal broadcast interval of every agent (s), ``0 ≤ h_min ≤ τ̄``.
    relaxation : {"separable", "corners"}
        ``separable`` bounds each agent's term by a slack ``H_j`` at the polygon's corners
        (4n + 2 blocks); ``corners`` states the condition at every combination of the
        agents' corners (3ⁿ or 4ⁿ blocks: exact for the functional, for small graphs).
        Either way the result is re-checked at every combination.
    margin : float
    backend, fallback
        The engine's solver protocol.
    """

    name = "async-forward"
    valid = True

    def __init__(self, adj, kp, kd, variant, tau_bar=1.0, h_min=0.0, relaxation="separable",
                 margin=DEFAULT_MARGIN, backend="clarabel", fallback=DEFAULT_FALLBACK):
        if relaxation not in RELAXATIONS:
            raise ValueError(f"relaxation must be one of {RELAXATIONS}, got {relaxation!r}")
        if not tau_bar > 0:
            raise ValueError(f"tau_bar must be > 0, got {tau_bar!r}")
        if not 0 <= h_min <= tau_bar:
            raise ValueError(f"h_min must lie in [0, tau_bar = {tau_bar!r}], got {h_min!r}")
        model = self.model = async_model(adj, kp, kd, variant)
        domains.check("async_certify_agents", model.n, "async_certify_agents")
        self.variant = variant
        self.tau_bar = float(tau_bar)
        self.h_min = float(h_min)
        self.relaxation = relaxation
        self.margin = float(margin)
        n, de, dz = model.n, model.de, model.dz
        spec = [("P", "sym", de)]
        spec += [(f"S{j}", "sym", 2) for j in range(n)] + [(f"R{j}", "sym", 2) for j in range(n)]
        spec += [(f"X{j}", "mat", (2, de)) for j in range(n)]
        spec += [(f"Y{j}", "mat", (dz, 2)) for j in range(n)]
        if relaxation == "separable":
            spec += [(f"H{j}", "sym", dz) for j in range(n)]
        self.layout = Layout(spec)
        # the corners (τ, f) as entries of p: (0, 0); (τ̄, 0); (0, f(τ̄)); (τ₀, 0), (0, f(h_min))
        corners = ([(None, None), (1, None), (None, 2)] if h_min == 0
                   else [(5, None), (None, 4), (1, None), (None, 2)])

        kept = {}  # Ω's pieces of the last V: the compile evaluates one V at every p

        def blocks(V, p):
            P = V["P"]
            S = [V[f"S{j}"] for j in range(n)]
            R = [V[f"R{j}"] for j in range(n)]
            X = [V[f"X{j}"] for j in range(n)]
            Y = [V[f"Y{j}"] for j in range(n)]
            if kept.get("V") is not V:
                kept.update(V=V, terms=_terms(model, P, S, R, X, Y))
            base0, baseP, Od = kept["terms"]
            top, top_tb, low = p[2], p[3], p[4]
            out = list(R)
            # positivity of V: [[P, F̄Xᵀ], [F̄X, F̄S + (F̄/τ̄)R]] ⪰ tI
            rows = [np.concatenate([P] + [top * _tr(X[j]) for j in range(n)], axis=-1)]
            for j in range(n):
                row = [top * X[j]] + [top * S[j] + top_tb * R[j] if k == j
                                      else np.zeros(P.shape[:-2] + (2, 2)) for k in range(n)]
                rows.append(np.concatenate(row, axis=-1))
            out.append(np.concatenate(rows, axis=-2))
            base = base0 + 2.0 * p[0] * baseP
            if relaxation == "corners":
                for combo in itertools.product(range(len(corners)), repeat=n):
                    Om, Ycol, Rdiag = base, [], []
                    for j, k in enumerate(combo):
                        it, i_f = corners[k]
                        if i_f is not None:
                            Om = Om + p[i_f] * Od[j]
                        if it is not None:  # τ Y R⁻¹ Yᵀ = (τY)(τR)⁻¹(τY)ᵀ
                            Ycol.append(p[it] * Y[j])
                            Rdiag.append(-p[it] * R[j])
                    out.append(-Om if not Ycol else -_stack2(
                        Om, np.concatenate(Ycol, axis=-1), _block_diag(Rdiag)))
                return out
            H = [V[f"H{j}"] for j in range(n)]
            out.append(-(base + sum(H)))
            for j in range(n):
                out.append(H[j] - top * Od[j])                             # (0, f(τ̄))
                out.append(H[j] - low * Od[j])                             # (0, f(h_min))
                out.append(-_stack2(-H[j], p[1] * Y[j], -p[1] * R[j]))    # (τ̄, 0)
            return out

        def normalisation(V):
            s = np.trace(V["P"], axis1=-2, axis2=-1)
            for j in range(n):
                s = s + np.trace(V[f"R{j}"], axis1=-2, axis2=-1)
            return s

        self.program = AffineConicProgram(self.layout, blocks, len(PARAMETERS), normalisation,
                                          backend=backend, fallback=fallback,
                                          options=LARGE_PROGRAMME_OPTIONS)

    def unpack(self, x):
        """``(P, S, R, X, Y, H)`` from a solution vector (``H`` None for ``corners``)."""
        V = self.layout.unpack(x)
        n = self.model.n
        get = lambda name: np.array([V[f"{name}{j}"] for j in range(n)])  # noqa: E731
        H = get("H") if self.relaxation == "separable" else None
        return V["P"], get("S"), get("R"), get("X"), get("Y"), H

    def test(self, alpha, tau_bar=None, wrt="alpha") -> Test:
        """Solve at ``(α, τ̄)`` (``h_min`` of the constructor) and re-check the result."""
        tau_bar = self.tau_bar if tau_bar is None else float(tau_bar)
        if not (0 <= alpha < np.inf and tau_bar >= self.h_min and tau_bar > 0):
            return Test(None, None, False)
        sol = self.program.solve([_params(alpha, tau_bar, self.h_min)])
        if sol.x is None:
            return Test(None, None, True)
        if not sol.t > self.margin:
            return Test(None, sol.t, False)
        P, S, R, X, Y, H = self.unpack(sol.x)
        checked = check_forward_certificate(self.model, tau_bar, self.h_min, alpha,
                                            P, S, R, X, Y, H)
        if not checked > 0.5 * self.margin:
            return Test(None, sol.t, True)
        cert = ForwardCertificate(float(alpha), tau_bar, self.h_min, self.variant, P, S, R,
                                  X, Y, float(sol.t), checked)
        slope = None
        if sol.grad is not None:
            g = np.asarray(sol.grad, float).reshape(-1)
            slope = float(g @ _param_slopes(alpha, tau_bar, self.h_min, wrt))
        return Test(cert, sol.t, False, slope)

    def feasible(self, alpha, tau_bar=None):
        """A re-checked :class:`ForwardCertificate` of rate ``α`` at ``τ̄``, or None."""
        return self.test(alpha, tau_bar).certificate

    def max_alpha(self, tol=AsyncSettings.tol, alpha_max=2.0, tau_bar=None,
                  guess=None, progress=None) -> ModeCertificate:
        """Largest certified α below ``alpha_max`` at ``τ̄`` (default: the constructor's).

        ``guess`` (1/s, optional; a rate or several, tried from the largest down) is a
        rate likely to be certified: the bracket starts at the first that is, which
        saves solves (a narrow bracket below the cap), and one found infeasible costs a
        solve and tops the brackets after it (:func:`~sdconsensus.engine.search_from_guess`;
        after the last, the search starts from 0).  ``progress``
        (optional) is called with ``(α, Test)`` after every solve (each takes seconds on
        six agents).
        """
        tau_bar = self.tau_bar if tau_bar is None else float(tau_bar)

        def test(alpha):
            r = self.test(alpha, tau_bar)
            if progress is not None:
                progress(alpha, r)
            return r

        def search(lo, hi):
            # no probe just below the cap: the cap is an upper bound (a schedule's rate),
            # which a certificate of this form does not reach, so it would be a lost solve
            return max_alpha(test, hi, tol, lo=lo, margin=self.margin, lam=tau_bar,
                             probe=False)

        return search_from_guess(search, float(alpha_max), guess)

    def max_tau_bar(self, alpha=0.0, tau_hi=10.0, tol=1e-3) -> ModeCertificate:
        """Largest τ̄ in ``[max(h_min, 1e-3), tau_hi)`` certified at rate α (the result's
        ``alpha`` holds that τ̄, ``lam`` the rate; ``alpha`` None if the bottom is not)."""
        lo = max(self.h_min, 1e-3)
        return max_alpha(lambda tb: self.test(alpha, tb, wrt="tau_bar"), float(tau_hi), tol,
                         lo=lo, margin=self.margin, lam=float(alpha))


def certify_forward(adj, kp: float, kd: float, variant: str, tau_bar: float,
                    h_min: float = 0.0, tol: float = AsyncSettings.tol,
                    alpha_max: float = 2.0, guess=None, progress=None,
                    **kw) -> ModeCertificate:
    """Largest rate certified by :class:`ForwardLKF` (``lam`` holds τ̄; ``guess`` and
    ``progress`` as in :meth:`ForwardLKF.max_alpha`)."""
    return ForwardLKF(adj, kp, kd, variant, tau_bar, h_min, **kw).max_alpha(
        tol, alpha_max, guess=guess, progress=progress)
