"""Stage ``bounds``: exact upper bounds of every mode of one graph."""

from __future__ import annotations

import time

from sdconsensus import io
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.stages import log


def bounds(*, graph_json, table, kp, kd, tau_bar, search, graph, variant):
    g = io.read_json(graph_json)
    start = time.perf_counter()
    rows = certify.bound_modes_table(g["name"], g["eigenvalues"], kp, kd, tau_bar, variant,
                                     search, progress=log.info)
    io.write_rows(table, rows)
    log.info("%s: %d mode bounds (%s) in %.2f s", graph, len(rows), variant,
             time.perf_counter() - start)
