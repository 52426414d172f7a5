"""Stage ``asynchronous``: per-agent broadcast instants, simulated, bounded and certified."""

from __future__ import annotations

import time

from sdconsensus import io
from sdconsensus.asynchronous import (
    async_experiment,
    async_intervals,
    simulate_async,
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


def asynchronous_table(*, tables, records, npz, certificates, tables_out, decay_figure,
                       states_figures, style):
    import numpy as np
    import pandas as pd

    from sdconsensus.output import evidence_figures, figures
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
