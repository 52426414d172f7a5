"""Stage ``sweeps``: one chunk of a sweep, the sweep's table, and its figures."""

from __future__ import annotations

import time

from sdconsensus import io
from sdconsensus.analysis import sweeps as sweeps_lib
from sdconsensus.stages import log


def sweep_chunk(*, table, brackets, values, certification, search, bracket, sweep, chunk):
    import collections

    start = time.perf_counter()
    log.info("chunk %s of sweep %s: graph %s, %s, %s, tau_bar=%g, kp=%g, %d kd values", chunk,
             sweep, values["graph"], values["variant"], "+".join(values["methods"]),
             values["tau_bar"], values["kp"], len(values["kd"]))
    rows = sweeps_lib.run_chunk(values, certification, search=search, bracket=bracket,
                                progress=log.info)
    io.write_rows(table, rows, columns=sweeps_lib.COLUMNS)  # without pandas
    log.info("certified in %.2f s; refining the brackets to %g", time.perf_counter() - start,
             bracket.target)
    refined = sweeps_lib.refine_chunk(rows, bracket, certification, search, progress=log.info)
    io.write_rows(brackets, refined, columns=sweeps_lib.BRACKET_COLUMNS)
    counts = collections.Counter(r["refined"] for r in refined)
    log.info("chunk done in %.2f s: %s", time.perf_counter() - start,
             ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))


def sweep_aggregate(*, chunks, brackets, table, bracket, sweep):
    import pandas as pd

    df = sweeps_lib.aggregate([pd.read_csv(p) for p in chunks],
                              [pd.read_csv(p) for p in brackets], bracket.soundness_tol)
    io.write_csv(table, df, float_format="%.10g")
    line = sweeps_lib.summary_line(sweep, df)
    log.info(line)
    print(line, flush=True)


def sweep_figure(*, table, figure, style, sweep, kind):
    import pandas as pd

    from sdconsensus.output import figures  # matplotlib only in the jobs that draw

    titles = {"tau": f"Sweep {sweep}: certified network rate against the sampling bound",
              "gains": f"Sweep {sweep}: certified network rate over the gains",
              "size": f"Sweep {sweep}: certified network rate against network size"}
    figures.sweep_figure(pd.read_csv(table), kind, titles[kind], figure, style)
    log.info("sweep %s: %s figure drawn", sweep, kind)
