"""Stage ``curves``: certified α against λ and against τ̄, with the exact bounds."""

from __future__ import annotations

import time

from sdconsensus import io
from sdconsensus.analysis import scans as curves_lib
from sdconsensus.stages import log


def _write(path, rows):
    import pandas as pd

    io.write_csv(path, pd.DataFrame(rows))


def curve_lambda(*, table, kp, kd, tau_bar, points, certification, variant, method):
    start = time.perf_counter()
    rows = curves_lib.lambda_curve(kp, kd, tau_bar, variant, method,
                                   curves_lib.lambda_grid(points), certification,
                                   progress=log.info)
    _write(table, rows)
    log.info("%d points in %.2f s", len(rows), time.perf_counter() - start)


def curve_tau(*, graph_json, table, kp, kd, tau_bars, certification, n_grid, variant, method):
    start = time.perf_counter()
    g = io.read_json(graph_json)
    rows = curves_lib.tau_curve(g["eigenvalues"], kp, kd, tau_bars, variant, method,
                                certification, n_grid=n_grid, progress=log.info)
    _write(table, rows)
    log.info("%d tau_bar values in %.2f s", len(rows), time.perf_counter() - start)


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


def curve_figures(*, lam, lam_bound, tau, tau_bound, alpha_vs_lambda, alpha_vs_tau_bar,
                  brackets, title_lambda, title_tau, style):
    import pandas as pd

    from sdconsensus.output import figures  # matplotlib only in the jobs that draw

    def cat(paths):
        return pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)

    curves = {"lambda": (cat(lam), cat(lam_bound)), "tau_bar": (cat(tau), cat(tau_bound))}
    figures.curve_figure(*curves["lambda"], "lambda", r"mode eigenvalue $\lambda$",
                         title_lambda, alpha_vs_lambda, style)
    figures.curve_figure(*curves["tau_bar"], "tau_bar",
                         r"maximal sampling interval $\bar\tau$ (s)", title_tau,
                         alpha_vs_tau_bar, style)
    figures.bracket_figure(curves, brackets, style)
    log.info("curves drawn")
