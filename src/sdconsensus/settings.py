"""Settings objects: the only defaults of the library, the pipeline and the CLI.

Each group of settings that travels together is one frozen dataclass.  It is built
by exactly one function from the validated ``config.yaml`` (``from_config``) and by
one from the command line's parsed flags (``from_args``); the stages, the library and
the CLI pass it whole instead of its fields one by one.  Every field is checked
against its domain (:data:`sdconsensus.domains.DOMAINS`) when the object is made, so
a bad value is refused with one line naming it wherever it comes from.

The config schema (``workflow/schemas/config.schema.yaml``) takes its defaults for
these keys from here (:func:`schema_defaults`), so the two cannot disagree.

Snakemake passes a settings object to a job as a plain mapping
(:meth:`Settings.as_params`), which is what its ``params:`` compare to decide a
rerun; the job entry (:func:`sdconsensus.stages.run_job`) turns it back into the
object by the parameter's name (:data:`BY_NAME`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from sdconsensus import domains

#: the root seed of every random draw, unless the config or --seed says otherwise
DEFAULT_SEED = 20140601


class Settings:
    """Common behaviour: domain checks on creation, mapping form for Snakemake."""

    #: field name -> domain name in :data:`domains.DOMAINS` (checked on creation)
    DOMAINS: dict = {}

    def __post_init__(self):
        for name, kind in self.DOMAINS.items():
            value = getattr(self, name)
            values = value if isinstance(value, tuple) else (value,)
            checked = tuple(domains.check(kind, v, name) for v in values)
            object.__setattr__(self, name, checked if isinstance(value, tuple) else checked[0])
        self.check()

    def check(self):
        """Conditions between fields (a subclass's); raise :class:`domains.DomainError`."""

    def as_params(self) -> dict:
        """The settings as a plain, sorted mapping (tuples as lists), for ``params:``."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return dict(sorted(out.items()))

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

    tol: float = 1e-4
    margin: float = 1e-7
    backend: str = "clarabel"
    cells: int = 32
    order: int = 8
    h_min: float = 0.0

    DOMAINS = {"tol": "tol", "margin": "margin", "cells": "cells", "order": "order",
               "h_min": "h_min"}
    BACKENDS = ("clarabel", "cvxpy")

    def check(self):
        if self.backend not in self.BACKENDS:
            raise domains.DomainError(f"backend: {self.backend!r} is not one of "
                                      f"{', '.join(self.BACKENDS)}")

    @classmethod
    def from_config(cls, config, tol=None):
        """From the config's ``certify:`` section and ``h_min`` (``tol`` overrides)."""
        c = config["certify"]
        return cls(tol=c["tol"] if tol is None else tol, margin=c["margin"],
                   backend=c["backend"], cells=c["lifted_cells"], order=c["polar_order"],
                   h_min=config["h_min"])

    @classmethod
    def from_args(cls, args):
        """From the flags ``--tol --margin --backend --cells --order --h-min`` (those given)."""
        d = cls()
        return cls(tol=_flag(args, "tol", d.tol), margin=_flag(args, "margin", d.margin),
                   backend=_flag(args, "backend", d.backend),
                   cells=_flag(args, "cells", d.cells), order=_flag(args, "order", d.order),
                   h_min=_flag(args, "h_min", d.h_min))


@dataclass(frozen=True)
class SearchSettings(Settings):
    """The search for slow admissible sampling sequences behind every upper bound.

    Attributes
    ----------
    n_grid : int
        Constant sampling intervals ``h`` in ``(h_min, τ̄]`` tried.
    sequence_length : int
        Periodic sequences of up to this many intervals, searched on a grid of
        ``sequence_grid`` points per interval.
    sequence_grid : int
    search_length : int
        Longest sequence of the local search that mixes τ̄-long intervals with bursts
        of short ones (0: no such search).
    search_starts : int
        Seeded starting points of that search per length.
    seed : int
        Seed of those starting points.
    h_min : float
        Smallest admissible sampling interval (s).
    """

    n_grid: int = 400
    sequence_length: int = 3
    sequence_grid: int = 24
    search_length: int = 8
    search_starts: int = 12
    seed: int = 1
    h_min: float = 0.0

    DOMAINS = {"n_grid": "n_grid", "sequence_length": "sequence_length",
               "sequence_grid": "sequence_grid", "search_length": "search_length",
               "search_starts": "search_starts", "seed": "seed", "h_min": "h_min"}

    def as_bound_options(self) -> dict:
        """The keywords of :func:`sdconsensus.analysis.bounds.mode_upper_bound`."""
        return dict(n_grid=self.n_grid, sequence_length=self.sequence_length,
                    sequence_grid=self.sequence_grid, search_length=self.search_length,
                    search_starts=self.search_starts, seed=self.seed, h_min=self.h_min)

    @classmethod
    def from_config(cls, config, search_length=None, search_starts=None):
        """From the config's ``bounds:`` section and ``h_min`` (the curves shorten the
        burst search with their own ``search_length`` and ``search_starts``)."""
        b = config["bounds"]
        return cls(n_grid=b["n_grid"], sequence_length=b["sequence_length"],
                   sequence_grid=b["sequence_grid"],
                   search_length=b["search_length"] if search_length is None else search_length,
                   search_starts=b["search_starts"] if search_starts is None else search_starts,
                   seed=b["search_seed"], h_min=config["h_min"])

    @classmethod
    def from_args(cls, args):
        """From ``--n-grid --h-min`` (the rest: the pipeline's defaults)."""
        d = cls()
        return cls(n_grid=_flag(args, "n_grid", d.n_grid), h_min=_flag(args, "h_min", d.h_min))


@dataclass(frozen=True)
class BracketSettings(Settings):
    """How certificates and bounds are compared.

    Attributes
    ----------
    soundness_tol : float
        A certificate above the best upper bound by more than this (1/s) is
        inconsistent (unsound if its method claims a proof).
    """

    soundness_tol: float = 1e-6

    DOMAINS = {"soundness_tol": "soundness_tol"}

    @classmethod
    def from_config(cls, config):
        return cls(soundness_tol=config["bounds"]["soundness_tol"])

    @classmethod
    def from_args(cls, args):
        return cls(soundness_tol=_flag(args, "soundness_tol", cls().soundness_tol))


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
    low, high : float
        The law's bounds (s), ``0 < low ≤ high ≤ τ̄``.
    x_range, v_range : (float, float)
        Initial positions (m) and velocities (m/s), uniform on these.
    seed : int
        Root seed (each graph draws from its own stream of it).
    """

    kp: float = 1.0
    kd: float = 2.0
    tau_bar: float = 1.0
    horizon: float = 20.0
    dense: int = 20
    law: str = "uniform"
    low: float = 0.1
    high: float = 1.0
    x_range: tuple = (-5.0, 5.0)
    v_range: tuple = (-1.0, 1.0)
    seed: int = DEFAULT_SEED

    DOMAINS = {"kp": "gain", "kd": "gain", "tau_bar": "tau_bar", "horizon": "horizon",
               "dense": "dense", "low": "interval", "high": "interval", "x_range": "state",
               "v_range": "state", "seed": "seed"}

    def check(self):
        domains.check_sampling_law(self.law, self.low, self.high, self.tau_bar)

    @classmethod
    def from_config(cls, config):
        s = config["simulation"]
        return cls(kp=s["kp"], kd=s["kd"], tau_bar=s["tau_bar"], horizon=s["horizon"],
                   dense=s["dense"], law=s["sampling"]["law"], low=s["sampling"]["low"],
                   high=s["sampling"]["high"], x_range=tuple(s["initial"]["x"]),
                   v_range=tuple(s["initial"]["v"]), seed=config["seed"])


@dataclass(frozen=True)
class EvidenceSettings(Settings):
    """The Monte Carlo runs behind the decay table (with the simulation's gains).

    Attributes
    ----------
    runs : int
        Seeded runs per sampling law.
    horizon : float
        Simulated time of a run (s).
    """

    runs: int = 4
    horizon: float = 60.0

    DOMAINS = {"runs": "runs", "horizon": "horizon"}

    @classmethod
    def from_config(cls, config):
        e = config["evidence"]
        return cls(runs=e["runs"], horizon=e["horizon"])


@dataclass(frozen=True)
class DesignSettings(Settings):
    """The search for the gains with the best valid certified network rate.

    Attributes
    ----------
    tau_bar : float
        Largest sampling interval (s) designed for.
    methods : tuple of str
        Valid certificate families; each mode takes the best of them.
    kp_range, kd_range : (float, float)
        The search box.
    grid : (int, int)
        Coarse log-spaced grid points in k_p and k_d.
    tol : float
        Bisection tolerance on α (1/s).
    compare : (float, float)
        Gains to compare with (the paper's).
    refine : bool
        Refine the best cells by Nelder–Mead in ``ln k``.
    starts, max_restarts, max_evaluations : int
        Refinement starts, restarts per start, and its budget of certified points.
    min_step : float
        Smallest refinement step in ``ln k``.
    """

    tau_bar: float = 1.0
    methods: tuple = ("derived", "lifted")
    kp_range: tuple = (0.1, 10.0)
    kd_range: tuple = (0.1, 10.0)
    grid: tuple = (9, 9)
    tol: float = 1e-4
    compare: tuple = (1.0, 2.0)
    refine: bool = True
    starts: int = 2
    max_restarts: int = 3
    min_step: float = 2e-3
    max_evaluations: int = 400

    DOMAINS = {"tau_bar": "tau_bar", "kp_range": "gain", "kd_range": "gain",
               "grid": "design_grid", "tol": "tol", "compare": "gain",
               "starts": "design_starts", "max_restarts": "design_restarts",
               "min_step": "design_min_step", "max_evaluations": "design_evaluations"}

    def check(self):
        from sdconsensus.families import VALID_METHODS

        methods = (self.methods,) if isinstance(self.methods, str) else tuple(self.methods)
        object.__setattr__(self, "methods", methods)
        bad = [m for m in methods if m not in VALID_METHODS]
        if bad or not methods:
            raise domains.DomainError(f"methods: {list(methods)!r} must be valid methods, "
                                      f"some of {', '.join(VALID_METHODS)}")
        for name in ("kp_range", "kd_range", "grid", "compare"):
            if len(getattr(self, name)) != 2:
                raise domains.DomainError(f"{name}: {getattr(self, name)!r} is not a pair")
        for name in ("kp_range", "kd_range"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise domains.DomainError(f"{name}: {lo:g} is not below {hi:g}")

    @classmethod
    def from_config(cls, config):
        d = config["design"]
        return cls(tau_bar=d["tau_bar"], methods=tuple(d["methods"]),
                   kp_range=tuple(d["kp_range"]), kd_range=tuple(d["kd_range"]),
                   grid=tuple(d["grid"]), tol=d["tol"], compare=tuple(d["compare"]))

    @classmethod
    def from_args(cls, args):
        d = cls()
        return cls(tau_bar=_flag(args, "tau_bar", d.tau_bar),
                   methods=tuple(_flag(args, "method", d.methods)),
                   kp_range=tuple(_flag(args, "kp_range", d.kp_range)),
                   kd_range=tuple(_flag(args, "kd_range", d.kd_range)),
                   grid=tuple(_flag(args, "grid", d.grid)), tol=_flag(args, "tol", d.tol),
                   compare=tuple(_flag(args, "compare", d.compare)))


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
        Per-agent sampling laws of the Monte Carlo runs.
    runs : int
        Seeded runs per law.
    horizon : float
        Simulated time of a run (s), at least ``MIN_HORIZON_TAU_BARS`` τ̄.
    low, high : float
        The uniform law's bounds and the fast agents' interval (s).
    tol : float
        Bisection tolerance of the certificate (1/s).
    certify_max_agents : int
        Largest graph the certificate is attempted on (its LMI grows with the agents).
    bound_starts : int
        Starting points of the slowest-schedule search.
    certify : bool
        Whether to attempt the certificate at all.
    seed : int
        Root seed.
    """

    kp: float = 1.0
    kd: float = 2.0
    tau_bar: float = 1.0
    laws: tuple = ("uniform", "periodic", "staggered", "phases", "mixed", "fast")
    runs: int = 4
    horizon: float = 60.0
    low: float = 0.1
    high: float = 1.0
    tol: float = 1e-3
    certify_max_agents: int = 8
    bound_starts: int = 4
    certify: bool = True
    seed: int = DEFAULT_SEED

    DOMAINS = {"kp": "gain", "kd": "gain", "tau_bar": "tau_bar", "runs": "runs",
               "horizon": "horizon", "low": "interval", "high": "interval", "tol": "tol",
               "certify_max_agents": "async_certify_agents", "bound_starts": "bound_starts",
               "seed": "seed"}

    def check(self):
        from sdconsensus.asynchronous import ASYNC_LAWS

        laws = (self.laws,) if isinstance(self.laws, str) else tuple(self.laws)
        object.__setattr__(self, "laws", laws)
        bad = [law for law in laws if law not in ASYNC_LAWS]
        if bad:
            raise domains.DomainError(f"laws: {bad[0]!r} is not one of {', '.join(ASYNC_LAWS)}")
        domains.check_sampling_law("uniform", self.low, self.high, self.tau_bar)
        domains.check_horizon(self.horizon, self.tau_bar)

    @classmethod
    def from_config(cls, config):
        a = config["asynchronous"]
        return cls(kp=a["kp"], kd=a["kd"], tau_bar=a["tau_bar"], laws=tuple(a["laws"]),
                   runs=a["runs"], horizon=a["horizon"], low=a["low"], high=a["high"],
                   tol=a["tol"], certify_max_agents=a["certify_max_agents"],
                   bound_starts=a["bound_starts"], seed=config["seed"])

    @classmethod
    def from_args(cls, args):
        d = cls()
        return cls(kp=_flag(args, "kp", d.kp), kd=_flag(args, "kd", d.kd),
                   tau_bar=_flag(args, "tau_bar", d.tau_bar),
                   laws=tuple(_flag(args, "laws", d.laws)), runs=_flag(args, "runs", d.runs),
                   horizon=_flag(args, "horizon", d.horizon), tol=_flag(args, "tol", d.tol),
                   certify=not _flag(args, "no_certificate", False),
                   seed=_flag(args, "seed", d.seed))


def _flag(args, name, default):
    """A parsed flag's value, or ``default`` where the command has no such flag or it
    was not given a value."""
    value = getattr(args, name, None)
    return default if value is None else value


#: a ``params:`` name -> the settings class it carries (see the module docstring)
BY_NAME = {"certification": CertificationSettings, "search": SearchSettings,
           "bracket": BracketSettings, "simulation": SimulationSettings,
           "evidence": EvidenceSettings, "design": DesignSettings,
           "asynchronous": AsyncSettings}


def from_config(config) -> dict:
    """Every settings object of a validated config, by its ``params:`` name."""
    return {name: cls.from_config(config) for name, cls in BY_NAME.items()}


#: config key path -> (settings class, field): where the schema's defaults come from
SCHEMA_DEFAULTS = {
    ("certify", "tol"): (CertificationSettings, "tol"),
    ("certify", "margin"): (CertificationSettings, "margin"),
    ("certify", "backend"): (CertificationSettings, "backend"),
    ("certify", "lifted_cells"): (CertificationSettings, "cells"),
    ("certify", "polar_order"): (CertificationSettings, "order"),
    ("h_min",): (CertificationSettings, "h_min"),
    ("seed",): (SimulationSettings, "seed"),
    ("bounds", "n_grid"): (SearchSettings, "n_grid"),
    ("bounds", "sequence_length"): (SearchSettings, "sequence_length"),
    ("bounds", "sequence_grid"): (SearchSettings, "sequence_grid"),
    ("bounds", "search_length"): (SearchSettings, "search_length"),
    ("bounds", "search_starts"): (SearchSettings, "search_starts"),
    ("bounds", "search_seed"): (SearchSettings, "seed"),
    ("bounds", "soundness_tol"): (BracketSettings, "soundness_tol"),
    ("simulation", "kp"): (SimulationSettings, "kp"),
    ("simulation", "kd"): (SimulationSettings, "kd"),
    ("simulation", "tau_bar"): (SimulationSettings, "tau_bar"),
    ("simulation", "horizon"): (SimulationSettings, "horizon"),
    ("simulation", "dense"): (SimulationSettings, "dense"),
    ("evidence", "runs"): (EvidenceSettings, "runs"),
    ("evidence", "horizon"): (EvidenceSettings, "horizon"),
    ("design", "tau_bar"): (DesignSettings, "tau_bar"),
    ("design", "methods"): (DesignSettings, "methods"),
    ("design", "kp_range"): (DesignSettings, "kp_range"),
    ("design", "kd_range"): (DesignSettings, "kd_range"),
    ("design", "grid"): (DesignSettings, "grid"),
    ("design", "tol"): (DesignSettings, "tol"),
    ("design", "compare"): (DesignSettings, "compare"),
    ("asynchronous", "kp"): (AsyncSettings, "kp"),
    ("asynchronous", "kd"): (AsyncSettings, "kd"),
    ("asynchronous", "tau_bar"): (AsyncSettings, "tau_bar"),
    ("asynchronous", "laws"): (AsyncSettings, "laws"),
    ("asynchronous", "runs"): (AsyncSettings, "runs"),
    ("asynchronous", "horizon"): (AsyncSettings, "horizon"),
    ("asynchronous", "low"): (AsyncSettings, "low"),
    ("asynchronous", "high"): (AsyncSettings, "high"),
    ("asynchronous", "tol"): (AsyncSettings, "tol"),
    ("asynchronous", "certify_max_agents"): (AsyncSettings, "certify_max_agents"),
    ("asynchronous", "bound_starts"): (AsyncSettings, "bound_starts"),
}


def schema_defaults() -> dict:
    """Config key path -> default value (lists for tuples), from the dataclasses."""
    out = {}
    for path, (cls, name) in SCHEMA_DEFAULTS.items():
        default = {f.name: f.default for f in dataclasses.fields(cls)}[name]
        out[path] = list(default) if isinstance(default, tuple) else default
    return out


__all__ = ["AsyncSettings", "BracketSettings", "CertificationSettings", "DesignSettings",
           "EvidenceSettings", "SearchSettings", "SimulationSettings", "BY_NAME",
           "from_config", "schema_defaults"]
