"""Stage ``curves``: certified α against λ and against τ̄, with the exact bounds."""

from __future__ import annotations

import time

from .. import curves as curves_lib
from .. import io
from . import log


def _write(path, rows):
    import pandas as pd

    io.write_csv(path, pd.DataFrame(rows))


def curve_lambda(*, table, kp, kd, tau_bar, points, tol, margin, cells, variant, method):
    start = time.perf_counter()
    rows = curves_lib.lambda_curve(kp, kd, tau_bar, variant, method,
                                   curves_lib.lambda_grid(points), tol=tol, margin=margin,
                                   cells=cells, progress=log.info)
    _write(table, rows)
    log.info("%d points in %.2f s", len(rows), time.perf_counter() - start)


def curve_tau(*, graph_json, table, kp, kd, tau_bars, tol, margin, cells, n_grid, variant,
              method):
    start = time.perf_counter()
    g = io.read_json(graph_json)
    rows = curves_lib.tau_curve(g["eigenvalues"], kp, kd, tau_bars, variant, method, tol=tol,
                                margin=margin, cells=cells, n_grid=n_grid, progress=log.info)
    _write(table, rows)
    log.info("%d tau_bar values in %.2f s", len(rows), time.perf_counter() - start)


def curve_bounds(*, graph_json, lam, tau, kp, kd, tau_bar, tau_bars, points, n_grid,
                 sequence_length, sequence_grid, variant):
    start = time.perf_counter()
    rows = curves_lib.lambda_bounds(kp, kd, tau_bar, variant, curves_lib.lambda_grid(points),
                                    n_grid, sequence_length, sequence_grid)
    _write(lam, rows)
    g = io.read_json(graph_json)
    trows = curves_lib.tau_bounds(g["eigenvalues"], kp, kd, tau_bars, variant, n_grid,
                                  sequence_length, sequence_grid)
    _write(tau, trows)
    log.info("bounds for %d lambda and %d tau_bar values in %.2f s", len(rows), len(trows),
             time.perf_counter() - start)


def curve_figures(*, lam, lam_bound, tau, tau_bound, alpha_vs_lambda, alpha_vs_tau_bar,
                  title_lambda, title_tau, style):
    import pandas as pd

    from .. import figures  # matplotlib only in the jobs that draw

    def cat(paths):
        return pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)

    figures.curve_figure(cat(lam), cat(lam_bound), "lambda", r"mode eigenvalue $\lambda$",
                         title_lambda, alpha_vs_lambda, style)
    figures.curve_figure(cat(tau), cat(tau_bound), "tau_bar",
                         r"maximal sampling interval $\bar\tau$ (s)", title_tau,
                         alpha_vs_tau_bar, style)
    log.info("curves drawn")
