"""The gain design's search machinery, shared by its certificate search and its polish.

Rates are in 1/s, gains enter the optimiser as ``u = (ln k_p, ln k_d)``; an evaluator is
a callable ``(kp, kd) -> point`` whose points carry ``kp``, ``kd`` and ``alpha`` (``None``:
not certified) and which counts its distinct points in ``n_evaluations``
(:class:`~sdconsensus.analysis.network_rate.RateEvaluator`,
:class:`~sdconsensus.analysis.design_tight.TightEvaluator`).
"""

from __future__ import annotations

import numpy as np


def fmt_rate(alpha):
    return "not certified" if alpha is None else f"{alpha:.6g}"


def grid_starts(land, count):
    """Up to ``count`` cells ``(i, j)`` of the landscape: local maxima, best first.

    A cell qualifies if no certified 8-neighbour is larger and it is no neighbour of a
    cell already taken (a plateau gives one start, not many).  Ties go to the first cell
    in row-major order.
    """
    finite = np.argwhere(np.isfinite(land))
    order = sorted(map(tuple, finite), key=lambda ij: (-land[ij], ij))
    taken = []
    for i, j in order:
        if len(taken) >= count:
            break
        nb = land[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
        if np.nanmax(nb) > land[i, j]:
            continue
        if any(abs(i - a) <= 1 and abs(j - b) <= 1 for a, b in taken):
            continue
        taken.append((int(i), int(j)))
    return taken


def nelder_mead(ev, x0, step, box, xatol, tol, budget, on_point):
    """One bounded Nelder-Mead run on ``−α(e^u)`` from ``x0`` (ln gains); its best point.

    The initial simplex is ``x0`` and ``x0 + step_k e_k`` (mirrored at the box).  An
    uncertified point scores ``+1`` (every certified one scores ``−α ≤ 0``).
    """
    from scipy.optimize import minimize

    lo, hi = box
    x0 = np.clip(np.asarray(x0, float), lo, hi)
    simplex = [x0]
    for k in range(2):
        e = np.zeros(2)
        e[k] = step[k]
        v = x0 + e if x0[k] + e[k] <= hi[k] else x0 - e
        simplex.append(np.clip(v, lo, hi))
    maxfev = budget - ev.n_evaluations
    if maxfev <= 0:
        return x0

    def f(u):
        r = ev(float(np.exp(u[0])), float(np.exp(u[1])))
        on_point(r)
        return 1.0 if r.alpha is None else -r.alpha

    res = minimize(f, x0, method="Nelder-Mead", bounds=list(zip(lo, hi, strict=True)),
                   options=dict(initial_simplex=np.array(simplex), xatol=xatol,
                                fatol=0.5 * tol, maxfev=int(maxfev)))
    return np.clip(res.x, lo, hi)


def better(a, b):
    """Whether rate ``a`` is strictly better than ``b`` (``None``: not certified)."""
    return a is not None and (b is None or a > b)


def keep_best(state, path):
    """The refinement's callback: ``state["best"]`` takes every better point, which
    ``path`` records."""
    def on_point(r):
        if better(r.alpha, state["best"].alpha):
            state["best"] = r
            path.append((r.kp, r.kd, r.alpha))
    return on_point
