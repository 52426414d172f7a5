"""The design's tight footing: refined brackets at gain points, and the rate they polish.

The design's search (:mod:`sdconsensus.analysis.design`) maximises the cheap valid
certificates (derived and lifted by default), which cost milliseconds a mode.  Where they
are loose, the best valid certificate is a polar one refined to the bracket target
(:func:`refinement.refine_network`), about a second a gain point.  This module evaluates
gain points on that footing: :func:`tight_bracket` refines one point's bracket, and
:class:`TightEvaluator` memoises the *tight rate* (the bracket's lower side, a proved
certificate) over gain points, for the design's final polish, a short Nelder–Mead on
it (:func:`polish_tight_rate`, run where :func:`needs_polish` says the cheap
certificates may have misled the search).  Nothing is random (the bounds' sequence search
is seeded).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from sdconsensus.analysis import mode_tables, refinement
from sdconsensus.analysis.design_search import better, fmt_rate, keep_best, nelder_mead
from sdconsensus.analysis.network_rate import (
    NetworkBound,
    NetworkRate,
    RateEvaluator,
    bound_over_modes,
)
from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings


@dataclasses.dataclass(frozen=True)
class TightPoint:
    """One gain point on the tight footing.

    Attributes
    ----------
    kp, kd : float
        The gains.
    alpha : float or None
        The tight rate (1/s): the refined bracket's lower side, the best valid
        certificate found there (``None``: none, or a bracket that is inconsistent).
    rate : NetworkRate
        The cheap certificate at the point.
    bound : NetworkBound
        The exact network upper bound at the point.
    bracket : dict
        :func:`tight_bracket` at the point.
    """

    kp: float
    kd: float
    alpha: float | None
    rate: NetworkRate
    bound: NetworkBound
    bracket: dict


def tight_bracket(ev: RateEvaluator, rate: NetworkRate, bound: NetworkBound,
                  bracket: BracketSettings, certification: CertificationSettings,
                  search: SearchSettings) -> dict:
    """The refined bracket of the network at ``rate``'s gains.

    Starts from the cheap certificate ``rate`` (dropped if it exceeds ``bound`` by more
    than ``bracket.soundness_tol``: such a certificate is no result) and the bound, and
    refines it to ``bracket.target`` within its budget.

    Returns
    -------
    dict
        ``lower`` (1/s or ``None``), ``lower_method``, ``upper`` (1/s), ``width`` and
        ``refined`` (:class:`refinement.Bracket`).
    """
    from sdconsensus.modes import system_matrices

    A, B = system_matrices(rate.kp, rate.kd, ev.variant)
    ok = mode_tables.is_consistent(rate.alpha, bound.upper_bound, bracket.soundness_tol)
    start = refinement.Bracket(rate.alpha if ok else None, rate.binding_method if ok else None,
                               bound.upper_bound, bound.worst_sequence)
    res, _ = refinement.refine_network(A, B, ev.params, ev.lams, ev.tau_bar, start,
                                       bracket.target, bracket, certification, search)
    return {"lower": res.lower, "lower_method": res.lower_method, "upper": res.upper,
            "width": res.width, "refined": res.refined}


class TightEvaluator:
    """Tight rates at gain points, memoised for one design (in memory).

    Calling it with ``(kp, kd)`` returns a :class:`TightPoint`: the cheap certificate
    from ``ev`` (a :class:`RateEvaluator`, whose memo it shares), the exact network bound
    under ``search`` and the bracket refined under ``bracket``.  ``n_evaluations`` counts
    the distinct points evaluated (a point given to :meth:`add` is not counted).
    """

    def __init__(self, ev: RateEvaluator, bracket: BracketSettings,
                 certification: CertificationSettings, search: SearchSettings):
        self.ev, self.bracket, self.certification, self.search = (ev, bracket, certification,
                                                                  search)
        self.memo = {}
        self.n_evaluations = 0

    @staticmethod
    def _key(kp, kd):
        return round(math.log(kp), 12), round(math.log(kd), 12)

    def add(self, rate: NetworkRate, bound: NetworkBound, bracket: dict) -> TightPoint:
        """Record a point already evaluated (the design's optimum, the compared gains).

        A bracket whose lower side exceeds its bound (``refined == "inconsistent"``) is no
        result: the point's tight rate is ``None`` (a maximiser would seek such points out).
        """
        lower = None if bracket["refined"] == "inconsistent" else bracket["lower"]
        point = TightPoint(rate.kp, rate.kd, lower, rate, bound, bracket)
        self.memo[self._key(rate.kp, rate.kd)] = point
        return point

    def __call__(self, kp, kd) -> TightPoint:
        key = self._key(kp, kd)
        if key in self.memo:
            return self.memo[key]
        ev = self.ev
        rate = ev(kp, kd)
        bound = bound_over_modes(ev.eigenvalues, kp, kd, ev.tau_bar, ev.variant, self.search)
        br = tight_bracket(ev, rate, bound, self.bracket, self.certification, self.search)
        self.n_evaluations += 1
        return self.add(rate, bound, br)


def needs_polish(tight, cmp_tight):
    """Whether the designed gains' cheap certificate may have misled the search: their
    bracket needed refining (the cheap certificate was loose there), or the compared
    gains are faster on the tight footing."""
    if tight["refined"] not in ("no", "floor"):  # "floor": too slow to be refined
        return True
    return bool(cmp_tight) and better(cmp_tight["lower"], tight["lower"])


def polish_tight_rate(tev: TightEvaluator, starts, box, step, xatol, tol, budget, say):
    """One bounded Nelder–Mead run on the tight rate, from the best of ``starts``.

    Parameters
    ----------
    tev : TightEvaluator
    starts : list of TightPoint
        Points already evaluated (:meth:`TightEvaluator.add`); the run starts at the one
        with the best tight rate.
    box : (ndarray, ndarray)
        ``(lo, hi)`` in ``(ln k_p, ln k_d)``.
    step : ndarray, shape (2,)
        The initial simplex's edges in ``ln k``.
    xatol, tol : float
        Nelder–Mead's tolerance in ``ln k``, and the rates' tolerance (1/s; the run stops
        below half of it).
    budget : int
        Points evaluated on the tight footing at most.
    say : callable
        Called with one line per point.

    Returns
    -------
    (TightPoint, list of (kp, kd, tight rate))
        The best point evaluated, and the accepted points from the start to it.
    """
    state = {"best": max(starts, key=lambda p: -math.inf if p.alpha is None else p.alpha)}
    path = [(state["best"].kp, state["best"].kd, state["best"].alpha)]
    say(f"polish on the tight footing from kp = {state['best'].kp:.5g}, kd = "
        f"{state['best'].kd:.5g} (tight rate {fmt_rate(state['best'].alpha)}), at most "
        f"{budget} points")
    keep, start = keep_best(state, path), time.perf_counter()

    def on_point(p):
        keep(p)
        say(f"polish point {tev.n_evaluations}/{budget}: kp = {p.kp:.5g}, kd = {p.kd:.5g}: "
            f"[{fmt_rate(p.alpha)}, {p.bracket['upper']:.6g}] ({p.bracket['lower_method']}); "
            f"best {fmt_rate(state['best'].alpha)} ({time.perf_counter() - start:.1f} s)")

    nelder_mead(tev, np.log([state["best"].kp, state["best"].kd]), step, box, xatol, tol,
                budget, on_point)
    return state["best"], path
