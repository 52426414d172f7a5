"""The boxes of the polar verification: their bounds, their subdivision, and the final
bisection over the rate.

:func:`sdconsensus.families.polar_proof.polar_rate` covers ``h × θ`` with boxes; on each
box ``F(h, θ) = e^{2αh}V(Φ(h)u_θ) − p(θ)`` is below the largest of its four corner values
plus the interpolation remainder ``(w_h² M_hh + w_θ² M_θθ)/8`` and a floating-point term
(``docs/polar.md``).  Here:

* :class:`BoxBounds` — that bound as a function of α, what does not depend on α computed
  once;
* :func:`largest_holding` — the largest α at which every finished box's bound holds;
* :func:`split` — a box halved in h or in θ, sharing its parent's corner values.
"""

from __future__ import annotations

import math

import numpy as np


def curvature_constants(P):
    """``(G, H, L_H)`` of ``docs/polar.md`` from the coefficient bounds
    ``P = (P₀, P₁, P₂, P₃)`` (``P_n ≥ sup|p^{(n)}|``): ``|∇V(y)| ≤ G|y|``, ``‖∇²V‖ ≤ H``,
    and ``L_H`` bounds the angular derivative of the Hessian.  The box bounds and the strip
    of :func:`~sdconsensus.families.polar_proof.polar_rate` both use them."""
    P0, P1, P2, P3 = P
    G = math.sqrt(4 * P0 ** 2 + P1 ** 2)
    H = math.sqrt((2 * P0) ** 2 + 2 * P1 ** 2 + (2 * P0 + P2) ** 2)
    dH = 2 * H + math.sqrt((2 * P1) ** 2 + 2 * P2 ** 2 + (2 * P1 + P3) ** 2)
    return G, H, dH


class BoxBounds:
    """Each box's bound on ``F`` as a function of the rate α ≥ 0: the largest of its four
    corner values plus the interpolation remainders
    ``(Δh² sup|∂²F/∂h²| + Δθ² sup|∂²F/∂θ²|)/8`` and the floating-point error ``fp``.
    What does not depend on α is computed once, on construction, so that a search over α
    (the final bisection) repeats only the rest.

    Called with ``(alpha, idx)``, the bounds of the boxes ``idx`` (an index array, or
    ``None`` for all); :meth:`parts` gives the two remainders as well.
    """

    def __init__(self, bx, norms, P, fp):
        P0, _, P2, _ = P
        d0, d1, d2, xi = norms
        G, H, dH = curvature_constants(P)
        small = np.where(xi < 0.9, xi, 0.9)
        self.P0, self.P2, self.G, self.HG, self.fp = P0, P2, G, H + G, fp
        self.ha, self.hb, self.Vu, self.p = bx["ha"], bx["hb"], bx["Vu"], bx["p"]
        self.d0, self.d1, self.d0sq = d0, d1, d0 ** 2
        self.c_d1, self.c_d2 = H * d1 ** 2, G * d0 * d2  # the terms of M_hh without α
        # |∂²F/∂θ²| ≤ the smaller of two bounds (docs/polar.md), E = e^{2αh_b}: directly
        # E(H + G)‖Φ‖² + P₂; and, using F(0, θ) ≡ 0 (it vanishes like h), with
        # ξ ≥ ‖Φ − I‖ < 1, E[Hξ(2 + ξ) + L_H ξ/√(1 − ξ²) + 2G(1 + ξ)ξ] + (E − 1)P₂
        self.near = (H * xi * (2 + xi) + dH * small / np.sqrt(1 - small ** 2)
                     + 2 * G * (1 + xi) * xi)
        self.close = xi < 0.9
        self.dh2, self.dt2 = (bx["hb"] - bx["ha"]) ** 2, (bx["tb"] - bx["ta"]) ** 2

    def parts(self, alpha, idx=None):
        """``(bound, rem_h, rem_t)`` of the boxes ``idx`` at the rate ``alpha``."""
        def at(x):
            return x if idx is None else x[..., idx]

        ea, eb = np.exp(2 * alpha * at(self.ha)), np.exp(2 * alpha * at(self.hb))
        d0, d0sq = at(self.d0), at(self.d0sq)
        mhh = eb * (4 * alpha ** 2 * self.P0 * d0sq + 4 * alpha * self.G * d0 * at(self.d1)
                    + at(self.c_d1) + at(self.c_d2))
        direct = eb * self.HG * d0sq + self.P2
        near = eb * at(self.near) + (eb - 1) * self.P2
        rem_h = at(self.dh2) * mhh
        rem_t = at(self.dt2) * np.where(at(self.close), np.minimum(direct, near), direct)
        Vu, p = at(self.Vu), at(self.p)
        corner = np.maximum(np.maximum(ea * Vu[0] - p[0], ea * Vu[1] - p[1]),
                            np.maximum(eb * Vu[2] - p[2], eb * Vu[3] - p[3]))
        return corner + (rem_h + rem_t) / 8 * (1 + 1e-12) + self.fp, rem_h, rem_t

    def __call__(self, alpha, idx=None):
        return self.parts(alpha, idx)[0]


def largest_holding(bound_at, least, top):
    """The largest α at which every finished box's bound is ≤ 0, by bisection.

    Parameters
    ----------
    bound_at : BoxBounds
        The finished boxes' bounds.
    least : float
        The lowest goal a box passed (1/s): the bracket's bottom.  Where some box fails
        there (boxes finished only by the node budget) the bracket is ``[0, least]``
        instead, and nothing is proved if a box fails at 0.
    top : float
        The bracket's top (1/s).

    Returns
    -------
    float
        The rate (1/s) at which every box's bound was found ≤ 0, to the bisection's
        resolution (24 halvings of the bracket, 40 from 0; it stops below ``1e-12·max(1,
        top)``), or ``−inf``.

    A box whose bound holds at the bracket's top holds below it (the bound increases with
    α), so only the boxes failing there are evaluated at the next point.  The answer is
    then checked on every box, and the bisection repeated on all of them if that check
    fails: the result is the plain bisection's wherever the rounded bounds keep the
    monotonicity of the exact ones (every case seen), and a rate every box holds at in
    any case.  Soundness does not rest on this check: every box is shown ≤ 0 at some
    α at or above the answer, and the exact ``F`` increases with α.
    """
    def holds(a):
        return bound_at(a).max() <= 0

    def bisect(prune):
        lo, hi = least, top
        if not holds(lo):  # boxes finished only by the budget
            lo = -np.inf if not holds(0.0) else 0.0
            hi = least
        F = bound_at(hi)
        failing = np.flatnonzero(~(F <= 0)) if prune else None  # NaN counts as failing
        if F.max() <= 0:
            lo = hi
        for _ in range(40 if lo == 0.0 else 24):
            if not (lo > -np.inf and hi - lo > 1e-12 * max(1.0, hi)):
                break
            mid = 0.5 * (lo + hi)
            F = bound_at(mid, failing)
            if F.max() <= 0:
                lo = mid
            else:
                hi = mid
                if prune:
                    failing = failing[~(F <= 0)]
        return lo

    alpha = bisect(prune=True)
    if alpha > -np.inf and not holds(alpha):
        alpha = bisect(prune=False)
    return alpha


def split(box, split_h, ev):
    """Each box halved in h (where ``split_h``) or in θ; a half keeps the two corner
    values it shares with its parent, and the two new corners are evaluated once."""
    sh, st = split_h, ~split_h
    ha, hb, ta, tb = box["ha"], box["hb"], box["ta"], box["tb"]
    hm, tm = 0.5 * (ha[sh] + hb[sh]), 0.5 * (ta[st] + tb[st])
    nh = hm.size
    new = ev.point_values(np.concatenate([hm, hm, ha[st], hb[st]]),
                          np.concatenate([ta[sh], tb[sh], tm, tm]))
    out = dict(ha=np.concatenate([ha[sh], hm, ha[st], ha[st]]),
               hb=np.concatenate([hm, hb[sh], hb[st], hb[st]]),
               ta=np.concatenate([ta[sh], ta[sh], ta[st], tm]),
               tb=np.concatenate([tb[sh], tb[sh], tm, tb[st]]))
    for key, n in zip(("Vu", "V", "p"), new, strict=True):
        X = box[key]
        ma, mb = n[:nh], n[nh:2 * nh]  # (h_mid, θa), (h_mid, θb)
        la, lb = n[2 * nh:2 * nh + tm.size], n[2 * nh + tm.size:]  # (a, θ_mid), (b, θ_mid)
        Xh, Xt = X[:, sh], X[:, st]
        out[key] = np.concatenate([np.stack([Xh[0], Xh[1], ma, mb]),
                                   np.stack([ma, mb, Xh[2], Xh[3]]),
                                   np.stack([Xt[0], la, Xt[2], lb]),
                                   np.stack([la, Xt[1], lb, Xt[3]])], axis=1)
    return out
