"""The certified network rate and the exact network bound of a graph at one gain point.

For a graph (its eigenvalues of ``W``), a maximal sampling interval τ̄ (s), a protocol
variant and one or more valid certificate families, :func:`network_rate` certifies the
network decay rate ``α(k_p, k_d)`` (1/s; the minimum over the non-consensus modes) and
:func:`network_bound` computes the exact network upper bound (1/s) no certificate can
exceed.  :mod:`sdconsensus.analysis.design` searches gains with these.

Every gain point compiles one family per method and re-uses it for all modes
(:func:`mode_tables.network_max_alpha`, with the modes in order of a cheap constant-sampling
bound).  Each mode obeys ``ẏ = A y + c B y(t_k)`` with ``(A, B)`` from
:func:`modes.system_matrices` and ``c`` from :func:`modes.mode_parameter`.  With several
methods each mode takes the best of them (modes are certified independently, as in
:func:`mode_tables.best_over_methods`).  Only valid methods (:func:`families.is_valid`) are
accepted: the printed LMI has no proof and is never a design result.  A point where some
mode is not certified (including through solver failures, which the engine never counts
as certificates) has no rate.

The exact network bound is the minimum over modes of :func:`bounds.mode_upper_bound`.
Nothing is random (the bound's sequence search is seeded) and nothing is cached beyond
one :class:`RateEvaluator`.

The input checks here (:func:`graph_eigenvalues`, :func:`check_variant`) are shared
with the design, beside those of the settings objects and of :mod:`sdconsensus.domains`;
each raises a one-line :class:`sdconsensus.domains.DomainError` naming the argument.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from sdconsensus import domains, families, graphs, modes
from sdconsensus.analysis import bounds, mode_tables
from sdconsensus.settings import CertificationSettings, SearchSettings

#: grid of the constant-sampling bound that only orders the modes (cheap; not reported)
ORDER_GRID = 64
#: the order in which a gain point searches its methods: the strong and cheap lifted
#: family first, so that the others search only above its rate (one that cannot beat
#: it costs a solve or two).  Each mode's rate is the best of them in any order, to the
#: search tolerance (``benchmarks/bench_design.py`` times the design)
SEARCH_ORDER = ("lifted", "derived", "polar")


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


# -- inputs ------------------------------------------------------------------------
def graph_eigenvalues(graph):
    """``(name, eigenvalues of W)`` from a spec, a :class:`graphs.Graph` or an array.

    Parameters
    ----------
    graph : str, graphs.Graph or array_like, shape (n,)
        A graph spec, a graph, or all ``n`` eigenvalues of ``W`` (``λ_1 = 1`` among
        them, each in the ``lambda`` domain).

    Returns
    -------
    name : str or None
        The spec (``None`` for eigenvalues).
    eigenvalues : ndarray, shape (n,)
    """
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


# -- one gain point ----------------------------------------------------------------
class _BestOf:
    """Several compiled families as one: each mode takes the best certificate of any.

    Presents the ``max_alpha(c, tol, alpha_max, alpha_min)`` interface that
    :func:`mode_tables.network_max_alpha` calls; a method that reaches ``alpha_max`` (the
    network value so far) ends the mode's search, and each further method searches only
    above the best rate so far (a method that cannot beat it costs one or two solves).
    """

    def __init__(self, fams):
        self.fams = fams  # {method: family}

    def max_alpha(self, c, tol=CertificationSettings.tol, alpha_max=None, alpha_min=0.0):
        best, best_method, solves, failures = None, None, 0, 0
        for name, fam in self.fams.items():
            res = fam.max_alpha(c, tol=tol, alpha_max=alpha_max,
                                alpha_min=alpha_min if best is None else best.alpha)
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


class RateEvaluator:
    """Certified network rates at gain points, memoised for one design (in memory).

    Parameters
    ----------
    lams : array_like, shape (n,)
        All eigenvalues of ``W`` (the consensus mode included; repeated modes are
        certified once).
    tau_bar : float
        Maximal sampling interval (s).
    variant : str
    methods : tuple of str
        Valid methods (:func:`families.check_valid_methods`); each mode takes the best
        of them.
    certification : CertificationSettings
        The families' settings and the bisection tolerance (1/s).

    Calling it with ``(kp, kd)`` returns a :class:`NetworkRate`; ``n_evaluations``,
    ``n_solves`` and ``solver_failures`` count the distinct points certified so far.
    The inputs are taken as checked.
    """

    def __init__(self, lams, tau_bar, variant, methods, certification):
        self.eigenvalues = np.asarray(lams, float)
        self.lams, _ = modes.distinct_modes(lams)
        if self.lams.size == 0:
            raise domains.DomainError("graph: no non-consensus mode to certify")
        self.params = np.array([float(modes.mode_parameter(variant, lam)) for lam in self.lams])
        self.tau_bar, self.variant, self.methods = tau_bar, variant, methods
        self.certification, self.tol = certification, certification.tol
        self.memo = {}
        self.n_evaluations = self.n_solves = self.solver_failures = 0

    def __call__(self, kp, kd) -> NetworkRate:
        key = (round(math.log(kp), 12), round(math.log(kd), 12))
        if key in self.memo:
            return self.memo[key]
        A, B = modes.system_matrices(kp, kd, self.variant)
        h_min = self.certification.h_min
        fams = {m: families.make(m, A, B, self.tau_bar, self.certification)
                for m in sorted(self.methods, key=SEARCH_ORDER.index)}
        # the order of the modes only saves solves (the weakest mode first)
        order_bounds = [bounds.constant_sampling_bound(A, c * B, self.tau_bar, n_grid=ORDER_GRID,
                                                       refine=False, h_min=h_min).upper_bound
                        for c in self.params]
        order_bounds = np.nan_to_num(np.asarray(order_bounds, float), nan=np.inf)
        seen = []
        alpha, binding_c = mode_tables.network_max_alpha(_BestOf(fams), self.params,
                                                         order_bounds, tol=self.tol,
                                                         on_mode=seen.append)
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


def check_variant(variant):
    """``variant`` if :func:`modes.check_variant` accepts it, else a ``DomainError``."""
    try:
        modes.check_variant(variant)
    except ValueError as exc:
        raise domains.DomainError(f"variant: {exc}") from None
    return variant


def network_rate(graph, kp, kd, tau_bar, variant="full", methods="derived",
                 certification: CertificationSettings | None = None) -> NetworkRate:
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
    certification : CertificationSettings, optional
        Tolerance (1/s), margin, backend, the families' options and ``h_min`` (s)
        (default ``CertificationSettings()``).

    Returns
    -------
    NetworkRate

    Raises
    ------
    sdconsensus.domains.DomainError
        (a ``ValueError``) for an input outside its domain or an invalid method.
    """
    c = CertificationSettings() if certification is None else certification
    _, lams = graph_eigenvalues(graph)
    tau_bar = domains.check("tau_bar", tau_bar, "tau_bar")
    domains.check_h_min(c.h_min, tau_bar)
    kp, kd = domains.check_pair((kp, kd), "gain", "gains")
    ev = RateEvaluator(lams, tau_bar, check_variant(variant),
                       families.check_valid_methods(methods), c)
    return ev(kp, kd)


def network_bound(graph, kp, kd, tau_bar, variant="full",
                  search: SearchSettings | None = None) -> NetworkBound:
    """Exact network upper bound at one gain point: the minimum over modes.

    Parameters
    ----------
    graph, kp, kd, tau_bar, variant
        As in :func:`network_rate` (τ̄ in s).
    search : SearchSettings, optional
        The sequences tried by :func:`bounds.mode_upper_bound`, ``h_min`` (s) included
        (default ``SearchSettings()``, what the pipeline uses, about 0.1 s per mode).

    Returns
    -------
    NetworkBound
        ``upper_bound`` in 1/s.
    """
    s = SearchSettings() if search is None else search
    _, lams = graph_eigenvalues(graph)
    tau_bar = domains.check("tau_bar", tau_bar, "tau_bar")
    domains.check_h_min(s.h_min, tau_bar)
    kp, kd = domains.check_pair((kp, kd), "gain", "gains")
    return bound_over_modes(lams, kp, kd, tau_bar, check_variant(variant), s)


def bound_over_modes(eigenvalues, kp, kd, tau_bar, variant,
                     search: SearchSettings) -> NetworkBound:
    """The smallest of the modes' bounds (:func:`mode_tables.bound_modes_table`).

    As :func:`network_bound` with its inputs taken as checked: ``eigenvalues`` all
    eigenvalues of ``W`` (shape (n,)), τ̄ in s.
    """
    rows = mode_tables.bound_modes_table(None, eigenvalues, [kp], [kd], [tau_bar], variant,
                                         search)
    # the first of equal bounds, as a strict comparison over the modes in order keeps it
    b = min(rows, key=lambda r: r["upper_bound"])
    return NetworkBound(float(b["upper_bound"]), float(b["lambda"]), b["worst_sequence"])
