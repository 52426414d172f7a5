"""Stage ``design``: the gains that maximise the certified network rate, per graph."""

from __future__ import annotations

from sdconsensus import io
from sdconsensus.analysis import design as design_lib
from sdconsensus.stages import figure_pairs, log


def design(*, graph_json, json, design, certification, search, bracket, graph, variant):
    g = io.read_json(graph_json)
    res = design_lib.design_gains(g["eigenvalues"], variant, design, certification, search,
                                  progress=log.info, bracket=bracket)
    # the wall time goes to the log, not the record, so that reruns give identical files
    record = dict(res.to_dict(), graph=g["name"])
    record.pop("wall_time", None)
    io.write_json(json, record)
    log.info("designed %s/%s: kp=%s kd=%s alpha=%s (compare %s: %s), %d gain points in %.1f s",
             graph, variant, res.kp, res.kd, res.alpha, list(design.compare or []),
             None if res.compare is None else res.compare.alpha, res.n_evaluations,
             res.wall_time)
    log.info("tight footing: design %s, compare %s, speed-up %s", res.tight,
             res.compare_tight, res.tight_speedup)


def design_table(*, designs, tables_out, figures, style):
    import pandas as pd

    from sdconsensus.output import evidence_figures, tables

    records = [io.read_json(p) for p in designs]
    df = pd.DataFrame([tables.design_row(r) for r in records])
    tables.write_tables(df, tables_out)
    for rec, paths in zip(records, figure_pairs(figures), strict=True):
        evidence_figures.design_figure(rec, paths, style)
    log.info("%d designs tabulated", len(records))

