"""Lifted (discrete-time) certificate, sound for every interval in ``(0, τ̄]``.

A quadratic ``V(y) = yᵀ P y`` of the sampled state that shrinks by ``e^{−2αh}`` over
every admissible interval, ``Φ(h)ᵀ P Φ(h) ⪯ e^{−2αh} P`` for all ``h ∈ (0, τ̄]``, proves
decay at rate α: ``‖y(t_k)‖ ≤ √cond(P) e^{−α t_k} ‖y(0)‖`` and between samples
``‖y(t_k + s)‖ ≤ max_{s ≤ τ̄} ‖Φ(s)‖ ‖y(t_k)‖``.  The argument is in ``docs/lifted.md``.

The certificate is found in two steps, and only the second one is trusted:

1. **Search for P** (a solver): the condition imposed on a grid of ``h`` and in the
   continuous-time limit, ``(A+B_d)ᵀP + P(A+B_d) + 2αP ⪯ 0``, is an LMI in ``P`` that is
   affine in ``(α, λ, λ², e^{−2αh_j})`` (``Φ(h_j) = E_j + λ G_j``), so one problem per
   ``(A, B, τ̄)`` serves every mode, on the engine of :mod:`sdconsensus.engine`.
2. **Verification of the P found** (no solver): :func:`verify_rate` computes, from
   matrix norms alone, a rate α(P) that ``P`` proves on *all* of ``(0, τ̄]``: a
   continuous-time bound on a first interval ``(0, h₁]`` and a Taylor bound with
   remainder on every cell of ``[h₁, τ̄]``, the cells that bind being split until the
   bound is within a small tolerance of what ``P`` achieves pointwise.

The reported rate is α(P) of the best ``P`` the search produced, never the gridded α.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sdconsensus import domains
from sdconsensus.engine import (
    DEFAULT_FALLBACK,
    DEFAULT_MARGIN,
    AffineConicProgram,
    ConicFamily,
    Layout,
)
from sdconsensus.matexp import expm
from sdconsensus.modes import sampled_generator
from sdconsensus.settings import CertificationSettings

#: grid points of the search for P (the verification does not depend on them)
DEFAULT_CELLS = CertificationSettings.cells
#: relative inflation of every computed norm, for round-off (see docs/lifted.md)
ROUNDOFF = 1e-12
#: the largest rate (1/s) a verification cell is held to: far above any rate of a mode
#: (a cell's own bracket starts at −ln N/(h_c − w/2), which near h = 0 is huge)
RATE_CAP = 1e3
#: Newton steps of a cell's rate at most (from the cell bound, quadratic near the root;
#: a cell whose last iterate does not check falls back to bisection)
NEWTON_STEPS = 30


def search_grid(tau_bar, n=DEFAULT_CELLS):
    """Interval lengths ``h_j`` (s) at which the search imposes the lifted condition.

    ``n`` uniform points ``τ̄ k/n`` and a geometric tail ``τ̄/(n·2^i)`` towards 0, where
    the condition approaches its continuous-time limit (imposed separately).
    """
    uniform = tau_bar * np.arange(1, n + 1) / n
    tail = tau_bar / n * 0.5 ** np.arange(1, 5)
    return np.sort(np.concatenate([tail, uniform]))


@dataclasses.dataclass
class LiftedCertificate:
    """A quadratic function of the sampled state and the rate it proves on (0, τ̄]."""

    alpha: float  # the verified rate α(P) (1/s)
    lam: float
    P: np.ndarray
    tested_alpha: float  # the α of the gridded search that produced P
    margin: float
    cells: int  # cells of the verification
    binding_h: float  # interval length (s) where the verification binds (0: first interval)
    #: the verification's own report (see :func:`verify_rate`)
    checked_margin: float = 0.0


@dataclasses.dataclass
class Verification:
    """What :func:`verify_rate` proved for a fixed ``P``."""

    alpha: float  # rate proved on all of (0, τ̄] (1/s), −inf if none
    pointwise: float  # min over the sampled h of the exact rate of P: an upper bound on alpha
    first: float  # the first interval's bound
    edges: np.ndarray  # cell edges covering [h1, τ̄]
    cell_alpha: np.ndarray  # rate proved by each cell
    binding_h: float


def _cell_maps(A, Bd, centre):
    """``Φ(h_c)`` and ``Φ'(h_c) = e^{A h_c}(A + B_d)`` at each centre, shape (N, m, m)."""
    m = A.shape[0]
    E = expm(centre.reshape(-1, 1, 1) * sampled_generator(A, Bd))
    Phi = E[:, :m, :m] + E[:, :m, m:]
    dPhi = E[:, :m, :m] @ (A + Bd)
    return Phi, dPhi


def _norms(M):
    """Spectral norms of a stack of matrices, shape ``M.shape[:-2]``.

    For 2 × 2 matrices ``[[a, b], [c, d]]`` in closed form,
    ``σ₁ = (|(a + d, b − c)| + |(a − d, b + c)|)/2``: a sum of two non-negative terms, each
    within a few ulps, so within the relative :data:`ROUNDOFF` every norm is inflated by
    (the singular value decomposition it replaces was most of a verification's time).
    """
    M = np.asarray(M, float)
    if M.shape[-2:] != (2, 2):
        return np.linalg.norm(M, ord=2, axis=(-2, -1))
    a, b, c, d = M[..., 0, 0], M[..., 0, 1], M[..., 1, 0], M[..., 1, 1]
    return 0.5 * (np.hypot(a + d, b - c) + np.hypot(a - d, b + c))


def _cell_rate(N_minus, N_plus, centre, half):
    """Largest α ≥ 0 with ``N_∓ ≤ e^{−α h_c}(1 ± α w/2)`` (−inf where N ≥ 1).

    The right-hand sides are the tangent of ``e^{−αh}`` at the cell centre, evaluated
    at the cell's two ends.  In logarithms the two conditions read ``g_∓(α) ≥ 0`` with
    ``g_∓(α) = −α h_c + ln(1 ± α w/2) − ln N_∓`` (``half`` is ``w/2``, ``centre`` is
    ``h_c``), both concave and positive at 0, so the
    largest α is the root of ``G = min(g_−, g_+)``.  Newton's method from above converges
    to it monotonically (a concave function lies below its tangents, so every iterate
    stays on the infeasible side); the answer is taken a relative 1e-9 below the last
    iterate and checked against both conditions, and a cell where the check fails (none
    is known) falls back to bisection.
    """
    out = np.full(centre.shape, -np.inf)
    ok = (N_minus < 1) & (N_plus < 1)
    if not ok.any():
        return out
    nm, npl, c, w = N_minus[ok], N_plus[ok], centre[ok], half[ok]
    log_nm, log_npl = np.log(nm), np.log(npl)
    # (1 ± αw/2) ≤ e^{±αw/2}: the root lies below −ln N / (h_c − w/2) for both ends
    hi = -np.log(np.maximum(nm, npl)) / np.maximum(c - w, 1e-300) + 1.0
    # and no rate above RATE_CAP is ever needed (a cell held to it proves less, soundly)
    hi = np.minimum(hi, RATE_CAP)

    def good(a):
        minus = -a * c + np.log1p(a * w) - log_nm >= 0
        plus_arg = 1 - a * w
        plus = np.where(plus_arg > 0, -a * c + np.log(np.maximum(plus_arg, 1e-300))
                        - log_npl, -np.inf) >= 0
        return minus & plus

    a = np.minimum(hi, (1.0 - 1e-12) / w)  # g_+ is defined below 1/w
    for _ in range(NEWTON_STEPS):
        arg = 1.0 - a * w
        g_m = -a * c + np.log1p(a * w) - log_nm
        g_p = -a * c + np.log(arg) - log_npl
        minus = g_m < g_p
        g = np.where(minus, g_m, g_p)
        slope = np.where(minus, -c + w / (1.0 + a * w), -c - w / arg)
        # only an infeasible iterate moves (g < 0 and a negative slope: down); a slope
        # that is not negative (the root beyond 1/w·…) leaves it for the check below
        step = np.where((g < 0) & (slope < 0), g / slope, 0.0)
        a = np.maximum(a - step, 0.0)
        if not np.any(step > 1e-15 * np.maximum(a, 1e-300)):
            break
    lo = np.maximum(a * (1.0 - 1e-9) - 1e-15, 0.0)
    held = good(lo)
    if not held.all():
        lo = np.where(held, lo, _bisect(good, hi, ~held))
    out[ok] = lo
    return out


def _bisect(good, hi, sel):
    """``lo`` of 40 halvings of ``[0, hi]`` on the cells ``sel`` (0 elsewhere): below
    RATE_CAP·2⁻⁴⁰ ≈ 1e-9 (1/s) of the root, ``lo`` holding throughout."""
    lo, top = np.zeros(hi.shape), np.where(sel, hi, 0.0)
    for _ in range(40):
        mid = 0.5 * (lo + top)
        g = good(mid) & sel
        lo = np.where(g, mid, lo)
        top = np.where(g, top, mid)
    return lo


def initial_edges(tau_bar, h1, width, ratio=0.25):
    """Cell edges from ``h1`` to ``τ̄``: geometric (width ``ratio·h``) up to ``width``."""
    edges = [h1]
    while edges[-1] < tau_bar:
        edges.append(min(edges[-1] + min(ratio * edges[-1], width), tau_bar))
    return np.array(edges)


def verify_rate(P, A, Bd, tau_bar, tol=1e-5, h1=None, max_cells=20000, h_min=0.0):
    """The decay rate that ``V(y) = yᵀPy`` proves for every interval in ``(0, τ̄]``
    (or in ``[h_min, τ̄]``: then the cells start at ``h_min`` and there is no first
    interval).

    With ``P = RᵀR`` the condition ``Φ(h)ᵀPΦ(h) ⪯ e^{−2αh}P`` reads
    ``‖RΦ(h)R⁻¹‖ ≤ e^{−αh}``; it is proved

    * on ``(0, h₁]`` from the continuous-time inequality with a remainder: with
      ``Ã = R(A + B_d)R⁻¹`` and ``Â = RAR⁻¹``,
      ``α ≤ −λ_max(Ã + Ãᵀ)/2 − ρ − h₁(‖Ã‖ + ρ)²/2``, ``ρ = g(h₁)‖Ã‖``,
      ``g(h) = (e^{‖Â‖h} − 1)/(‖Â‖h) − 1``;
    * on each cell ``[a, b]`` of ``[h₁, τ̄]`` (centre ``h_c``, width ``w``) from
      ``‖RΦ(h)R⁻¹‖ ≤ max_± ‖R(Φ(h_c) ± (w/2)Φ'(h_c))R⁻¹‖ + δ`` (the norm of a matrix
      affine in h is convex), ``δ = (w²/8) e^{‖Â‖w/2} ‖RAΦ'(h_c)R⁻¹‖`` bounding the
      Taylor remainder, against the tangent of ``e^{−αh}`` at ``h_c`` (below the
      exponential, and linear, so its two end values suffice).

    Cells that bind more than ``tol`` below the pointwise rate of ``P`` are halved,
    until none is left or ``max_cells`` is reached.  Every norm is inflated by a
    relative ``ROUNDOFF · max(1, cond(R)/100)`` for floating-point error.

    Parameters
    ----------
    P : (m, m) symmetric positive definite
    A, Bd : (m, m)
    tau_bar : float
        Maximal sampling interval (s).
    tol : float
        Target gap (1/s) between the verified rate and the pointwise rate of ``P``.
    h1 : float, optional
        End of the first interval (default ``10⁻⁶ τ̄``).

    Returns
    -------
    Verification
    """
    A = np.asarray(A, float)
    Bd = np.asarray(Bd, float)
    P = 0.5 * (np.asarray(P, float) + np.asarray(P, float).T)
    try:
        L = np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        return Verification(-np.inf, -np.inf, -np.inf, np.array([]), np.array([]), 0.0)
    R = L.T  # P = Rᵀ R
    Ri = np.linalg.inv(R)
    # round-off in R(·)R⁻¹ grows with the conditioning of R: inflate accordingly
    rel = ROUNDOFF * max(1.0, _norms(R) * _norms(Ri) / 100.0)
    up = 1.0 + rel
    Acl = A + Bd
    At = R @ Acl @ Ri
    Ah = R @ A @ Ri
    nAh = _norms(Ah) * up
    nAt = _norms(At) * up
    ct = -np.linalg.eigvalsh(0.5 * (At + At.T)).max()
    if h_min > 0:
        h1, first = h_min, np.inf  # intervals shorter than h_min are not admissible
    else:
        h1 = 1e-6 * tau_bar if h1 is None else h1
        g = np.expm1(nAh * h1) / (nAh * h1) - 1.0 if nAh * h1 > 0 else 0.0
        rho = g * nAt * up
        first = ct - rel * (abs(ct) + nAt) - rho - 0.5 * h1 * (nAt + rho) ** 2

    def rates(left, right):
        c = 0.5 * (left + right)
        half = 0.5 * (right - left)
        Phi, dPhi = _cell_maps(A, Bd, c)
        RPhi = R @ Phi @ Ri
        RdPhi = R @ dPhi @ Ri
        w = 2 * half
        delta = (w ** 2 / 8) * np.exp(nAh * half) * _norms(R @ (A @ dPhi) @ Ri) * up
        n_minus = _norms(RPhi - half[:, None, None] * RdPhi) * up + delta
        n_plus = _norms(RPhi + half[:, None, None] * RdPhi) * up + delta
        with np.errstate(divide="ignore"):
            point = -np.log(_norms(RPhi)) / c
        return _cell_rate(n_minus, n_plus, c, half), point

    edges = initial_edges(tau_bar, h1, tau_bar / 24)
    left, right = edges[:-1], edges[1:]
    cell, point = rates(left, right)
    upper = min(float(point.min()), ct if h_min == 0 else np.inf)
    for _ in range(60):
        bad = cell < min(upper, first) - tol
        if not bad.any() or left.size + bad.sum() > max_cells:
            break
        # halve the cells that bind; only the new halves are evaluated
        mid = 0.5 * (left[bad] + right[bad])
        new_left = np.concatenate([left[bad], mid])
        new_right = np.concatenate([mid, right[bad]])
        c_new, p_new = rates(new_left, new_right)
        keep = ~bad
        left = np.concatenate([left[keep], new_left])
        right = np.concatenate([right[keep], new_right])
        cell = np.concatenate([cell[keep], c_new])
        upper = min(upper, float(p_new.min()))
    order = np.argsort(left)
    left, right, cell = left[order], right[order], cell[order]
    edges = np.concatenate([left, right[-1:]])
    k = int(np.argmin(cell))
    alpha = min(first, float(cell[k]))
    binding = 0.0 if first <= cell[k] else float(0.5 * (left[k] + right[k]))
    return Verification(float(alpha), float(upper), float(first), edges, cell, binding)


class LiftedFamily(ConicFamily):
    """Lifted certificate of ``ẏ = A y + λ B y(t_k)``, every λ from one compiled search.

    Parameters
    ----------
    A, B : array_like, shape (m, m)
        Mode dynamics; for a plain sampled-data system pass ``B = B_d``, ``λ = 1``.
    tau_bar : float
        Maximal sampling interval (s).
    cells : int
        Uniform grid points of the search for ``P`` (:func:`search_grid`).
    margin : float
        Minimum margin ``t`` of the gridded search that counts as feasible.
    verify_tol : float
        Target gap of :func:`verify_rate`.
    backend, solver, fallback
        The engine's solver protocol.
    """

    name = "lifted"
    valid = True
    OPTIONS = ("cells", "h_min")

    def __init__(self, A, B, tau_bar, cells=DEFAULT_CELLS, margin=DEFAULT_MARGIN,
                 backend="clarabel", solver="CLARABEL", fallback=DEFAULT_FALLBACK,
                 verify_tol=1e-5, h_min=0.0):
        super().__init__(margin)
        if not tau_bar > 0:
            raise ValueError(f"tau_bar must be > 0, got {tau_bar!r}")
        if cells < 1:
            raise ValueError(f"cells must be at least 1, got {cells}")
        self.A = np.asarray(A, float)
        self.B = np.asarray(B, float)
        self.tau_bar = float(tau_bar)
        self.verify_tol = float(verify_tol)
        domains.check_h_min(h_min, tau_bar)
        self.h_min = float(h_min)
        m = self.m = self.A.shape[0]
        self.h = search_grid(self.tau_bar, cells)
        if self.h_min > 0:
            self.h = np.concatenate([[self.h_min], self.h[self.h > self.h_min]])
        E = expm(self.h.reshape(-1, 1, 1) * sampled_generator(self.A, self.B))
        eA, G = E[:, :m, :m], E[:, :m, m:]  # Φ(h_j) = e^{A h_j} + λ Γ(h_j) B
        A_, B_ = self.A, self.B
        self.layout = Layout([("P", "sym", m)])

        Et, Gt = np.swapaxes(eA, 1, 2), np.swapaxes(G, 1, 2)

        def blocks(V, p):
            alpha, lam, mu, c = p[0], p[1], p[2], p[3:]
            P = np.asarray(V["P"])
            batch = P.ndim == 3
            Pb = P if batch else P[None]
            ct = -(A_.T @ Pb + Pb @ A_ + lam * (B_.T @ Pb + Pb @ B_) + 2 * alpha * Pb)
            if self.h_min > 0:  # no short intervals: the continuous-time limit is not needed
                ct = Pb
            # every grid point at once: (batch, N, m, m)
            Pj = Pb[:, None]
            quad = (Et @ Pj @ eA + lam * (Et @ Pj @ G + Gt @ Pj @ eA) + mu * (Gt @ Pj @ G))
            grid = c[None, :, None, None] * Pj - quad
            out = [Pb, ct] + [grid[:, j] for j in range(self.h.size)]
            return out if batch else [M[0] for M in out]

        # a grid point's condition is within O(h) of singular: scale its margin
        self.scales = np.concatenate([[1.0, 1.0], self.h / self.tau_bar])
        self.program_blocks = lambda P, p: [np.asarray(M) for M in blocks({"P": P}, p)]
        self.program = AffineConicProgram(self.layout, blocks, 3 + self.h.size,
                                          lambda V: np.trace(V["P"], axis1=-2, axis2=-1),
                                          scales=self.scales, backend=backend, solver=solver,
                                          fallback=fallback,
                                          exclusive=range(3, 3 + self.h.size))

    def points(self, lam, alpha):
        if not alpha >= 0:
            return None
        lam = float(lam)
        return [np.concatenate([[alpha, lam, lam * lam], np.exp(-2 * alpha * self.h)])]

    def cap(self, lam):
        if self.h_min > 0:
            from sdconsensus.analysis.bounds import constant_sampling_bound

            return max(constant_sampling_bound(self.A, float(lam) * self.B, self.tau_bar,
                                               h_min=self.h_min).upper_bound, 0.0) + 1e-9
        # the continuous-time condition needs α below the rate of A + λB
        acl = -np.linalg.eigvals(self.A + float(lam) * self.B).real.max()
        return max(acl, 0.0)

    def accept(self, lam, alpha, solution):
        """A candidate ``P``, re-checked on the search's own grid (verified later)."""
        P = self.layout.unpack(solution.x)["P"]
        P = 0.5 * (P + P.T)
        mats = np.stack(self.program_blocks(P, self.points(lam, alpha)[0]))
        checked = float((np.linalg.eigvalsh(mats).min(axis=1) / self.scales).min())
        if not checked > 0.5 * self.margin:
            return None
        return LiftedCertificate(float("nan"), float(lam), P, float(alpha), solution.t, 0,
                                 float("nan"), float(checked))

    def finalize(self, lam, result, floor=None, candidates=3):
        """Verify the candidates of the largest tested α; report the best verified rate.

        Only :func:`verify_rate` decides the reported α; the search's α says where
        to look.  (``floor`` is not used: the verification is one pass over a grid.)
        """
        best = None
        for alpha, cand in sorted(result.accepted, key=lambda ac: -ac[0])[:candidates]:
            v = verify_rate(cand.P, self.A, float(lam) * self.B, self.tau_bar,
                            tol=self.verify_tol, h_min=self.h_min)
            if v.alpha >= 0 and (best is None or v.alpha > best.alpha):
                best = dataclasses.replace(cand, alpha=v.alpha, cells=int(v.edges.size - 1),
                                           binding_h=v.binding_h)
            if best is not None and best.alpha >= alpha - self.verify_tol:
                break  # within the verification's tolerance of the search: done
        result.alpha = None if best is None else float(best.alpha)
        result.certificate = best
        return result
