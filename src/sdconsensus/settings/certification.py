"""The settings of certificates and bounds: how a rate is certified, how the bounds'
sequence search runs, how brackets are judged and refined, and the gain design's search."""

from __future__ import annotations

from dataclasses import dataclass

from sdconsensus import domains
from sdconsensus.settings.base import Settings, setting


@dataclass(frozen=True)
class CertificationSettings(Settings):
    """How a certified decay rate is searched for and accepted.

    Attributes
    ----------
    tol : float
        Bisection tolerance on α (1/s).
    margin : float
        Smallest margin of the conic programme that counts as strictly feasible.
    backend : {"clarabel", "cvxpy"}
        Clarabel through its own API, or the same programme through cvxpy.
    cells : int
        Grid ``h = τ̄ k / cells`` of the lifted certificate's search for ``P``.
    order : int
        Order ``K`` of the polar certificate's trigonometric polynomial.
    h_min : float
        Smallest admissible sampling interval (s); 0 admits every interval in (0, τ̄].
    """

    tol: float = setting("certify", "tol", default=1e-4, domain="tol")
    margin: float = setting("certify", "margin", default=1e-7, domain="margin")
    backend: str = setting("certify", "backend", default="clarabel")
    cells: int = setting("certify", "lifted_cells", default=32, domain="cells")
    order: int = setting("certify", "polar_order", default=8, domain="order")
    h_min: float = setting("h_min", default=0.0, domain="h_min")

    BACKENDS = ("clarabel", "cvxpy")

    def check(self):
        if self.backend not in self.BACKENDS:
            raise domains.DomainError(f"backend: {self.backend!r} is not one of "
                                      f"{', '.join(self.BACKENDS)}")


@dataclass(frozen=True)
class SearchSettings(Settings):
    """The search for slow admissible sampling sequences behind every upper bound.

    Attributes
    ----------
    n_grid : int
        Constant sampling intervals ``h`` in ``(h_min, τ̄]`` tried.
    sequence_length, sequence_grid : int
        Periodic sequences of up to ``sequence_length`` intervals, searched on a grid of
        ``sequence_grid`` points per interval.
    search_length : int
        Longest sequence of the local search that mixes τ̄-long intervals with bursts of
        short ones (0: no such search).
    search_starts : int
        Seeded starting points of that search per length.
    seed : int
        Seed of those starting points.
    h_min : float
        Smallest admissible sampling interval (s).
    """

    n_grid: int = setting("bounds", "n_grid", default=400, domain="n_grid")
    sequence_length: int = setting("bounds", "sequence_length", default=3,
                                   domain="sequence_length", flag="")
    sequence_grid: int = setting("bounds", "sequence_grid", default=24, domain="sequence_grid",
                                 flag="")
    search_length: int = setting("bounds", "search_length", default=8, domain="search_length",
                                 flag="")
    search_starts: int = setting("bounds", "search_starts", default=12, domain="search_starts",
                                 flag="")
    seed: int = setting("bounds", "search_seed", default=1, domain="seed", flag="")
    h_min: float = setting("h_min", default=0.0, domain="h_min")

    @classmethod
    def matching(cls, certification, search=None):
        """``search`` (default: the default search at the certification's ``h_min``),
        checked to admit the same intervals as ``certification``: a bound over other
        sequences than the certificate's would judge it wrongly."""
        search = cls(h_min=certification.h_min) if search is None else search
        if search.h_min != certification.h_min:
            raise domains.DomainError(f"search: h_min = {search.h_min!r} differs from the "
                                      f"certification's h_min = {certification.h_min!r}")
        return search


@dataclass(frozen=True)
class BracketSettings(Settings):
    """How certificates are judged against the bounds.

    Attributes
    ----------
    soundness_tol : float
        A certificate above the best upper bound by more than this (1/s) is inconsistent
        (and unsound, if its method claims a proof).
    target : float
        Relative width ``(upper − lower)/upper`` a bracket is refined down to.
    paper_point : float
        The same target at the paper's operating point (the certificate tables).
    max_order : int
        Highest order of the polar certificate the refinement tries (orders 8, 16, 24,
        32 up to it): the refinement's budget on the lower side.
    paper_order : int
        The same budget at the paper's operating point (the certificate tables).
    search_length, search_starts : int
        The longer burst search the refinement runs on the upper side.
    min_rate : float
        Brackets whose upper bound lies below this rate (1/s) are not refined: near zero
        a relative width says little, and below zero nothing can be certified.
    """

    soundness_tol: float = setting("bounds", "soundness_tol", default=1e-6,
                                   domain="soundness_tol")
    target: float = setting("bracket", "target", default=0.01, domain="bracket_target",
                            flag="")
    paper_point: float = setting("bracket", "paper_point", default=0.001,
                                 domain="bracket_target", flag="")
    max_order: int = setting("bracket", "max_order", default=8, domain="order", flag="")
    paper_order: int = setting("bracket", "paper_order", default=32, domain="order", flag="")
    search_length: int = setting("bracket", "search_length", default=16,
                                 domain="search_length", flag="")
    search_starts: int = setting("bracket", "search_starts", default=24,
                                 domain="search_starts", flag="")
    min_rate: float = setting("bracket", "min_rate", default=0.02, domain="alpha", flag="")


@dataclass(frozen=True)
class DesignSettings(Settings):
    """The search for the gains with the best valid certified network rate.

    The certificates' own settings (tolerance included) travel beside these as a
    :class:`CertificationSettings`, the bounds' as a :class:`SearchSettings`.

    Attributes
    ----------
    tau_bar : float
        Largest sampling interval (s) designed for.
    methods : tuple of str
        Valid certificate families; each mode takes the best of them.
    kp_range, kd_range : (float, float)
        The search box.
    grid : (int, int)
        Coarse log-spaced grid points in k_p and k_d (one number: both).
    compare : (float, float) or None
        Gains to compare with (the paper's); ``None``: no comparison.
    refine : bool
        Refine the best cells by Nelder–Mead in ``ln k``.
    starts, max_restarts, max_evaluations : int
        Refinement starts, restarts per start, and its budget of certified points.
    min_step : float
        Smallest refinement step in ``ln k``.
    widen : int
        Times an optimum on the box's edge widens the box tenfold on that side (within
        the gains' domain) and the refinement continues from it.
    polish : int
        Gain points of the final polish on the tight footing (0: no polish).
    """

    tau_bar: float = setting("design", "tau_bar", default=1.0, domain="tau_bar")
    methods: tuple = setting("design", "methods", default=("derived", "lifted"), flag="method")
    kp_range: tuple = setting("design", "kp_range", default=(0.1, 10.0))
    kd_range: tuple = setting("design", "kd_range", default=(0.1, 10.0))
    grid: tuple = setting("design", "grid", default=(9, 9))
    compare: tuple | None = setting("design", "compare", default=(1.0, 2.0))
    refine: bool = setting(default=True)
    starts: int = setting(default=2, domain="design_starts")
    max_restarts: int = setting(default=3, domain="design_restarts")
    min_step: float = setting(default=2e-3, domain="design_min_step")
    max_evaluations: int = setting(default=400,
                                   domain="design_evaluations")
    widen: int = setting("design", "widen", default=1, domain="design_widen", flag="")
    polish: int = setting("design", "polish", default=24, domain="design_polish")

    def check(self):
        from sdconsensus.families import check_valid_methods

        grid = self.grid
        if isinstance(grid, (int, float, str)):
            grid = (grid, grid)
        checked = dict(
            methods=check_valid_methods(self.methods),
            kp_range=domains.check_range(self.kp_range, "gain", "kp_range"),
            kd_range=domains.check_range(self.kd_range, "gain", "kd_range"),
            grid=domains.check_pair(grid, "design_grid", "grid", ("(k_p points)",
                                                                 "(k_d points)")),
            compare=None if self.compare is None else domains.check_pair(
                self.compare, "gain", "compare"))
        for name, value in checked.items():
            object.__setattr__(self, name, value)
