"""Settings objects: the only defaults of the library, the pipeline and the CLI.

Each group of settings that travels together is one frozen dataclass.  It is built by
one function from the validated ``config.yaml`` (:meth:`Settings.from_config`) and by one
from the command line's parsed flags (:meth:`Settings.from_args`); the stages, the library
and the CLI pass it whole instead of its fields one by one.  Every field is checked
against its domain (:data:`sdconsensus.domains.DOMAINS`) when the object is made, so a
bad value is refused with one line naming it, wherever it comes from.

Each field names the config key it is read from (:func:`setting`).  The config schema
(``workflow/schemas/config.schema.yaml``) takes the defaults of those keys from here
(:func:`schema_defaults`, used by :func:`sdconsensus.config.load_schema`), so the two
cannot disagree.

Snakemake passes a settings object to a job as a plain mapping (:meth:`Settings.as_params`),
which is what its ``params:`` compare to decide a rerun; the job entry
(:func:`sdconsensus.stages.run_job`) turns it back into the object by the parameter's name
(:data:`BY_NAME`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from sdconsensus import domains

#: the root seed of every random draw, unless the config or --seed says otherwise
DEFAULT_SEED = 20140601


def setting(*key, default=dataclasses.MISSING, domain=None, flag=None, factory=None):
    """A settings field read from config key ``key`` (a path of names; none: a setting of
    the library and the CLI only).

    ``domain`` names the field's entry of :data:`domains.DOMAINS` (each value of a tuple
    is checked); ``flag`` the parsed command-line flag that sets it (default: the
    field's own name; ``""``: no flag); ``factory`` makes the default when it is not a
    constant.
    """
    meta = {"config": key or None, "domain": domain, "flag": flag}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


class Settings:
    """What every settings class shares: checks on creation, the config and flag builders,
    the mapping form for Snakemake."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            kind = f.metadata.get("domain")
            value = getattr(self, f.name)
            if kind is None or value is None:
                continue
            if isinstance(value, (tuple, list)):
                value = tuple(domains.check(kind, v, f.name) for v in value)
            else:
                value = domains.check(kind, value, f.name)
            object.__setattr__(self, f.name, value)
        self.check()

    def check(self):
        """Conditions between fields (a subclass's); raise :class:`domains.DomainError`."""

    @classmethod
    def from_config(cls, config, **overrides):
        """From a validated config (every key present): each field from its key, unless
        given in ``overrides`` (say the curves' own tolerance)."""
        values = {}
        for f in dataclasses.fields(cls):
            if f.name in overrides:
                values[f.name] = overrides.pop(f.name)
                continue
            node = config
            for k in f.metadata["config"] or ():
                node = node.get(k) if isinstance(node, dict) else None
            if f.metadata["config"] and node is not None:
                values[f.name] = tuple(node) if isinstance(node, list) else node
        if overrides:
            raise TypeError(f"{cls.__name__}: unknown settings {sorted(overrides)}")
        return cls(**values)

    @classmethod
    def from_args(cls, args):
        """From parsed flags: each field from its flag where the command has it and it was
        given a value; the default otherwise."""
        values = {}
        for f in dataclasses.fields(cls):
            flag = f.metadata.get("flag")
            value = None if flag == "" else getattr(args, flag or f.name, None)
            if value is not None:
                values[f.name] = tuple(value) if isinstance(value, list) else value
        return cls(**values)

    def as_params(self) -> dict:
        """The settings as a plain, sorted mapping (tuples as lists), for ``params:``."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {k: list(v) if isinstance(v, tuple) else v for k, v in sorted(out.items())}

    @classmethod
    def from_params(cls, params: dict):
        """The object back from :meth:`as_params`."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(params) - names
        if unknown:
            raise TypeError(f"{cls.__name__}: unknown settings {sorted(unknown)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in params.items()})

    def replace(self, **changes):
        """A copy with ``changes`` (checked like a new object)."""
        return dataclasses.replace(self, **changes)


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
class SimulationSettings(Settings):
    """One seeded simulation of the synchronously sampled protocol.

    Attributes
    ----------
    kp, kd : float
        Gains.
    tau_bar : float
        Largest sampling interval (s).
    horizon : float
        Simulated time (s).
    dense : int
        Output points per sampling interval.
    law : {"uniform", "periodic"}
        Intervals uniform on ``[low, high]``, or all equal to ``high``.
    low, high : float, optional
        The law's bounds (s), ``0 < low ≤ high ≤ τ̄``; default τ̄/10 and τ̄.
    x_range, v_range : (float, float)
        Initial positions (m) and velocities (m/s), uniform on these.
    seed : int
        Root seed (each graph draws from a stream of its own).
    """

    kp: float = setting("simulation", "kp", default=1.0, domain="gain")
    kd: float = setting("simulation", "kd", default=2.0, domain="gain")
    tau_bar: float = setting("simulation", "tau_bar", default=1.0, domain="tau_bar")
    horizon: float = setting("simulation", "horizon", default=20.0, domain="horizon")
    dense: int = setting("simulation", "dense", default=20, domain="dense")
    law: str = setting("simulation", "sampling", "law", default="uniform")
    low: float | None = setting("simulation", "sampling", "low", default=None,
                                domain="interval")
    high: float | None = setting("simulation", "sampling", "high", default=None,
                                 domain="interval")
    x_range: tuple = setting("simulation", "initial", "x", default=(-5.0, 5.0), domain="state")
    v_range: tuple = setting("simulation", "initial", "v", default=(-1.0, 1.0), domain="state")
    seed: int = setting("seed", default=DEFAULT_SEED, domain="seed")

    def check(self):
        from sdconsensus.simulate import SAMPLING_LAWS

        if self.law not in SAMPLING_LAWS:
            raise domains.DomainError(f"law: {self.law!r} is not one of "
                                      f"{', '.join(SAMPLING_LAWS)}")
        _resolve_law_bounds(self)


@dataclass(frozen=True)
class EvidenceSettings(Settings):
    """The Monte Carlo runs behind the decay table (the simulation's gains and law).

    Attributes
    ----------
    kp, kd : float
        Gains.
    tau_bar : float
        Largest sampling interval (s).
    low, high : float, optional
        Bounds of the uniform sampling law (s), ``0 < low ≤ high ≤ τ̄``; default τ̄/10 and τ̄.
    runs : int
        Seeded runs per sampling law.
    horizon : float
        Simulated time of a run (s).
    seed : int
        Root seed.
    """

    kp: float = setting("simulation", "kp", default=SimulationSettings.kp, domain="gain")
    kd: float = setting("simulation", "kd", default=SimulationSettings.kd, domain="gain")
    tau_bar: float = setting("simulation", "tau_bar", default=SimulationSettings.tau_bar,
                             domain="tau_bar")
    low: float | None = setting("simulation", "sampling", "low", default=None,
                                domain="interval")
    high: float | None = setting("simulation", "sampling", "high", default=None,
                                 domain="interval")
    runs: int = setting("evidence", "runs", default=4, domain="runs")
    horizon: float = setting("evidence", "horizon", default=60.0, domain="horizon")
    seed: int = setting("seed", default=DEFAULT_SEED, domain="seed")

    def check(self):
        _resolve_law_bounds(self)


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


def _async_laws() -> tuple:
    from sdconsensus.asynchronous import ASYNC_LAWS

    return tuple(ASYNC_LAWS)


@dataclass(frozen=True)
class AsyncSettings(Settings):
    """Asynchronous exchange: every agent broadcasts at its own instants.

    Attributes
    ----------
    kp, kd : float
        Gains.
    tau_bar : float
        Largest broadcast interval of every agent (s).
    laws : tuple of str
        Per-agent sampling laws of the Monte Carlo runs (default all of them).
    runs : int
        Seeded runs per law.
    horizon : float
        Simulated time of a run (s), at least ``domains.MIN_HORIZON_TAU_BARS`` τ̄.
    low, high : float
        The uniform law's bounds and the fast agents' interval (s).
    tol : float
        Bisection tolerance of the certificate (1/s).
    certify_max_agents : int
        Largest graph the certificate is attempted on (its LMI grows with the agents).
    bound_starts : int
        Random starts of the slowest-schedule search.
    search_budget : int
        Schedules one slowest-schedule search evaluates at most.
    search_h_floor : float
        Smallest broadcast interval the search uses when ``h_min`` is below it (s).
    bracket_tau_bars : tuple of float
        τ̄ of the bracket table (s).
    bracket_h_min : tuple of float
        Minimum broadcast intervals of the bracket table (s); each pair with
        ``h_min ≤ τ̄`` is a row.
    clocked_degree, clocked_pieces : int
        Degree and pieces above ``h_min`` of the clock dependence of the full protocol's
        certificate (``docs/asynchronous.md`` §3b).
    clocked_tol : float
        Bisection tolerance of that certificate (1/s).
    certify : bool
        Whether to attempt the certificate at all.
    seed : int
        Root seed.
    """

    kp: float = setting("asynchronous", "kp", default=1.0, domain="gain")
    kd: float = setting("asynchronous", "kd", default=2.0, domain="gain")
    tau_bar: float = setting("asynchronous", "tau_bar", default=1.0, domain="tau_bar")
    laws: tuple = setting("asynchronous", "laws", factory=_async_laws)
    runs: int = setting("asynchronous", "runs", default=4, domain="runs")
    horizon: float = setting("asynchronous", "horizon", default=60.0, domain="horizon")
    low: float = setting("asynchronous", "low", default=0.1, domain="interval")
    high: float = setting("asynchronous", "high", default=1.0, domain="interval")
    tol: float = setting("asynchronous", "tol", default=1e-4, domain="tol")
    certify_max_agents: int = setting("asynchronous", "certify_max_agents", default=8,
                                      domain="async_certify_agents", flag="")
    bound_starts: int = setting("asynchronous", "bound_starts", default=4,
                                domain="bound_starts", flag="")
    search_budget: int = setting("asynchronous", "search_budget", default=150,
                                 domain="async_budget", flag="")
    search_h_floor: float = setting("asynchronous", "search_h_floor", default=0.01,
                                    domain="interval", flag="")
    bracket_tau_bars: tuple = setting("asynchronous", "bracket_tau_bars", default=(0.5, 1.0, 2.0),
                                      domain="tau_bar", flag="")
    bracket_h_min: tuple = setting("asynchronous", "bracket_h_min",
                                   default=(0.0, 0.05, 0.1, 0.2, 0.5), domain="h_min", flag="")
    clocked_degree: int = setting("asynchronous", "clocked_degree", default=4,
                                  domain="clocked_degree", flag="")
    clocked_pieces: int = setting("asynchronous", "clocked_pieces", default=2,
                                  domain="clocked_pieces", flag="")
    clocked_tol: float = setting("asynchronous", "clocked_tol", default=1e-3, domain="tol",
                                 flag="")
    certify: bool = setting(default=True, flag="")
    seed: int = setting("seed", default=DEFAULT_SEED, domain="seed")

    def check(self):
        from sdconsensus.asynchronous import ASYNC_LAWS

        if self.clocked_degree % 2:
            raise domains.DomainError(f"clocked_degree: {self.clocked_degree!r} must be even "
                                      "(a sum of squares has even degree)")

        laws = (self.laws,) if isinstance(self.laws, str) else tuple(self.laws)
        object.__setattr__(self, "laws", laws)
        bad = [law for law in laws if law not in ASYNC_LAWS]
        if bad:
            raise domains.DomainError(f"laws: {bad[0]!r} is not one of {', '.join(ASYNC_LAWS)}")
        domains.check_sampling_law(self.low, self.high, self.tau_bar)
        domains.check_horizon(self.horizon, self.tau_bar)
        if self.search_h_floor > self.tau_bar:
            raise domains.DomainError(f"search_h_floor: {self.search_h_floor!r} is above "
                                      f"tau_bar = {self.tau_bar!r}")
        for name in ("bracket_tau_bars", "bracket_h_min"):
            values = tuple(getattr(self, name))
            if len(set(values)) != len(values):
                raise domains.DomainError(f"{name}: {list(values)!r} lists a value twice")
        top = max(self.bracket_tau_bars, default=self.tau_bar)
        for h in self.bracket_h_min:
            if h > top:
                raise domains.DomainError(f"bracket_h_min: {h!r} is above every tau_bar of "
                                          f"bracket_tau_bars (largest {top!r}): no schedule "
                                          "is admissible")

    def bracket_pairs(self) -> list:
        """The ``(τ̄, h_min)`` rows of the bracket table: every pair with ``h_min ≤ τ̄``."""
        return [(t, h) for t in self.bracket_tau_bars for h in self.bracket_h_min if h <= t]

    @classmethod
    def from_args(cls, args):
        s = super().from_args(args)
        return s.replace(certify=not getattr(args, "no_certificate", False))


def _resolve_law_bounds(s):
    """A sampling law's ``low`` and ``high`` (s): given, or τ̄/10 and τ̄; then checked."""
    low = s.tau_bar / 10 if s.low is None else s.low
    high = s.tau_bar if s.high is None else s.high
    object.__setattr__(s, "low", domains.check("interval", low, "low"))
    object.__setattr__(s, "high", domains.check("interval", high, "high"))
    domains.check_sampling_law(s.low, s.high, s.tau_bar)


#: a ``params:`` name -> the settings class it carries (see the module docstring)
BY_NAME = {"certification": CertificationSettings, "search": SearchSettings,
           "bracket": BracketSettings, "simulation": SimulationSettings,
           "evidence": EvidenceSettings, "design": DesignSettings,
           "asynchronous": AsyncSettings}


def schema_defaults() -> dict:
    """Config key path -> default value (lists for tuples) of every settings field.

    A key read by two classes (the evidence reads the simulation's gains) has one default:
    the second class refers to the first one's, and this checks that they agree.  Keys whose
    default is ``None`` (computed from other keys) and fields without a config key are left
    out.
    """
    out = {}
    for cls in BY_NAME.values():
        for f in dataclasses.fields(cls):
            default = f.default_factory() if f.default is dataclasses.MISSING else f.default
            if default is None or f.metadata["config"] is None:
                continue
            default = list(default) if isinstance(default, tuple) else default
            key = f.metadata["config"]
            if out.setdefault(key, default) != default:
                raise AssertionError(f"config key {'.'.join(key)}: two defaults, "
                                     f"{out[key]!r} and {default!r}")
    return out
