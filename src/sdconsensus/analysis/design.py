"""Gain design: the gains ``(k_p, k_d)`` with the best valid certified network rate.

For a graph, a maximal sampling interval τ̄, a protocol variant and one or more valid
certificate families, :func:`design_gains` maximises the certified network decay rate
``α(k_p, k_d)`` (1/s; the minimum over the non-consensus modes) over a box of gains:

1. a coarse grid, log-spaced in both gains (the *landscape*, kept for a figure);
2. a local refinement from the best grid points (the best local maxima of the grid,
   ``starts`` of them): bounded Nelder-Mead in ``(ln k_p, ln k_d)`` from a simplex of half
   a grid cell, restarted from its end with a simplex half as large while a restart
   still gains more than ``tol/2`` (at most ``max_restarts`` times).

The certified rate is the minimum of the modes' rates, so it has sharp ridges where two
modes cross (and cliffs where a mode stops being certified), and at the bisection
tolerance ``tol`` it is noisy.  Nelder-Mead needs no derivatives and its simplex
stretches along a ridge (a compass search stalls on one: on the paper's example with the
lifted family it stopped 0.01/s below what Nelder-Mead finds); the restarts undo a
simplex that collapsed early.  The result is the best point *certified* anywhere in the
design, never a point the optimiser merely reports or interpolates.  A point where some
mode is not certified (including through solver failures, which the engine never counts
as certificates) has no rate, enters the optimiser as a penalty, and is never an optimum.

Every gain point compiles one family per method and re-uses it for all modes
(:func:`certify.network_max_alpha`, with the modes in order of a cheap constant-sampling
bound).  Each mode obeys ``ẏ = A y + c B y(t_k)`` with ``(A, B)`` from
:func:`modes.system_matrices` and ``c`` from :func:`modes.mode_parameter`.  With several
methods each mode takes the best of them (modes are certified independently, as in
:func:`certify.best_over_methods`).  Only valid methods (:func:`families.is_valid`) are
accepted: the printed LMI has no proof and is never a design result.

At the optimum and at the comparison gains (default the paper's ``(1, 2)``) the exact
network upper bound (:func:`bounds.mode_upper_bound`, minimum over modes) is computed too,
so the design reports where its certificate stands against the true rate.  Nothing is
random (the bound's sequence search is seeded) and nothing is cached beyond one call.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np

from sdconsensus import domains, families, graphs, modes
from sdconsensus.analysis import bounds as _bounds
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.engine import DEFAULT_MARGIN

log = logging.getLogger(__name__)

#: the default box of gains (both log-spaced)
DEFAULT_KP_RANGE = (0.1, 10.0)
DEFAULT_KD_RANGE = (0.1, 10.0)
#: points of the coarse grid, (k_p, k_d)
DEFAULT_GRID = (9, 9)
#: the paper's gains, the default comparison
DEFAULT_COMPARE = (1.0, 2.0)
#: Nelder-Mead's simplex tolerance in ln(k) (0.2 % in the gains), and the smallest restart
DEFAULT_MIN_STEP = 2e-3
#: grid local maxima the refinement starts from, and restarts per start
DEFAULT_STARTS = 2
DEFAULT_MAX_RESTARTS = 3
#: the refinement certifies at most this many new gain points
DEFAULT_MAX_EVALUATIONS = 400
#: grid of the constant-sampling bound that only orders the modes (cheap; not reported)
ORDER_GRID = 64

_GRID_SIZE = domains.Domain(2, 200, "", "points of the coarse grid per gain", integer=True)
_MIN_STEP = domains.Domain(1e-6, 1.0, "", "refinement step in ln(gain)")
_STARTS = domains.Domain(1, 50, "", "starting points of the refinement", integer=True)
_RESTARTS = domains.Domain(0, 50, "", "restarts of the refinement per start", integer=True)
_MAX_EVALS = domains.Domain(0, 100000, "", "gain points certified by the refinement",
                            integer=True)



@dataclasses.dataclass(frozen=True)
class NetworkRate:
    """The certified network rate at one gain point.

    Attributes
    ----------
    kp, kd : float
        The gains.
    alpha : float or None
        Certified network decay rate (1/s), the minimum over modes; ``None`` when some
        mode is not certified (not even α = 0, or only through solver failures).
    binding_lambda : float or None
        The eigenvalue of ``W`` whose mode attains ``alpha`` (or, when ``alpha`` is
        ``None``, the first mode found uncertified).
    binding_method : str or None
        The method certifying the binding mode.
    n_solves, solver_failures : int
        Conic solves and solver failures spent at this point.
    """

    kp: float
    kd: float
    alpha: float | None
    binding_lambda: float | None
    binding_method: str | None
    n_solves: int
    solver_failures: int


@dataclasses.dataclass(frozen=True)
class NetworkBound:
    """The exact network upper bound at one gain point (no certificate can exceed it).

    Attributes
    ----------
    upper_bound : float
        Minimum over modes of :func:`bounds.mode_upper_bound` (1/s).
    binding_lambda : float
        The eigenvalue whose mode attains it.
    worst_sequence : str
        The sampling sequence attaining it (:func:`bounds.format_sequence`, s).
    """

    upper_bound: float
    binding_lambda: float
    worst_sequence: str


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
        Their certified network rate (1/s).
    binding_lambda : float or None
        Eigenvalue of the mode that binds ``alpha``.
    method : str or None
        The method that certifies the binding mode.
    upper_bound : NetworkBound or None
        Exact network upper bound at ``(kp, kd)``.
    consistent : bool or None
        ``alpha ≤ upper_bound + certify.DEFAULT_SOUNDNESS_TOL`` (``None`` if nothing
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
        Gain points certified (grid + refinement + comparison).
    n_solves, solver_failures : int
        Conic solves and solver failures in all of them.
    wall_time : float
        Wall time of the whole design (s), bounds included.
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

    def to_dict(self) -> dict:
        """JSON-ready: arrays as lists (NaN as ``None``), records as dicts."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, (NetworkRate, NetworkBound)):
                v = dataclasses.asdict(v)
            elif isinstance(v, np.ndarray):
                v = np.where(np.isnan(v), None, v).tolist() if v.dtype.kind == "f" else v.tolist()
            elif f.name == "path":
                v = [list(p) for p in v]
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        return out


# -- inputs ------------------------------------------------------------------------
def _eigenvalues(graph):
    """``(name, eigenvalues of W)`` from a spec, a :class:`graphs.Graph` or an array."""
    if isinstance(graph, str):
        g = graphs.from_spec(graph)
        return g.name, graphs.spectrum(g.adjacency).eigenvalues
    if isinstance(graph, graphs.Graph):
        return graph.name, graphs.spectrum(graph.adjacency).eigenvalues
    try:
        lam = np.asarray(graph, dtype=float)
    except (TypeError, ValueError):
        raise domains.DomainError(f"graph: {graph!r} is neither a graph spec, a Graph nor "
                                  "an array of eigenvalues") from None
    if lam.ndim != 1 or lam.size < 2:
        raise domains.DomainError(f"graph: eigenvalues of shape {lam.shape}, expected all n "
                                  "eigenvalues of W (n >= 2) in one row")
    for x in lam:
        domains.check("lambda", x, "graph eigenvalue")
    if abs(lam.max() - 1.0) > 1e-9:
        raise domains.DomainError(f"graph: the largest eigenvalue is {lam.max()!r}, expected "
                                  "lambda_1 = 1 among all n eigenvalues of W")
    return None, lam


def _methods(methods):
    names = (methods,) if isinstance(methods, str) else tuple(methods)
    if not names:
        raise domains.DomainError("methods: empty, expected one or more of "
                                  f"{families.VALID_METHODS}")
    out = []
    for m in names:
        if m not in families.METHODS:
            raise domains.DomainError(f"methods: {m!r} is not a method, expected one of "
                                      f"{families.VALID_METHODS}")
        if not families.is_valid(m):
            raise domains.DomainError(f"methods: {m!r} has no proof (its certificates are no "
                                      f"results), use one of {families.VALID_METHODS}")
        if m not in out:
            out.append(m)
    return tuple(out)


def _gain_range(value, name):
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise domains.DomainError(f"{name}: {value!r} is not a pair (low, high)") from None
    lo = domains.check("gain", lo, f"{name} low end")
    hi = domains.check("gain", hi, f"{name} high end")
    if not lo < hi:
        raise domains.DomainError(f"{name}: low end {lo:g} is not below high end {hi:g}")
    return lo, hi


def _grid_shape(grid):
    if isinstance(grid, (int, np.integer, str, float)):
        grid = (grid, grid)
    try:
        a, b = grid
    except (TypeError, ValueError):
        raise domains.DomainError(f"grid: {grid!r} is neither a size nor a pair of sizes "
                                  "(n_kp, n_kd)") from None
    return _GRID_SIZE.check(a, "grid (k_p points)"), _GRID_SIZE.check(b, "grid (k_d points)")


def _gains(pair, name):
    try:
        kp, kd = pair
    except (TypeError, ValueError):
        raise domains.DomainError(f"{name}: {pair!r} is not a pair (kp, kd)") from None
    return domains.check("gain", kp, f"{name} kp"), domains.check("gain", kd, f"{name} kd")


# -- one gain point ----------------------------------------------------------------
class _BestOf:
    """Several compiled families as one: each mode takes the best certificate of any.

    Presents the ``max_alpha(c, tol, alpha_max)`` interface that
    :func:`certify.network_max_alpha` calls; a method that reaches ``alpha_max`` (the
    network value so far) ends the mode's search.
    """

    def __init__(self, fams):
        self.fams = fams  # {method: family}

    def max_alpha(self, c, tol=1e-4, alpha_max=None):
        best, best_method, solves, failures = None, None, 0, 0
        for name, fam in self.fams.items():
            res = fam.max_alpha(c, tol=tol, alpha_max=alpha_max)
            solves += res.n_solves
            failures += res.solver_failures
            if res.alpha is not None and (best is None or res.alpha > best.alpha):
                best, best_method = res, name
            if best is not None and alpha_max is not None and best.alpha >= alpha_max - tol:
                break
        return _ModeResult(None if best is None else best.alpha, best_method, solves, failures)


@dataclasses.dataclass
class _ModeResult:
    alpha: float | None
    method: str | None
    n_solves: int
    solver_failures: int


class _Evaluator:
    """Certified network rates at gain points, memoised for one design (in memory)."""

    def __init__(self, lams, tau_bar, variant, methods, tol, options):
        self.eigenvalues = np.asarray(lams, float)
        self.lams, _ = modes.distinct_modes(lams)
        if self.lams.size == 0:
            raise domains.DomainError("graph: no non-consensus mode to certify")
        self.params = np.array([float(modes.mode_parameter(variant, lam)) for lam in self.lams])
        self.tau_bar, self.variant, self.methods, self.tol = tau_bar, variant, methods, tol
        self.options = options
        self.memo = {}
        self.n_evaluations = self.n_solves = self.solver_failures = 0

    def __call__(self, kp, kd) -> NetworkRate:
        key = (round(math.log(kp), 12), round(math.log(kd), 12))
        if key in self.memo:
            return self.memo[key]
        A, B = modes.system_matrices(kp, kd, self.variant)
        opts = dict(self.options)
        h_min = opts["h_min"]
        fams = {m: families.make(m, A, B, self.tau_bar, **opts) for m in self.methods}
        # the order of the modes only saves solves (the weakest mode first)
        order_bounds = [_bounds.constant_sampling_bound(A, c * B, self.tau_bar, n_grid=ORDER_GRID,
                                                        refine=False, h_min=h_min).upper_bound
                        for c in self.params]
        order_bounds = np.nan_to_num(np.asarray(order_bounds, float), nan=np.inf)
        seen = []
        alpha, binding_c = certify.network_max_alpha(_BestOf(fams), self.params, order_bounds,
                                                     tol=self.tol, on_mode=seen.append)
        solves = sum(r.n_solves for r in seen)
        failures = sum(r.solver_failures for r in seen)
        lam, method = None, None
        if binding_c is not None:
            k = int(np.argmin(np.abs(self.params - binding_c)))
            lam = float(self.lams[k])
            if alpha is not None:
                # network_max_alpha keeps the first mode that attains the minimum
                method = next((r.method for r in seen if r.alpha == alpha), None)
        out = NetworkRate(float(kp), float(kd), None if alpha is None else float(alpha), lam,
                          method, int(solves), int(failures))
        self.memo[key] = out
        self.n_evaluations += 1
        self.n_solves += solves
        self.solver_failures += failures
        return out


def _check_options(tau_bar, tol, h_min, margin):
    tau_bar = domains.check("tau_bar", tau_bar, "tau_bar")
    tol = domains.check("tol", tol, "tol")
    h_min = domains.check("h_min", h_min, "h_min")
    if not h_min < tau_bar:
        raise domains.DomainError(f"h_min: {h_min!r} is not below tau_bar = {tau_bar!r}")
    margin = domains.check("margin", margin, "margin")
    return tau_bar, tol, h_min, margin


def _check_variant(variant):
    try:
        modes.system_matrices(1.0, 1.0, variant)
    except ValueError as exc:
        raise domains.DomainError(f"variant: {exc}") from None
    return variant


def network_rate(graph, kp, kd, tau_bar, variant="full", methods="derived", tol=1e-4, *,
                 margin=DEFAULT_MARGIN, backend="clarabel", cells=None, order=None,
                 h_min=0.0) -> NetworkRate:
    """Certified network decay rate at one gain point.

    Parameters
    ----------
    graph : str, graphs.Graph or array_like, shape (n,)
        A graph spec (``"paper"``), a graph, or all ``n`` eigenvalues of ``W``
        (including ``λ_1 = 1``).
    kp, kd : float
        Gains, in the ``gain`` domain.
    tau_bar : float
        Maximal sampling interval (s).
    variant : str
        A protocol variant of :func:`modes.system_matrices`.
    methods : str or sequence of str
        Valid certificate families; each mode takes the best of them.
    tol : float
        Bisection tolerance (1/s).
    margin, backend, cells, order, h_min
        As in :func:`families.make` (``h_min`` in s).

    Returns
    -------
    NetworkRate

    Raises
    ------
    sdconsensus.domains.DomainError
        (a ``ValueError``) for an input outside its domain or an invalid method.
    """
    _, lams = _eigenvalues(graph)
    tau_bar, tol, h_min, margin = _check_options(tau_bar, tol, h_min, margin)
    kp, kd = _gains((kp, kd), "gains")
    ev = _Evaluator(lams, tau_bar, _check_variant(variant), _methods(methods), tol,
                    dict(margin=margin, backend=backend, cells=cells, order=order, h_min=h_min))
    return ev(kp, kd)


def network_bound(graph, kp, kd, tau_bar, variant="full", search=None,
                  h_min=0.0) -> NetworkBound:
    """Exact network upper bound at one gain point: the minimum over modes.

    Parameters
    ----------
    graph, kp, kd, tau_bar, variant
        As in :func:`network_rate` (τ̄ in s).
    search : dict, optional
        Keyword arguments of :func:`bounds.mode_upper_bound` (``n_grid``,
        ``sequence_length``, ``sequence_grid``, ``search_length``, ``search_starts``,
        ``seed``); default :data:`bounds.DEFAULT_SEARCH` (what the pipeline uses,
        about 0.1 s per mode).
    h_min : float
        Smallest admissible interval (s).

    Returns
    -------
    NetworkBound
        ``upper_bound`` in 1/s.
    """
    _, lams = _eigenvalues(graph)
    tau_bar = domains.check("tau_bar", tau_bar, "tau_bar")
    h_min = domains.check("h_min", h_min, "h_min")
    if not h_min < tau_bar:
        raise domains.DomainError(f"h_min: {h_min!r} is not below tau_bar = {tau_bar!r}")
    kp, kd = _gains((kp, kd), "gains")
    return _network_bound(lams, kp, kd, tau_bar, _check_variant(variant), search, h_min)


def _network_bound(eigenvalues, kp, kd, tau_bar, variant, search, h_min):
    """The smallest of the modes' bounds (:func:`certify.bound_modes_table`)."""
    search = dict(_bounds.DEFAULT_SEARCH if search is None else search)
    rows = certify.bound_modes_table(None, eigenvalues, [kp], [kd], [tau_bar], variant,
                                     h_min=h_min, **search)
    # the first of equal bounds, as a strict comparison over the modes in order keeps it
    b = min(rows, key=lambda r: r["upper_bound"])
    return NetworkBound(float(b["upper_bound"]), float(b["lambda"]), b["worst_sequence"])


# -- the design --------------------------------------------------------------------
def _fmt(alpha):
    return "not certified" if alpha is None else f"{alpha:.6g}"


def _grid_starts(land, count):
    """Up to ``count`` cells ``(i, j)`` of the landscape: local maxima, best first.

    A cell qualifies if no certified 8-neighbour is larger and it is no neighbour of a
    cell already taken (a plateau gives one start, not many).  Ties go to the first cell
    in row-major order.
    """
    finite = np.argwhere(np.isfinite(land))
    order = sorted(map(tuple, finite), key=lambda ij: (-land[ij], ij))
    taken = []
    for i, j in order:
        if len(taken) >= count:
            break
        nb = land[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
        if np.nanmax(nb) > land[i, j]:
            continue
        if any(abs(i - a) <= 1 and abs(j - b) <= 1 for a, b in taken):
            continue
        taken.append((int(i), int(j)))
    return taken


def _nelder_mead(ev, x0, step, box, xatol, tol, budget, on_point):
    """One bounded Nelder-Mead run on ``−α(e^u)`` from ``x0`` (ln gains); its best point.

    The initial simplex is ``x0`` and ``x0 + step_k e_k`` (mirrored at the box).  An
    uncertified point scores ``+1`` (every certified one scores ``−α ≤ 0``).
    """
    from scipy.optimize import minimize

    lo, hi = box
    x0 = np.clip(np.asarray(x0, float), lo, hi)
    simplex = [x0]
    for k in range(2):
        e = np.zeros(2)
        e[k] = step[k]
        v = x0 + e if x0[k] + e[k] <= hi[k] else x0 - e
        simplex.append(np.clip(v, lo, hi))
    maxfev = budget - ev.n_evaluations
    if maxfev <= 0:
        return x0

    def f(u):
        r = ev(float(np.exp(u[0])), float(np.exp(u[1])))
        on_point(r)
        return 1.0 if r.alpha is None else -r.alpha

    res = minimize(f, x0, method="Nelder-Mead", bounds=list(zip(lo, hi, strict=True)),
                   options=dict(initial_simplex=np.array(simplex), xatol=xatol,
                                fatol=0.5 * tol, maxfev=int(maxfev)))
    return np.clip(res.x, lo, hi)


def _better(a, b):
    """Whether rate ``a`` is strictly better than ``b`` (``None``: not certified)."""
    return a is not None and (b is None or a > b)


def design_gains(graph, tau_bar, variant="full", methods="derived", *,
                 kp_range=DEFAULT_KP_RANGE, kd_range=DEFAULT_KD_RANGE, grid=DEFAULT_GRID,
                 tol=1e-4, compare=DEFAULT_COMPARE, refine=True, starts=DEFAULT_STARTS,
                 max_restarts=DEFAULT_MAX_RESTARTS, min_step=DEFAULT_MIN_STEP,
                 max_evaluations=DEFAULT_MAX_EVALUATIONS, bound_search=None,
                 margin=DEFAULT_MARGIN, backend="clarabel", cells=None, order=None,
                 h_min=0.0, progress=None) -> GainDesign:
    """Gains ``(k_p, k_d)`` with the best valid certified network rate in a box.

    Parameters
    ----------
    graph : str, graphs.Graph or array_like, shape (n,)
        A graph spec (``"paper"``), a graph, or all ``n`` eigenvalues of ``W``
        (including ``λ_1 = 1``).
    tau_bar : float
        Maximal sampling interval (s).
    variant : str
        A protocol variant of :func:`modes.system_matrices`.
    methods : str or sequence of str
        Valid certificate families (``derived``, ``lifted``, ``polar``); with several,
        each mode takes the best of them.  ``printed`` is refused (no proof).
    kp_range, kd_range : (float, float)
        The box searched, ends in the ``gain`` domain, low below high.  The refinement
        stays inside it.
    grid : int or (int, int)
        Points of the coarse log-spaced grid in ``k_p`` and ``k_d`` (2 to 200 each).
    tol : float
        Bisection tolerance of every certified rate (1/s).  Rates closer than ``tol``
        are not told apart reliably.
    compare : (float, float) or None
        Gains to compare with (default the paper's ``(1, 2)``); ``None`` skips them.
    refine : bool
        Refine from the best grid points (Nelder-Mead in ``ln k``, see the module).
    starts : int
        Grid local maxima to refine from, best first (not neighbours of each other).
    max_restarts : int
        Restarts of Nelder-Mead per start (each from the previous end, with a simplex
        half as large; they stop when one gains no more than ``tol/2``).
    min_step : float
        Nelder-Mead's simplex tolerance in ``ln k`` (``2e-3``: 0.2 % in the gains);
        no restart uses a smaller simplex.
    max_evaluations : int
        Most new gain points the refinement certifies (all starts together).
    bound_search : dict, optional
        Options of :func:`bounds.mode_upper_bound` for the exact bounds at the optimum
        and the comparison gains (default :data:`bounds.DEFAULT_SEARCH`).
    margin, backend, cells, order, h_min
        As in :func:`families.make` (``h_min`` in s).
    progress : callable, optional
        Called with one line (str) per grid row and per refinement poll.

    Returns
    -------
    GainDesign
        ``kp``, ``kd`` and ``alpha`` are ``None`` when no grid point is certified.

    Raises
    ------
    sdconsensus.domains.DomainError
        (a ``ValueError``, one line naming the argument) for an input outside its
        domain, an unknown or invalid method, or an unknown variant.
    """
    start = time.perf_counter()
    name, lams = _eigenvalues(graph)
    tau_bar, tol, h_min, margin = _check_options(tau_bar, tol, h_min, margin)
    variant = _check_variant(variant)
    methods = _methods(methods)
    kp_lo, kp_hi = _gain_range(kp_range, "kp_range")
    kd_lo, kd_hi = _gain_range(kd_range, "kd_range")
    n_kp, n_kd = _grid_shape(grid)
    cmp_gains = None if compare is None else _gains(compare, "compare")
    min_step = _MIN_STEP.check(min_step, "min_step")
    starts = _STARTS.check(starts, "starts")
    max_restarts = _RESTARTS.check(max_restarts, "max_restarts")
    max_evaluations = _MAX_EVALS.check(max_evaluations, "max_evaluations")
    if progress is not None and not callable(progress):
        raise domains.DomainError(f"progress: {progress!r} is not callable")
    if bound_search is not None and not isinstance(bound_search, dict):
        raise domains.DomainError(f"bound_search: {bound_search!r} is not a dict of "
                                  "bounds.mode_upper_bound options")
    say = progress or (lambda line: None)
    ev = _Evaluator(lams, tau_bar, variant, methods, tol,
                    dict(margin=margin, backend=backend, cells=cells, order=order, h_min=h_min))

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
            if _better(r.alpha, None if best is None else best.alpha):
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
    if best is not None and refine:
        budget = ev.n_evaluations + max_evaluations
        cell = np.log([kp_hi / kp_lo, kd_hi / kd_lo]) / (np.array([n_kp, n_kd]) - 1)
        box = (np.log([kp_lo, kd_lo]), np.log([kp_hi, kd_hi]))
        state = {"best": best}

        def on_point(r):
            if _better(r.alpha, state["best"].alpha):
                state["best"] = r
                path.append((r.kp, r.kd, r.alpha))

        for s, (i, j) in enumerate(_grid_starts(land, starts)):
            x = np.log([kp_grid[i], kd_grid[j]])
            step = 0.5 * cell
            start_alpha = prev_end = land[i, j]
            for rnd in range(max_restarts + 1):
                if ev.n_evaluations >= budget:
                    break
                runs += 1
                u = _nelder_mead(ev, x, step, box, min_step, tol, budget, on_point)
                r = ev(float(np.exp(u[0])), float(np.exp(u[1])))
                say(f"refine {runs} (start {s + 1}: kp = {kp_grid[i]:.4g}, kd = {kd_grid[j]:.4g}"
                    f", alpha = {start_alpha:.6g}; round {rnd + 1}, simplex {step.max():.3g} in "
                    f"ln k): kp = {r.kp:.5g}, kd = {r.kd:.5g}, alpha = {_fmt(r.alpha)}; best "
                    f"{state['best'].alpha:.6g} ({ev.n_evaluations} points)")
                gained = r.alpha is not None and r.alpha > prev_end + 0.5 * tol
                if rnd > 0 and not gained:
                    break
                prev_end = max(prev_end, r.alpha if r.alpha is not None else -np.inf)
                # restart from this run's end (a fresh simplex undoes a collapsed one)
                x, step = u, 0.5 * step
                if step.max() < min_step:
                    break
        best = state["best"]

    # 3. the comparison gains and the exact bounds
    cmp_rate = cmp_bound = None
    if cmp_gains is not None:
        cmp_rate = ev(*cmp_gains)
        cmp_bound = _network_bound(ev.eigenvalues, *cmp_gains, tau_bar, variant, bound_search,
                                   h_min)
    bound = consistent = None
    if best is not None:
        bound = _network_bound(ev.eigenvalues, best.kp, best.kd, tau_bar, variant,
                               bound_search, h_min)
        consistent = certify.is_consistent(best.alpha, bound.upper_bound)
        if not consistent:
            log.warning("design: certified %.6g at kp=%g kd=%g exceeds the exact bound %.6g",
                        best.alpha, best.kp, best.kd, bound.upper_bound)
    speedup = None
    if best is not None and cmp_rate is not None and cmp_rate.alpha and cmp_rate.alpha > 0:
        speedup = best.alpha / cmp_rate.alpha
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
        solver_failures=ev.solver_failures, wall_time=wall)


def table_row(record) -> dict:
    """One row of the design table from a :meth:`GainDesign.to_dict` record."""
    ub, cmp, cb = record.get("upper_bound") or {}, record.get("compare") or {}, \
        record.get("compare_bound") or {}
    return dict(graph=record.get("graph"), variant=record["variant"],
                tau_bar=record["tau_bar"], methods="+".join(record["methods"]),
                kp=record["kp"], kd=record["kd"], alpha=record["alpha"],
                method=record["method"], binding_lambda=record["binding_lambda"],
                upper_bound=ub.get("upper_bound"), bound_lambda=ub.get("binding_lambda"),
                consistent=record["consistent"], compare_kp=cmp.get("kp"),
                compare_kd=cmp.get("kd"), compare_alpha=cmp.get("alpha"),
                compare_bound=cb.get("upper_bound"), speedup=record["speedup"],
                gain_points=record["n_evaluations"], solver_failures=record["solver_failures"],
                at_box_edge=_at_edge(record))


def _at_edge(record):
    """Whether the designed gains lie on the search box's boundary (within 1 %)."""
    if record["kp"] is None:
        return None
    kp, kd = record["kp_grid"], record["kd_grid"]
    return bool(any(abs(math.log(v / e)) < 0.01 for v, ends in
                    ((record["kp"], (kp[0], kp[-1])), (record["kd"], (kd[0], kd[-1])))
                    for e in ends))
