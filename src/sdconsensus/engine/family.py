"""The base class of a certificate family: a formulation on the engine.

A family subclasses :class:`ConicFamily` and provides its blocks (an
:class:`~sdconsensus.engine.program.AffineConicProgram`), how to unpack a solution and
how to re-check it; the search (:func:`~sdconsensus.engine.search.max_alpha`), the
solver protocol and the failure accounting are the same for all.
"""

from __future__ import annotations

import numpy as np

from sdconsensus.engine.search import DEFAULT_MARGIN, ModeCertificate, Test, max_alpha
from sdconsensus.settings import CertificationSettings


class ConicFamily:
    """Base of every certificate family: a formulation on :class:`AffineConicProgram`.

    A subclass sets ``name`` and ``valid`` (whether its method has a proof), builds
    ``self.program`` in ``__init__`` and implements :meth:`points` (the parameter
    vectors of a mode or vertex list at α), :meth:`accept` (unpack and re-check a
    solution) and :meth:`cap` (the top of the α bracket); :meth:`finalize` may
    replace the search's answer by what a verification of its candidates proves.
    ``max_alpha``, ``feasible`` and the failure accounting come from here.
    """

    name = "?"
    #: True when the family's certificate implies the decay rate (a proof exists)
    valid = False
    #: True when one certificate can cover several (λ, μ) vertices (an interval of λ)
    supports_vertices = False
    #: options of :func:`sdconsensus.families.make` the family's constructor takes
    OPTIONS = ()

    def __init__(self, margin=DEFAULT_MARGIN):
        self.margin = float(margin)

    # the family's part ----------------------------------------------------------
    def points(self, lam, alpha):  # pragma: no cover - abstract
        raise NotImplementedError

    def accept(self, lam, alpha, solution):  # pragma: no cover - abstract
        """A re-checked certificate from a solver's solution, or None."""
        raise NotImplementedError

    def cap(self, lam):  # pragma: no cover - abstract
        raise NotImplementedError

    def finalize(self, lam, result, floor=None):
        """The search's result as reported (a family that verifies its candidates
        afterwards replaces ``alpha`` and ``certificate`` here; ``floor``, the least rate
        the caller can use, lets it stop a verification that cannot reach it)."""
        return result

    def program_for(self, lam):
        """The compiled programme that certifies mode ``lam`` (one for all, by default)."""
        return self.program

    # the common part ------------------------------------------------------------
    def test(self, lam, alpha) -> Test:
        """One feasibility test at ``(λ, α)``: solve, then re-check what came back."""
        pts = self.points(lam, alpha)
        if pts is None:  # α outside what the formulation can express
            return Test(None, None, False)
        sol = self.program_for(lam).solve(pts)
        if sol.x is None:
            return Test(None, None, True)
        if not sol.t > self.margin:
            return Test(None, sol.t, False, self._slope(lam, alpha, pts, sol))
        cert = self.accept(lam, alpha, sol)
        if cert is None:
            return Test(None, sol.t, True)
        return Test(cert, sol.t, False, self._slope(lam, alpha, pts, sol))

    def _slope(self, lam, alpha, pts, sol):
        """dt*/dα from the solver's sensitivities dt*/dp and dp/dα (finite difference)."""
        if sol.grad is None:
            return None
        eps = 1e-6 * max(1.0, abs(alpha))
        other = self.points(lam, alpha - eps) if alpha - eps >= 0 else None
        if other is None:
            other, eps = self.points(lam, alpha + eps), -eps
        if other is None:
            return None
        dp = (np.asarray(pts, float) - np.asarray(other, float)) / eps
        return float(np.sum(sol.grad * dp))

    def feasible(self, lam, alpha):
        """A certificate that proves rate α at λ, as reported (verified), or None.

        None means infeasible, a solver failure, a failed re-check, or (for a family
        that verifies its candidates) a verification below α.
        """
        r = self.test(lam, alpha)
        if r.certificate is None:
            return None
        res = self.finalize(lam, ModeCertificate(_lam_value(lam), float(alpha), r.certificate,
                                                 1, int(r.failed), [(float(alpha), r.certificate)]),
                            floor=float(alpha))
        return res.certificate if res.alpha is not None and res.alpha >= alpha else None

    def max_alpha(self, lam, tol=CertificationSettings.tol, alpha_max=None,
                  alpha_min=0.0) -> ModeCertificate:
        """Largest certified α of mode λ (a scalar, or a vertex list if supported).

        The search runs in ``[alpha_min, min(cap, alpha_max))``; a mode not certified
        at ``alpha_min`` gets nothing (a caller that already holds a certificate of
        rate ``alpha_min`` by another method only wants a better one).
        """
        hi = self.cap(lam)
        if alpha_max is not None:
            hi = min(hi, alpha_max)
        res = max_alpha(lambda a: self.test(lam, a), hi, tol, lo=max(float(alpha_min), 0.0),
                        margin=self.margin, lam=_lam_value(lam))
        return self.finalize(lam, res, floor=max(float(alpha_min), 0.0))


def _lam_value(lam):
    return float(lam) if np.ndim(lam) == 0 else [tuple(map(float, v)) for v in lam]
