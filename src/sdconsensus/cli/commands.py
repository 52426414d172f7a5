"""The commands of the command line: each ``cmd_*`` turns the parsed arguments into the
records it answers with (plain dicts, ``None`` where nothing was certified), and
:func:`run` prints them, as JSON or as the tables of :mod:`sdconsensus.cli.printing`.

The computations are the library's (:mod:`sdconsensus.analysis`,
:mod:`sdconsensus.families`, :mod:`sdconsensus.asynchronous`) and so are the rules about
admissible input (:mod:`sdconsensus.domains`); a command checks its arguments against
them, estimates its work against ``--max-seconds`` and raises :class:`UsageError` with
one line naming the option when an argument cannot be used.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math

import numpy as np

from sdconsensus import domains, families, graphs
from sdconsensus.analysis import bounds, mode_tables
from sdconsensus.cli.printing import (
    TAU_DIGITS,
    Progress,
    print_async,
    print_bound,
    print_certify,
    print_design,
    print_graph,
    print_system,
    stderr_line,
)
from sdconsensus.domains import DomainError
from sdconsensus.modes import distinct_modes, mode_parameter, system_matrices
from sdconsensus.settings import (
    AsyncSettings,
    CertificationSettings,
    DesignSettings,
    SearchSettings,
)


class UsageError(Exception):
    """A bad argument value found after parsing."""


def _load_graph(spec):
    """The graph of ``spec`` and the eigenvalues of its W (a bad spec: :class:`UsageError`)."""
    try:
        g = graphs.from_spec(spec)
    except graphs.GraphError as exc:
        raise UsageError(str(exc)) from None
    return g, graphs.spectrum(g.adjacency).eigenvalues


def _search(args):
    """The bound search of the pipeline's defaults, with this command's grid and h_min."""
    return SearchSettings.from_args(args)


def _check_h_min(args):
    """--h-min below every --tau-bar (the rule of :func:`domains.check_h_min`)."""
    try:
        domains.check_h_min(args.h_min, args.tau_bar, "--h-min")
    except DomainError:
        raise UsageError(f"--h-min: {args.h_min:g} must be below every --tau-bar "
                         f"(the smallest is {min(args.tau_bar):g})") from None


def _bound_records(args, spec, eig, progress):
    """The mode bounds of every variant (rows of :func:`mode_tables.bound_modes_table`)."""
    out = []
    for variant in args.variant:
        rows = mode_tables.bound_modes_table(spec, eig, args.kp, args.kd, args.tau_bar,
                                             variant, _search(args), progress=progress.step)
        out.extend(rows)
    return out


def _modes_of(args):
    """(graph name, eigenvalues) of --graph, or of the λ grid of --lambda-range."""
    if args.graph is None:
        a, b = args.lambda_range
        return f"[{a:g},{b:g}]", _range_bound_modes(a, b)
    _, eig = _load_graph(args.graph)
    return args.graph, eig


def _range_bound_modes(a, b, n=41):
    """λ points at which an interval claim is judged: the ends and a grid inside."""
    return np.unique(np.concatenate([[1.0], np.linspace(a, b, n)]))[::-1]


def _estimate(args, n_modes, methods):
    """Refuse a certify or bound whose estimated time exceeds --max-seconds."""
    configs = len(args.kp) * len(args.kd) * len(args.tau_bar) * len(args.variant)
    secs = configs * n_modes * domains.SECONDS_PER_BOUND
    secs += sum(configs * n_modes * domains.SECONDS_PER_MODE[m] for m in methods)
    domains.check_work(secs, args.max_seconds, f"{args.command} of {configs} configuration(s) "
                       f"x {n_modes} mode(s)")


def cmd_bound(args):
    """``bound``: the network bound of each configuration, with its modes' bounds.

    Returns
    -------
    list of dict
        The records of :func:`mode_tables.network_bound_rows`.
    """
    _check_h_min(args)
    spec, eig = _modes_of(args)
    lams, _ = distinct_modes(eig)
    _estimate(args, lams.size, [])
    progress = Progress(lams.size * len(args.variant) * len(args.kp) * len(args.kd)
                        * len(args.tau_bar), "bounds", not args.json)
    try:
        rows = _bound_records(args, spec, eig, progress)
    finally:
        progress.close()
    return mode_tables.network_bound_rows(rows)


def cmd_certify(args):
    """``certify``: each configuration's network rate and bound, with its modes'.

    Returns
    -------
    list of dict
        One per (k_p, k_d, τ̄, variant, method): ``graph, kp, kd, tau_bar, h_min, variant,
        method, alpha, binding_lambda, upper_bound, valid, consistent, bound_lambda,
        modes`` (rates in 1/s, None where nothing was certified).
    """
    _check_h_min(args)
    if args.graph is None:
        return cmd_certify_range(args)
    spec, eig = _modes_of(args)
    lams, _ = distinct_modes(eig)
    _estimate(args, lams.size, args.method)
    configs = len(args.kp) * len(args.kd) * len(args.tau_bar) * len(args.variant)
    progress = Progress(configs * lams.size * (1 + len(args.method)), "modes", not args.json)
    try:
        bnds = _bound_records(args, spec, eig, progress)
        rows = []
        for variant, method in itertools.product(args.variant, args.method):
            try:
                rows += mode_tables.certify_modes_table(
                    spec, eig, args.kp, args.kd, args.tau_bar, variant, method,
                    CertificationSettings.from_args(args), progress=progress.step)
            except ValueError as exc:
                raise UsageError(str(exc)) from None
    finally:
        progress.close()
    summaries = mode_tables.network_summary(mode_tables.merge_bounds(rows, bnds),
                                            args.soundness_tol)
    mode_tables.best_over_methods(summaries)
    keys = ("graph", "kp", "kd", "tau_bar", "h_min", "variant", "method", "alpha",
            "binding_lambda", "upper_bound", "valid", "consistent")
    return [dict({k: s[k] for k in keys}, bound_lambda=s["bound_lambda"],
                 modes=[{"lambda": m["lambda"], "alpha": m["alpha"],
                         "upper_bound": m["upper_bound"], "consistent": m["consistent"]}
                        for m in s["modes"]]) for s in summaries]


#: most λ points at which a piece of --lambda-range is bounded beyond the grid: the ends
#: of at most 2**4 pieces (the bisection depth of ``max_alpha_interval``)
_PIECE_ENDS = 2 ** 4 + 1


def _piece_bound(bound_at, lo, hi, grid):
    """``(upper bound, λ attaining it)`` of the modes in ``[lo, hi]``.

    Any λ of the piece may be a mode of the network, so no certificate of the whole
    piece can exceed the bound of any one λ in it: the piece's bound is the smallest of
    the bounds at its ends and at the grid points inside it (``bound_at(λ)``, the
    project's :func:`bounds.mode_upper_bound`).
    """
    lams = sorted({float(lo), float(hi), *(float(x) for x in grid if lo <= x <= hi)})
    return min(((bound_at(lam), lam) for lam in lams), key=lambda x: x[0])


def cmd_certify_range(args):
    """``certify --lambda-range``: one interval certificate per configuration, judged
    against the bounds on a λ grid of the interval (records as :func:`cmd_certify`'s).

    Each piece of the certificate carries its own ``upper_bound`` and ``bound_lambda``
    (:func:`_piece_bound`); the configuration's is the smallest over the grid and the
    pieces' ends.  When nothing is certified, the whole interval is one piece with
    ``alpha`` None and the configuration's bound.
    """
    from sdconsensus.families.intervals import max_alpha_interval

    a, b = args.lambda_range
    single = [m for m in args.method if not families.supports_vertices(m)]
    if single:
        raise UsageError(f"--lambda-range needs a method that certifies intervals of lambda; "
                         f"{', '.join(single)} certifies one mode at a time")
    spec = f"[{a:g},{b:g}]"
    grid = _range_bound_modes(a, b)[1:]  # without the consensus eigenvalue λ = 1
    combos = list(itertools.product(args.kp, args.kd, args.tau_bar, args.variant, args.method))
    n_bounds = len(set(itertools.product(args.kp, args.kd, args.tau_bar, args.variant)))
    domains.check_work(len(combos) * 2.0 + n_bounds * (grid.size + _PIECE_ENDS)
                       * domains.SECONDS_PER_BOUND,
                       args.max_seconds, f"certify of {len(combos)} interval(s)")
    progress = Progress(len(combos), "intervals", not args.json)
    cache = {}  # (k_p, k_d, τ̄, variant, λ) → bound: the bounds do not depend on the method
    out = []
    try:
        for kp, kd, tau, variant, method in combos:
            A, B = system_matrices(kp, kd, variant)

            def bound_at(lam, kp=kp, kd=kd, tau=tau, variant=variant, A=A, B=B):
                key = (kp, kd, tau, variant, lam)
                if key not in cache:
                    cache[key] = bounds.mode_upper_bound(
                        A, mode_parameter(variant, lam) * B, tau, _search(args))["upper_bound"]
                return cache[key]

            # the interval certificate covers every interval in (0, τ̄] (h_min unused)
            cert = CertificationSettings(tol=args.tol)
            res = max_alpha_interval(A, B, tau, a, b, method=method, certification=cert,
                                     variant=variant)
            pieces = []
            for lo, hi in res.pieces or [(a, b)]:
                ub, lam_p = _piece_bound(bound_at, lo, hi, grid)
                pieces.append({"lambda": [float(lo), float(hi)], "alpha": res.alpha,
                               "upper_bound": ub, "bound_lambda": lam_p,
                               "consistent": mode_tables.is_consistent(
                                   res.alpha, ub, args.soundness_tol)})
            bound, lam_b = min([(bound_at(float(lam)), float(lam)) for lam in grid]
                               + [(p["upper_bound"], p["bound_lambda"]) for p in pieces],
                               key=lambda x: x[0])
            out.append(dict(graph=spec, kp=kp, kd=kd, tau_bar=tau, h_min=args.h_min,
                            variant=variant, method=method, alpha=res.alpha,
                            binding_lambda=None, upper_bound=bound,
                            valid=families.is_valid(method),
                            consistent=mode_tables.is_consistent(res.alpha, bound,
                                                                 args.soundness_tol),
                            bound_lambda=lam_b, modes=pieces))
            progress.step()
    finally:
        progress.close()
    return out


def cmd_system(args):
    """``certify-system`` and ``bound-system``: one record for y' = A y + B_d y(t_k).

    Returns
    -------
    dict
        The certified rate ``alpha`` (or, with --max-tau-bar, the largest ``tau_bar``) or
        the bound ``upper_bound`` with its ``worst_sequence``; rates in 1/s, τ̄ in s.
    """
    A, Bd = args.A, args.Bd
    if A.shape != Bd.shape:
        raise UsageError(f"--A is {A.shape[0]}x{A.shape[0]} but --Bd is "
                         f"{Bd.shape[0]}x{Bd.shape[0]}")
    try:
        domains.check_h_min(args.h_min, args.tau_bar, "--h-min")
    except DomainError:
        raise UsageError(f"--h-min: {args.h_min:g} must be below --tau-bar "
                         f"{args.tau_bar:g}") from None
    m = A.shape[0]
    if args.tau_bar is not None:
        try:
            domains.check_growth(A, args.tau_bar, "--A")
        except DomainError as exc:
            raise UsageError(str(exc)) from None
    if args.command == "bound-system":
        if args.max_tau_bar:
            b = bounds.max_tau_bar_search(A, Bd, args.alpha, SearchSettings(h_min=args.h_min))
            return {"tau_bar": _finite(b["tau_bar"]), "alpha": args.alpha, "h_min": args.h_min,
                    "worst_sequence": b["worst_sequence"], "rate": b["rate"],
                    "constant_sampling_tau_bar": _finite(b["constant_tau_bar"])}
        b = bounds.mode_upper_bound(A, Bd, args.tau_bar, SearchSettings(h_min=args.h_min))
        return {"upper_bound": b["upper_bound"], "tau_bar": args.tau_bar, "h_min": args.h_min,
                "h": b["h"], "constant_sampling_bound": b["constant_bound"],
                "worst_sequence": b["worst_sequence"]}
    per = domains.SECONDS_PER_MODE[args.method] * max(1.0, (m / 2.0) ** 6)
    domains.check_work(per * (30 if args.max_tau_bar else 1), args.max_seconds,
                       f"certify-system of a {m}x{m} system ({args.method})")
    try:
        cert = CertificationSettings.from_args(args)
        if args.max_tau_bar:
            # rounded down to the printed digits: the τ̄ printed is the τ̄ certified, and
            # the rate mode certifies it again (alpha_at_tau_bar)
            rec = mode_tables.system_max_tau_bar_record(A, Bd, args.method, args.alpha,
                                                        certification=cert,
                                                        digits=TAU_DIGITS)
            return {"tau_bar": rec["tau_bar"], "alpha": args.alpha, "h_min": args.h_min,
                    "method": args.method, "valid": families.is_valid(args.method),
                    "alpha_at_tau_bar": rec["alpha_at_tau_bar"], "tests": rec["tests"]}
        res = mode_tables.system_max_alpha(A, Bd, args.tau_bar, args.method, cert)
    except ValueError as exc:  # e.g. the polar family on a system that is not 2x2
        raise UsageError(str(exc)) from None
    return {"alpha": res.alpha, "method": args.method, "valid": families.is_valid(args.method),
            "tau_bar": args.tau_bar, "h_min": args.h_min, "tol": args.tol,
            "n_solves": res.n_solves, "solver_failures": res.solver_failures}


def _finite(x):
    """JSON has no infinity: an unbounded τ̄ is reported as null."""
    return None if x is None or not math.isfinite(x) else x


def cmd_max_lambda2(args):
    """``max-lambda2``: the largest λ_2 for which rate --alpha (1/s) stays certified."""
    from sdconsensus.families.intervals import max_lambda2

    if not args.lambda_min < 1.0:
        raise UsageError("--lambda-min must be in [-1, 1)")
    if not args.alpha < 1 / (2 * args.tau_bar):
        raise UsageError(f"--alpha must be in [0, 1/(2 tau_bar)) = [0, "
                         f"{1 / (2 * args.tau_bar):g})")
    A, B = system_matrices(args.kp, args.kd, args.variant)
    lam2 = max_lambda2(A, B, args.tau_bar, args.alpha, args.method, lower=args.lambda_min,
                       variant=args.variant)
    return {"kp": args.kp, "kd": args.kd, "tau_bar": args.tau_bar, "variant": args.variant,
            "method": args.method, "alpha": args.alpha, "lambda_min": args.lambda_min,
            "max_lambda2": lam2}


def cmd_graph(args):
    """``graph``: size and spectrum of W, or an enclosure of it beyond DENSE_LIMIT nodes."""
    try:
        n, _ = graphs.estimated_size(args.graph)
        if n > domains.DENSE_LIMIT:
            a = graphs.sparse_from_spec(args.graph)
            from sdconsensus.families.intervals import spectrum_enclosure

            known = graphs.known_extremes(args.graph)
            lo, hi = known or spectrum_enclosure(a)
            return {"graph": args.graph, "n": int(a.shape[0]), "edges": int(a.nnz // 2),
                    "eigenvalues": None, "lambda_2_at_most": hi, "lambda_n_at_least": lo,
                    "enclosure": "closed form" if known else "Lanczos", "pi": None}
        g, eig = _load_graph(args.graph)
    except (graphs.GraphError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    sp = graphs.spectrum(g.adjacency)
    return {"graph": args.graph, "n": g.n, "edges": int(g.adjacency.sum() // 2),
            "eigenvalues": sp.eigenvalues.tolist(), "pi": sp.pi.tolist()}


def cmd_design(args):
    """``design``: the designed gains and their rates.

    Returns
    -------
    (dict, float)
        The record of :func:`sdconsensus.analysis.design.design_gains` (without its wall
        time) and that wall time (s), which only the printed answer shows.
    """
    from sdconsensus.analysis import design

    g, eig = _load_graph(args.graph)
    lams, _ = distinct_modes(eig)
    points = args.grid[0] * args.grid[1] + DesignSettings().max_evaluations // 4
    secs = points * lams.size * sum(domains.SECONDS_PER_MODE[m] for m in args.method)
    # the polish: a bound and a polar certificate of the binding mode per point
    secs += args.polish * (lams.size * domains.SECONDS_PER_BOUND
                           + domains.SECONDS_PER_MODE["polar"])
    domains.check_work(secs, args.max_seconds, f"design over {int(args.grid[0])}x"
                       f"{int(args.grid[1])} gains x {lams.size} mode(s)"
                       + (f" and a polish of {args.polish} points" if args.polish else ""))
    try:
        res = design.design_gains(eig, args.variant, DesignSettings.from_args(args),
                                  CertificationSettings.from_args(args), SearchSettings(),
                                  progress=None if args.json else stderr_line)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    rec = dict(res.to_dict(), graph=args.graph)
    rec.pop("wall_time", None)
    return rec, res.wall_time


def cmd_async(args):
    """``async``: certified asynchronous rate, slowest periodic schedule, Monte Carlo rates.

    Returns
    -------
    dict
        ``certified`` (1/s, None if not certified or not attempted), ``slowest_schedule``
        (1/s), ``runs`` (per law: min, max and number of the fitted rates) and
        ``below_certificate`` (runs slower than the certificate).
    """
    from sdconsensus import asynchronous as asy
    from sdconsensus.simulate import law_bounds

    g, _ = _load_graph(args.graph)
    n = g.adjacency.shape[0]
    max_agents = int(domains.DOMAINS["async_certify_agents"].hi)
    if not args.no_certificate and n > max_agents:
        raise UsageError(f"--graph {args.graph}: the asynchronous certificate handles at most "
                         f"{max_agents} agents (this graph has {n}); add --no-certificate")
    try:
        domains.check_horizon(args.horizon, args.tau_bar, "--horizon")
    except DomainError as exc:
        raise UsageError(str(exc)) from None
    if args.h_min > args.tau_bar:
        raise UsageError(f"--h-min {args.h_min:g} is above --tau-bar {args.tau_bar:g}: no "
                         "schedule is admissible")
    try:
        low, high = law_bounds(args.tau_bar, args.horizon)
        # the laws keep to the minimum interval the certificate assumes
        low = max(low, args.h_min)
        domains.check("sampling_instants", args.horizon / low * n,
                      "--horizon (broadcasts of one run)")
        # low and high follow --tau-bar: they must be set when the settings are made, as
        # the object checks low <= high <= tau_bar then; the command attempts the
        # certificate on every graph the domain admits
        flags = argparse.Namespace(**vars(args), low=low, high=high)
        settings = AsyncSettings.from_args(flags).replace(certify_max_agents=max_agents)
        exp = asy.async_experiment(g.adjacency, args.variant, settings, spec=args.graph,
                                   h_min=args.h_min)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    rows, cert = exp["rows"], exp["certified"]
    laws = {}
    for r in rows:
        if math.isfinite(r["rate"]):
            laws.setdefault(r["law"], []).append(r["rate"])
    return dict(graph=args.graph, kp=args.kp, kd=args.kd, tau_bar=args.tau_bar,
                h_min=args.h_min, variant=args.variant, certified=cert,
                slowest_schedule=exp["slowest_schedule_rate"],
                runs={law: {"min": float(min(v)), "max": float(max(v)), "n": len(v)}
                      for law, v in laws.items()},
                certified_attempted=exp["certified_attempted"],
                below_certificate=None if cert is None else
                int(sum(r["rate"] < cert for r in rows if math.isfinite(r["rate"]))))


def _one_record(args):
    """``(record, print it)`` of the commands that answer with one record."""
    if args.command == "design":
        rec, seconds = cmd_design(args)
        return rec, lambda: print_design(rec, seconds)
    if args.command == "async":
        rec = cmd_async(args)
        return rec, lambda: print_async(rec)
    if args.command == "graph":
        rec = cmd_graph(args)
        return rec, lambda: print_graph(rec)
    rec = cmd_max_lambda2(args) if args.command == "max-lambda2" else cmd_system(args)
    return rec, lambda: print_system(rec, args.command, args)


def run(args):
    """Run the command of ``args`` and print its answer on stdout (``--json``: as JSON)."""
    if args.command not in ("certify", "bound"):
        rec, show = _one_record(args)
        if args.json:
            print(json.dumps(rec))
        else:
            show()
        return
    records = cmd_certify(args) if args.command == "certify" else cmd_bound(args)
    if args.json:
        print(json.dumps(records, indent=1))
    elif args.command == "certify":
        print_certify(records, args)
    else:
        print_bound(records, args)
