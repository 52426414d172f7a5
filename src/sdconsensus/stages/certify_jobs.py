"""Stage ``certify``: the maximal certified α of every mode of one graph."""

from __future__ import annotations

import time

from sdconsensus import io
from sdconsensus.analysis import mode_tables as certify_lib
from sdconsensus.stages import log


def certify(*, graph_json, tables, kp, kd, tau_bar, methods, certification, graph, variant):
    """One table per method of ``methods`` (in the order of ``tables``)."""
    g = io.read_json(graph_json)
    for table, method in zip(tables, methods, strict=True):
        start = time.perf_counter()
        rows = certify_lib.certify_modes_table(g["name"], g["eigenvalues"], kp, kd, tau_bar,
                                               variant, method, certification,
                                               progress=log.info)
        io.write_rows(table, rows)
        fails = sum(r["solver_failures"] for r in rows)
        log.info("%s: %d mode certificates (%s/%s) in %.2f s, %d solver failures counted as "
                 "not certified", graph, len(rows), variant, method,
                 time.perf_counter() - start, fails)
