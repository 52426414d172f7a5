"""The polar family: a solver proposes the polynomial ``p`` of ``V(y) = |y|² p(θ)``.

The polar certificate of a 2-dimensional mode is ``V(y) = |y|² p(θ)`` with ``p`` a
positive even trigonometric polynomial of order ``K``
(:mod:`sdconsensus.families.polar_proof` defines it and says why it proves a rate).  As
for :mod:`sdconsensus.families.lifted`, a solver only proposes ``p`` and a verification
proves:

1. **Search** (a linear programme on the engine, here): for fixed ``(h_j, θ_i)`` the
   condition ``e^{−2αh_j} p(θ_i) − |Φ(h_j)u_i|² p(φ_ij) ≥ 0`` (``u_i`` the unit vector
   at ``θ_i``, ``φ_ij`` the angle of ``Φ(h_j)u_i``) is linear in the coefficients, and so
   are the continuous-time condition ``2(uᵀA_cl u + α)p(θ) + (u⊥ᵀA_cl u)p'(θ) ≤ 0``
   (the limit h → 0) and positivity.  The data are affine in ``(α, e^{−2αh_1}, …)``; one
   programme per mode.
2. **Verification** (:func:`~sdconsensus.families.polar_proof.polar_rate`, no solver):
   :meth:`PolarFamily.finalize` reports the rate that the verification proves for the
   search's best candidates, not the rate the search tested.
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
from sdconsensus.families.lifted import search_grid
from sdconsensus.families.polar_proof import PolarCertificate, basis, polar_rate, unit_vectors
from sdconsensus.modes import interval_map
from sdconsensus.settings import CertificationSettings

#: default order K of the trigonometric polynomial
DEFAULT_ORDER = CertificationSettings.order
#: θ points of the search's grid on [0, π) at order 8 and below
SEARCH_THETA = 64


def search_size(order):
    """θ points and uniform h cells of the search's grid for order ``K``.

    A polynomial of order K oscillates 2K times on [0, π), and the programme constrains
    it only at the grid's points: its p can dip between them by what the verification
    then takes off.  The grid grows with K (8K θ points, 2K cells; 64 and 16 up to K = 8).
    """
    return max(SEARCH_THETA, 8 * int(order)), max(16, 2 * int(order))


class PolarFamily(ConicFamily):
    """Polar certificate of a 2-dimensional mode ``ẏ = A y + λ B y(t_k)``.

    Parameters
    ----------
    A, B : array_like, shape (2, 2)
    tau_bar : float
        Maximal sampling interval (s).
    order : int
        Order K of the trigonometric polynomial (K = 1: quadratic functions).
    cells : int, optional
        Uniform h points of the search grid (:func:`lifted.search_grid`); default from
        :func:`search_size`, as the grid's θ points.
    h_min : float
        Smallest admissible interval (s); 0 admits arbitrarily short ones.
    """

    name = "polar"
    valid = True
    OPTIONS = ("order", "h_min")

    def __init__(self, A, B, tau_bar, cells=None, order=DEFAULT_ORDER, h_min=0.0,
                 margin=DEFAULT_MARGIN, backend="clarabel", solver="CLARABEL",
                 fallback=DEFAULT_FALLBACK, verify_tol=1e-3):
        super().__init__(margin)
        self.A = np.asarray(A, float)
        self.B = np.asarray(B, float)
        if self.A.shape != (2, 2):
            raise ValueError("the polar certificate applies to 2-dimensional systems only, "
                             f"got {self.A.shape[0]}x{self.A.shape[0]}")
        if not tau_bar > 0:
            raise ValueError(f"tau_bar must be > 0, got {tau_bar!r}")
        domains.check_h_min(h_min, tau_bar)
        self.tau_bar, self.order, self.h_min = float(tau_bar), int(order), float(h_min)
        self.theta, default_cells = search_size(self.order)
        self.cells = default_cells if cells is None else int(cells)
        self.verify_tol = float(verify_tol)
        self.backend, self.solver, self.fallback = backend, solver, fallback
        self._programs = {}
        self._nodes = (None, {})

    # one programme per mode: the rows depend on λ through the angles of Φ(h)u
    def _program(self, lam):
        key = float(lam)
        if key in self._programs:
            return self._programs[key]
        Bd = key * self.B
        Acl = self.A + Bd
        K = self.order
        n = 2 * K + 1
        nt = self.theta
        th = np.pi * np.arange(nt) / nt
        U = unit_vectors(th)
        F = basis(th, K)
        h = search_grid(self.tau_bar, self.cells)
        h = h[h >= self.h_min]
        if self.h_min > 0 and (h.size == 0 or h[0] > self.h_min):
            h = np.concatenate([[self.h_min], h])
        zero = np.zeros((nt, 1))

        def rows(M):
            return np.concatenate([M, zero], axis=1)

        blocks = [{"kind": "rows", "size": nt, "C0": rows(F), "Cp": {}}]
        scales = [1.0]
        if self.h_min == 0:
            a1 = np.einsum("ij,jk,ik->i", U, Acl, U)
            a2 = np.einsum("ij,jk,ik->i", unit_vectors(th + np.pi / 2), Acl, U)
            ct = -(2 * a1[:, None] * F + a2[:, None] * basis(th, K, 1))
            blocks.append({"kind": "rows", "size": nt, "C0": rows(ct),
                           "Cp": {0: rows(-2 * F)}})
            scales.append(1.0)
        Y = np.einsum("hab,ib->hia", interval_map(self.A, Bd, h), U)
        r2 = (Y ** 2).sum(-1)
        phi = np.arctan2(Y[..., 1], Y[..., 0])
        for j in range(h.size):
            blocks.append({"kind": "rows", "size": nt,
                           "C0": rows(-r2[j][:, None] * basis(phi[j], K)),
                           "Cp": {1 + j: rows(F)}})
            scales.append(h[j] / self.tau_bar)
        layout = Layout([("c", "vec", n)])
        prog = AffineConicProgram(layout, None, 1 + h.size, lambda V: V["c"][..., 0],
                                  scales=scales, affine=blocks, backend=self.backend,
                                  solver=self.solver, fallback=self.fallback)
        self._programs[key] = (prog, h, layout)
        return self._programs[key]

    def program_for(self, lam):
        return self._program(lam)[0]

    def points(self, lam, alpha):
        if not alpha >= 0:
            return None
        _, h, _ = self._program(lam)
        return [np.concatenate([[alpha], np.exp(-2 * alpha * h)])]

    def cap(self, lam):
        from sdconsensus.analysis.bounds import constant_sampling_bound

        return constant_sampling_bound(self.A, float(lam) * self.B, self.tau_bar,
                                       h_min=self.h_min).upper_bound + 1e-9

    def accept(self, lam, alpha, solution):
        prog, h, layout = self._program(lam)
        c = layout.unpack(solution.x)["c"]
        pts = self.points(lam, alpha)[0]
        # the smallest margin of any row at the solution, on the programme's own data
        checked = min(float((v / np.asarray(b["scale"])).min())
                      for b, v in zip(prog.blocks, prog.block_values(c, pts), strict=True))
        if not checked > 0.5 * self.margin:
            return None
        return PolarCertificate(float("nan"), float(lam), c, self.order, float(alpha),
                                solution.t, 0, checked)

    def _enclosures(self, lam):
        """The interval enclosures of Φ(h) for mode ``lam``, shared by its candidates'
        verifications; only the last mode's are kept."""
        key = float(lam)
        if self._nodes[0] != key:
            self._nodes = (key, {})
        return self._nodes[1]

    def finalize(self, lam, result, floor=None, candidates=2):
        """Verify the candidates of the largest tested α; report the best verified rate.

        A ``p`` found right at the search's boundary can be badly shaped (nearly zero
        somewhere, large derivatives), which the verification punishes; when the best
        verified rate falls short of the search's by more than a few tolerances, ``p``
        is also taken from the programme at 1 %, 3 % and 10 % below, where its margin
        is larger; where none of those verifies, 30 % below and at α = 0.  With a
        ``floor`` (a feasibility test at that α) a verification stops once it cannot
        reach it.
        """
        best = None
        # a rate below 0 is never reported, nor one that does not beat the best so far
        least = 0.0 if floor is None else max(float(floor), 0.0)

        def consider(alpha, cand):
            nonlocal best
            rate, boxes = polar_rate(cand.coef, self.order, self.A, float(lam) * self.B,
                                     self.tau_bar, h_min=self.h_min, tol=self.verify_tol,
                                     floor=least if best is None else max(least, best.alpha),
                                     nodes=self._enclosures(lam))
            if rate >= 0 and (best is None or rate > best.alpha):
                best = dataclasses.replace(cand, alpha=rate, boxes=boxes)

        ranked = sorted(result.accepted, key=lambda ac: -ac[0])
        for alpha, cand in ranked[:candidates]:
            consider(alpha, cand)
            if best is not None and best.alpha >= alpha - 2 * self.verify_tol:
                break
        if ranked and (best is None or best.alpha < ranked[0][0] - 5 * self.verify_tol):
            top = ranked[0][0]
            # 30 % below and α = 0 only when nothing verified yet: near the edge of what
            # the family certifies (a cap of a few 1e-3) every p of the upper bracket can
            # fail the verification while the one at α = 0 passes
            for f in (0.01, 0.03, 0.1, 0.3, 1.0):
                if f > 0.1 and best is not None:
                    break
                r = self.test(lam, top * (1 - f))
                result.n_solves += 1
                result.solver_failures += int(r.failed)
                if r.certificate is not None:
                    consider(top * (1 - f), r.certificate)
                if best is not None and best.alpha >= top * (1 - f):
                    break
        result.alpha = None if best is None else float(best.alpha)
        result.certificate = best
        return result
