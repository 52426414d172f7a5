"""The polar certificate's function and the solver-free proof of the rate it gives.

For a 2-dimensional mode, ``V(y) = |y|² p(θ)`` with ``θ`` the angle of ``y`` and ``p`` a
positive even trigonometric polynomial of order ``K``,

    p(θ) = c₀ + Σ_{k=1..K} (c_{2k−1} cos 2kθ + c_{2k} sin 2kθ),

(period π, so ``V(−y) = V(y)``; ``K = 1`` is exactly the quadratic forms).  If
``V(Φ(h)y) ≤ e^{−2αh} V(y)`` for every ``y`` and every ``h`` in the admissible range, the
sampled state decays at rate α (``min p · |y|² ≤ V(y) ≤ max p · |y|²``), and between
samples ``|y(t_k + s)| ≤ max_s ‖Φ(s)‖ |y(t_k)|``.  The argument is in ``docs/polar.md``.

A solver only proposes ``p`` (:mod:`sdconsensus.families.polar_search`); this module
proves, without one, the rate that ``p`` gives (:func:`polar_rate`): on every box of
``h × θ`` the function ``F(h, θ) = e^{2αh}V(Φ(h)u_θ) − p(θ)`` is below the largest of
its four corner values plus the interpolation remainder ``(w_h² M_hh + w_θ² M_θθ)/8``,
with ``M_hh, M_θθ`` rigorous bounds on its second derivatives from the coefficient sums
of ``p`` and bounds on ``‖Φ‖, ‖Φ'‖, ‖Φ''‖``; near ``h = 0`` a strip uses the
continuous-time condition with a remainder.  ``Φ`` at every node is enclosed in
interval arithmetic (python-flint's arb, :func:`map_enclosures`); the rest is evaluated
in floating point with the error bound of ``docs/polar.md``.  Boxes that do not pass
are split (the boxes' bounds, their split and the final bisection over α:
:mod:`sdconsensus.families.polar_boxes`).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from sdconsensus.families.enclosures import map_enclosures
from sdconsensus.families.polar_boxes import (
    BoxBounds,
    curvature_constants,
    largest_holding,
    split,
)

#: unit round-off of IEEE double precision
_U = 2.0 ** -53
#: θ-cells of the strip near h = 0 (proved from the continuous-time condition); cheap,
#: and at order 32 the remainder over 4096 cells cost the paper point 1e-4 of its rate
STRIP_CELLS = 16384


def basis(theta, order, derivative=0):
    """``[1, cos 2θ, sin 2θ, …, cos 2Kθ, sin 2Kθ]`` (or its derivative), shape (…, 2K+1).

    The pairs ``(cos 2kθ, sin 2kθ)`` are the powers ``z^k`` of ``z = e^{2iθ}``, taken by
    products ``z^(j+n) = z^j z^n`` (one complex exponential per angle instead of 2K
    trigonometric calls); the error of ``z^k`` adds up over its ``k − 1`` products, each
    within ``√5·u`` (docs/polar.md).
    """
    theta = np.asarray(theta, float)
    out = np.empty(theta.shape + (2 * order + 1,))
    out[..., 0] = 1.0 if derivative == 0 else 0.0
    if order:
        p = np.empty(theta.shape + (order,), complex)
        p[..., 0] = np.exp(2j * theta)  # 2θ is exact: only the exponential rounds
        n = 1
        while n < order:  # z^(j+n) = z^j z^n for j = 1..n: the powers by doubling
            m = min(n, order - n)
            p[..., n:n + m] = p[..., :m] * p[..., n - 1:n]
            n += m
        if derivative:
            # d^n/dθ^n e^{2ikθ} = (2ik)^n e^{2ikθ}
            p = p * (1j ** derivative * (2.0 * np.arange(1, order + 1)) ** derivative)
        out[..., 1::2] = p.real
        out[..., 2::2] = p.imag
    return out


@functools.lru_cache(maxsize=4)
def grid_basis(order, n, derivative=0):
    """:func:`basis` at the angles ``θ_i = πi/n``, i = 0..n (read-only, cached).

    The strip's θ-cells and the positivity grid are the same for every ``p`` of an order:
    a mode's candidates, and every mode, share these rows instead of recomputing them.
    """
    out = basis(np.pi * np.arange(n + 1) / n, order, derivative)
    out.setflags(write=False)
    return out


def derivative_sums(coef, order):
    """Bounds ``P_n ≥ sup_θ |p^{(n)}(θ)|``, n = 0..3, from the coefficients.

    ``|a cos 2kθ + b sin 2kθ| ≤ hypot(a, b)`` and each derivative multiplies by 2k.
    """
    coef = np.asarray(coef, float)
    amp = np.hypot(coef[1::2], coef[2::2])
    w = 2.0 * np.arange(1, order + 1)
    return [float(abs(coef[0]) * (n == 0) + np.sum(w ** n * amp)) * (1 + 1e-12)
            for n in range(4)]


@dataclasses.dataclass
class PolarCertificate:
    """A trigonometric polynomial ``p`` and the rate ``V = |y|² p(θ)`` proves."""

    alpha: float  # verified rate (1/s)
    lam: float
    coef: np.ndarray  # coefficients of p (see :func:`basis`)
    order: int
    tested_alpha: float
    margin: float
    boxes: int = 0  # boxes of the verification
    checked_margin: float = 0.0

    def p(self, theta):
        return basis(theta, self.order) @ self.coef

    def value(self, y):
        """``V(y)`` for points ``y`` of shape (..., 2)."""
        y = np.asarray(y, float)
        return (y ** 2).sum(-1) * self.p(np.arctan2(y[..., 1], y[..., 0]))


def unit_vectors(theta):
    """The unit vectors ``u_θ = (cos θ, sin θ)`` at the angles ``theta``, shape (…, 2)."""
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


# -- the verification ------------------------------------------------------------------
class _Evaluator:
    """Node values of ``V(Φ(h)u_θ)`` and ``p(θ)`` with rigorous error bounds, cached."""

    def __init__(self, coef, order, A, Bd, nodes=None):
        self.coef = np.asarray(coef, float)
        self.order = order
        self.A, self.Bd = A, Bd
        self.P = derivative_sums(coef, order)
        self.S = float(np.abs(self.coef).sum())
        self.nA = float(np.linalg.norm(A, 2)) * (1 + 1e-12)
        # the enclosures depend on the mode only, not on p: a caller verifying several
        # candidates of one mode passes one dict for all of them, which remembers its mode
        self._node = {} if nodes is None else nodes
        mode = ("mode", np.asarray(A, float).tobytes(), np.asarray(Bd, float).tobytes())
        if self._node.setdefault("mode", mode) != mode:
            raise ValueError("nodes: the enclosures of another mode (A, Bd) were passed")

    def nodes(self, hs):
        """Per h: Φ in floating point, the rigorous bound on its error, and the norms."""
        missing = sorted({float(h) for h in np.unique(hs) if float(h) not in self._node})
        if missing:
            enc = map_enclosures(self.A, self.Bd, missing)
            for i, h in enumerate(missing):
                self._node[h] = {k: v[i] for k, v in enc.items()}
        return [self._node[float(h)] for h in hs]

    def node_arrays(self, hs):
        """The nodes' data as arrays over ``hs`` (repeats looked up once): ``float``
        (shape (n, m, m)), ``err``, ``phi``, ``xi``, ``d1``, ``d2`` (shape (n,))."""
        uh, inv = np.unique(np.asarray(hs, float), return_inverse=True)
        nodes = self.nodes(uh)
        out = {k: np.array([nd[k] for nd in nodes]) for k in ("err", "phi", "xi", "d1", "d2")}
        out["float"] = np.stack([nd["mid"] for nd in nodes])
        return {k: v[inv] for k, v in out.items()}

    def p(self, theta):
        return basis(theta, self.order) @ self.coef

    def point_values(self, hs, theta):
        """``V(Φ(h)u_θ)`` at the points ``(h_i, θ_i)`` with its error bound, and ``p(θ_i)``.

        Returns ``(V + error bound, V, p)``, each shape (n,).
        """
        nd = self.node_arrays(hs)
        Phi, dphi = nd["float"], nd["err"]
        Y = np.einsum("pab,pb->pa", Phi, unit_vectors(theta))
        r2 = (Y ** 2).sum(-1)
        V = r2 * (basis(np.arctan2(Y[:, 1], Y[:, 0]), self.order) @ self.coef)
        r = np.sqrt(r2)
        G = math.sqrt(4 * self.P[0] ** 2 + self.P[1] ** 2)
        nphi = np.sqrt((Phi ** 2).sum(axis=(1, 2)))
        # |y_float − y| ≤ δΦ + 2u‖Φ‖ (one product and one sum per entry); the value at the
        # computed point moves by at most G·r·|δy| + its own rounding (docs/polar.md)
        dy = dphi + 4 * _U * nphi
        err = G * (r + dy) * dy + (16 * self.order ** 2 + 64) * _U * self.S * (r2 + 1)
        return V + err, V, self.p(theta)


def _segment_norm_bounds(ev, a, b):
    """Upper bounds on ``‖Φ‖, ‖Φ'‖, ‖Φ''‖, ‖Φ − I‖`` over ``h ∈ [a, b]`` (each (n,)).

    ``Φ'(h) = e^{Ah}A_cl`` and ``Φ''(h) = A e^{Ah}A_cl``, so with ``w = b − a``,
    ``‖Φ'(h)‖ ≤ ‖e^{Aa}A_cl‖ e^{‖A‖w}``, ``‖Φ''(h)‖ ≤ ‖Ae^{Aa}A_cl‖ e^{‖A‖w}`` and
    ``‖Φ(h) − X‖ ≤ ‖Φ(a) − X‖ + w sup‖Φ'‖`` for ``X = 0, I``; the norms at ``a`` are
    rigorous (:func:`map_enclosures`).
    """
    a, b = np.atleast_1d(a), np.atleast_1d(b)
    nd = ev.node_arrays(a)
    w = b - a
    grow = np.exp(ev.nA * w) * (1 + 1e-12)
    d1 = nd["d1"] * grow
    d2 = nd["d2"] * grow
    xi = nd["xi"] + w * d1
    d0 = nd["phi"] + w * d1
    up = 1 + 1e-12
    return d0 * up, d1 * up, d2 * up, xi * up


def _bisect_increasing(f, hi, iters=48):
    """Largest α in ``[0, hi]`` with ``f(α) ≤ 0``, entry by entry, for a vectorised ``f``
    that increases in α (``−inf`` where ``f(0) > 0``)."""
    hi = np.asarray(hi, float)
    lo = np.zeros_like(hi)
    ok0 = f(lo) <= 0
    top = f(hi) <= 0
    lo = np.where(top, hi, lo)
    up = hi.copy()
    for _ in range(iters):
        mid = 0.5 * (lo + up)
        g = f(mid) <= 0
        lo = np.where(g, mid, lo)
        up = np.where(g, up, mid)
    return np.where(ok0, lo, -np.inf)


def _strip_terms(ev, Acl, n):
    """``g(θ) = g0(θ) + 2αp(θ)`` on a fine θ grid and the pieces of ``sup |g''|``.

    ``g = F_h(0, θ) = 2(α + a1)p + a2 p'`` with ``a1 = uᵀA_cl u``, ``a2 = u⊥ᵀA_cl u``; each
    of ``a1, a2`` is a mean plus a cos/sin pair in 2θ, so ``|a^{(k)}| ≤ |mean|[k = 0] +
    2^k·amplitude``, and ``g'' = 2[a1''p + 2a1'p' + (α + a1)p''] + a2''p' + 2a2'p'' +
    a2 p⁽³⁾`` is bounded by ``gpp0 + |α|·2P₂``.
    """
    P0, P1, P2, P3 = ev.P
    th = np.pi * np.arange(n + 1) / n
    U = unit_vectors(th)
    a1 = np.einsum("ij,jk,ik->i", U, Acl, U)
    a2 = np.einsum("ij,jk,ik->i", unit_vectors(th + np.pi / 2), Acl, U)
    p = grid_basis(ev.order, n) @ ev.coef
    dp = grid_basis(ev.order, n, 1) @ ev.coef
    g0 = 2 * a1 * p + a2 * dp
    m1 = abs(Acl[0, 0] + Acl[1, 1]) / 2
    r1 = math.hypot(Acl[0, 0] - Acl[1, 1], Acl[0, 1] + Acl[1, 0]) / 2
    m2 = abs(Acl[1, 0] - Acl[0, 1]) / 2
    r2 = math.hypot(Acl[1, 0] + Acl[0, 1], Acl[1, 1] - Acl[0, 0]) / 2
    gpp0 = (2 * ((m1 + r1) * P2 + 2 * (2 * r1) * P1 + (4 * r1) * P0)
            + (m2 + r2) * P3 + 2 * (2 * r2) * P2 + (4 * r2) * P1)
    return g0, p, gpp0, 2 * P2, n


def polar_rate(coef, order, A, Bd, tau_bar, h_min=0.0, tol=1e-4, max_nodes=600000,
               floor=-np.inf, nodes=None):
    """The decay rate ``V(y) = |y|² p(θ)`` proves for every h in ``[h_min, τ̄]``.

    An adaptive subdivision of ``h × θ`` into boxes (``docs/polar.md``): a box's bound is
    the largest of its four corner values of ``F = e^{2αh}V(Φ(h)u_θ) − p(θ)`` plus the
    interpolation remainder and the floating-point error.  A box is finished once its
    bound is negative at the goal ``target − tol``, ``target`` the least rate that ``p``
    attains at any node so far (an upper bound on what it can prove); any other box is
    split in two, in h or in θ, whichever remainder dominates, and keeps the two corner
    values it shares with each half.  The rate proved is the largest α at which every
    finished box's bound is negative.  With ``h_min = 0`` the strip ``(0, h_s]`` is
    proved from the continuous-time condition.

    ``floor`` (1/s) is the least rate the caller can use: the subdivision stops,
    unproved, as soon as the rate cannot reach it (the target is below it, or a finished
    box's bound is not negative at it); a result at or above ``floor`` is the same as
    without one.

    ``nodes`` (a dict, optional) keeps the interval enclosures of ``Φ(h)`` between calls
    for the same ``(A, Bd)``: they do not depend on ``p``.

    Returns
    -------
    (alpha, boxes) : float (−inf if nothing is proved), int
        ``boxes`` counts the finished boxes (and the strip's θ-cells).
    """
    A = np.asarray(A, float)
    Bd = np.asarray(Bd, float)
    Acl = A + Bd
    ev = _Evaluator(coef, order, A, Bd, nodes)
    P0, _, P2, _ = ev.P
    G, H, _ = curvature_constants(ev.P)
    # rounding in evaluating p and the corner values, and the floating-point θ nodes'
    # distance from the exact grid (docs/polar.md)
    fp = 64 * _U * ev.S + 1e-12 * (1 + ev.S)
    # positivity of p: corners minus the curvature term on a fine θ grid
    nth = 1024
    pv = grid_basis(order, nth) @ ev.coef
    if not (np.minimum(pv[:-1], pv[1:]) - (np.pi / nth) ** 2 * P2 / 8 - fp).min() > 0:
        return -np.inf, 0

    def mhh(alpha, b, d0, d1, d2):
        """A bound on |∂²F/∂h²| over a cell ending at b (alpha may be an array)."""
        return np.exp(2 * alpha * b) * (4 * alpha ** 2 * P0 * d0 ** 2 + 4 * alpha * G * d0 * d1
                                        + H * d1 ** 2 + G * d0 * d2)

    boxes, cap = 0, np.inf
    if h_min == 0:
        g0, pt, gpp0, gpp_a, n_t = _strip_terms(ev, Acl, STRIP_CELLS)

        def strip_bound(alpha):
            g = g0 + 2 * alpha * pt
            return (np.maximum(g[:-1], g[1:]).max()
                    + (np.pi / n_t) ** 2 * (gpp0 + abs(alpha) * gpp_a) / 8
                    + 1e-12 * (1 + np.abs(g).max()))

        cap = float(_bisect_increasing(
            lambda a: np.array([strip_bound(float(x)) for x in a]),
            np.array([10.0 + float(np.abs(g0 / pt).max())]))[0])
        if not cap > 0:
            return -np.inf, n_t
        boxes += n_t
    if h_min == 0:
        # the strip (0, h_s] must hold at the rate aimed for, cap − tol: F ≤ h(g + (h/2)M_hh)
        # there, so h_s takes at most the strip's slack at that rate
        aim = max(cap - tol, 0.0)
        h_s = 1e-3 * tau_bar
        d0, d1, d2, _ = _segment_norm_bounds(ev, np.array([0.0]), np.array([h_s]))
        slack = -strip_bound(aim)
        fit = max(slack, 0.0) / float(mhh(aim, h_s, d0, d1, d2)[0])
        if not fit > 0:
            return -np.inf, boxes
        # a shorter strip is h_s halved until it fits, so that the nodes below (and, by
        # the halving splits, inside) the cells are shared by every candidate and mode
        # of these matrices (their enclosures are cached, enclosures.drift_enclosures)
        ratio = h_s / fit  # inf for a subnormal fit
        halvings = 0 if fit >= h_s else (1060 if not math.isfinite(ratio)
                                          else min(1060, math.ceil(math.log2(ratio))))
        while halvings and h_s * 2.0 ** -halvings > fit:
            halvings += 1
        if h_s * 2.0 ** -halvings == 0:
            return -np.inf, boxes
    top = h_min if h_min > 0 else h_s
    edges = [] if h_min > 0 else [h_s * 2.0 ** -k for k in range(halvings, 0, -1)]
    edges.append(top)
    while edges[-1] < tau_bar:
        edges.append(min(edges[-1] + min(0.25 * edges[-1], tau_bar / 32), tau_bar))
    n0 = 64
    he, te = np.array(edges), np.pi * np.arange(n0 + 1) / n0
    grid = [x.reshape(he.size, n0 + 1)
            for x in ev.point_values(np.repeat(he, n0 + 1), np.tile(te, he.size))]

    def corners(X):
        """(4, boxes) in the order (a, θa), (a, θb), (b, θa), (b, θb)."""
        return np.stack([X[:-1, :-1].ravel(), X[:-1, 1:].ravel(),
                         X[1:, :-1].ravel(), X[1:, 1:].ravel()])

    box = dict(ha=np.repeat(he[:-1], n0), hb=np.repeat(he[1:], n0),
               ta=np.tile(te[:-1], he.size - 1), tb=np.tile(te[1:], he.size - 1),
               Vu=corners(grid[0]), V=corners(grid[1]), p=corners(grid[2]))
    evaluated, target = he.size * (n0 + 1), cap  # corner values computed (the budget)

    def box_bound(bx):
        """The boxes' bounds on F as a function of the rate (:class:`BoxBounds`)."""
        return BoxBounds(bx, _segment_norm_bounds(ev, bx["ha"], bx["hb"]), ev.P, fp)

    def take(bx, keep):
        return {k: (v[:, keep] if v.ndim == 2 else v[keep]) for k, v in bx.items()}

    done, least = [], np.inf  # least: the lowest goal a finished box was held to
    while box["ha"].size:
        hc = np.stack([box["ha"], box["ha"], box["hb"], box["hb"]])
        with np.errstate(divide="ignore", invalid="ignore"):
            node = -np.log(box["V"] / box["p"]) / (2 * hc)
        target = min(target, float(node.min()))
        if target < max(floor, 0.0):  # no rate ≥ 0 (or ≥ floor) can be proved
            return -np.inf, boxes + sum(d["ha"].size for d in done)
        goal = max(target - tol, 0.0)
        least = min(least, goal)
        F, rem_h, rem_t = box_bound(box).parts(goal)
        ok = (F <= 0) | (evaluated > max_nodes)
        if ok.any():
            fin = take(box, ok)
            # a finished box that fails at the floor bounds the rate below it
            if (floor > goal or evaluated > max_nodes) and floor > -np.inf \
                    and not box_bound(fin)(max(floor, 0.0)).max() <= 0:
                return -np.inf, boxes + sum(d["ha"].size for d in done) + int(ok.sum())
            done.append(fin)
        if ok.all():
            break
        box, split_h = take(box, ~ok), (rem_h >= rem_t)[~ok]
        box = split(box, split_h, ev)
        evaluated += 2 * split_h.size
    fin = {k: np.concatenate([d[k] for d in done], axis=-1) for k in done[0]}
    boxes += fin["ha"].size
    # one α for all finished boxes: each box's bound increases with α, so the largest α
    # with every bound negative is the least of the boxes' own rates; it lies between
    # the lowest goal a box passed and the target (none is proved above a node's rate)
    lo = largest_holding(box_bound(fin), least, min(cap, target))
    alpha = min(lo, cap)
    if h_min == 0 and alpha > 0:
        # the strip (0, h_s], h_s the first cell's edge: F ≤ h(g + (h_s/2) M_hh) there
        hs = edges[0]
        d0, d1, d2, _ = _segment_norm_bounds(ev, np.array([0.0]), np.array([hs]))

        def strip_total(a):
            return np.array([strip_bound(float(x)) + 0.5 * hs * float(mhh(x, hs, d0, d1, d2)[0])
                             for x in a])

        alpha = min(alpha, float(_bisect_increasing(strip_total, np.array([alpha]))[0]))
    return float(alpha), boxes
