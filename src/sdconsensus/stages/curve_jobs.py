"""Stage ``curves``: certified α against λ and against τ̄, with the exact bounds."""

from __future__ import annotations

import time

from sdconsensus import io
from sdconsensus.analysis import refinement
from sdconsensus.analysis import scans as curves_lib
from sdconsensus.stages import log


def _write(path, rows):
    io.write_rows(path, rows)  # without pandas: these jobs only write their rows


def curve_lambda(*, tables, kp, kd, tau_bar, points, methods, certification, variant):
    """One table per method of ``methods`` (in the order of ``tables``)."""
    for table, method in zip(tables, methods, strict=True):
        start = time.perf_counter()
        rows = curves_lib.lambda_curve(kp, kd, tau_bar, variant, method,
                                       curves_lib.lambda_grid(points), certification,
                                       progress=log.info)
        _write(table, rows)
        log.info("%s: %d points in %.2f s", method, len(rows), time.perf_counter() - start)


def curve_tau(*, graph_json, tables, kp, kd, tau_bars, methods, certification, n_grid,
              variant):
    """One table per method of ``methods`` (in the order of ``tables``)."""
    g = io.read_json(graph_json)
    for table, method in zip(tables, methods, strict=True):
        start = time.perf_counter()
        rows = curves_lib.tau_curve(g["eigenvalues"], kp, kd, tau_bars, variant, method,
                                    certification, n_grid=n_grid, progress=log.info)
        _write(table, rows)
        log.info("%s: %d tau_bar values in %.2f s", method, len(rows),
                 time.perf_counter() - start)


def curve_bounds(*, graph_json, lam, tau, kp, kd, tau_bar, tau_bars, points, search, variant):
    start = time.perf_counter()
    rows = curves_lib.lambda_bounds(kp, kd, tau_bar, variant, curves_lib.lambda_grid(points),
                                    search)
    _write(lam, rows)
    g = io.read_json(graph_json)
    trows = curves_lib.tau_bounds(g["eigenvalues"], kp, kd, tau_bars, variant, search)
    _write(tau, trows)
    log.info("bounds for %d lambda and %d tau_bar values in %.2f s", len(rows), len(trows),
             time.perf_counter() - start)


def curve_brackets_lambda(*, certs, bound, table, kp, kd, tau_bar, bracket, certification,
                          search, variant):
    start = time.perf_counter()
    rows = refinement.lambda_brackets(_records(certs), io.read_records(bound), kp, kd,
                                      tau_bar, variant, bracket, certification, search,
                                      progress=log.info)
    _write_brackets(table, rows, start)


def curve_brackets_tau(*, graph_json, certs, bound, table, graph, kp, kd, bracket,
                       certification, search, variant):
    start = time.perf_counter()
    g = io.read_json(graph_json)
    rows = refinement.tau_brackets(g["eigenvalues"], _records(certs), io.read_records(bound),
                                   graph, kp, kd, variant, bracket, certification, search,
                                   progress=log.info)
    _write_brackets(table, rows, start)


def _write_brackets(table, rows, start):
    import pandas as pd

    io.write_csv(table, pd.DataFrame(rows, columns=refinement.BRACKET_COLUMNS))
    counts = {k: sum(r["refined"] == k for r in rows) for k in refinement.REFINED}
    log.info("%d brackets (%s) in %.2f s", len(rows),
             ", ".join(f"{v} {k}" for k, v in counts.items()), time.perf_counter() - start)


def curve_brackets_table(*, tables, table):
    import pandas as pd

    frames = [pd.read_csv(p, dtype={"worst_sequence": str}) for p in tables]
    io.write_csv(table, pd.concat(frames, ignore_index=True)[refinement.BRACKET_COLUMNS])
    log.info("%d brackets from %d variants", sum(len(f) for f in frames), len(frames))


def _records(paths):
    return [r for p in paths for r in io.read_records(p)]


def curve_figures(*, lam, lam_bound, tau, tau_bound, bracket_table, alpha_vs_lambda,
                  alpha_vs_tau_bar, brackets, title_lambda, title_tau, style):
    import pandas as pd

    from sdconsensus.output import figures  # matplotlib only in the jobs that draw

    def cat(paths):
        return pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)

    curves = {"lambda": (cat(lam), cat(lam_bound)), "tau_bar": (cat(tau), cat(tau_bound))}
    br = pd.read_csv(bracket_table, dtype={"worst_sequence": str})
    figures.curve_figure(*curves["lambda"], "lambda", r"mode eigenvalue $\lambda$",
                         title_lambda, alpha_vs_lambda, style,
                         refined=br[br["curve"] == "lambda"])
    figures.curve_figure(*curves["tau_bar"], "tau_bar",
                         r"maximal sampling interval $\bar\tau$ (s)", title_tau,
                         alpha_vs_tau_bar, style, refined=br[br["curve"] == "tau_bar"])
    figures.bracket_figure(br, brackets, style)
    log.info("curves drawn")
