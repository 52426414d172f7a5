"""The settings of simulated runs: one simulation of the synchronously sampled protocol, the
Monte Carlo evidence behind the decay table, and the asynchronous exchange's runs,
searches and certificates."""

from __future__ import annotations

from dataclasses import dataclass

from sdconsensus import domains
from sdconsensus.settings.base import DEFAULT_SEED, Settings, setting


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
