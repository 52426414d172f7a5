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
from sdconsensus.settings import CertificationSettings, SearchSettings

log = logging.getLogger(__name__)


def lambda_grid(points, lo=-1.0, hi=0.95):
    """The λ grid of the α-versus-λ curve: ``points`` values on ``[lo, hi]``."""
    return np.round(np.linspace(lo, hi, int(points)), 12)


def lambda_curve(kp, kd, tau_bar, variant, method, lambdas,
                 certification: CertificationSettings | None = None, progress=None):
    """Certified α of a single mode for each λ (one compiled family for all of them).

    ``lambdas`` are eigenvalues of ``W``; each is certified at its factor
    ``modes.mode_parameter(variant, λ)``, with ``certification`` (default
    ``CertificationSettings()``).

    Returns
    -------
    list of dict with ``variant, method, lambda, alpha, solver_failures``
    """
    c = CertificationSettings() if certification is None else certification
    A, B = system_matrices(kp, kd, variant)
    fam = families.make(method, A, B, tau_bar, c)
    rows = []
    for i, lam in enumerate(lambdas, 1):
        res = fam.max_alpha(float(mode_parameter(variant, float(lam))), tol=c.tol)
        rows.append({"variant": variant, "method": method, "lambda": float(lam),
                     "alpha": res.alpha, "solver_failures": res.solver_failures})
        if progress:
            progress(f"lambda {i}/{len(lambdas)} = {lam:+.4f}: alpha = {res.alpha}")
    return rows


def tau_curve(eigenvalues, kp, kd, tau_bars, variant, method,
              certification: CertificationSettings | None = None, n_grid=bounds.DEFAULT_GRID,
              progress=None):
    """Network α (minimum over the graph's modes) for each τ̄, with its binding mode.

    The modes are certified in order of their constant-sampling bounds on ``n_grid``
    intervals (:func:`mode_tables.network_max_alpha`), with ``certification`` (default
    ``CertificationSettings()``).  A certificate valid up to τ̄' is valid at every smaller
    τ̄, so each point reports the best certificate among its own and those of the larger
    τ̄ of the list (monotone in τ̄ by construction); ``from_tau_bar`` says whose it is.
    The points are certified from the largest τ̄ down, each searched above the
    certificate it inherits only (``alpha_min`` of ``network_max_alpha``).

    Returns
    -------
    list of dict with ``variant, method, tau_bar, alpha, binding_lambda, from_tau_bar``
    """
    s = CertificationSettings() if certification is None else certification
    lams, _ = distinct_modes(eigenvalues)
    A, B = system_matrices(kp, kd, variant)
    cs = mode_parameter(variant, lams)
    out, best = [], None  # best: the point whose certificate holds at every smaller τ̄
    # from the largest τ̄ down: a point only has to beat the certificate it inherits, so
    # its search starts there (and stops at the first mode not certified there)
    for tau in sorted(tau_bars, reverse=True):
        ub = [bounds.constant_sampling_bound(A, c * B, tau, n_grid, h_min=s.h_min).upper_bound
              for c in cs]
        fam = families.make(method, A, B, tau, s)
        inherit = best is not None and tau >= s.h_min
        floor = best["alpha"] if inherit else 0.0
        alpha, binding = certify.network_max_alpha(fam, lams, ub, s.tol, factors=cs,
                                                   alpha_min=floor)
        if progress:
            progress(f"tau_bar = {tau:g}: network alpha = {alpha} (binding lambda {binding})"
                     + (f", searched above {floor:.6g} (tau_bar = {best['from_tau_bar']:g})"
                        if inherit else ""))
        row = {"variant": variant, "method": method, "tau_bar": float(tau),
               "alpha": alpha, "binding_lambda": binding, "from_tau_bar": float(tau)}
        if inherit and (alpha is None or alpha < floor):
            # a certificate valid for intervals up to τ̄' holds for every smaller τ̄ ≥ h_min
            row.update(alpha=best["alpha"], binding_lambda=best["binding_lambda"],
                       from_tau_bar=best["from_tau_bar"])
        out.append(row)
        if row["alpha"] is not None:
            best = row
    return out[::-1]


def lambda_bounds(kp, kd, tau_bar, variant, lambdas, search: SearchSettings | None = None):
    """Best upper bound of each single mode λ (``search``: the sequences tried by
    :func:`bounds.mode_upper_bound`).

    Returns
    -------
    list of dict with ``variant, lambda, upper_bound, constant_bound, worst_sequence``
    """
    A, B = system_matrices(kp, kd, variant)
    rows = []
    for lam in sorted(float(x) for x in lambdas):
        b = bounds.mode_upper_bound(A, mode_parameter(variant, lam) * B, tau_bar, search)
        rows.append({"variant": variant, "lambda": lam, "upper_bound": b["upper_bound"],
                     "constant_bound": b["constant_bound"],
                     "worst_sequence": b["worst_sequence"]})
    return rows


def tau_bounds(eigenvalues, kp, kd, tau_bars, variant, search: SearchSettings | None = None):
    """Network bound (minimum over the graph's modes) for each τ̄ (``search``: the
    sequences tried by :func:`bounds.mode_upper_bound`), monotone in τ̄ by construction.

    A sequence admissible at τ̄ is admissible at every larger τ̄, so each mode's bound at
    τ̄ is the smallest of its own search and the exact rates, at this mode, of the worst
    sequences found at every smaller τ̄ of the list.

    Returns
    -------
    list of dict with ``variant, tau_bar, upper_bound, worst_sequence`` (the sequence
    attaining the network bound, :func:`bounds.format_sequence`)
    """
    lams, _ = distinct_modes(eigenvalues)
    A, B = system_matrices(kp, kd, variant)
    factors = mode_parameter(variant, lams)
    found = []  # worst sequences of the smaller τ̄, as text
    # a sequence's rate at a mode does not depend on τ̄: each is computed once per mode
    rates = {}

    def rate(k, text):
        if (k, text) not in rates:
            rates[k, text] = bounds.sequence_rate(A, factors[k] * B, bounds.parse_runs(text))
        return rates[k, text]

    out = []
    for tau in sorted(tau_bars):
        best = None
        own = []
        for k, c in enumerate(factors):
            b = bounds.mode_upper_bound(A, c * B, tau, search)
            own.append(b["worst_sequence"])
            cands = [(b["upper_bound"], b["worst_sequence"])]
            cands += [(rate(k, t), t) for t in found]
            mode_best = min(cands, key=lambda x: x[0])
            if best is None or mode_best[0] < best[0]:
                best = mode_best
        found += [t for t in dict.fromkeys(own) if t not in found]
        out.append({"variant": variant, "tau_bar": float(tau), "upper_bound": float(best[0]),
                    "worst_sequence": best[1]})
    return out
