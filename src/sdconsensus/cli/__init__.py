"""Command line of sdconsensus: certified decay rates of sampled-data consensus.

Commands:
  certify         certified decay rate of every mode of a graph (or of an interval of λ)
  bound           best upper bound of every mode: the slowest admissible sampling found
  certify-system  certified rate, or largest τ̄, of any system y' = A y + B_d y(t_k)
  bound-system    upper bound on the rate, or on τ̄, of such a system
  max-lambda2     how close to 1 the second eigenvalue may be for a rate to stay certified
  graph           a graph's size and the spectrum of its weighted adjacency W
  design          the gains (k_p, k_d) with the best valid certified network rate
  async           asynchronous exchange: certificate, slowest schedule, Monte Carlo

Lists (--kp, --kd, --tau-bar, --variant, --method) take comma-separated values and the
command works on their product.  --json prints machine-readable records (null where nothing
was certified).  Bad arguments exit with status 2 and one line on stderr.  A value starting
with '-' needs '=' (argparse would read it as an option): --lambda-range=-0.9,0.62.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys

import numpy as np

from sdconsensus import __version__, domains, families, graphs
from sdconsensus.analysis import bounds
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.asynchronous import ASYNC_LAWS
from sdconsensus.domains import DomainError
from sdconsensus.engine import DEFAULT_MARGIN
from sdconsensus.families import METHODS
from sdconsensus.modes import VARIANTS, distinct_modes, mode_parameter, system_matrices

EXAMPLES = {
    "certify": """examples:
  sdconsensus certify --graph paper --method derived,lifted,polar
  sdconsensus certify --graph ring:10 --kp 0.5,1,2 --variant full,position --summary
  sdconsensus certify --lambda-range=-0.9,0.62 --variant full,position --json""",
    "bound": """examples:
  sdconsensus bound --graph paper --variant full,position
  sdconsensus bound --graph paper --tau-bar 1 --h-min 0.1 --json""",
    "certify-system": """examples:
  sdconsensus certify-system --A '[[0,1],[-1,-2]]' --Bd '[[0,0],[0.6,1.2]]' --tau-bar 1 \\
      --method lifted
  sdconsensus certify-system --A '[[0,1],[0,-0.1]]' --Bd '[[0,0],[-0.375,-1.15]]' --max-tau-bar""",
    "bound-system": """examples:
  sdconsensus bound-system --A '[[0,1],[0,-0.1]]' --Bd '[[0,0],[-0.375,-1.15]]' --tau-bar 1
  sdconsensus bound-system --A '[[0,1],[0,-0.1]]' --Bd '[[0,0],[-0.375,-1.15]]' --max-tau-bar""",
    "max-lambda2": """examples:
  sdconsensus max-lambda2 --kp 1 --kd 2 --tau-bar 1 --alpha 0.1 --lambda-min=-0.5""",
    "graph": """examples:
  sdconsensus graph --graph paper
  sdconsensus graph --graph erdos_renyi:200:0.05:1 --json""",
    "design": """examples:
  sdconsensus design --graph paper --tau-bar 1 --variant full
  sdconsensus design --graph paper --variant position --method derived,lifted --json""",
    "async": """examples:
  sdconsensus async --graph paper --variant position --tau-bar 1
  sdconsensus async --graph ring:5 --variant full --runs 2 --no-certificate --json""",
}

LEGEND = ("α: certified decay rate (1/s), '-' where nothing is certified (for the pieces of "
          "--lambda-range, bounds are given per interval only); bound: best upper "
          "bound (1/s), the exact rate of the slowest admissible sampling sequence found; "
          "valid: the method has a proof (printed has none); consistent: α ≤ bound.")
CAP_NOTE = ("{cap}: the printed and derived LMIs cannot certify α ≥ 1/(2τ̄) (the functional's "
            "free weighting needs 1 − 2ατ̄ > 0), so a mode they certify up to that cap "
            "reads 1/(2τ̄) − tol/2.")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


class UsageError(Exception):
    """A bad argument value found after parsing."""


def _number(kind, name):
    """An argparse type: one number in the domain ``kind`` (:mod:`sdconsensus.domains`)."""

    def parse(text):
        try:
            return domains.check(kind, text.strip(), name)
        except DomainError as exc:
            raise argparse.ArgumentTypeError(str(exc).split(": ", 1)[1]) from None
    parse.domain = domains.DOMAINS[kind]
    return parse


def _numbers(kind, name):
    """An argparse type: comma-separated numbers in the domain ``kind``, without repeats."""
    one = _number(kind, name)

    def parse(text):
        return list(dict.fromkeys(one(part) for part in text.split(",")))
    parse.domain = one.domain
    return parse


def _pair(kind, name):
    """An argparse type: exactly two comma-separated numbers in the domain ``kind``."""
    one = _number(kind, name)

    def parse(text):
        parts = text.split(",")
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(f"{text!r} is not two comma-separated numbers")
        return [one(p) for p in parts]
    parse.domain = one.domain
    return parse


def _count(name, lo, hi):
    """An argparse type: an integer in ``[lo, hi]``."""
    dom = domains.Domain(lo, hi, "", name, integer=True)

    def parse(text):
        try:
            return int(dom.check(text.strip(), name))
        except DomainError as exc:
            raise argparse.ArgumentTypeError(str(exc).split(": ", 1)[1]) from None
    parse.domain = dom
    return parse


def _choices(allowed):
    def parse(text):
        out = [p.strip() for p in text.split(",")]
        for p in out:
            if p not in allowed:
                raise argparse.ArgumentTypeError(f"{p!r} is not one of {', '.join(allowed)}")
        return list(dict.fromkeys(out))
    return parse


def _matrix(text):
    try:
        M = np.array(json.loads(text), dtype=float)
    except (ValueError, TypeError, OverflowError, RecursionError):
        raise argparse.ArgumentTypeError(
            f"{text[:60]!r} is not a JSON matrix like [[0,1],[-1,-2]]") from None
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.size == 0:
        raise argparse.ArgumentTypeError(f"{text[:60]!r} is not a square matrix")
    try:
        domains.check("matrix_size", M.shape[0], "size")
        for x in M.ravel():
            domains.check("matrix_entry", x, "entry")
    except DomainError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return M


def _lambda_range(text):
    parts = text.split(",")
    try:
        a, b = (domains.check("lambda", p.strip(), "λ") for p in parts)
    except (ValueError, DomainError):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not two numbers A,B with -1 <= A <= B < 1") from None
    if not (a <= b < 1.0):
        raise argparse.ArgumentTypeError(f"{text!r} must satisfy -1 <= A <= B < 1")
    return a, b


def _graph_option(p):
    p.add_argument("--graph", metavar="SPEC",
                   help=f"the communication graph: {graphs.SPEC_HELP}")


def _common_options(p, with_method):
    src = p.add_mutually_exclusive_group(required=True)
    _graph_option(src)
    src.add_argument("--lambda-range", type=_lambda_range, metavar="A,B",
                     help="every mode λ in [A, B] at once instead of a graph's modes (needs "
                          "'=' when A is negative: --lambda-range=-0.9,0.62)")
    p.add_argument("--kp", type=_numbers("gain", "--kp"), default=[1.0], metavar="LIST",
                   help="proportional gain(s) k_p, comma-separated (default 1)")
    p.add_argument("--kd", type=_numbers("gain", "--kd"), default=[2.0], metavar="LIST",
                   help="derivative gain(s) k_d, comma-separated (default 2)")
    p.add_argument("--tau-bar", type=_numbers("tau_bar", "--tau-bar"), default=[1.0],
                   metavar="LIST", help="maximal sampling interval(s) τ̄ in s (default 1)")
    p.add_argument("--h-min", type=_number("h_min", "--h-min"), default=0.0, metavar="S",
                   help="smallest admissible sampling interval in s, below every τ̄ "
                        "(default 0: any interval in (0, τ̄])")
    p.add_argument("--variant", type=_choices(VARIANTS), default=["full"], metavar="LIST",
                   help="full (positions and velocities sent), position (positions only), "
                        "self_sampled and/or self_sampled_position (the same, with the "
                        "agent's own state sampled too) (default full)")
    if with_method:
        p.add_argument("--method", type=_choices(METHODS), default=["derived"], metavar="LIST",
                       help="printed, derived, lifted and/or polar (default derived)")
        p.add_argument("--tol", type=_number("tol", "--tol"), default=1e-4, metavar="X",
                       help="search tolerance on α in 1/s (default 1e-4)")
        p.add_argument("--margin", type=_number("margin", "--margin"), default=DEFAULT_MARGIN,
                       metavar="X", help="strict-feasibility margin (default 1e-7)")
        p.add_argument("--backend", choices=("clarabel", "cvxpy"), default="clarabel",
                       help="Clarabel through its own API (default) or the cvxpy model")
        p.add_argument("--summary", action="store_true",
                       help="print the network rows only, not every mode")
    p.add_argument("--n-grid", type=_number("n_grid", "--n-grid"), default=400, metavar="N",
                   help="constant sampling intervals tried by the bound (default 400)")
    p.add_argument("--soundness-tol", type=_number("soundness_tol", "--soundness-tol"),
                   default=certify.DEFAULT_SOUNDNESS_TOL, metavar="X",
                   help="excess of a certificate over its bound still counted consistent "
                        "(default 1e-6)")
    _budget_and_json(p)


def _budget_and_json(p):
    p.add_argument("--max-seconds", type=float, default=600.0, metavar="S",
                   help="refuse work estimated to take longer (default 600)")
    p.add_argument("--json", action="store_true", help="print JSON records")


def build_parser() -> argparse.ArgumentParser:
    doc = __doc__.split("\n\n", 1)
    parser = _Parser(prog="sdconsensus", description=doc[0],
                     epilog=doc[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"sdconsensus {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser,
                                metavar="COMMAND")

    def add(name, helptext):
        return sub.add_parser(name, help=helptext, description=helptext,
                              epilog=EXAMPLES[name],
                              formatter_class=argparse.RawDescriptionHelpFormatter)

    _common_options(add("certify", "certified decay rate of every mode of a graph"),
                    with_method=True)
    _common_options(add("bound", "best upper bound of every mode: the slowest admissible "
                                 "sampling sequence found"), with_method=False)
    for name, helptext in (
            ("certify-system", "certified decay rate (or largest τ̄) of y' = A y + B_d y(t_k)"),
            ("bound-system", "upper bound on the decay rate (or on τ̄) of y' = A y + B_d y(t_k)")):
        q = add(name, helptext)
        q.add_argument("--A", type=_matrix, required=True, metavar="JSON",
                       help="the continuous part, a square JSON matrix like '[[0,1],[-1,-2]]'")
        q.add_argument("--Bd", type=_matrix, required=True, metavar="JSON",
                       help="the sampled part (held between samples), same size as --A")
        mode = q.add_mutually_exclusive_group(required=True)
        mode.add_argument("--tau-bar", type=_number("tau_bar", "--tau-bar"), metavar="S",
                          help="maximal sampling interval τ̄ in s")
        mode.add_argument("--max-tau-bar", action="store_true",
                          help="find the largest τ̄ for which rate --alpha holds instead")
        q.add_argument("--alpha", type=_number("alpha", "--alpha"), default=0.0, metavar="X",
                       help="decay rate in 1/s for --max-tau-bar (default 0: stability)")
        q.add_argument("--h-min", type=_number("h_min", "--h-min"), default=0.0, metavar="S",
                       help="smallest admissible sampling interval in s (default 0)")
        if name == "certify-system":
            q.add_argument("--method", choices=METHODS, default="derived",
                           help="the certificate (default derived; polar needs a 2x2 system)")
            q.add_argument("--tol", type=_number("tol", "--tol"), default=1e-4, metavar="X",
                           help="search tolerance on α in 1/s (default 1e-4)")
            q.add_argument("--cells", type=_number("cells", "--cells"), default=None,
                           metavar="N", help="grid of the lifted search (default 32)")
        _budget_and_json(q)
    ml = add("max-lambda2", "the largest λ_2 for which rate --alpha stays certified on "
                            "[--lambda-min, λ_2]")
    ml.add_argument("--kp", type=_number("gain", "--kp"), default=1.0, metavar="X",
                    help="proportional gain k_p (default 1)")
    ml.add_argument("--kd", type=_number("gain", "--kd"), default=2.0, metavar="X",
                    help="derivative gain k_d (default 2)")
    ml.add_argument("--tau-bar", type=_number("tau_bar", "--tau-bar"), default=1.0,
                    metavar="S", help="maximal sampling interval τ̄ in s (default 1)")
    ml.add_argument("--variant", choices=VARIANTS, default="full",
                    help="full, position, self_sampled or self_sampled_position "
                         "(default full)")
    ml.add_argument("--method", choices=[m for m in METHODS if families.supports_vertices(m)],
                    default="derived", help="an LMI method that certifies intervals of λ")
    ml.add_argument("--alpha", type=_number("alpha", "--alpha"), required=True, metavar="X",
                    help="the decay rate (1/s) to keep certified")
    ml.add_argument("--lambda-min", type=_number("lambda", "--lambda-min"), default=-1.0,
                    metavar="X", help="the smallest eigenvalue λ_n, in [-1, 1) (default -1)")
    _budget_and_json(ml)
    g = add("graph", "a graph's size and the spectrum of its weighted adjacency W")
    g.add_argument("--graph", required=True, metavar="SPEC",
                   help=f"the graph: {graphs.SPEC_HELP}")
    g.add_argument("--json", action="store_true", help="print a JSON record")
    d = add("design", "the gains (k_p, k_d) that maximise the best valid certified network "
                      "rate: a coarse grid and a local refinement")
    d.add_argument("--graph", required=True, metavar="SPEC",
                   help=f"the communication graph: {graphs.SPEC_HELP}")
    d.add_argument("--tau-bar", type=_number("tau_bar", "--tau-bar"), default=1.0,
                   metavar="S", help="maximal sampling interval τ̄ in s (default 1)")
    d.add_argument("--variant", choices=VARIANTS, default="full",
                   help="the protocol (default full)")
    d.add_argument("--method", type=_choices(families.VALID_METHODS), default=["lifted"],
                   metavar="LIST", help="valid methods, each mode taking the best of them: "
                                        "derived, lifted and/or polar (default lifted)")
    d.add_argument("--kp-range", type=_pair("gain", "--kp-range"), default=[0.1, 10.0],
                   metavar="LO,HI", help="search box of k_p (default 0.1,10)")
    d.add_argument("--kd-range", type=_pair("gain", "--kd-range"), default=[0.1, 10.0],
                   metavar="LO,HI", help="search box of k_d (default 0.1,10)")
    d.add_argument("--grid", type=_pair("design_grid", "--grid"), default=[9, 9], metavar="NP,ND",
                   help="coarse grid points in k_p and k_d (default 9,9)")
    d.add_argument("--compare", type=_pair("gain", "--compare"), default=[1.0, 2.0],
                   metavar="KP,KD", help="gains to compare with (default the paper's 1,2)")
    d.add_argument("--tol", type=_number("tol", "--tol"), default=1e-4, metavar="X",
                   help="search tolerance on α in 1/s (default 1e-4)")
    _budget_and_json(d)
    a = add("async", "asynchronous exchange (each agent broadcasts at its own instants): "
                     "certificate, slowest periodic schedule and Monte Carlo rates")
    a.add_argument("--graph", required=True, metavar="SPEC",
                   help=f"the communication graph: {graphs.SPEC_HELP}")
    a.add_argument("--kp", type=_number("gain", "--kp"), default=1.0, metavar="X",
                   help="proportional gain k_p (default 1)")
    a.add_argument("--kd", type=_number("gain", "--kd"), default=2.0, metavar="X",
                   help="derivative gain k_d (default 2)")
    a.add_argument("--tau-bar", type=_number("tau_bar", "--tau-bar"), default=1.0,
                   metavar="S", help="largest broadcast interval of every agent in s "
                                     "(default 1)")
    a.add_argument("--variant", choices=("full", "position"), default="position",
                   help="the paper's protocol: full or position (default position)")
    a.add_argument("--laws", type=_choices(ASYNC_LAWS), default=list(ASYNC_LAWS),
                   metavar="LIST", help="per-agent laws of the Monte Carlo runs: "
                                        + ", ".join(ASYNC_LAWS) + " (default all)")
    a.add_argument("--runs", type=_count("--runs", 1, 1000), default=4, metavar="N",
                   help="seeded runs per law (default 4)")
    a.add_argument("--horizon", type=_number("horizon", "--horizon"), default=60.0,
                   metavar="S", help="simulated time of a run in s (default 60)")
    a.add_argument("--seed", type=_number("seed", "--seed"), default=20140601, metavar="N",
                   help="root seed (default the pipeline's)")
    a.add_argument("--tol", type=_number("tol", "--tol"), default=1e-3, metavar="X",
                   help="search tolerance of the certificate in 1/s (default 1e-3)")
    a.add_argument("--no-certificate", action="store_true",
                   help="skip the certificate (its LMI grows with the agents)")
    _budget_and_json(a)
    _help_domains(parser)
    return parser


def _help_domains(parser):
    """Append each numeric option's domain (:data:`domains.DOMAINS`) to its help."""
    for action in parser._actions:
        dom = getattr(action.type, "domain", None)
        if dom is not None and action.help:
            action.help = f"{action.help}; domain {dom.describe()}".replace("%", "%%")
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _help_domains(sub)


# -- progress --------------------------------------------------------------------------
class _Progress:
    """A progress bar on stderr when it is a terminal (tqdm), silent otherwise."""

    def __init__(self, total, desc, enabled):
        self.bar = None
        if enabled and total > 1 and sys.stderr.isatty():
            import shutil

            from tqdm import tqdm

            width = shutil.get_terminal_size((80, 24)).columns or 80
            self.bar = tqdm(total=total, desc=desc, unit=desc.rstrip("s"), file=sys.stderr,
                            leave=False, ncols=min(max(width, 40), 100))

    def step(self, *_):
        if self.bar is not None:
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


# -- the commands ----------------------------------------------------------------------
def _load_graph(spec):
    try:
        g = graphs.from_spec(spec)
    except graphs.GraphError as exc:
        raise UsageError(str(exc)) from None
    return g, graphs.spectrum(g.adjacency).eigenvalues


def _search(args):
    """The bound search of the pipeline's defaults, with this command's grid and h_min."""
    return dict(bounds.DEFAULT_SEARCH, n_grid=args.n_grid, h_min=args.h_min)


def _check_h_min(args):
    taus = args.tau_bar if isinstance(args.tau_bar, list) else [args.tau_bar]
    taus = [t for t in taus if t is not None]
    if taus and args.h_min >= min(taus):
        raise UsageError(f"--h-min: {args.h_min:g} must be below every --tau-bar "
                         f"(the smallest is {min(taus):g})")


def _bound_records(args, spec, eig, progress):
    out = []
    for variant in args.variant:
        rows = certify.bound_modes_table(spec, eig, args.kp, args.kd, args.tau_bar, variant,
                                         **_search(args), progress=progress.step)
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
    configs = len(args.kp) * len(args.kd) * len(args.tau_bar) * len(args.variant)
    secs = configs * n_modes * domains.SECONDS_PER_BOUND
    secs += sum(configs * n_modes * domains.SECONDS_PER_MODE[m] for m in methods)
    domains.check_work(secs, args.max_seconds, f"{args.command} of {configs} configuration(s) "
                       f"x {n_modes} mode(s)")


def cmd_bound(args):
    _check_h_min(args)
    spec, eig = _modes_of(args)
    lams, _ = distinct_modes(eig)
    _estimate(args, lams.size, [])
    progress = _Progress(lams.size * len(args.variant) * len(args.kp) * len(args.kd)
                         * len(args.tau_bar), "bounds", not args.json)
    try:
        rows = _bound_records(args, spec, eig, progress)
    finally:
        progress.close()
    records = []
    for (kp, kd, tau, variant), grp in itertools.groupby(
            rows, key=lambda r: (r["kp"], r["kd"], r["tau_bar"], r["variant"])):
        grp = list(grp)
        best = min(grp, key=lambda r: r["upper_bound"])
        records.append(dict(graph=spec, kp=kp, kd=kd, tau_bar=tau, h_min=args.h_min,
                            variant=variant, upper_bound=best["upper_bound"],
                            bound_lambda=best["lambda"], worst_sequence=best["worst_sequence"],
                            modes=[{"lambda": r["lambda"], "upper_bound": r["upper_bound"],
                                    "h": r["h"], "worst_sequence": r["worst_sequence"]}
                                   for r in grp]))
    return records


def cmd_certify(args):
    _check_h_min(args)
    if args.graph is None:
        return cmd_certify_range(args)
    spec, eig = _modes_of(args)
    lams, _ = distinct_modes(eig)
    _estimate(args, lams.size, args.method)
    configs = len(args.kp) * len(args.kd) * len(args.tau_bar) * len(args.variant)
    progress = _Progress(configs * lams.size * (1 + len(args.method)), "modes", not args.json)
    try:
        bnds = _bound_records(args, spec, eig, progress)
        rows = []
        for variant, method in itertools.product(args.variant, args.method):
            try:
                rows += certify.certify_modes_table(spec, eig, args.kp, args.kd, args.tau_bar,
                                                    variant, method, tol=args.tol,
                                                    margin=args.margin, backend=args.backend,
                                                    h_min=args.h_min, progress=progress.step)
            except ValueError as exc:
                raise UsageError(str(exc)) from None
    finally:
        progress.close()
    summaries = certify.network_summary(certify.merge_bounds(rows, bnds), args.soundness_tol)
    certify.best_over_methods(summaries)
    keys = ("graph", "kp", "kd", "tau_bar", "h_min", "variant", "method", "alpha",
            "binding_lambda", "upper_bound", "valid", "consistent")
    return [dict({k: s[k] for k in keys}, bound_lambda=s["bound_lambda"],
                 modes=[{"lambda": m["lambda"], "alpha": m["alpha"],
                         "upper_bound": m["upper_bound"], "consistent": m["consistent"]}
                        for m in s["modes"]]) for s in summaries]


def cmd_certify_range(args):
    """One interval certificate per configuration, judged on a λ grid of the interval."""
    from sdconsensus.families.intervals import max_alpha_interval

    a, b = args.lambda_range
    single = [m for m in args.method if not families.supports_vertices(m)]
    if single:
        raise UsageError(f"--lambda-range needs a method that certifies intervals of lambda; "
                         f"{', '.join(single)} certifies one mode at a time")
    spec = f"[{a:g},{b:g}]"
    grid = _range_bound_modes(a, b)
    combos = list(itertools.product(args.kp, args.kd, args.tau_bar, args.variant, args.method))
    domains.check_work(len(combos) * (2.0 + grid.size * domains.SECONDS_PER_BOUND),
                       args.max_seconds, f"certify of {len(combos)} interval(s)")
    progress = _Progress(len(combos), "intervals", not args.json)
    out = []
    try:
        for kp, kd, tau, variant, method in combos:
            A, B = system_matrices(kp, kd, variant)
            res = max_alpha_interval(A, B, tau, a, b, method=method, tol=args.tol,
                                     variant=variant)
            ub = [(lam, bounds.mode_upper_bound(A, mode_parameter(variant, lam) * B, tau,
                                                **_search(args))["upper_bound"])
                  for lam in grid[1:]]
            lam_b, bound = min(ub, key=lambda x: x[1])
            out.append(dict(graph=spec, kp=kp, kd=kd, tau_bar=tau, h_min=args.h_min,
                            variant=variant, method=method, alpha=res.alpha,
                            binding_lambda=None, upper_bound=bound,
                            valid=families.is_valid(method),
                            consistent=certify.is_consistent(res.alpha, bound,
                                                             args.soundness_tol),
                            bound_lambda=lam_b,
                            modes=[{"lambda": [lo, hi], "alpha": res.alpha,
                                    "upper_bound": None, "consistent": None}
                                   for lo, hi in res.pieces]))
            progress.step()
    finally:
        progress.close()
    return out


def cmd_system(args):
    A, Bd = args.A, args.Bd
    if A.shape != Bd.shape:
        raise UsageError(f"--A is {A.shape[0]}x{A.shape[0]} but --Bd is "
                         f"{Bd.shape[0]}x{Bd.shape[0]}")
    if args.tau_bar is not None and args.h_min >= args.tau_bar:
        raise UsageError(f"--h-min: {args.h_min:g} must be below --tau-bar {args.tau_bar:g}")
    m = A.shape[0]
    if args.tau_bar is not None:
        try:
            domains.check_growth(A, args.tau_bar, "--A")
        except DomainError as exc:
            raise UsageError(str(exc)) from None
    if args.command == "bound-system":
        if args.max_tau_bar:
            b = bounds.max_tau_bar_bound(A, Bd, args.alpha)
            return {"tau_bar": _finite(b.upper_bound), "alpha": args.alpha, "h": _finite(b.h)}
        b = bounds.mode_upper_bound(A, Bd, args.tau_bar,
                                    **dict(bounds.DEFAULT_SEARCH, h_min=args.h_min))
        return {"upper_bound": b["upper_bound"], "tau_bar": args.tau_bar, "h_min": args.h_min,
                "h": b["h"], "constant_sampling_bound": b["constant_bound"],
                "worst_sequence": b["worst_sequence"]}
    per = domains.SECONDS_PER_MODE[args.method] * max(1.0, (m / 2.0) ** 6)
    domains.check_work(per * (30 if args.max_tau_bar else 1), args.max_seconds,
                       f"certify-system of a {m}x{m} system ({args.method})")
    try:
        if args.max_tau_bar:
            tau = certify.system_max_tau_bar(A, Bd, args.method, args.alpha, cells=args.cells)
            return {"tau_bar": tau, "alpha": args.alpha, "method": args.method,
                    "valid": families.is_valid(args.method)}
        res = certify.system_max_alpha(A, Bd, args.tau_bar, args.method, tol=args.tol,
                                       cells=args.cells, h_min=args.h_min)
    except ValueError as exc:  # e.g. the polar family on a system that is not 2x2
        raise UsageError(str(exc)) from None
    return {"alpha": res.alpha, "method": args.method, "valid": families.is_valid(args.method),
            "tau_bar": args.tau_bar, "h_min": args.h_min, "tol": args.tol,
            "n_solves": res.n_solves, "solver_failures": res.solver_failures}


def _finite(x):
    """JSON has no infinity: an unbounded τ̄ is reported as null."""
    return None if x is None or not math.isfinite(x) else x


def cmd_max_lambda2(args):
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


# -- printing --------------------------------------------------------------------------
def _digits(tol):
    """Decimals a rate is printed with: what the search tolerance supports."""
    return max(1, min(8, math.ceil(-math.log10(tol))))


def _num(x, digits=4, signed=False):
    if x is None:
        return "-"
    return f"{x:+.{digits}f}" if signed else f"{x:.{digits}f}"


def _yes(flag):
    return "-" if flag is None else ("yes" if flag else "NO")


def _lam(x):
    if isinstance(x, (list, tuple)):
        return f"[{x[0]:+.4f}, {x[1]:+.4f}]"
    return _num(x, 4, signed=True)


def _print_certify(records, args):
    d = _digits(args.tol)
    gw = max(5, *(len(r["graph"]) for r in records)) if records else 5
    head = (f"{'graph':<{gw}}  {'k_p':>6} {'k_d':>6} {'τ̄ (s)':>7}  {'variant':<8} "
            f"{'method':<7} {'α (1/s)':>{d + 4}} {'bound (1/s)':>{d + 7}} {'binding λ':>10}  "
            f"valid consistent")
    print(head)
    caps, other = False, False
    for r in records:
        marker = "*" if r["bound_lambda"] != r["binding_lambda"] and r["alpha"] is not None \
            and r["binding_lambda"] is not None else " "
        other |= marker == "*"
        print(f"{r['graph']:<{gw}}  {r['kp']:>6g} {r['kd']:>6g} {r['tau_bar']:>7g}  "
              f"{r['variant']:<8} {r['method']:<7} {_num(r['alpha'], d):>{d + 4}} "
              f"{_num(r['upper_bound'], d):>{d + 6}}{marker} {_lam(r['binding_lambda']):>10}  "
              f"{_yes(r['valid']):<5} {_yes(r['consistent'])}")
        cap = 1 / (2 * r["tau_bar"]) - args.tol / 2
        if args.summary:
            continue
        for m in r["modes"]:
            at_cap = m["alpha"] is not None and r["method"] in ("printed", "derived") \
                and abs(m["alpha"] - cap) < 1e-9
            caps |= at_cap
            print(f"{'':<{gw}}    λ = {_lam(m['lambda'])}: α {_num(m['alpha'], d)}"
                  f"{'†' if at_cap else ''}, bound {_num(m['upper_bound'], d)}"
                  f"{'  ABOVE THE BOUND' if m['consistent'] is False else ''}")
    _note(LEGEND)
    if other:
        _note("*: the network bound comes from another mode than the binding λ.")
    if caps:
        _note("†" + CAP_NOTE.format(cap=""))


def _note(text):
    import textwrap

    print(textwrap.fill(text, width=100))


def _print_bound(records, args):
    gw = max(5, *(len(r["graph"]) for r in records)) if records else 5
    print(f"{'graph':<{gw}}  {'k_p':>6} {'k_d':>6} {'τ̄ (s)':>7}  {'variant':<8} "
          f"{'bound (1/s)':>11}  slowest sequence found (s, h*n = n intervals of h)")
    for r in records:
        print(f"{r['graph']:<{gw}}  {r['kp']:>6g} {r['kd']:>6g} {r['tau_bar']:>7g}  "
              f"{r['variant']:<8} {_num(r['upper_bound'], 6):>11}  {r['worst_sequence']}")
        for m in r["modes"]:
            print(f"{'':<{gw}}    λ = {_lam(m['lambda'])}: bound {_num(m['upper_bound'], 6)}"
                  f", sequence {m['worst_sequence']}")


def _print_system(rec, command, args):
    if command == "max-lambda2":
        v = rec["max_lambda2"]
        print(f"rate {rec['alpha']:g} 1/s stays certified ({rec['method']}) for every λ in "
              f"[{rec['lambda_min']:g}, λ_2] with λ_2 up to "
              f"{'- (not even λ_2 = λ_min)' if v is None else f'{v:.4f}'}")
    elif "alpha" in rec and "upper_bound" not in rec and not args.max_tau_bar:
        d = _digits(rec["tol"])
        print(f"α = {_num(rec['alpha'], d)} 1/s ({rec['method']}"
              f"{'' if rec['valid'] else ', no proof'}; τ̄ = {rec['tau_bar']:g} s, "
              f"{rec['n_solves']} solves, {rec['solver_failures']} solver failures)")
    elif args.max_tau_bar:
        tau = rec["tau_bar"]
        text = "unbounded in the range searched" if tau is None else f"{tau:.5g} s"
        print(f"largest τ̄ for rate {rec['alpha']:g} 1/s: {text}"
              + (f" ({rec['method']})" if "method" in rec else " (exact bound, constant sampling)"))
    else:
        print(f"upper bound {rec['upper_bound']:.6f} 1/s (τ̄ = {rec['tau_bar']:g} s), attained by "
              f"the sequence {rec['worst_sequence']} (s; h*n = n intervals of h); constant "
              f"sampling alone: {rec['constant_sampling_bound']:.6f}")


def _print_graph(rec):
    print(f"graph {rec['graph']}: {rec['n']} nodes, {rec['edges']} edges")
    if rec["eigenvalues"] is None:
        print(f"eigenvalues of W ({rec['enclosure']} enclosure, the graph has over "
              f"{domains.DENSE_LIMIT} nodes): λ_2 ≤ {rec['lambda_2_at_most']:.12g}, "
              f"λ_n ≥ {rec['lambda_n_at_least']:.12g}")
    else:
        print("eigenvalues of W: " + ", ".join(f"{x:.6f}" for x in rec["eigenvalues"]))


def cmd_design(args):
    from sdconsensus.analysis import design

    g, eig = _load_graph(args.graph)
    lams, _ = distinct_modes(eig)
    points = args.grid[0] * args.grid[1] + design.DEFAULT_MAX_EVALUATIONS // 4
    secs = points * lams.size * sum(domains.SECONDS_PER_MODE[m] for m in args.method)
    domains.check_work(secs, args.max_seconds, f"design over {int(args.grid[0])}x"
                       f"{int(args.grid[1])} gains x {lams.size} mode(s)")
    try:
        res = design.design_gains(eig, args.tau_bar, args.variant, args.method,
                                  kp_range=tuple(args.kp_range), kd_range=tuple(args.kd_range),
                                  grid=tuple(int(x) for x in args.grid), tol=args.tol,
                                  compare=tuple(args.compare),
                                  progress=None if args.json else _stderr_line)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    rec = dict(res.to_dict(), graph=args.graph)
    rec.pop("wall_time", None)
    return rec, res.wall_time


def cmd_async(args):
    from sdconsensus import asynchronous as asy

    g, _ = _load_graph(args.graph)
    n = g.adjacency.shape[0]
    if not args.no_certificate and n > asy.CERTIFY_MAX_AGENTS:
        raise UsageError(f"--graph {args.graph}: the asynchronous certificate handles at most "
                         f"{asy.CERTIFY_MAX_AGENTS} agents (this graph has {n}); add "
                         "--no-certificate")
    if args.horizon < asy.MIN_HORIZON_TAU_BARS * args.tau_bar:
        raise UsageError(f"--horizon: {args.horizon:g} s is too short to fit a decay rate; "
                         f"give at least {asy.MIN_HORIZON_TAU_BARS} tau_bar = "
                         f"{asy.MIN_HORIZON_TAU_BARS * args.tau_bar:g} s")
    try:
        low, high = asy.law_bounds(args.tau_bar, args.horizon)
        domains.check("sampling_instants", args.horizon / low * n,
                      "--horizon (broadcasts of one run)")
        exp = asy.async_experiment(g.adjacency, args.kp, args.kd, args.variant, args.tau_bar,
                                   args.laws, int(args.runs), int(args.seed), args.horizon,
                                   low, high, tol=args.tol, certify=not args.no_certificate,
                                   spec=args.graph)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    rows, cert = exp["rows"], exp["certified"]
    laws = {}
    for r in rows:
        if math.isfinite(r["rate"]):
            laws.setdefault(r["law"], []).append(r["rate"])
    return dict(graph=args.graph, kp=args.kp, kd=args.kd, tau_bar=args.tau_bar,
                variant=args.variant, certified=cert,
                slowest_schedule=exp["slowest_schedule_rate"],
                runs={law: {"min": float(min(v)), "max": float(max(v)), "n": len(v)}
                      for law, v in laws.items()},
                certified_attempted=exp["certified_attempted"],
                below_certificate=None if cert is None else
                int(sum(r["rate"] < cert for r in rows if math.isfinite(r["rate"]))))


def _stderr_line(text):
    if sys.stderr.isatty():
        print(text, file=sys.stderr)


def _print_design(rec, seconds):
    d = _digits(rec["tol"])
    ub = rec["upper_bound"] or {}
    cmp = rec["compare"] or {}
    print(f"graph {rec['graph']}, {rec['variant']} protocol, tau_bar = {rec['tau_bar']:g} s, "
          f"methods {'+'.join(rec['methods'])}")
    if rec["kp"] is None:
        print("no gains in the box are certified")
    else:
        print(f"designed gains: kp = {rec['kp']:.4g}, kd = {rec['kd']:.4g}: alpha = "
              f"{_num(rec['alpha'], d)} 1/s ({rec['method']}, binding lambda = "
              f"{_lam(rec['binding_lambda'])}), bound {_num(ub.get('upper_bound'), d)} 1/s")
    print(f"compared gains: kp = {cmp.get('kp'):g}, kd = {cmp.get('kd'):g}: alpha = "
          f"{_num(cmp.get('alpha'), d)} 1/s, bound "
          f"{_num((rec['compare_bound'] or {}).get('upper_bound'), d)} 1/s")
    if rec["speedup"] is not None:
        print(f"certified speed-up: {rec['speedup']:.3f}x")
    print(f"{rec['n_evaluations']} gain points, {rec['n_solves']} solves, "
          f"{rec['solver_failures']} solver failures, {seconds:.1f} s")


def _print_async(rec):
    d = _digits(1e-3)
    print(f"graph {rec['graph']}, {rec['variant']} protocol, kp = {rec['kp']:g}, "
          f"kd = {rec['kd']:g}, tau_bar = {rec['tau_bar']:g} s (per agent)")
    if not rec["certified_attempted"]:
        print("certified asynchronous rate: not attempted (--no-certificate)")
    else:
        print(f"certified asynchronous rate: {_num(rec['certified'], d)} 1/s"
              + ("" if rec["certified"] is not None else " (nothing certified)"))
    print(f"slowest periodic asynchronous schedule found: {_num(rec['slowest_schedule'], 4)} "
          "1/s (an upper bound on any guaranteed rate)")
    for law, r in rec["runs"].items():
        print(f"  {law:<10} {r['n']} runs: fitted rates {_num(r['min'], 4)} .. "
              f"{_num(r['max'], 4)} 1/s")
    if rec["below_certificate"] is not None:
        print(f"runs below the certificate: {rec['below_certificate']}")


def _one_record(args):
    """``(record, print it)`` of the commands that answer with one record."""
    if args.command == "design":
        rec, seconds = cmd_design(args)
        return rec, lambda: _print_design(rec, seconds)
    if args.command == "async":
        rec = cmd_async(args)
        return rec, lambda: _print_async(rec)
    if args.command == "graph":
        rec = cmd_graph(args)
        return rec, lambda: _print_graph(rec)
    rec = cmd_max_lambda2(args) if args.command == "max-lambda2" else cmd_system(args)
    return rec, lambda: _print_system(rec, args.command, args)


def _run(args):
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
        _print_certify(records, args)
    else:
        _print_bound(records, args)


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if getattr(args, "max_seconds", 1.0) <= 0 or not math.isfinite(
                getattr(args, "max_seconds", 1.0)):
            raise UsageError("--max-seconds must be a finite number > 0")
        _run(args)
        sys.stdout.flush()
    except (UsageError, DomainError) as exc:
        print(f"sdconsensus: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader (head, less) stopped reading: end quietly, as a pipe expects
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("sdconsensus: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
