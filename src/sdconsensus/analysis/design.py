"""Gain design: the gains ``(k_p, k_d)`` with the best valid certified network rate.

For a graph, a maximal sampling interval τ̄, a protocol variant and one or more valid
certificate families, :func:`design_gains` maximises the certified network decay rate
``α(k_p, k_d)`` (1/s; the minimum over the non-consensus modes, from
:mod:`sdconsensus.analysis.network_rate`) over a box of gains:

1. a coarse grid, log-spaced in both gains (the *landscape*, kept for a figure);
2. a local refinement from the best grid points (the best local maxima of the grid,
   ``starts`` of them): bounded Nelder-Mead in ``(ln k_p, ln k_d)`` from a simplex of half
   a grid cell, restarted from its end with a simplex half as large while a restart
   still gains more than ``tol/2`` (at most ``max_restarts`` times).  A start within half
   a grid cell of where an earlier start's refinement ended is taken to lie in that
   optimum's basin and is skipped (a heuristic, like the choice of starts itself: every
   reported point is certified either way).

The certified rate is the minimum of the modes' rates, so it has sharp ridges where two
modes cross (and cliffs where a mode stops being certified), and at the bisection
tolerance ``tol`` it is noisy.  Nelder-Mead needs no derivatives and its simplex
stretches along a ridge (a compass search stalls on one: on the paper's example with the
lifted family it stopped 0.01/s below what Nelder-Mead finds); the restarts undo a
simplex that collapsed early.  The result is the best point *certified* anywhere in the
design, never a point the optimiser merely reports or interpolates.  A point where some
mode is not certified has no rate, enters the optimiser as a penalty, and is never an
optimum of the certificate search (the polish, below, judges points by their tight rate,
which may certify a point that the cheap certificates do not).

At the optimum and at the comparison gains (default the paper's ``(1, 2)``) the exact
network upper bound (:func:`network_rate.network_bound`, the minimum over modes of
:func:`bounds.mode_upper_bound`) is computed too, so the design reports where its
certificate stands against the true rate.  Both points are then judged on the same
footing, the tight one: their brackets are refined (:func:`refinement.refine_network`,
polar certificates included) to the bracket target, and ``tight_speedup`` compares the
refined lower sides.  A design whose cheap certificate looks better than the paper's
gains can be slower in truth, where the cheap certificates are loose.  So when the
designed gains' bracket needed refining, or the compared gains are faster on the tight
footing, a last step polishes the *tight rate* itself (the refined lower side, a proved
certificate; :mod:`sdconsensus.analysis.design_tight`): one bounded Nelder–Mead run of at
most ``polish`` points from the better of the two, with a simplex of a quarter grid
cell.  The best point on the tight footing is then the proposal (``proposed_by`` says
which step found it).  Nothing is random (the bound's sequence search is seeded) and
nothing is cached beyond one call.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np

from sdconsensus import domains
from sdconsensus.analysis import mode_tables
from sdconsensus.analysis.design_search import (
    better,
    fmt_rate,
    grid_starts,
    keep_best,
    nelder_mead,
)
from sdconsensus.analysis.design_tight import (
    TightEvaluator,
    needs_polish,
    polish_tight_rate,
    tight_bracket,
)
from sdconsensus.analysis.network_rate import (
    NetworkBound,
    NetworkRate,
    RateEvaluator,
    bound_over_modes,
    check_variant,
    graph_eigenvalues,
)
from sdconsensus.settings import (
    BracketSettings,
    CertificationSettings,
    DesignSettings,
    SearchSettings,
)

log = logging.getLogger(__name__)

@dataclasses.dataclass(frozen=True)
class GainDesign:
    """The result of :func:`design_gains`.

    Attributes
    ----------
    graph : str or None
        The graph spec (``None`` when eigenvalues were given).
    tau_bar : float
        Maximal sampling interval (s).
    variant : str
    methods : tuple of str
        The valid methods searched (each mode takes the best of them).
    tol : float
        Bisection tolerance of every certified rate (1/s).
    kp, kd : float or None
        The designed gains (``None`` if no grid point was certified).
    alpha : float or None
        Their cheap certified network rate (1/s; the methods').  A proposal of the
        polish (``proposed_by``) is judged by ``tight`` instead: its cheap rate may be
        lower, or ``None`` where only the tight footing certifies it.
    binding_lambda : float or None
        Eigenvalue of the mode that binds ``alpha``.
    method : str or None
        The method that certifies the binding mode.
    upper_bound : NetworkBound or None
        Exact network upper bound at ``(kp, kd)``.
    consistent : bool or None
        ``alpha ≤ upper_bound + mode_tables.DEFAULT_SOUNDNESS_TOL`` (``None`` if nothing
        was certified); ``False`` would mean an unsound certificate.
    compare : NetworkRate or None
        The certified rate at the comparison gains.
    compare_bound : NetworkBound or None
        The exact network upper bound at the comparison gains.
    speedup : float or None
        ``alpha / compare.alpha`` (``None`` unless both are certified and the
        comparison rate is positive).
    kp_grid, kd_grid : ndarray, shape (n_kp,), (n_kd,)
        The coarse grid.
    landscape : ndarray, shape (n_kp, n_kd)
        Certified network rate (1/s) at ``(kp_grid[i], kd_grid[j])``, NaN where not
        certified.
    path : tuple of (kp, kd, alpha)
        The refinement's accepted points, from the best grid point to the optimum.
    refine_runs : int
        Nelder-Mead runs of the refinement (each a line of ``progress``).
    n_evaluations : int
        Gain points certified (grid + refinement + comparison + polish).
    n_solves, solver_failures : int
        Conic solves and solver failures in all of them.
    wall_time : float
        Wall time of the whole design (s), bounds included.
    tight, compare_tight : dict or None
        The refined bracket at the designed and at the comparison gains: ``lower``,
        ``lower_method``, ``upper``, ``width``, ``refined``
        (:class:`refinement.Bracket`).
    tight_speedup : float or None
        ``tight["lower"] / compare_tight["lower"]``: the speed-up on the tight footing.
    box : ((float, float), (float, float))
        The final search box ``((kp_lo, kp_hi), (kd_lo, kd_hi))``.
    widened : int
        How often the box was widened because the optimum lay on its edge.
    proposed_by : str
        ``"certificate search"`` (the optimum of the cheap certificates) or ``"tight
        polish"`` (the best tight rate found by the polish, which may be the compared
        gains themselves).
    polish : tuple of (kp, kd, tight rate)
        The polish's accepted points, from its start (empty: no polish).
    polish_evaluations : int
        Gain points evaluated on the tight footing by the polish.
    """

    graph: str | None
    tau_bar: float
    variant: str
    methods: tuple
    tol: float
    kp: float | None
    kd: float | None
    alpha: float | None
    binding_lambda: float | None
    method: str | None
    upper_bound: NetworkBound | None
    consistent: bool | None
    compare: NetworkRate | None
    compare_bound: NetworkBound | None
    speedup: float | None
    kp_grid: np.ndarray
    kd_grid: np.ndarray
    landscape: np.ndarray
    path: tuple
    refine_runs: int
    n_evaluations: int
    n_solves: int
    solver_failures: int
    wall_time: float
    tight: dict | None = None
    compare_tight: dict | None = None
    tight_speedup: float | None = None
    box: tuple | None = None
    widened: int = 0
    proposed_by: str = "certificate search"
    polish: tuple = ()
    polish_evaluations: int = 0

    def to_dict(self) -> dict:
        """JSON-ready: arrays as lists (NaN as ``None``), records as dicts."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, (NetworkRate, NetworkBound)):
                v = dataclasses.asdict(v)
            elif isinstance(v, np.ndarray):
                v = np.where(np.isnan(v), None, v).tolist() if v.dtype.kind == "f" else v.tolist()
            elif f.name in ("path", "polish"):
                v = [list(p) for p in v]
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        return out


# -- the design --------------------------------------------------------------------
def design_gains(graph, variant="full", design: DesignSettings | None = None,
                 certification: CertificationSettings | None = None,
                 search: SearchSettings | None = None, progress=None,
                 bracket: BracketSettings | None = None) -> GainDesign:
    """Gains ``(k_p, k_d)`` with the best valid certified network rate in a box.

    Parameters
    ----------
    graph : str, graphs.Graph or array_like, shape (n,)
        A graph spec (``"paper"``), a graph, or all ``n`` eigenvalues of ``W``
        (including ``λ_1 = 1``).
    variant : str
        A protocol variant of :func:`modes.system_matrices`.
    design : DesignSettings, optional
        τ̄ (s), the valid methods (with several, each mode takes the best of them), the
        box and its coarse log-spaced grid, the comparison gains (``None`` skips them)
        and the refinement's options (see the module); default ``DesignSettings()``.
    certification : CertificationSettings, optional
        How every rate is certified: its tolerance (1/s; rates closer than it are not
        told apart reliably), margin, backend, the families' options and ``h_min`` (s);
        default ``CertificationSettings()``.
    search : SearchSettings, optional
        The sequences of the exact bounds at the optimum and the comparison gains
        (default ``SearchSettings()``); its ``h_min`` must be the certification's.
    progress : callable, optional
        Called with one line (str) per grid row, per refinement poll and per point of
        the polish.
    bracket : BracketSettings, optional
        The target and budget of the tight comparison and of the polish's brackets
        (default ``BracketSettings()``).  The polish runs with ``design.refine`` off too;
        ``design.polish = 0`` turns it off.

    Returns
    -------
    GainDesign
        ``kp``, ``kd`` and ``alpha`` are ``None`` when no grid point is certified.

    Raises
    ------
    sdconsensus.domains.DomainError
        (a ``ValueError``, one line naming the argument) for an input outside its
        domain, settings of the wrong kind, or an unknown variant (the settings
        objects check their own fields when they are made).
    """
    start = time.perf_counter()
    d = DesignSettings() if design is None else design
    c = CertificationSettings() if certification is None else certification
    search = SearchSettings(h_min=c.h_min) if search is None else search
    for name, value, cls in (("design", d, DesignSettings),
                             ("certification", c, CertificationSettings),
                             ("search", search, SearchSettings)):
        if not isinstance(value, cls):
            raise domains.DomainError(f"{name}: {value!r} is not a {cls.__name__}")
    search = SearchSettings.matching(c, search)
    name, lams = graph_eigenvalues(graph)
    tau_bar, tol, methods = d.tau_bar, c.tol, d.methods
    domains.check_h_min(c.h_min, tau_bar)
    variant = check_variant(variant)
    (kp_lo, kp_hi), (kd_lo, kd_hi), (n_kp, n_kd) = d.kp_range, d.kd_range, d.grid
    cmp_gains = d.compare
    if progress is not None and not callable(progress):
        raise domains.DomainError(f"progress: {progress!r} is not callable")
    say = progress or (lambda line: None)
    ev = RateEvaluator(lams, tau_bar, variant, methods, c)

    # 1. the coarse grid
    kp_grid = np.geomspace(kp_lo, kp_hi, n_kp)
    kd_grid = np.geomspace(kd_lo, kd_hi, n_kd)
    kp_grid[[0, -1]], kd_grid[[0, -1]] = (kp_lo, kp_hi), (kd_lo, kd_hi)
    land = np.full((n_kp, n_kd), np.nan)
    best = None
    for i, kp in enumerate(kp_grid):
        row_start = time.perf_counter()
        for j, kd in enumerate(kd_grid):
            r = ev(float(kp), float(kd))
            if r.alpha is not None:
                land[i, j] = r.alpha
            if better(r.alpha, None if best is None else best.alpha):
                best = r
        row = land[i]
        top = (f"best {np.nanmax(row):.6g} at kd = {kd_grid[int(np.nanargmax(row))]:.4g}"
               if np.isfinite(row).any() else "nothing certified")
        say(f"grid row {i + 1}/{n_kp} kp = {kp:.4g}: {int(np.isfinite(row).sum())}/{n_kd} "
            f"certified, {top} ({time.perf_counter() - row_start:.2f} s)")

    # 2. refinement: restarted bounded Nelder-Mead in (ln kp, ln kd), inside the box
    path, runs = [], 0
    if best is not None:
        path.append((best.kp, best.kd, best.alpha))
    # one grid cell in (ln kp, ln kd): the refinement's first simplex is half of it
    cell = np.log([kp_hi / kp_lo, kd_hi / kd_lo]) / (np.array([n_kp, n_kd]) - 1)
    if best is not None and d.refine:
        budget = ev.n_evaluations + d.max_evaluations
        box = (np.log([kp_lo, kd_lo]), np.log([kp_hi, kd_hi]))
        state = {"best": best}
        on_point = keep_best(state, path)

        ends = []  # where the earlier starts' refinements ended (ln gains)
        for s, (i, j) in enumerate(grid_starts(land, d.starts)):
            x = np.log([kp_grid[i], kd_grid[j]])
            near = next((e for e in ends if np.all(np.abs(x - e) <= 0.5 * cell)), None)
            if near is not None:
                # within half a grid cell of an optimum already found: taken to be its
                # basin, whose refinement would find that optimum again
                say(f"start {s + 1} (kp = {kp_grid[i]:.4g}, kd = {kd_grid[j]:.4g}) lies within "
                    f"half a grid cell of the refined kp = {np.exp(near[0]):.5g}, kd = "
                    f"{np.exp(near[1]):.5g}: not refined again")
                continue
            step, last = 0.5 * cell, None
            start_alpha = prev_end = land[i, j]
            for rnd in range(d.max_restarts + 1):
                if ev.n_evaluations >= budget:
                    break
                runs += 1
                u = nelder_mead(ev, x, step, box, d.min_step, tol, budget, on_point)
                last = u
                r = ev(float(np.exp(u[0])), float(np.exp(u[1])))
                say(f"refine {runs} (start {s + 1}: kp = {kp_grid[i]:.4g}, kd = {kd_grid[j]:.4g}"
                    f", alpha = {start_alpha:.6g}; round {rnd + 1}, simplex {step.max():.3g} in "
                    f"ln k): kp = {r.kp:.5g}, kd = {r.kd:.5g}, alpha = {fmt_rate(r.alpha)}; best "
                    f"{state['best'].alpha:.6g} ({ev.n_evaluations} points)")
                gained = r.alpha is not None and r.alpha > prev_end + 0.5 * tol
                if rnd > 0 and not gained:
                    break
                prev_end = max(prev_end, r.alpha if r.alpha is not None else -np.inf)
                # restart from this run's end (a fresh simplex undoes a collapsed one)
                x, step = u, 0.5 * step
                if step.max() < d.min_step:
                    break
            if last is not None:
                ends.append(np.asarray(last, float))
        best = state["best"]

    # 2b. an optimum on the box's edge: widen the box tenfold on that side, refine on
    box_ranges, widened = [[kp_lo, kp_hi], [kd_lo, kd_hi]], 0
    for _ in range(d.widen if d.refine else 0):
        sides = [] if best is None else edge_sides((best.kp, best.kd), box_ranges)
        if not sides:
            break
        new = _widened(box_ranges, sides)
        if new == box_ranges:
            say("the optimum lies on the box's edge at the gains' domain limit "
                f"[{GAIN_LIMITS[0]:g}, {GAIN_LIMITS[1]:g}]: the box cannot widen")
            break
        box_ranges, widened = new, widened + 1
        say(f"the optimum (kp = {best.kp:.5g}, kd = {best.kd:.5g}) lies on the box's edge: "
            f"the box widens to kp in [{new[0][0]:g}, {new[0][1]:g}], kd in "
            f"[{new[1][0]:g}, {new[1][1]:g}]")
        state = {"best": best}
        on_wide = keep_best(state, path)
        box = (np.log([new[0][0], new[1][0]]), np.log([new[0][1], new[1][1]]))
        x, step = np.log([best.kp, best.kd]), 0.5 * cell
        budget = ev.n_evaluations + d.max_evaluations
        for _rnd in range(d.max_restarts + 1):
            if ev.n_evaluations >= budget or step.max() < d.min_step:
                break
            runs += 1
            before = state["best"].alpha
            x = nelder_mead(ev, x, step, box, d.min_step, tol, budget, on_wide)
            say(f"refine {runs} (widened box): best {state['best'].alpha:.6g} at kp = "
                f"{state['best'].kp:.5g}, kd = {state['best'].kd:.5g} "
                f"({ev.n_evaluations} points)")
            if not state["best"].alpha > before + 0.5 * tol:
                break
            step = 0.5 * step
        best = state["best"]

    # 3. the comparison gains and the exact bounds
    cmp_rate = cmp_bound = None
    if cmp_gains is not None:
        cmp_rate = ev(*cmp_gains)
        cmp_bound = bound_over_modes(ev.eigenvalues, *cmp_gains, tau_bar, variant, search)
    bound = None
    if best is not None:
        bound = bound_over_modes(ev.eigenvalues, best.kp, best.kd, tau_bar, variant, search)

    # 4. both points on the tight footing: their brackets refined
    b = BracketSettings() if bracket is None else bracket
    tight = cmp_tight = tight_speedup = None
    if best is not None:
        tight = tight_bracket(ev, best, bound, b, c, search)
        say(f"tight bracket at the design: {tight}")
    if cmp_rate is not None:
        cmp_tight = tight_bracket(ev, cmp_rate, cmp_bound, b, c, search)
        say(f"tight bracket at the comparison gains: {cmp_tight}")

    # 5. the polish on the tight footing, where the cheap certificates may mislead
    proposed_by, polish, tev = "certificate search", [], TightEvaluator(ev, b, c, search)
    if d.polish and tight is not None and needs_polish(tight, cmp_tight):
        designed = tev.add(best, bound, tight)
        starts = [designed] + ([tev.add(cmp_rate, cmp_bound, cmp_tight)] if cmp_tight else [])
        lo, hi = np.log([r[0] for r in box_ranges]), np.log([r[1] for r in box_ranges])
        top, polish = polish_tight_rate(tev, starts, (lo, hi), 0.25 * cell, d.min_step, tol,
                                        d.polish, say)
        if better(top.alpha, designed.alpha):
            best, bound, tight, proposed_by = top.rate, top.bound, top.bracket, "tight polish"
            same = cmp_gains is not None and (top.kp, top.kd) == (cmp_rate.kp, cmp_rate.kd)
            say(f"the polish proposes kp = {top.kp:.5g}, kd = {top.kd:.5g}: tight rate "
                f"{fmt_rate(top.alpha)} ({top.bracket['lower_method']}) against "
                f"{fmt_rate(designed.alpha)} at the certificate search's optimum"
                + (" (the compared gains themselves)" if same else ""))
        else:
            say("the polish found no better tight rate than the certificate search's optimum")

    # the proposal's cheap certificate against its bound (a polish's proposal that only
    # the tight footing certifies: its tight rate), and against the compared gains
    consistent = speedup = None
    if best is not None:
        claimed = best.alpha if best.alpha is not None else tight["lower"]
        consistent = mode_tables.is_consistent(claimed, bound.upper_bound)
        if not consistent:
            log.warning("design: certified %.6g at kp=%g kd=%g exceeds the exact bound %.6g",
                        claimed, best.kp, best.kd, bound.upper_bound)
        if best.alpha is not None and cmp_rate is not None and cmp_rate.alpha \
                and cmp_rate.alpha > 0:
            speedup = best.alpha / cmp_rate.alpha
    if tight and cmp_tight and tight["lower"] is not None and cmp_tight["lower"]:
        tight_speedup = tight["lower"] / cmp_tight["lower"]
    wall = time.perf_counter() - start
    log.info("design %s tau_bar=%g %s %s: kp=%s kd=%s alpha=%s, %d points, %.1f s",
             name, tau_bar, variant, "+".join(methods), None if best is None else best.kp,
             None if best is None else best.kd, None if best is None else best.alpha,
             ev.n_evaluations, wall)
    return GainDesign(
        graph=name, tau_bar=tau_bar, variant=variant, methods=methods, tol=tol,
        kp=None if best is None else best.kp, kd=None if best is None else best.kd,
        alpha=None if best is None else best.alpha,
        binding_lambda=None if best is None else best.binding_lambda,
        method=None if best is None else best.binding_method,
        upper_bound=bound, consistent=consistent, compare=cmp_rate, compare_bound=cmp_bound,
        speedup=speedup, kp_grid=kp_grid, kd_grid=kd_grid, landscape=land, path=tuple(path),
        refine_runs=runs, n_evaluations=ev.n_evaluations, n_solves=ev.n_solves,
        solver_failures=ev.solver_failures, wall_time=wall, tight=tight,
        compare_tight=cmp_tight, tight_speedup=tight_speedup,
        box=tuple(tuple(float(v) for v in r) for r in box_ranges), widened=widened,
        proposed_by=proposed_by, polish=tuple(polish), polish_evaluations=tev.n_evaluations)


#: the gains' domain (:data:`domains.DOMAINS`): a box never widens beyond it
GAIN_LIMITS = (domains.DOMAINS["gain"].lo, domains.DOMAINS["gain"].hi)


def edge_sides(gains, ranges, rel=0.01):
    """``(gain index, 0 for the low end / 1 for the high end)`` of every box edge the
    gains lie on (within ``rel`` in ``ln k``)."""
    return [(g, side) for g, (v, ends) in enumerate(zip(gains, ranges, strict=True))
            for side, e in enumerate(ends) if abs(math.log(v / e)) < rel]


def _widened(ranges, sides):
    """The box ``ranges`` widened tenfold on ``sides``, within :data:`GAIN_LIMITS`."""
    new = [list(r) for r in ranges]
    for g, side in sides:
        new[g][side] = (min(new[g][side] * 10.0, GAIN_LIMITS[1]) if side
                        else max(new[g][side] / 10.0, GAIN_LIMITS[0]))
    return new
