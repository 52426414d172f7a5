"""Stage ``evidence``: Monte Carlo decay, the consensus value, the claims audit."""

from __future__ import annotations

import json
import time

from sdconsensus import io
from sdconsensus.analysis import decay as decay_lib  # the stages below take its names
from sdconsensus.analysis.claims import audit_claims
from sdconsensus.analysis.consensus import consensus_table
from sdconsensus.output import tables
from sdconsensus.stages import log


def decay(*, graph_json, bounds_table, table, evidence, search, graph, variant):
    import numpy as np
    import pandas as pd

    kp, kd, tau_bar = evidence.kp, evidence.kd, evidence.tau_bar
    g = io.read_json(graph_json)
    start = time.perf_counter()
    worst = decay_lib.stored_worst_sequence(pd.read_csv(bounds_table,
                                                        dtype={"worst_sequence": str}),
                                            kp, kd, tau_bar)
    if worst is None:
        log.info("no stored bound for kp=%g kd=%g tau_bar=%g: searching the worst sequence",
                 kp, kd, tau_bar)
    rows = decay_lib.monte_carlo(np.array(g["adjacency"], float), np.array(g["pi"]),
                                 g["eigenvalues"], variant, evidence, search, worst=worst,
                                 progress=log.info)
    df = pd.DataFrame(rows).assign(graph=g["name"], kp=kp, kd=kd, tau_bar=tau_bar,
                                   variant=variant)
    io.write_csv(table, df)
    for law, grp in df.groupby("law"):
        log.info("%s/%s %s: rates %.4f..%.4f over %d runs", graph, variant, law,
                 grp["rate"].min(), grp["rate"].max(), len(grp))
    log.info("%d runs in %.2f s", len(df), time.perf_counter() - start)


def decay_table(*, decay, certificates, tables_out, figure, style):
    import pandas as pd

    from sdconsensus.output import evidence_figures

    df = decay_lib.decay_table([pd.read_csv(p, dtype={"sequence": str}) for p in decay])
    tables.write_tables(df, tables_out)
    evidence_figures.decay_figure(df, pd.read_csv(certificates), figure, style)
    log.info("decay table: %d runs", len(df))


def consensus_value(*, sims, variants, tables_out, figure, kp, kd, tau_bar, style):
    import pandas as pd

    from sdconsensus.output import evidence_figures

    sims = [sims] if isinstance(sims, str) else sims
    rows = consensus_table({v: io.read_npz(p) for v, p in
                            zip(variants, sims, strict=True)}, kp, kd)
    df = pd.DataFrame(rows)
    tables.write_tables(df, tables_out)
    log.info("consensus value: %s", df[["variant", "predicted_position", "simulated_position",
                                        "position_error"]].to_dict("records"))
    evidence_figures.beta_figure(kp, kd, tau_bar, figure, style, variants=variants)


def claims(*, certificates, modes, decay, tables_out):
    import pandas as pd

    rows = audit_claims(pd.read_csv(certificates), pd.read_csv(modes), pd.read_csv(decay))
    for r in rows:
        r["values"] = json.dumps(r.get("values", {}), sort_keys=True)
    df = pd.DataFrame(rows, columns=["id", "claim", "computed", "how", "verdict", "values"])
    tables.write_tables(df, tables_out)
    for r in rows:
        log.info("%s: %s", r["id"], r["verdict"])
