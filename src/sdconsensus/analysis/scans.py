"""Certified rates along a curve: against the mode eigenvalue λ, and against τ̄.

Plain functions over the families of :mod:`sdconsensus.families` and the bounds of
:mod:`sdconsensus.analysis.bounds`; the pipeline's ``curves`` stage writes what they return.
"""

from __future__ import annotations

import logging

import numpy as np

from sdconsensus import families
from sdconsensus.analysis import bounds
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.modes import distinct_modes, mode_parameter, system_matrices

log = logging.getLogger(__name__)


def lambda_grid(points, lo=-1.0, hi=0.95):
    """The λ grid of the α-versus-λ curve: ``points`` values on ``[lo, hi]``."""
    return np.round(np.linspace(lo, hi, int(points)), 12)


def lambda_curve(kp, kd, tau_bar, variant, method, lambdas, tol=1e-3, margin=None,
                 cells=None, order=None, h_min=0.0, progress=None):
    """Certified α of a single mode for each λ (one compiled family for all of them).

    ``lambdas`` are eigenvalues of ``W``; each is certified at its factor
    ``modes.mode_parameter(variant, λ)``.

    Returns
    -------
    list of dict with ``variant, method, lambda, alpha, solver_failures``
    """
    A, B = system_matrices(kp, kd, variant)
    kw = {} if margin is None else {"margin": margin}
    fam = families.make(method, A, B, tau_bar, cells=cells, order=order, h_min=h_min, **kw)
    rows = []
    for i, lam in enumerate(lambdas, 1):
        res = fam.max_alpha(float(mode_parameter(variant, float(lam))), tol=tol)
        rows.append({"variant": variant, "method": method, "lambda": float(lam),
                     "alpha": res.alpha, "solver_failures": res.solver_failures})
        if progress:
            progress(f"lambda {i}/{len(lambdas)} = {lam:+.4f}: alpha = {res.alpha}")
    return rows


def tau_curve(eigenvalues, kp, kd, tau_bars, variant, method, tol=1e-3, margin=None,
              cells=None, order=None, h_min=0.0, n_grid=bounds.DEFAULT_GRID, progress=None):
    """Network α (minimum over the graph's modes) for each τ̄, with its binding mode.

    Returns
    -------
    list of dict with ``variant, method, tau_bar, alpha, binding_lambda``
    """
    lams, _ = distinct_modes(eigenvalues)
    A, B = system_matrices(kp, kd, variant)
    kw = {} if margin is None else {"margin": margin}
    out = []
    for tau in sorted(tau_bars):
        cs = mode_parameter(variant, lams)
        ub = [bounds.constant_sampling_bound(A, c * B, tau, n_grid, h_min=h_min).upper_bound
              for c in cs]
        fam = families.make(method, A, B, tau, cells=cells, order=order, h_min=h_min, **kw)
        alpha, binding = certify.network_max_alpha(fam, lams, ub, tol, factors=cs)
        out.append({"variant": variant, "method": method, "tau_bar": float(tau),
                    "alpha": alpha, "binding_lambda": binding})
        if progress:
            progress(f"tau_bar = {tau:g}: network alpha = {alpha} (binding lambda {binding})")
    return out


def lambda_bounds(kp, kd, tau_bar, variant, lambdas, **search):
    """Best upper bound of each single mode λ (``search``: :func:`bounds.mode_upper_bound`'s
    settings).

    Returns
    -------
    list of dict with ``variant, lambda, upper_bound, constant_bound, worst_sequence``
    """
    A, B = system_matrices(kp, kd, variant)
    rows = []
    for lam in sorted(float(x) for x in lambdas):
        b = bounds.mode_upper_bound(A, mode_parameter(variant, lam) * B, tau_bar, **search)
        rows.append({"variant": variant, "lambda": lam, "upper_bound": b["upper_bound"],
                     "constant_bound": b["constant_bound"],
                     "worst_sequence": b["worst_sequence"]})
    return rows


def tau_bounds(eigenvalues, kp, kd, tau_bars, variant, **search):
    """Network bound (minimum over the graph's modes) for each τ̄ (``search``: the
    settings of :func:`bounds.mode_upper_bound`).

    Returns
    -------
    list of dict with ``variant, tau_bar, upper_bound``
    """
    lams, _ = distinct_modes(eigenvalues)
    A, B = system_matrices(kp, kd, variant)
    out = []
    for tau in sorted(tau_bars):
        ub = min(bounds.mode_upper_bound(A, c * B, tau, **search)["upper_bound"]
                 for c in mode_parameter(variant, lams))
        out.append({"variant": variant, "tau_bar": float(tau), "upper_bound": ub})
    return out
