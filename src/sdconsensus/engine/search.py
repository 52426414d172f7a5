"""The one search for the largest certified α, and what it reports.

:func:`max_alpha` keeps a bracket ``[lo, hi]`` with a re-checked certificate at ``lo``
and none at ``hi`` and narrows it by Newton-type steps on the solver's margin ``t*(α)``
and its slope (from the feasible side, else back from the infeasible side; bisection
when neither is usable) until ``hi − lo ≤ tol``.  It
only sees a callable ``α -> Test``: every family (:mod:`sdconsensus.engine.family`) and
the asynchronous functional search the same way, with the same failure accounting.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sdconsensus.settings import CertificationSettings

#: default minimum margin ``t`` that counts as strictly feasible
DEFAULT_MARGIN = CertificationSettings.margin


@dataclasses.dataclass
class ModeCertificate:
    """Result of the search for one mode (or one parameter point of a system)."""

    lam: float | list
    alpha: float | None  # None: not even α = 0 could be certified
    certificate: object | None
    n_solves: int
    solver_failures: int
    #: every accepted ``(α, certificate)`` of the search, in the order found
    accepted: list = dataclasses.field(default_factory=list, repr=False)


@dataclasses.dataclass
class Test:
    """Outcome of one feasibility test at α."""

    certificate: object | None  # re-checked certificate, or None
    margin: float | None  # the solver's optimal margin t*(α), None if it failed
    failed: bool  # a solver failure or a failed re-check (counted, never a pass)
    slope: float | None = None  # dt*/dα from the solver's duals, where known


#: the finest tolerance of :func:`max_alpha`, in float spacings of its bracket
TOL_SPACINGS = 64


def max_alpha(test, hi, tol, *, lo=0.0, margin=DEFAULT_MARGIN, probe=True, lam=None):
    """Largest certified α in ``[lo, hi)``.

    The bracket ``[lo, hi]`` has a re-checked certificate at ``lo`` and none at
    ``hi``.  On the feasible side the solver's optimal margin ``t*(α)`` and its slope
    (from the duals) are known, and the next point is the root of
    ``t*(α) = margin`` under the model ``t* − margin ≈ C (r − α)^k``: one point gives
    Newton's step (k = 1), two give k as well, which covers a margin that bends either
    way.  Where that estimate is unusable or lies beyond ``hi`` (a margin bending
    upwards makes these steps undershoot, then overshoot), Newton's step back from the
    last infeasible point is taken, aimed half a tolerance short of the root; it is also
    tried straight after a probe that only just failed, which may spare the solve at
    ``lo``.  Once the estimate is within a few tolerances of ``lo`` the point is
    pushed half a tolerance beyond it so that the bracket closes; where no estimate
    is usable, the bracket is halved.  No point is closer
    than ``0.45·tol`` to an end, so every step shrinks the bracket; the loop ends when
    ``hi − lo ≤ tol``.

    Parameters
    ----------
    test : callable ``alpha -> Test``
    hi : float
        Top of the bracket; nothing at or above it is tried.
    tol : float
        The search stops when ``hi − lo ≤ tol``.  A tolerance below
        :data:`TOL_SPACINGS` float spacings of the bracket could never be met (the
        bracket stops shrinking there): it is raised to that floor.
    lo : float
        Bottom of the bracket, tried right after the probe.
    margin : float
        The margin a feasible solve must exceed.
    probe : bool
        Try ``hi − tol/2`` first, so that a mode certified up to the cap costs one solve.

    Returns
    -------
    ModeCertificate
        ``alpha`` is the largest α at which a certificate was accepted, so the result
        is conservative even where feasibility is not monotone in α.  If the bottom of
        the bracket is infeasible (not a solver failure), nothing is certified.
    """
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol: {tol!r} must be a finite number > 0")
    if not np.isfinite(hi) or not hi > lo:
        hi = lo
    tol = max(float(tol), TOL_SPACINGS * np.spacing(max(abs(lo), abs(hi), 1.0)))
    solves = failures = 0
    accepted = []

    def attempt(alpha):
        nonlocal solves, failures
        r = test(alpha)
        solves += 1
        failures += bool(r.failed)
        if r.certificate is not None:
            accepted.append((float(alpha), r.certificate))
        return r

    def result():
        if not accepted:
            return ModeCertificate(lam, None, None, solves, failures, accepted)
        a, c = max(accepted, key=lambda ac: ac[0])
        return ModeCertificate(lam, a, c, solves, failures, accepted)

    # feasible points with a usable slope: (α, (t* − margin) / |dt*/dα|)
    steps = []
    # the last infeasible point with a usable margin and slope: (α, its Newton step back)
    right = None

    def remember(alpha, r):
        nonlocal right
        usable = (r.margin is not None and r.slope is not None and np.isfinite(r.margin)
                  and np.isfinite(r.slope) and r.slope < 0)
        if r.certificate is not None:
            if usable:
                steps.append((alpha, (r.margin - margin) / -r.slope))
        elif not r.failed:
            right = (alpha, (margin - r.margin) / -r.slope) if usable else None

    def back_step(reach):
        """Newton's step back from an infeasible ``hi``, half a tolerance short of the
        root (a certificate right at the boundary is the worst shaped), if it lands
        inside the bracket within ``reach`` of its width below ``hi``."""
        if right is None or right[0] != hi:
            return None
        est = hi - right[1] - 0.5 * tol
        inside = lo + 0.45 * tol < est < hi - 0.45 * tol
        return est if inside and hi - est <= reach * (hi - lo) else None

    def advance(x):
        """Test ``x`` inside the bracket and move the end it belongs to."""
        nonlocal lo, hi, have_lo
        r = attempt(x)
        if r.certificate is not None:
            lo, have_lo = x, True
        else:
            hi = x
        remember(x, r)

    have_lo = False
    if probe and hi - 0.5 * tol > lo:
        x = hi - 0.5 * tol
        r = attempt(x)
        if r.certificate is not None:
            return result()
        hi = x
        remember(x, r)
        # a probe that only just failed (a mode certified close to the cap): its
        # Newton step back is tried before the bottom of the bracket, which it may spare
        x = back_step(0.25)
        if x is not None:
            advance(x)
    if not have_lo:
        r = attempt(lo)
        if r.certificate is None and not r.failed:
            return result()  # infeasible at the bottom of the bracket: nothing to search
        have_lo = r.certificate is not None
        remember(lo, r)
    while hi - lo > tol:
        x = None
        if have_lo and steps and steps[-1][0] == lo:
            a2, d2 = steps[-1]
            k = 1.0
            if len(steps) > 1:
                a1, d1 = steps[-2]
                if d1 > d2 > 0 and a2 > a1:
                    k_fit = (a2 - a1) / (d1 - d2)
                    # a margin that bends upwards (k < 1) or vanishes like a power
                    # (k > 1); a fit close to 1 is noise, and Newton's step is safer
                    if k_fit < 1.0 or k_fit > 1.3:
                        k = min(max(k_fit, 0.5), 4.0)
            est = lo + k * d2
            if np.isfinite(est):
                if est - lo < 3 * tol:
                    # close: aim just past the root, or just below hi, to close the bracket
                    est = est + 0.5 * tol
                    if est > hi - 0.45 * tol:
                        est = hi - 0.95 * tol
                if lo < est < hi:
                    x = est
        if x is None:
            # the feasible side's model overshoots: the infeasible side's step, where it
            # lands in the bracket's upper half (a margin flat beyond the boundary, as
            # an SDP's often is, gives a long step that says little), or halve
            x = back_step(0.5)
        if x is None:
            x = 0.5 * (lo + hi)
        x = min(max(x, lo + 0.45 * tol), hi - 0.45 * tol)
        if not lo < x < hi:
            break
        advance(x)
    return result()


def search_from_guess(search, hi, guess=None) -> ModeCertificate:
    """``search(lo, hi)`` (a :func:`max_alpha` run in ``[lo, hi]``) started at ``guess``.

    ``guess`` is a rate, or a sequence of rates tried from the largest down, likely to be
    certified: the first that is starts the bracket, which saves solves (a narrow bracket
    below ``hi``).  One found infeasible costs its solve (a solver failure there, the
    search of the bracket above it) and becomes the top of the brackets after it: nothing
    above it is searched, so the result stays a certified rate, at worst a lower one where
    feasibility is not monotone.  After the last, the search runs from 0.  Guesses outside
    ``(0, hi)`` and not finite are ignored; the solves and solver failures of every
    attempt are counted in the result.
    """
    guesses = [] if guess is None else np.atleast_1d(np.asarray(guess, float)).tolist()
    guesses = [g for g in guesses if np.isfinite(g)]  # NaN would break the order
    solves = failures = 0
    top = float(hi)
    for g in sorted(guesses, reverse=True):
        if not 0 < g < top:
            continue
        first = search(float(g), top)
        solves += first.n_solves
        failures += first.solver_failures
        if first.alpha is not None:
            first.n_solves, first.solver_failures = solves, failures
            return first
        top = float(g)
    again = search(0.0, top)
    again.n_solves += solves
    again.solver_failures += failures
    return again
