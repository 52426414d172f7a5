"""Network-level certification: modes of a graph × gains × τ̄ × variant × method.

These functions are what the pipeline's jobs and the CLI both call.  They return
plain records (lists of dicts) with ``None`` where nothing could be certified.
"""

from __future__ import annotations

import itertools
import logging
import time

import numpy as np

from sdconsensus import families
from sdconsensus.analysis import bounds as _bounds
from sdconsensus.modes import distinct_modes, mode_parameter, system_matrices
from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings

log = logging.getLogger(__name__)

#: a certificate may exceed the exact bound by at most this much and still count as sound
DEFAULT_SOUNDNESS_TOL = BracketSettings.soundness_tol


def network_max_alpha(family, lambdas, upper_bounds, tol=CertificationSettings.tol, on_mode=None,
                      factors=None, alpha_min=0.0):
    """Network rate (minimum over modes) without certifying every mode to the end.

    Modes are taken in order of increasing upper bound; once a network value
    ``α_net`` is known, a further mode only has to be tested just below it (one
    solve when it reaches it, a bisection below ``α_net`` when it does not).
    ``factors`` are the modes' factors of ``B`` (``modes.mode_parameter`` of
    ``lambdas``; default: the eigenvalues themselves); the binding mode is reported by
    its eigenvalue.  With ``alpha_min`` (1/s; a network rate already certified by
    another method) every mode is searched above it only, and the first mode not
    certified there ends the search with nothing: only a better certificate helps.

    Returns
    -------
    alpha : float or None
    binding_lambda : float or None
    """
    factors = lambdas if factors is None else factors
    order = np.argsort(upper_bounds, kind="stable")
    net, binding = None, None
    for k in order:
        res = family.max_alpha(float(factors[k]), tol=tol,
                               alpha_max=None if net is None else net + 0.5 * tol,
                               alpha_min=alpha_min)
        if on_mode is not None:
            on_mode(res)
        # a family that verifies its candidates may report a rate below alpha_min: that
        # mode is not certified above it either
        if res.alpha is None or res.alpha < alpha_min:
            return None, float(lambdas[k])
        if net is None or res.alpha < net:
            net, binding = res.alpha, float(lambdas[k])
    return net, binding


def certify_modes_table(graph, eigenvalues, kps, kds, tau_bars, variant, method,
                        certification: CertificationSettings | None = None, progress=None):
    """Maximal certified α for every distinct mode and every (k_p, k_d, τ̄).

    ``certification`` holds the tolerance, margin, backend, the lifted and polar
    families' options and ``h_min`` (default ``CertificationSettings()``).  One problem
    is compiled per (k_p, k_d, τ̄) and method and re-solved for each mode and search
    step; mode λ is certified at the factor ``modes.mode_parameter(variant, λ)`` of ``B``
    (the rows keep λ itself).

    Returns
    -------
    list of dict
        Keys ``graph, kp, kd, tau_bar, h_min, variant, method, mode, lambda,
        multiplicity, alpha, n_solves, solver_failures``; ``alpha`` is ``None`` when not
        even α = 0 is certified.  ``progress`` (optional) is called with one line per
        mode.
    """
    c = CertificationSettings() if certification is None else certification
    lams, mult = distinct_modes(eigenvalues)
    rows = []
    combos = list(itertools.product(kps, kds, tau_bars))
    for n, (kp, kd, tau) in enumerate(combos, 1):
        start = time.perf_counter()
        A, B = system_matrices(kp, kd, variant)
        family = families.make(method, A, B, tau, c)
        for i, (lam, mu) in enumerate(zip(lams, mult, strict=True)):
            res = family.max_alpha(mode_parameter(variant, lam), tol=c.tol)
            rows.append(dict(graph=graph, kp=float(kp), kd=float(kd), tau_bar=float(tau),
                             h_min=float(c.h_min), variant=variant, method=method, mode=i,
                             **{"lambda": lam}, multiplicity=int(mu), alpha=res.alpha,
                             n_solves=res.n_solves, solver_failures=res.solver_failures))
            if progress:
                progress(f"mode {i + 1}/{lams.size} lambda = {lam:+.4f}: alpha = {res.alpha}"
                         f" ({res.n_solves} solves)")
        log.info("certified %d/%d: kp=%g kd=%g tau_bar=%g %s/%s, %d modes in %.2f s",
                 n, len(combos), kp, kd, tau, variant, method, len(lams),
                 time.perf_counter() - start)
    return rows


def bound_modes_table(graph, eigenvalues, kps, kds, tau_bars, variant,
                      search: SearchSettings | None = None, progress=None):
    """Exact upper bounds for every distinct mode and (k_p, k_d, τ̄).

    ``constant_bound`` is the constant-sampling bound (attained at ``h``); the
    sequences of ``search`` (:func:`bounds.mode_upper_bound`; default
    ``SearchSettings()``) are searched too; ``upper_bound`` is the smallest rate found,
    attained by ``worst_sequence`` (:func:`bounds.format_sequence`).  ``progress``
    (optional) is called with one line per mode.

    Returns
    -------
    list of dict
        Keys ``graph, kp, kd, tau_bar, h_min, variant, mode, lambda, upper_bound, h,
        constant_bound, worst_sequence``.
    """
    search = SearchSettings() if search is None else search
    lams, _ = distinct_modes(eigenvalues)
    rows = []
    for kp, kd, tau in itertools.product(kps, kds, tau_bars):
        A, B = system_matrices(kp, kd, variant)
        for i, lam in enumerate(lams):
            b = _bounds.mode_upper_bound(A, mode_parameter(variant, lam) * B, tau, search)
            rows.append(dict(graph=graph, kp=float(kp), kd=float(kd), tau_bar=float(tau),
                             h_min=float(search.h_min), variant=variant, mode=i, **{"lambda": lam},
                             **b))
            if progress:
                progress(f"mode {i + 1}/{lams.size} lambda = {lam:+.4f}, kp = {kp:g}, "
                         f"kd = {kd:g}, tau_bar = {tau:g}: bound = {b['upper_bound']:.6g}")
    return rows


def network_bound_rows(bound_rows):
    """The network bound of each configuration: the smallest bound over its modes.

    Parameters
    ----------
    bound_rows : list of dict
        Rows of :func:`bound_modes_table` (several variants' tables may be concatenated),
        the modes of one (k_p, k_d, τ̄, variant) consecutive, as that function returns them.

    Returns
    -------
    list of dict
        One per configuration, in the order of ``bound_rows``.  Keys ``graph, kp, kd,
        tau_bar, h_min, variant``; ``upper_bound`` (1/s), the smallest bound of its modes;
        ``bound_lambda``, the mode attaining it (the first, on a tie), and
        ``worst_sequence``, its sequence (s); ``modes``, per mode ``lambda, upper_bound,
        h, worst_sequence``.
    """
    out = []
    for (kp, kd, tau, variant), grp in itertools.groupby(
            bound_rows, key=lambda r: (r["kp"], r["kd"], r["tau_bar"], r["variant"])):
        grp = list(grp)
        best = min(grp, key=lambda r: r["upper_bound"])
        out.append(dict(graph=grp[0]["graph"], kp=kp, kd=kd, tau_bar=tau,
                        h_min=grp[0]["h_min"], variant=variant,
                        upper_bound=best["upper_bound"], bound_lambda=best["lambda"],
                        worst_sequence=best["worst_sequence"],
                        modes=[{"lambda": r["lambda"], "upper_bound": r["upper_bound"],
                                "h": r["h"], "worst_sequence": r["worst_sequence"]}
                               for r in grp]))
    return out


def is_consistent(alpha, upper_bound, soundness_tol=DEFAULT_SOUNDNESS_TOL):
    """Whether a certified rate does not exceed the best upper bound (beyond the tolerance).

    ``None`` when nothing was certified (there is no claim to judge).  Consistency is
    not validity: a method without a proof (the printed LMI) can be consistent by luck,
    and only a valid method's certificates are results (:func:`families.is_valid`).
    """
    if alpha is None:
        return None
    return bool(alpha <= upper_bound + soundness_tol)


def network_summary(mode_rows, soundness_tol=DEFAULT_SOUNDNESS_TOL):
    """Collapse per-mode rows (with ``alpha`` and ``upper_bound``) to one per configuration.

    The network α is the minimum over modes (``None`` if any mode is uncertified),
    the binding mode the one attaining it, the network bound the minimum of the
    mode bounds.  ``valid`` says whether the method has a proof; ``consistent`` whether
    every mode's certificate is within its bound (``None`` where nothing was certified).

    Returns
    -------
    list of dict
        Keys ``graph, kp, kd, tau_bar, variant, method, alpha, binding_lambda,
        upper_bound, valid, consistent, modes`` (``modes``: the per-mode dicts, in order).
    """
    groups = {}
    for r in mode_rows:
        key = (r["graph"], r["kp"], r["kd"], r["tau_bar"], r["variant"], r["method"])
        groups.setdefault(key, []).append(r)
    out = []
    for key, rows in groups.items():
        rows = sorted(rows, key=lambda r: r["mode"])
        valid = families.is_valid(key[5])
        for r in rows:
            r["valid"] = valid
            r["consistent"] = is_consistent(r["alpha"], r["upper_bound"], soundness_tol)
        alphas = [r["alpha"] for r in rows]
        if not rows or any(a is None for a in alphas):
            alpha, binding, consistent = None, None, None
        else:
            j = int(np.argmin(alphas))
            alpha, binding = alphas[j], rows[j]["lambda"]
            consistent = all(r["consistent"] for r in rows)
        ub = min(r["upper_bound"] for r in rows) if rows else None
        names = ("graph", "kp", "kd", "tau_bar", "variant", "method")
        out.append(dict(zip(names, key, strict=True),
                        alpha=alpha, binding_lambda=binding, upper_bound=ub, valid=valid,
                        consistent=consistent, h_min=float(rows[0].get("h_min") or 0.0),
                        solver_failures=int(sum(r.get("solver_failures") or 0 for r in rows)),
                        modes=rows))
    return out


def best_over_methods(summaries):
    """Annotate modes and configurations with the best valid certificate of any method.

    Per mode: ``best_alpha`` (largest α among the methods that are valid and whose
    certificate of that mode is consistent with its bound), ``best_method`` and
    ``gap_ratio = best_alpha / upper_bound``.  Per configuration: the minimum over modes
    of ``best_alpha`` (each mode may use another method: the modes are certified
    independently), its ``gap_ratio`` against the network bound, and the worst sequence
    of the binding-bound mode.  The values are the same on the rows of every method of
    a configuration.  A certificate of the printed LMI is never "best".
    """
    by_mode = {}
    for s in summaries:
        for r in s["modes"]:
            key = (s["graph"], s["kp"], s["kd"], s["tau_bar"], s["variant"], r["mode"])
            cur = by_mode.get(key)
            if (r["alpha"] is not None and r["valid"] and r["consistent"]
                    and (cur is None or r["alpha"] > cur[0])):
                by_mode[key] = (r["alpha"], s["method"])
    for s in summaries:
        bests = []
        for r in s["modes"]:
            key = (s["graph"], s["kp"], s["kd"], s["tau_bar"], s["variant"], r["mode"])
            a, m = by_mode.get(key, (None, None))
            r["best_alpha"], r["best_method"] = a, m
            r["gap_ratio"] = _ratio(a, r["upper_bound"])
            bests.append(a)
        s["best_alpha"] = None if (not bests or any(b is None for b in bests)) else min(bests)
        s["gap_ratio"] = _ratio(s["best_alpha"], s["upper_bound"])
        worst = min(s["modes"], key=lambda r: r["upper_bound"]) if s["modes"] else {}
        s["worst_sequence"] = worst.get("worst_sequence")
        s["bound_lambda"] = worst.get("lambda")
    return summaries


def brackets(summaries):
    """The true rate bracketed: per configuration and per mode, [best valid, best bound].

    Returns
    -------
    list of dict with ``graph, kp, kd, tau_bar, h_min, variant, scope`` (``mode`` or
    ``network``), ``lambda`` (the mode; for the network the mode whose bound binds),
    ``lower`` and ``lower_method`` (the best valid certificate; for the network the
    minimum over modes, and the method that certifies the binding mode), ``upper`` and
    ``worst_sequence`` (the best upper bound and the sequence attaining it) and
    ``width`` (``(upper − lower)/upper``).
    """
    seen, out = set(), []
    for s in summaries:
        key = (s["graph"], s["kp"], s["kd"], s["tau_bar"], s["variant"])
        if key in seen:
            continue
        seen.add(key)
        base = dict(zip(("graph", "kp", "kd", "tau_bar", "variant"), key, strict=True),
                    h_min=s["h_min"])
        for r in s["modes"]:
            out.append(dict(base, scope="mode", **{"lambda": r["lambda"]}, lower=r["best_alpha"],
                            lower_method=r["best_method"], upper=r["upper_bound"],
                            worst_sequence=r.get("worst_sequence"),
                            width=_width(r["best_alpha"], r["upper_bound"])))
        binding = (min((r for r in s["modes"] if r["best_alpha"] is not None),
                       key=lambda r: r["best_alpha"], default=None))
        out.append(dict(base, scope="network", **{"lambda": s.get("bound_lambda")},
                        lower=s["best_alpha"],
                        lower_method=binding["best_method"] if binding and s["best_alpha"]
                        is not None else None,
                        upper=s["upper_bound"], worst_sequence=s.get("worst_sequence"),
                        width=_width(s["best_alpha"], s["upper_bound"])))
    return out


def _width(lo, hi):
    return None if lo is None or hi is None or not hi > 0 else (hi - lo) / hi


def _ratio(a, b):
    return None if a is None or b is None or not b > 0 else a / b


def merge_bounds(cert_rows, bound_rows):
    """Attach the bound columns of the matching mode to each certificate row."""
    idx = {(b["graph"], b["kp"], b["kd"], b["tau_bar"], b["variant"], b["mode"]): b
           for b in bound_rows}
    merged = []
    for r in cert_rows:
        key = (r["graph"], r["kp"], r["kd"], r["tau_bar"], r["variant"], r["mode"])
        if key not in idx:
            raise KeyError(f"no upper bound for mode {key}")
        b = idx[key]
        if abs(b["lambda"] - r["lambda"]) > 1e-9:
            raise ValueError(f"mode {key}: eigenvalue differs between certificate "
                             f"({r['lambda']}) and bound ({b['lambda']})")
        merged.append(dict(r, **{k: v for k, v in b.items()
                                 if k in ("upper_bound", "h", "constant_bound", "worst_sequence",
                                          "h_min")}))
    return merged


# -- any sampled-data system ẏ = A y + B_d y(t_k) ---------------------------------
def system_max_alpha(A, Bd, tau_bar, method="derived",
                     certification: CertificationSettings | None = None):
    """Maximal certified decay rate (1/s) of a sampled-data system for intervals in
    ``[h_min, τ̄]`` (``certification``: default ``CertificationSettings()``).

    Returns
    -------
    ModeCertificate
        ``alpha`` is ``None`` if not even α = 0 is certified.
    """
    c = CertificationSettings() if certification is None else certification
    return families.make(method, A, Bd, tau_bar, c).max_alpha(1.0, tol=c.tol)


def _feasible(A, Bd, tau_bar, method, alpha, certification):
    fam = families.make(method, A, Bd, tau_bar, certification)
    return fam.feasible(1.0, alpha) is not None


def system_max_tau_bar(A, Bd, method="derived", alpha=0.0, rtol=1e-4,
                       certification: CertificationSettings | None = None, digits=None):
    """Largest maximal sampling interval τ̄ (s) for which rate ``alpha`` is certified.

    The intervals are those of ``[h_min, τ̄]`` with the ``h_min`` of ``certification``
    (which also supplies the margin, the tolerance and the families' options): the
    lifted and polar families use it, the LMI families certify all of ``(0, τ̄]``.
    See :func:`system_max_tau_bar_record` for the search; this is its ``tau_bar``.

    Returns
    -------
    float or None
        ``None`` if not even a short interval is certified.
    """
    return system_max_tau_bar_record(A, Bd, method, alpha, rtol, certification,
                                     digits)["tau_bar"]


def system_max_tau_bar_record(A, Bd, method="derived", alpha=0.0, rtol=1e-4,
                              certification: CertificationSettings | None = None,
                              digits=None) -> dict:
    """The largest certified τ̄ and the rate-mode certificate that confirms it.

    The search starts from the exact bound ``τ̄*`` of :func:`bounds.max_tau_bar_bound`
    (constant sampling in ``[h_min, τ̄]``): for a method without a proof ``τ̄*`` itself is
    tested (passing it shows the method unsound, and the search goes on doubling rather
    than hide it), then
    ``0.99 τ̄*``, ``0.9 τ̄*`` and halvings towards ``h_min`` until a certified point is
    found, then bisection to relative tolerance ``rtol``.  ``digits`` rounds the result
    down to that many significant digits (what a command prints, so that the printed
    value is the one certified).  Last, the rate mode (:func:`system_max_alpha`, same
    method and settings) certifies the result again; where it does not reach ``alpha``
    (the search certifies one α, the rate mode bisects on α and verifies its best
    candidates), τ̄ steps down until it does.

    Returns
    -------
    dict
        ``tau_bar`` (s; None if not even a short interval is certified), ``alpha_at_tau_bar``
        (1/s, the rate mode's certificate at ``tau_bar``), ``h_min`` (s), ``tests`` (how
        many τ̄ were tried).
    """
    c = CertificationSettings() if certification is None else certification
    A = np.asarray(A, float)
    Bd = np.asarray(Bd, float)
    h_min = float(c.h_min)
    scale = 1.0 / max(np.linalg.norm(A + Bd, 2), 1e-12)
    tests = 0

    def feasible(tau):
        nonlocal tests
        tests += 1
        return _feasible(A, Bd, tau, method, alpha, c)

    def record(tau, rate=None):
        return {"tau_bar": tau, "alpha_at_tau_bar": rate, "h_min": h_min, "tests": tests}

    ref = _bounds.max_tau_bar_bound(A, Bd, alpha, h_min=h_min).upper_bound
    if not np.isfinite(ref) or ref <= h_min:
        ref = h_min + 10.0 * scale
    hi = ref * (1 + 1e-3)
    lo = None
    # no sound certificate passes the bound: a method with a proof is not tested there
    if not families.is_valid(method) and feasible(hi):
        lo = hi
        while feasible(2 * lo):
            lo *= 2
            if lo > 1e3 * scale:
                return _confirmed(A, Bd, lo, method, alpha, c, digits, record, h_min)
        hi = 2 * lo
    else:
        for f in (0.99, 0.9, 0.5):
            if feasible(h_min + f * (ref - h_min)):
                lo = h_min + f * (ref - h_min)
                break
            hi = h_min + f * (ref - h_min)
        while lo is None:
            tau = h_min + 0.25 * (hi - h_min)
            if tau - h_min < 1e-4 * scale:
                return record(None)
            if feasible(tau):
                lo = tau
            else:
                hi = tau
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return _confirmed(A, Bd, lo, method, alpha, c, digits, record, h_min)


def _confirmed(A, Bd, tau, method, alpha, c, digits, record, h_min):
    """``tau`` (rounded down to ``digits``) once the rate mode certifies ``alpha`` there;
    else ``tau`` steps down by 0.1 % (at most 20 times) until it does."""
    for _ in range(20):
        if digits is not None:
            tau = _round_down(tau, digits)
        if not tau > h_min:
            break
        res = system_max_alpha(A, Bd, tau, method, c)
        if res.alpha is not None and res.alpha >= alpha:
            return record(float(tau), float(res.alpha))
        tau = h_min + (tau - h_min) * (1 - 1e-3)
    return record(None)


def _round_down(x, digits):
    """``x > 0`` rounded towards zero to ``digits`` significant digits (the float that
    prints as those digits)."""
    q = 10.0 ** (int(np.floor(np.log10(x))) - int(digits) + 1)
    k = np.floor(x / q)
    r = float(f"{k * q:.{digits}g}")
    return r if r <= x else float(f"{(k - 1) * q:.{digits}g}")
