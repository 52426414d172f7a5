"""The domain of every numeric input, in one place: the CLI, the config schema and the
library check values against these.

Each domain states its range, its unit and why the range is what it is: the computations
are matrix exponentials and small conic programmes in double precision, and outside these
ranges they either lose every digit (an interval of 1e-300 s maps the state to itself to
the last bit), overflow (``e^{‖A‖τ̄}`` beyond 1e308), or cost more memory and time than any
machine has.  A value outside its domain is refused with one line that names the input,
the value and the range; nothing is computed.

Work that would exceed a time or memory budget (:func:`check_work`, :func:`check_memory`)
is refused up front the same way, naming the budget and the way around it.
"""

from __future__ import annotations

import dataclasses
import math
import os

#: unit round-off of IEEE double precision
EPS = 2.0 ** -52


class DomainError(ValueError):
    """A value outside its domain, or work beyond a budget: one line, naming the input."""


@dataclasses.dataclass(frozen=True)
class Domain:
    """A closed or half-open interval of admissible values, with its reason."""

    lo: float
    hi: float
    unit: str = ""
    why: str = ""
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def describe(self) -> str:
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        unit = f" {self.unit}" if self.unit else ""
        fmt = (lambda x: str(int(x))) if self.integer else (lambda x: f"{x:g}")
        return f"{left}{fmt(self.lo)}, {fmt(self.hi)}{right}{unit}"

    def check(self, value, name: str):
        """``value`` as a number if it lies in the domain; else :class:`DomainError`."""
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise DomainError(f"{name}: {value!r} is not a number") from None
        # as typed (a string, an int) or as a plain float (never "np.float64(...)")
        shown = repr(value) if isinstance(value, (str, int)) else repr(x)
        if isinstance(value, bool) or not math.isfinite(x):
            raise DomainError(f"{name}: {shown} is not a finite number")
        if self.integer and not float(x).is_integer():
            raise DomainError(f"{name}: {shown} is not a whole number")
        below = x <= self.lo if self.lo_open else x < self.lo
        above = x >= self.hi if self.hi_open else x > self.hi
        if below or above:
            why = f" ({self.why})" if self.why else ""
            raise DomainError(f"{name}: {shown} is outside {self.describe()}{why}")
        return int(x) if self.integer else x


DOMAINS = {
    "gain": Domain(1e-4, 1e4, "", "the mode matrices hold k_p and k_d; outside [1e-4, 1e4] "
                   "the LMIs' entries span more than 1e8 and the conic solvers' tolerances no "
                   "longer tell feasible from infeasible"),
    "tau_bar": Domain(1e-6, 1e3, "s", "shorter intervals leave the sampled maps equal to the "
                      "identity in double precision; longer ones overflow e^{A tau_bar}"),
    "h_min": Domain(0.0, 1e3, "s", "a minimum interval, below tau_bar"),
    "tol": Domain(1e-9, 1e-2, "1/s", "finer than 1e-9 is below what the solvers resolve; "
                  "coarser than 1e-2 says little"),
    "margin": Domain(1e-12, 1e-3, "", "the smallest margin that counts as strictly feasible"),
    "soundness_tol": Domain(0.0, 1e-2, "1/s", "how far a certificate may exceed its bound"),
    "alpha": Domain(0.0, 1e3, "1/s", "a decay rate"),
    "lambda": Domain(-1.0, 1.0, "", "the eigenvalues of W = D^-1 A lie in [-1, 1]"),
    "matrix_entry": Domain(-1e6, 1e6, "", "entries beyond 1e6 overflow the exponentials"),
    "matrix_size": Domain(1, 8, "", "a dense m x m certificate costs about m^6; beyond 8 "
                          "it takes hours and gigabytes", integer=True),
    "cells": Domain(2, 200, "", "grid points of the lifted search", integer=True),
    "design_grid": Domain(2, 50, "", "coarse grid points per gain of the gain design",
                          integer=True),
    "order": Domain(1, 32, "", "order of the polar certificate's polynomial: its search "
                    "and verification grow like the order's square", integer=True),
    "bracket_target": Domain(0.0, 1.0, "", "a relative width (upper - lower)/upper",
                             lo_open=True, hi_open=True),
    "n_grid": Domain(10, 100000, "", "constant intervals tried by the bound", integer=True),
    "graph_nodes": Domain(2, 2_000_000, "", "agents of a graph", integer=True),
    "seed": Domain(0, 2 ** 63 - 1, "", "a random seed", integer=True),
    "interval": Domain(1e-6, 1e3, "s", "a sampling interval of a simulation, in the range of "
                       "tau_bar"),
    "horizon": Domain(1e-3, 1e5, "s", "simulated time; a run stores every sampling instant"),
    "state": Domain(-1e6, 1e6, "", "initial positions (m) and velocities (m/s); the "
                    "dynamics are linear, so larger values only scale the runs"),
    "check_atol": Domain(0.0, 0.1, "1/s", "how far a reproduced value may drift from its "
                         "expectation", lo_open=True),
    "sampling_instants": Domain(1, 1e7, "", "sampling instants of one simulated run "
                                "(horizon / smallest interval)"),
    "sequence_length": Domain(1, 4, "", "intervals of the periodic sequences searched on a "
                              "grid (the grid's size grows like its power)", integer=True),
    "sequence_grid": Domain(4, 60, "", "grid points per interval of that search",
                            integer=True),
    "search_length": Domain(0, 16, "", "longest sequence of the burst search (0: none)",
                            integer=True),
    "search_starts": Domain(1, 200, "", "seeded starts of the burst search per length",
                            integer=True),
    "dense": Domain(1, 1000, "", "output points per sampling interval of a simulation",
                    integer=True),
    "runs": Domain(1, 1000, "", "seeded Monte Carlo runs per sampling law", integer=True),
    "async_certify_agents": Domain(0, 10, "", "agents of the largest graph the asynchronous "
                                   "certificate is attempted on: its LMI has one block per "
                                   "agent and its size grows like their square", integer=True),
    "bound_starts": Domain(0, 100, "", "starts of the slowest-schedule search",
                           integer=True),
    "clocked_degree": Domain(2, 6, "", "even degree of the clock dependence of the full "
                             "protocol's certificate (its sums of squares grow with it)",
                             integer=True),
    "clocked_pieces": Domain(1, 8, "", "pieces of [h_min, tau_bar] in the full protocol's "
                             "certificate (its programme grows with them)", integer=True),
    "async_budget": Domain(10, 100000, "", "schedules the slowest-schedule search evaluates "
                           "(one exact monodromy each, about 1 ms on six agents)", integer=True),
    "design_starts": Domain(1, 50, "", "starting points of the refinement", integer=True),
    "design_restarts": Domain(0, 50, "", "restarts of the refinement per start",
                              integer=True),
    "design_min_step": Domain(1e-6, 1.0, "", "refinement step in ln(gain)"),
    "design_widen": Domain(0, 4, "", "tenfold widenings of the design box (each costs a "
                           "refinement)", integer=True),
    "design_evaluations": Domain(0, 100000, "", "gain points certified by the refinement",
                                 integer=True),
    "design_polish": Domain(0, 1000, "", "gain points of the design's polish on the tight "
                            "footing (each about a second)", integer=True),
}

#: a decay rate is fitted on at least this many τ̄ of simulated time
MIN_HORIZON_TAU_BARS = 10

#: graphs with more nodes than this get their extreme eigenvalues by Lanczos, not eigh
DENSE_LIMIT = 3000


#: the largest growth exponent max Re λ(A)·τ̄ over one interval: e^300 ≈ 1e130 leaves
#: room for the products and squares of the interval maps below the 1e308 of a double
MAX_GROWTH = 300.0


def check_growth(A, tau_bar, name="A"):
    """Refuse a system that grows by more than ``e^MAX_GROWTH`` over one interval.

    Its interval maps overflow double precision on the way to any certificate or bound
    (and no sampled-data protocol holds it: the rate bound is hugely negative).
    """
    import numpy as np

    a = float(np.max(np.linalg.eigvals(np.asarray(A, float)).real))
    if a * float(tau_bar) > MAX_GROWTH:
        raise DomainError(f"{name}: grows like e^({a:.3g} t), by e^{a * tau_bar:.3g} over one "
                          f"interval of tau_bar = {tau_bar:g} s, beyond e^{MAX_GROWTH:g} "
                          "(double precision overflows); shorten tau_bar or rescale A")


def check(kind: str, value, name: str):
    """Check ``value`` against the domain ``kind`` (one of :data:`DOMAINS`)."""
    return DOMAINS[kind].check(value, name)


def memory_budget_mb() -> float:
    """The memory budget for graph construction (MiB): ``SDCONSENSUS_MEMORY_MB`` or 2048."""
    raw = os.environ.get("SDCONSENSUS_MEMORY_MB", "2048")
    try:
        value = float(raw)
    except ValueError:
        raise DomainError(f"SDCONSENSUS_MEMORY_MB: {raw!r} is not a number") from None
    if not value > 0:
        raise DomainError(f"SDCONSENSUS_MEMORY_MB: {raw!r} must be > 0")
    return value


def check_memory(estimate_bytes: float, what: str, way_around: str = ""):
    """Refuse work whose memory estimate exceeds :func:`memory_budget_mb`."""
    budget = memory_budget_mb()
    if estimate_bytes > budget * 2 ** 20:
        hint = f"; {way_around}" if way_around else ""
        raise DomainError(f"{what} needs about {estimate_bytes / 2 ** 30:.3g} GiB, over the "
                          f"budget of {budget:g} MiB (SDCONSENSUS_MEMORY_MB){hint}")


#: seconds per mode certification, by method (measured on a 2-core machine; generous)
SECONDS_PER_MODE = {"printed": 0.03, "derived": 0.03, "lifted": 0.06, "polar": 1.5}
#: seconds per mode bound (constant, periodic and burst sequences)
SECONDS_PER_BOUND = 0.2


def check_work(seconds: float, budget: float, what: str):
    """Refuse work whose estimated duration exceeds ``budget`` seconds."""
    if seconds > budget:
        raise DomainError(f"{what} would take about {seconds:.3g} s, over the time budget of "
                          f"{budget:g} s (raise it with --max-seconds, or ask for less)")


def check_h_min(h_min, tau_bars, name="h_min"):
    """``h_min`` in its domain and below every τ̄ of ``tau_bars`` (a number or a list)."""
    h_min = check("h_min", h_min, name)
    taus = [t for t in (tau_bars if isinstance(tau_bars, (list, tuple)) else [tau_bars])
            if t is not None]
    if taus and not h_min < min(taus):
        raise DomainError(f"{name}: {h_min!r} is not below tau_bar = {min(taus)!r}")
    return h_min


def check_sampling_law(low, high, tau_bar, name="sampling law"):
    """A sampling law's bounds: ``0 < low ≤ high ≤ τ̄`` (s)."""
    if not (0 < low <= high <= tau_bar):
        raise DomainError(f"{name}: needs 0 < low <= high <= tau_bar, got low={low}, "
                          f"high={high}, tau_bar={tau_bar}")


def check_horizon(horizon, tau_bar, name="horizon"):
    """A horizon long enough to fit a decay rate: at least MIN_HORIZON_TAU_BARS τ̄."""
    if horizon < MIN_HORIZON_TAU_BARS * tau_bar:
        raise DomainError(f"{name}: {horizon:g} s is too short to fit a decay rate; give at "
                          f"least {MIN_HORIZON_TAU_BARS} tau_bar = "
                          f"{MIN_HORIZON_TAU_BARS * tau_bar:g} s")


def check_pair(value, kind, name, parts=("kp", "kd")):
    """Two numbers of the domain ``kind``, named ``"{name} {part}"`` in errors (a tuple)."""
    try:
        a, b = value
    except (TypeError, ValueError):
        raise DomainError(f"{name}: {value!r} is not a pair ({', '.join(parts)})") from None
    return check(kind, a, f"{name} {parts[0]}"), check(kind, b, f"{name} {parts[1]}")


def check_range(value, kind, name):
    """An interval ``(low, high)`` of the domain ``kind`` with low below high (a tuple)."""
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise DomainError(f"{name}: {value!r} is not a pair (low, high)") from None
    lo, hi = check(kind, lo, f"{name} low end"), check(kind, hi, f"{name} high end")
    if not lo < hi:
        raise DomainError(f"{name}: low end {lo:g} is not below high end {hi:g}")
    return lo, hi
