"""The pipeline's asynchronous experiment: empirical decay, Monte Carlo, summary.

* :func:`async_decay` — the empirical decay rate of the disagreement of a run
  (:func:`sdconsensus.analysis.decay.fit_decay`, as the project's Monte Carlo does).
* :func:`async_monte_carlo` — seeded runs per sampling law.
* :func:`async_experiment` — what the pipeline and the CLI report for one graph and
  variant: the runs, the slowest periodic schedule found and the certificate.
* :func:`summary_row` — one row of the asynchronous table.
* :func:`bracket_rows` — the rows of the asynchronous bracket table (certificate below,
  slowest admissible schedule above, per ``(τ̄, h_min)``).
"""

from __future__ import annotations

import numpy as np

from sdconsensus.analysis.decay import fit_decay
from sdconsensus.asynchronous.forward import certify_forward
from sdconsensus.asynchronous.schedules import async_intervals
from sdconsensus.asynchronous.search import async_upper_bound
from sdconsensus.asynchronous.simulator import AsyncSimulation, simulate_async
from sdconsensus.settings import AsyncSettings
from sdconsensus.simulate import disagreement

#: the certificate's search starts its bracket at the first of these fractions of the
#: slowest schedule's rate that it certifies, tried from the largest (on the paper's
#: example the certificate is 99 % of it); each one found infeasible costs a solve and
#: tops the bracket after it, and below the last the search starts from 0
GUESS_FRACTIONS = (0.985, 0.95)


def disagreement_norm(x, v, pi):
    """``‖x − 1πᵀx‖ + ‖v − 1πᵀv‖`` per row (the quantity the project's fits use)."""
    return (np.linalg.norm(disagreement(x, pi), axis=1)
            + np.linalg.norm(disagreement(v, pi), axis=1))


def async_decay(sim: AsyncSimulation, pi, skip: float = 0.2, max_points: int = 4000):
    """Empirical decay rate of the disagreement of a run.

    The norm is taken at the events and fitted by :func:`sdconsensus.analysis.decay.fit_decay`
    on at most ``max_points`` events spread evenly in time (as
    :func:`sdconsensus.analysis.decay.monte_carlo` does, so fast agents do not weigh more).

    Returns
    -------
    dict
        The fit (``rate`` in 1/s, ``stderr``, ``residual``, ``t_start``, ``t_end``,
        ``points``).
    """
    t = sim.t_events
    d = disagreement_norm(sim.x_events, sim.v_events, pi)
    grid = np.linspace(t[0], t[-1], min(t.size, int(max_points)))
    keep = np.unique(np.minimum(np.searchsorted(t, grid), t.size - 1))
    return fit_decay(t[keep], d[keep], skip=skip)

def async_monte_carlo(adj, variant: str, settings: AsyncSettings | None = None,
                      spec: str = ""):
    """Fitted decay rates of seeded asynchronous runs, per law and run.

    With the gains, τ̄, laws, runs, horizon, law bounds and seed of ``settings``
    (default ``AsyncSettings()``), run ``r`` of law ``ℓ`` draws its initial conditions
    and every agent's intervals from ``numpy.random.default_rng([seed, crc32(spec), r,
    index of ℓ])``, so adding a law or a run leaves the others' draws unchanged.

    Returns
    -------
    list of dict with ``law, run, events`` and the fit of :func:`async_decay`
    """
    import zlib

    from sdconsensus.simulate import initial_conditions

    s = AsyncSettings() if settings is None else settings
    a = np.asarray(adj, float)
    n = a.shape[0]
    deg = a.sum(axis=1)
    pi = deg / deg.sum()
    rows = []
    for li, law in enumerate(s.laws):
        for run in range(s.runs):
            rng = np.random.default_rng([s.seed, zlib.crc32(spec.encode()), run, li])
            x0, v0 = initial_conditions(rng, n)
            h = async_intervals(rng, n, s.tau_bar, s.horizon, law, s.low, s.high)
            sim = simulate_async(a, s.kp, s.kd, variant, x0, v0, h, s.horizon)
            rows.append(dict(law=law, run=run, events=int(sim.t_events.size - 1),
                             **async_decay(sim, pi)))
    return rows


def solve_line(alpha, test, seconds) -> str:
    """One progress line of a certificate search: the rate tried (1/s), whether the
    solve ``test`` (an :class:`~sdconsensus.engine.Test`) certified it, its margin, and
    the ``seconds`` since the search began."""
    return (f"  alpha={alpha:.6f}: "
            f"{'certified' if test.certificate is not None else 'not certified'} "
            f"(margin {test.margin}, {seconds:.1f} s)")


def async_experiment(adj, variant: str, settings: AsyncSettings | None = None,
                     spec: str = "", progress=None, h_min: float = 0.0) -> dict:
    """What the pipeline and the CLI report for one graph and variant.

    The Monte Carlo runs of :func:`async_monte_carlo`, the slowest periodic asynchronous
    schedule that :func:`async_upper_bound` finds for the disagreement (intervals in
    ``[search_h_floor, τ̄]``, ``search_budget`` schedules, its ``bound_starts`` random
    starts and move order drawn from ``default_rng([seed, 1])``), and the forward-weighted
    certificate (:func:`~sdconsensus.asynchronous.forward.certify_forward`, intervals in
    ``(0, τ̄]``, searched below that schedule's rate) to the settings' tolerance when
    ``settings.certify`` and the graph has at most ``settings.certify_max_agents`` agents
    (for the full protocol none exists, docs/asynchronous.md §5(a) and §3a, so none is
    searched: ``certified`` is None).  With ``h_min > 0`` (s, at most τ̄) every agent's
    intervals lie in ``[h_min, τ̄]``: the search keeps to them, and the certificate is the
    forward-weighted one at that ``h_min`` (position) or the clock-dependent one of
    :mod:`~sdconsensus.asynchronous.clocked` (full; its settings ``clocked_*``).  The Monte
    Carlo laws are the caller's to keep at or above ``h_min``.

    Returns
    -------
    dict with ``rows`` (the runs), ``slowest_schedule_rate`` (1/s),
    ``slowest_schedule_period`` (s), ``slowest_schedule_params`` (its family and
    parameters, :func:`~sdconsensus.asynchronous.search.schedule_instants`), ``certified``
    (1/s, or None) and
    ``certified_attempted``; ``progress`` (optional) gets one line (str) per stage and
    per solve of the certificate search
    """
    import time

    s = AsyncSettings() if settings is None else settings
    say = progress or (lambda line: None)
    certify = s.certify and np.asarray(adj).shape[0] <= s.certify_max_agents
    t0 = time.perf_counter()
    rows = async_monte_carlo(adj, variant, s, spec=spec)
    say(f"{len(rows)} Monte Carlo runs in {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    bound = async_upper_bound(adj, s.kp, s.kd, variant, s.tau_bar,
                              np.random.default_rng([s.seed, 1]), starts=s.bound_starts,
                              key="disagreement_rate", h_floor=s.search_h_floor,
                              budget=s.search_budget, h_min=h_min)
    say(f"slowest-schedule search: {bound['rate']:.6f} 1/s after {bound['evaluations']} "
        f"schedules, {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    # no sound certificate exceeds the rate of an admissible schedule: search below it
    cap = max(float(bound["rate"]), s.tol)
    cert = None

    def solved(alpha, test):
        # a solve takes seconds on six agents: one line each, so a long job shows progress
        say(solve_line(alpha, test, time.perf_counter() - t0))

    if certify and variant == "full" and h_min > 0 and bound["rate"] > 0:
        from sdconsensus.asynchronous.clocked import certify_clocked_with

        cert = certify_clocked_with(adj, variant, s, h_min, cap, progress=solved).alpha
        say(f"certificate (intervals in [{h_min:g}, {s.tau_bar:g}] s): {cert} 1/s in "
            f"{time.perf_counter() - t0:.1f} s")
    elif certify and variant == "full":
        say("certificate: with intervals in (0, tau_bar] no positive rate exists for the full "
            "protocol (docs/asynchronous.md 5); not searched")
    elif certify:
        cert = certify_forward(adj, s.kp, s.kd, variant, s.tau_bar, h_min=h_min, tol=s.tol,
                               alpha_max=cap, guess=[f * cap for f in GUESS_FRACTIONS],
                               progress=solved).alpha
        say(f"certificate: {cert} 1/s in {time.perf_counter() - t0:.1f} s")
    return dict(rows=rows, slowest_schedule_rate=float(bound["rate"]),
                slowest_schedule_period=float(bound["period"]),
                slowest_schedule_params=bound["params"], certified=cert,
                certified_attempted=bool(certify), evaluations=int(bound["evaluations"]))


def summary_row(record, runs, certs) -> dict:
    """One row of the asynchronous table: certificate, bound, Monte Carlo, synchronous.

    ``runs`` are the Monte Carlo rows of every (graph, variant), ``certs`` the synchronous
    certificate table; ``below_certificate`` counts runs whose fitted rate falls below the
    asynchronous certificate (a sound certificate leaves none).
    """
    d = runs[(runs["graph"] == record["graph"]) & (runs["variant"] == record["variant"])]
    slowest = d.loc[d["rate"].idxmin()]
    c = certs[(certs["graph"] == record["graph"]) & (certs["kp"] == record["kp"])
              & (certs["kd"] == record["kd"]) & (certs["tau_bar"] == record["tau_bar"])
              & (certs["variant"] == record["variant"])]
    cert = record.get("certified")
    return dict(graph=record["graph"], variant=record["variant"], kp=record["kp"],
                kd=record["kd"], tau_bar=record["tau_bar"], certified=cert,
                certified_attempted=bool(record.get("certified_attempted", True)),
                slowest_schedule=record["slowest_schedule_rate"],
                empirical_min=float(slowest["rate"]), empirical_min_law=slowest["law"],
                runs=int(len(d)),
                below_certificate=None if cert is None else int((d["rate"] < cert).sum()),
                sync_best=float(c["best_alpha"].iloc[0]) if len(c) else None,
                sync_bound=float(c["upper_bound"].iloc[0]) if len(c) else None)


#: why a bracket row has no lower side (the ``lower_method`` column)
NO_LOWER = {
    "full_h0": "none: with intervals in (0, tau_bar] the full protocol has no positive rate "
               "(docs/asynchronous.md 5(b), 5(c))",
    "full_uncomputed": "not computed: the clock-dependent certificate (docs/asynchronous.md "
                       "3b) runs at the experiment's tau_bar on its graphs only (about 30 s "
                       "per h_min)",
    "uncomputed": "not computed: the certificate is computed at the experiment's tau_bar "
                  "on its graphs only (about 28 s per graph and tau_bar)",
}
CLOCKED_METHOD = ("certificate: clock-dependent functional of the event state "
                  "(docs/asynchronous.md 3b), valid for every schedule with intervals in "
                  "[h_min, tau_bar]")
LOWER_METHOD = ("certificate: forward-weighted per-agent functional (docs/asynchronous.md "
                "3a), valid for every schedule with intervals in (0, tau_bar], hence in "
                "[h_min, tau_bar]")


def bracket_rows(brackets, records, clocked=()) -> list:
    """The rows of the asynchronous bracket table.

    Parameters
    ----------
    brackets : list of dict
        The bracket records (graph spec, variant, and per ``(τ̄, h_min)`` the upper side
        and the schedule that attains it).
    records : list of dict
        The experiment records (their certificates, at their τ̄).
    clocked : list of dict
        The full protocol's certificates with a minimum interval (graph spec, ``τ̄``,
        ``h_min``, ``certified``, ``reason``;
        :func:`~sdconsensus.asynchronous.clocked.certify_clocked`).

    Returns
    -------
    list of dict with ``graph, variant, tau_bar, h_min, lower, lower_method, upper, width``
    (``upper − lower``, 1/s), ``worst_schedule``
    (:func:`~sdconsensus.asynchronous.search.describe`), ``relative_width``
    (``width / upper``), ``min_interval`` and
    ``max_interval`` (its shortest and longest broadcast interval, s) and ``evaluations``
    """
    from sdconsensus.asynchronous.search import describe

    certs = {(r["graph"], r["variant"], float(r["tau_bar"])): r.get("certified")
             for r in records if r.get("certified_attempted", True)}
    full = {(c["graph"], float(c["tau_bar"]), float(c["h_min"])): c for c in clocked}
    out = []
    for b in brackets:
        for r in b["rows"]:
            k = (b["graph"], b["variant"], float(r["tau_bar"]))
            lower = certs.get(k)
            c = full.get((b["graph"], float(r["tau_bar"]), float(r["h_min"])))
            if b["variant"] == "full" and c is not None:
                lower = c["certified"]
                method = CLOCKED_METHOD if lower is not None else f"none: {c['reason']}"
            elif lower is not None:
                method = LOWER_METHOD
            elif b["variant"] == "full" and float(r["h_min"]) == 0:
                method = NO_LOWER["full_h0"]
            elif b["variant"] == "full":
                method = NO_LOWER["full_uncomputed"]
            elif k in certs:
                method = "none: the certificate search found no feasible rate"
            else:
                method = NO_LOWER["uncomputed"]
            up = float(r["upper"])
            width = None if lower is None else up - float(lower)
            out.append(dict(graph=b["graph"], variant=b["variant"], tau_bar=r["tau_bar"],
                            h_min=r["h_min"], lower=lower, lower_method=method, upper=up,
                            width=width, worst_schedule=describe(r["params"]),
                            relative_width=None if width is None or up <= 0 else width / up,
                            min_interval=r["min_gap"], max_interval=r["max_gap"],
                            evaluations=r["evaluations"]))
    return out
