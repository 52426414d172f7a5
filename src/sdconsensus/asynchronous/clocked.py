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

In :mod:`sdconsensus.asynchronous.clocked_check` (imported here too):

* :func:`event_model` — ``F``, the supports ``E_j`` and the flow bases ``U_j``.
* :func:`clock_knots` — the pieces of ``p_j``: ``[0, h_min]`` and a geometric split of
  ``[h_min, τ̄]``.
* :func:`poly_min_eig` — a lower bound on the smallest eigenvalue of a matrix polynomial
  on an interval (grid values, concavity of ``λ_min``, a bound on the second derivative).
* :func:`check_clocked_certificate` — the solver-free re-check of every condition.

Here:

* :class:`ClockedLKF` — the conditions as one cvxpy problem with α a parameter (compiled
  once, re-solved along the search); :func:`certify_clocked` searches the largest rate.

The argument is in ``docs/asynchronous.md`` §3b.
"""

from __future__ import annotations

import warnings

import numpy as np

from sdconsensus import domains
from sdconsensus.asynchronous.clocked_check import (  # noqa: F401 (re-exported)
    ClockedCertificate,
    EventModel,
    _he,
    check_clocked_certificate,
    clock_knots,
    event_model,
    poly_min_eig,
)
from sdconsensus.engine import (
    CLARABEL_OPTIONS,
    DEFAULT_MARGIN,
    LARGE_PROGRAMME_OPTIONS,
    ModeCertificate,
    Test,
    max_alpha,
    search_from_guess,
)

#: Clarabel's options here: the engine's and its large programmes' (no iterative
#: refinement, :data:`~sdconsensus.engine.backends.LARGE_PROGRAMME_OPTIONS`), with gap and
#: feasibility tolerances of 1e-9.  The margins of this programme are small (the clock
#: terms are of order h_min²) and a looser tolerance lowers them where they decide: at
#: the four ``h_min`` of the default configuration the search certified 0.02222, 0.04410,
#: 0.07959 and 0.15141 1/s with 1e-9, and 0.02222, 0.04376, 0.07901 and 0.15136 with
#: Clarabel's default 1e-8, in the same time (25.8 s against 25.3 s); with the
#: refinement, 1e-8 certified 0.02041 at h_min = 0.05 where 1e-9 certified 0.02233
SOLVER_OPTIONS = dict(CLARABEL_OPTIONS, **LARGE_PROGRAMME_OPTIONS, tol_gap_abs=1e-9,
                      tol_gap_rel=1e-9, tol_feas=1e-9)
#: polynomial degrees of the clock dependence the search accepts
DEGREES = (2, 4, 6)
#: the search's bracket starts at this fraction of its cap (the slowest schedule's rate;
#: on the paper's example the certificate is 94–97 % of it), and again at 0 if not certified
GUESS_FRACTION = 0.9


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
    gaps uncoupled in ``P_0`` (``P_0[r_j, r_k] = 0``, ``P_0[r_j, e]`` inside ``E_j``).  α and
    the pieces' lengths (with their powers) are cvxpy parameters: cvxpy compiles the
    problem on the first solve and re-uses it for every α and, through :meth:`set_h_min`,
    for every ``h_min`` below ``τ̄`` (the pieces change length, not number).  (The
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
        self.variant, self.tau_bar = variant, float(tau_bar)
        self.degree, self.margin, self.pieces = int(degree), float(margin), int(pieces)
        knots = clock_knots(float(h_min), self.tau_bar, pieces)
        # h_min = τ̄ has one piece and its broadcast condition at τ̄ only: a structure of
        # its own, which set_h_min keeps
        self._at_top = float(h_min) >= knots[-1]
        n, de, d, F = model.n, model.de, model.d, model.F
        alpha = self.alpha = cp.Parameter(nonneg=True)
        # piece i's length L_i, its powers L_i^q (q ≤ degree) and α L_i^q, each a parameter
        # of its own (a power or a product of parameters would not be DPP)
        self._lengths = [[cp.Parameter(nonneg=True) for _ in range(self.degree)]
                         for _ in range(len(knots) - 1)]
        self._scaled = [[cp.Parameter(nonneg=True) for _ in range(self.degree)]
                        for _ in range(len(knots) - 1)]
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

            def phi(X, E=E, U=U, aX=None):
                """``U He_α(EᵀXE) Uᵀ``; ``aX`` is ``αX`` where X holds parameters."""
                if aX is None:
                    return U @ _he(E.T @ X @ E, F, alpha) @ U.T
                Y = E.T @ X @ E
                return U @ (Y @ F + F.T @ Y + 2.0 * (E.T @ aX @ E)) @ U.T

            A, aA, Cj = np.zeros((k, k)), np.zeros((k, k)), []
            for i, (powers, scaled) in enumerate(zip(self._lengths, self._scaled,
                                                     strict=True)):
                Li = powers[0]
                Cs = [cp.Variable((k, k), symmetric=True) for _ in range(self.degree)]
                Cj.append(Cs)
                _sos(cp, [Gj + A - t * Ik] + Cs, Li, k, cons)
                flow = [Hj - phi(A, aX=aA) - t * Iu] + [np.zeros((u, u))] * self.degree
                for q in range(1, self.degree + 1):
                    flow[q - 1] = flow[q - 1] - q * (T @ Cs[q - 1] @ T.T)
                    flow[q] = flow[q] - phi(Cs[q - 1])
                _sos(cp, flow, Li, u, cons)
                if i > 0:  # h_min is knot 1 (below τ̄): the pieces above it
                    _sos(cp, [Dj + A - t * Ik] + Cs, Li, k, cons)
                # p_j at the piece's end, and α times it
                A = A + sum(powers[q] * Cs[q] for q in range(self.degree))
                aA = aA + sum(scaled[q] * Cs[q] for q in range(self.degree))
            if self._at_top:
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
        ids = {alpha.id} | {par.id for row in self._scaled for par in row}
        self._with_alpha = [c for c in cons if any(par.id in ids for par in c.parameters())]
        self.set_h_min(h_min)

    def _fits(self, h_min, knots) -> bool:
        """Whether ``knots`` (those of ``h_min``) have this problem's pieces."""
        return (float(h_min) >= knots[-1]) == self._at_top and len(knots) - 1 == len(
            self._lengths)

    def accepts(self, h_min) -> bool:
        """Whether :meth:`set_h_min` can re-state this problem for ``h_min`` (s)."""
        try:
            knots = clock_knots(float(h_min), self.tau_bar, self.pieces)
        except ValueError:
            return False
        return self._fits(h_min, knots)

    def set_h_min(self, h_min):
        """Re-state the conditions for broadcast intervals in ``[h_min, τ̄]`` (s): the
        pieces' lengths change, the compiled problem stays.  ``h_min`` must keep the
        structure (below ``τ̄``, or equal to it, as the constructor's)."""
        # an h_min outside (0, τ̄] is refused here, with clock_knots' own reason
        knots = clock_knots(float(h_min), self.tau_bar, self.pieces)
        if not self._fits(h_min, knots):
            raise ValueError(f"h_min = {h_min!r} changes the pieces of this problem "
                             f"(compiled for h_min {'=' if self._at_top else '<'} tau_bar)")
        self.h_min, self.knots = float(h_min), knots
        for powers, L in zip(self._lengths, np.diff(knots), strict=True):
            for q, par in enumerate(powers):
                par.value = float(L) ** (q + 1)
        self._set_alpha(self.alpha.value or 0.0)

    def _set_alpha(self, alpha):
        """α and the products α L_i^q that stand for it beside the lengths."""
        self.alpha.value = float(alpha)
        for powers, scaled in zip(self._lengths, self._scaled, strict=True):
            for par, sc in zip(powers, scaled, strict=True):
                sc.value = float(alpha) * par.value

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
        self._set_alpha(float(alpha) + 1.0)
        try:
            later = [np.asarray(c.expr.value, float) for c in self._with_alpha]
        finally:
            self._set_alpha(alpha)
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
        self._set_alpha(alpha)
        try:
            with warnings.catch_warnings():
                # "solution may be inaccurate": the status says so, and the re-check decides
                warnings.simplefilter("ignore", UserWarning)
                # a fresh solver each time: cvxpy's warm start would keep Clarabel's solver
                # (and its scaling of the first data) and feed it the new data, which moved
                # margins by up to 1e-3 of themselves, so that a result depended on the
                # solves before it (along the search, and across set_h_min)
                self.problem.solve(solver="CLARABEL", warm_start=False, **SOLVER_OPTIONS)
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

        def search(lo, hi):
            return max_alpha(test, hi, tol, lo=lo, margin=self.margin, lam=self.h_min,
                             probe=False)

        return search_from_guess(search, float(alpha_max), guess)


def certify_clocked(adj, kp: float, kd: float, variant: str, tau_bar: float, h_min: float,
                    tol: float = 1e-3, alpha_max: float = 1.0, guess=None, progress=None,
                    **kw) -> ModeCertificate:
    """Largest rate certified by :class:`ClockedLKF` (``lam`` holds ``h_min``)."""
    return ClockedLKF(adj, kp, kd, variant, tau_bar, h_min, **kw).max_alpha(
        tol, alpha_max, guess=guess, progress=progress)


def certify_clocked_with(adj, variant: str, settings, h_min: float, cap: float,
                         progress=None, problems=None) -> ModeCertificate:
    """:func:`certify_clocked` with the gains, τ̄ and ``clocked_*`` of an
    :class:`~sdconsensus.settings.AsyncSettings`, below ``cap`` (1/s, the slowest admissible
    schedule's rate) from :data:`GUESS_FRACTION` of it: the pipeline's job and the
    command line search the same way.

    ``problems`` (optional, a list) keeps the compiled :class:`ClockedLKF` of ``adj``,
    ``variant`` and ``settings`` between calls: a later ``h_min`` re-uses one that
    :meth:`ClockedLKF.accepts` it (compiling costs about as much as a solve), and a new
    one is appended.
    """
    s = settings
    lkf = next((p for p in problems or () if p.accepts(h_min)), None)
    if lkf is None:
        lkf = ClockedLKF(adj, s.kp, s.kd, variant, s.tau_bar, h_min, degree=s.clocked_degree,
                         pieces=s.clocked_pieces)
        if problems is not None:
            problems.append(lkf)
    else:
        lkf.set_h_min(h_min)
    return lkf.max_alpha(s.clocked_tol, cap, guess=GUESS_FRACTION * cap, progress=progress)
