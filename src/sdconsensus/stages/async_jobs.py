"""Stage ``asynchronous``: per-agent broadcast instants, simulated, bounded and certified;
the upper sides of the asynchronous bracket over ``(τ̄, h_min)`` and the bracket table."""

from __future__ import annotations

import time

from sdconsensus import io
from sdconsensus.asynchronous import (
    async_brackets,
    async_experiment,
    async_intervals,
    describe,
    simulate_async,
    solve_line,
    summary_row,
)
from sdconsensus.simulate import initial_conditions
from sdconsensus.stages import figure_pairs, log


def asynchronous(*, graph_json, table, json, npz, asynchronous, graph, variant):
    import numpy as np
    import pandas as pd

    s = asynchronous
    kp, kd, tau_bar, laws = s.kp, s.kd, s.tau_bar, s.laws
    g = io.read_json(graph_json)
    adj = np.array(g["adjacency"], float)
    start = time.perf_counter()
    exp = async_experiment(adj, variant, s, spec=g["name"], progress=log.info)
    attempt = exp["certified_attempted"]
    df = pd.DataFrame(exp["rows"]).assign(graph=g["name"], kp=kp, kd=kd, tau_bar=tau_bar,
                                          variant=variant)
    for law, grp in df.groupby("law", sort=False):
        log.info("%s/%s %s: rates %.4f..%.4f over %d runs", graph, variant, law,
                 grp["rate"].min(), grp["rate"].max(), len(grp))
    log.info("slowest asynchronous schedule found: %.6f (%d schedules)",
             exp["slowest_schedule_rate"], exp["evaluations"])
    if attempt:
        log.info("asynchronous certificate: %s", exp["certified"])
    else:
        log.info("%d agents > %d: no asynchronous certificate attempted", adj.shape[0],
                 s.certify_max_agents)
    # one run of the first law, densely, for the figure in the paper's layout
    rng = np.random.default_rng([s.seed, 2])
    x0, v0 = initial_conditions(rng, adj.shape[0])
    h = async_intervals(rng, adj.shape[0], tau_bar, s.horizon, laws[0], s.low, s.high)
    sim = simulate_async(adj, kp, kd, variant, x0, v0, h, s.horizon, dense=4)
    io.write_csv(table, df)
    io.write_json(json, dict(graph=g["name"], variant=variant, kp=kp, kd=kd, tau_bar=tau_bar,
                             certified=exp["certified"], certified_attempted=attempt, tol=s.tol,
                             slowest_schedule_rate=exp["slowest_schedule_rate"],
                             slowest_schedule_period=exp["slowest_schedule_period"],
                             empirical_min=float(df["rate"].min()), figure_law=laws[0]))
    io.write_npz(npz, sim.arrays())
    log.info("asynchronous %s/%s in %.1f s", graph, variant, time.perf_counter() - start)


def asynchronous_bracket(*, bracket, asynchronous, spec, bgraph, variant):
    """The slowest admissible schedule found at every ``(τ̄, h_min)`` of the settings.

    The graph is built from ``spec`` here (it need not be one the paper pipeline
    certifies); the search is seeded by ``default_rng([seed, crc32(spec), 3, variant])``.
    """
    import zlib

    import numpy as np

    from sdconsensus import graphs

    s = asynchronous
    start = time.perf_counter()
    adj = graphs.from_spec(spec).adjacency
    rng = np.random.default_rng([s.seed, zlib.crc32(spec.encode()), 3,
                                 zlib.crc32(variant.encode())])
    rows = async_brackets(adj, s.kp, s.kd, variant, s.bracket_pairs(), rng,
                          starts=s.bound_starts, key="disagreement_rate",
                          h_floor=s.search_h_floor, budget=s.search_budget)
    out = []
    for r in rows:
        log.info("%s/%s tau_bar=%g h_min=%g: %.6f 1/s after %d schedules (%s)", spec, variant,
                 r["tau_bar"], r["h_min"], r["rate"], r["evaluations"], describe(r["params"]))
        out.append(dict(tau_bar=r["tau_bar"], h_min=r["h_min"], upper=r["rate"],
                        params=r["params"], min_gap=r["min_gap"], max_gap=r["max_gap"],
                        period=r["period"], evaluations=r["evaluations"]))
    io.write_json(bracket, dict(graph=spec, variant=variant, kp=s.kp, kd=s.kd,
                                h_floor=s.search_h_floor, budget=s.search_budget, rows=out))
    log.info("asynchronous bracket %s/%s: %d searches in %.1f s", bgraph, variant, len(out),
             time.perf_counter() - start)


def asynchronous_clocked(*, bracket, clocked, asynchronous, spec, min_interval, bgraph):
    """The full protocol's certificate for intervals in ``[h_min, τ̄]`` (§3b), for every
    ``h_min`` of ``min_interval`` (s, one per path of ``clocked``, in order), each searched
    below the slowest schedule of the bracket at that pair (which no certificate
    exceeds).  One job per graph: the programme is compiled once and re-solved for every
    ``h_min``."""
    from sdconsensus import graphs
    from sdconsensus.asynchronous.clocked import certify_clocked_with

    s = asynchronous
    if len(clocked) != len(min_interval):
        raise ValueError(f"{len(clocked)} outputs for {len(min_interval)} values of h_min")
    adj = graphs.from_spec(spec).adjacency
    rows = io.read_json(bracket)["rows"]
    problems = []  # the compiled programmes, re-used along the h_min
    for path, h_min in zip(clocked, map(float, min_interval), strict=True):
        start = time.perf_counter()
        caps = [r["upper"] for r in rows if r["tau_bar"] == s.tau_bar and r["h_min"] == h_min]
        cap = float(caps[0]) if caps else None
        out = dict(graph=spec, variant="full", kp=s.kp, kd=s.kd, tau_bar=s.tau_bar,
                   h_min=h_min, degree=s.clocked_degree, pieces=s.clocked_pieces,
                   tol=s.clocked_tol, upper=cap, certified=None, attempted=False, reason=None)
        if adj.shape[0] > s.certify_max_agents:
            out["reason"] = (f"{adj.shape[0]} agents > certify_max_agents = "
                             f"{s.certify_max_agents}")
        elif cap is None or not cap > 0:
            out["reason"] = "no positive rate: the slowest schedule found does not decay"
        else:
            log.info("%s tau_bar=%g h_min=%g: searching below the slowest schedule's "
                     "%.6f 1/s", spec, s.tau_bar, h_min, cap)

            def progress(alpha, test, start=start):
                log.info(solve_line(alpha, test, time.perf_counter() - start))

            res = certify_clocked_with(adj, "full", s, h_min, cap, progress=progress,
                                       problems=problems)
            out.update(attempted=True, certified=res.alpha, solves=res.n_solves,
                       solver_failures=res.solver_failures)
            if res.certificate is not None:
                out.update(checked=res.certificate.checked_margin,
                           margin=res.certificate.margin)
            else:
                out["reason"] = "the certificate search found no feasible rate"
        io.write_json(path, out)
        log.info("clocked certificate %s h_min=%g: %s (upper %s) in %.1f s", bgraph, h_min,
                 out["certified"], cap, time.perf_counter() - start)


def asynchronous_table(*, tables, records, npz, certificates, brackets, clocked, tables_out,
                       decay_figure, states_figures, brackets_out, bracket_figure, style):
    import numpy as np
    import pandas as pd

    from sdconsensus.asynchronous.experiment import bracket_rows
    from sdconsensus.output import async_figures, evidence_figures, figures
    from sdconsensus.output import tables as tables_lib

    runs = pd.concat([pd.read_csv(p) for p in tables], ignore_index=True)
    recs = [io.read_json(p) for p in records]
    certs = pd.read_csv(certificates)
    rows = [summary_row(rec, runs, certs) for rec in recs]
    tables_lib.write_tables(pd.DataFrame(rows), tables_out)
    evidence_figures.async_decay_figure(runs, recs, certs, decay_figure, style)
    for rec, path, paths in zip(recs, npz, figure_pairs(states_figures), strict=True):
        with np.load(path) as z:
            sim = {k: z[k] for k in ("t", "x", "v")}
        figures.states_figure(sim, f"Asynchronous exchange ({rec['figure_law']} law): "
                              f"{figures.variant_label(rec['variant'])} protocol, graph "
                              f"{rec['graph']}", paths, style)
    for r in rows:
        log.info("%s", r)
    bracket = pd.DataFrame(bracket_rows([io.read_json(p) for p in brackets], recs,
                                        [io.read_json(p) for p in clocked]))
    tables_lib.write_tables(bracket, brackets_out)
    async_figures.async_bracket_figure(bracket, bracket_figure, style)
    for r in bracket.to_dict("records"):
        log.info("bracket %s", r)
