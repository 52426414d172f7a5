"""Command-line interface: ``sdconsensus certify | bound | graph``.

Every list option (``--kp``, ``--kd``, ``--tau-bar``, ``--variant``, ``--method``)
takes comma-separated values and the command works on their product in one
process.  ``--json`` prints machine-readable records; without it a readable table.
Bad arguments exit with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys

import numpy as np

from . import bounds, certify, families, graphs
from .engine import DEFAULT_MARGIN
from .families import METHODS
from .modes import VARIANTS, system_matrices


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


class UsageError(Exception):
    """A bad argument value found after parsing."""


def _positive_floats():
    def parse(text):
        out = []
        for part in text.split(","):
            try:
                x = float(part)
            except ValueError:
                raise argparse.ArgumentTypeError(f"{part!r} is not a number") from None
            if not math.isfinite(x) or x <= 0:
                raise argparse.ArgumentTypeError(f"{part!r} must be a finite number > 0")
            out.append(x)
        return list(dict.fromkeys(out))
    return parse


def _choices(allowed):
    def parse(text):
        out = [p.strip() for p in text.split(",")]
        for p in out:
            if p not in allowed:
                raise argparse.ArgumentTypeError(
                    f"{p!r} is not one of {', '.join(allowed)}")
        return list(dict.fromkeys(out))
    return parse


def _positive_float(upper=None):
    def parse(text):
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(x) or x <= 0 or (upper is not None and x > upper):
            rng = f"in (0, {upper}]" if upper is not None else "> 0"
            raise argparse.ArgumentTypeError(f"{text!r} must be {rng}")
        return x
    return parse


def _matrix(text):
    try:
        M = np.array(json.loads(text), dtype=float)
    except (ValueError, TypeError):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a JSON matrix like [[0,1],[-1,-2]]") from None
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.size == 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a square matrix")
    if not np.all(np.isfinite(M)):
        raise argparse.ArgumentTypeError(f"{text!r} has non-finite entries")
    return M


def _lambda_range(text):
    parts = text.split(",")
    try:
        a, b = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not two numbers A,B") from None
    if not (-1.0 <= a <= b < 1.0):
        raise argparse.ArgumentTypeError(f"{text!r} must satisfy -1 <= A <= B < 1")
    return a, b


def _system_options(p, with_method):
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--graph",
                     help="paper, ring:N, path:N, star:N, complete:N, grid:RxC or file:PATH")
    src.add_argument("--lambda-range", type=_lambda_range, metavar="A,B",
                     help="certify every mode λ in [A, B] at once instead of a graph's modes")
    p.add_argument("--kp", type=_positive_floats(), default=[1.0],
                   help="proportional gain(s), comma-separated (default 1)")
    p.add_argument("--kd", type=_positive_floats(), default=[2.0],
                   help="derivative gain(s), comma-separated (default 2)")
    p.add_argument("--tau-bar", type=_positive_floats(), default=[1.0],
                   help="maximal sampling interval(s) in s, comma-separated (default 1)")
    p.add_argument("--variant", type=_choices(VARIANTS), default=["full"],
                   help="full and/or position (default full)")
    if with_method:
        p.add_argument("--method", type=_choices(METHODS), default=["derived"],
                       help="printed, derived and/or lifted (default derived)")
        p.add_argument("--tol", type=_positive_float(0.01), default=1e-4,
                       help="bisection tolerance on alpha, 1/s (default 1e-4)")
        p.add_argument("--margin", type=_positive_float(1e-3),
                       default=DEFAULT_MARGIN, help="strict-feasibility margin (default 1e-7)")
        p.add_argument("--backend", choices=("clarabel", "cvxpy"), default="clarabel",
                       help="native Clarabel (default) or the cvxpy DPP model")
    p.add_argument("--n-grid", type=int, default=400,
                   help="constant sampling intervals tried by the upper bound (default 400)")
    p.add_argument("--soundness-tol", type=float, default=certify.DEFAULT_SOUNDNESS_TOL,
                   help="allowed excess of a certificate over the exact bound (default 1e-6)")
    p.add_argument("--h-min", type=float, default=0.0,
                   help="smallest admissible sampling interval (s), default 0")
    p.add_argument("--json", action="store_true", help="print JSON records")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="sdconsensus", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    c = sub.add_parser("certify", help="maximal certified decay rate of every mode")
    _system_options(c, with_method=True)
    b = sub.add_parser("bound", help="exact constant-sampling upper bound of every mode")
    _system_options(b, with_method=False)
    for name, helptext in (
            ("certify-system", "maximal certified α (or τ̄) of ẏ = A y + B_d y(t_k)"),
            ("bound-system", "exact upper bound on α (or τ̄) of ẏ = A y + B_d y(t_k)")):
        q = sub.add_parser(name, help=helptext)
        q.add_argument("--A", type=_matrix, required=True,
                       help="JSON matrix, e.g. '[[0,1],[-1,-2]]'")
        q.add_argument("--Bd", type=_matrix, required=True, help="JSON matrix of the sampled term")
        mode = q.add_mutually_exclusive_group(required=True)
        mode.add_argument("--tau-bar", type=_positive_float(), help="maximal sampling interval (s)")
        mode.add_argument("--max-tau-bar", action="store_true",
                          help="find the largest tau_bar for rate --alpha instead")
        q.add_argument("--alpha", type=float, default=0.0,
                       help="rate for --max-tau-bar (default 0)")
        if name == "certify-system":
            q.add_argument("--method", choices=families.METHODS, default="derived")
            q.add_argument("--tol", type=_positive_float(0.01), default=1e-4)
            q.add_argument("--cells", type=int, default=None, help="cells of the lifted method")
        q.add_argument("--h-min", type=float, default=0.0,
                       help="smallest admissible interval (s), default 0")
        q.add_argument("--json", action="store_true")
    ml = sub.add_parser("max-lambda2", help="largest λ_2 keeping rate α certified on [λ_min, λ_2]")
    ml.add_argument("--kp", type=_positive_float(), default=1.0)
    ml.add_argument("--kd", type=_positive_float(), default=2.0)
    ml.add_argument("--tau-bar", type=_positive_float(), default=1.0)
    ml.add_argument("--variant", choices=VARIANTS, default="full")
    ml.add_argument("--method", choices=("printed", "derived"), default="derived")
    ml.add_argument("--alpha", type=float, required=True)
    ml.add_argument("--lambda-min", type=float, default=-1.0)
    ml.add_argument("--json", action="store_true")
    g = sub.add_parser("graph", help="spectrum of a graph's weighted adjacency W")
    g.add_argument("--graph", required=True)
    g.add_argument("--json", action="store_true")
    return parser


def _load_graph(spec):
    try:
        g = graphs.from_spec(spec)
    except graphs.GraphError as exc:
        raise UsageError(str(exc)) from None
    return g, graphs.spectrum(g.adjacency).eigenvalues


def _search(args):
    """The bound search of the pipeline's defaults, with this command's grid and h_min."""
    return dict(bounds.DEFAULT_SEARCH, n_grid=args.n_grid, h_min=args.h_min)


def _bound_records(args, spec, eig):
    out = []
    for variant in args.variant:
        rows = certify.bound_modes_table(spec, eig, args.kp, args.kd, args.tau_bar, variant,
                                         **_search(args))
        out.extend(rows)
    return out


def _source(args):
    """(name, eigenvalues) from --graph, or None for --lambda-range."""
    if args.graph is None:
        return None
    _, eig = _load_graph(args.graph)
    return args.graph, eig


def _range_bound_modes(a, b, n=41):
    """λ points at which an interval claim is judged: the ends and a grid inside."""
    return np.unique(np.concatenate([[1.0], np.linspace(a, b, n)]))[::-1]


def cmd_bound(args):
    src = _source(args)
    if src is None:
        a, b = args.lambda_range
        spec, eig = f"[{a:g},{b:g}]", _range_bound_modes(a, b)
    else:
        spec, eig = src
    rows = _bound_records(args, spec, eig)
    records = []
    for (kp, kd, tau, variant), grp in itertools.groupby(
            rows, key=lambda r: (r["kp"], r["kd"], r["tau_bar"], r["variant"])):
        grp = list(grp)
        records.append(dict(graph=spec, kp=kp, kd=kd, tau_bar=tau, variant=variant,
                            upper_bound=min(r["upper_bound"] for r in grp),
                            modes=[{"lambda": r["lambda"], "upper_bound": r["upper_bound"],
                                    "h": r["h"], "worst_sequence": r["worst_sequence"]}
                                   for r in grp]))
    return records


def cmd_certify(args):
    if args.graph is None:
        return cmd_certify_range(args)
    spec, eig = _source(args)
    bnds = _bound_records(args, spec, eig)
    rows = []
    for variant, method in itertools.product(args.variant, args.method):
        rows += certify.certify_modes_table(spec, eig, args.kp, args.kd, args.tau_bar,
                                            variant, method, tol=args.tol,
                                            margin=args.margin, backend=args.backend,
                                            h_min=args.h_min)
    summaries = certify.network_summary(certify.merge_bounds(rows, bnds), args.soundness_tol)
    keys = ("graph", "kp", "kd", "tau_bar", "h_min", "variant", "method", "alpha",
            "binding_lambda", "upper_bound", "valid", "consistent")
    return [dict({k: s[k] for k in keys},
                 modes=[{"lambda": m["lambda"], "alpha": m["alpha"],
                         "upper_bound": m["upper_bound"], "consistent": m["consistent"]}
                        for m in s["modes"]]) for s in summaries]


def cmd_certify_range(args):
    """One interval certificate per configuration, judged on a λ grid of the interval."""
    from .spectral import max_alpha_interval

    a, b = args.lambda_range
    single = [m for m in args.method if not families.supports_vertices(m)]
    if single:
        raise UsageError(f"--lambda-range needs a method that certifies intervals of lambda; "
                         f"{', '.join(single)} certifies one mode at a time")
    spec = f"[{a:g},{b:g}]"
    grid = _range_bound_modes(a, b)
    out = []
    for kp, kd, tau, variant, method in itertools.product(args.kp, args.kd, args.tau_bar,
                                                           args.variant, args.method):
        A, B = system_matrices(kp, kd, variant)
        res = max_alpha_interval(A, B, tau, a, b, method=method, tol=args.tol)
        ub = [(lam, bounds.mode_upper_bound(A, lam * B, tau, **_search(args))["upper_bound"])
              for lam in grid[1:]]
        lam_b, bound = min(ub, key=lambda x: x[1])
        out.append(dict(graph=spec, kp=kp, kd=kd, tau_bar=tau, h_min=args.h_min,
                        variant=variant, method=method, alpha=res.alpha, binding_lambda=lam_b,
                        upper_bound=bound, valid=families.is_valid(method),
                        consistent=certify.is_consistent(res.alpha, bound, args.soundness_tol),
                        modes=[{"lambda": [lo, hi], "alpha": res.alpha, "upper_bound": None,
                                "consistent": None} for lo, hi in res.pieces]))
    return out


def cmd_system(args):
    A, Bd = args.A, args.Bd
    if A.shape != Bd.shape:
        raise UsageError(f"--A is {A.shape[0]}x{A.shape[0]} but --Bd is "
                         f"{Bd.shape[0]}x{Bd.shape[0]}")
    if args.max_tau_bar and args.alpha < 0:
        raise UsageError("--alpha must be >= 0")
    if args.command == "bound-system":
        if args.max_tau_bar:
            b = bounds.max_tau_bar_bound(A, Bd, args.alpha)
            return {"tau_bar": b.upper_bound, "alpha": args.alpha, "h": b.h}
        b = bounds.mode_upper_bound(A, Bd, args.tau_bar,
                                    **dict(bounds.DEFAULT_SEARCH, h_min=args.h_min))
        return {"upper_bound": b["upper_bound"], "tau_bar": args.tau_bar, "h_min": args.h_min,
                "h": b["h"], "constant_sampling_bound": b["constant_bound"],
                "worst_sequence": b["worst_sequence"]}
    if args.cells is not None and args.cells < 1:
        raise UsageError("--cells must be at least 1")
    if args.max_tau_bar:
        tau = certify.system_max_tau_bar(A, Bd, args.method, args.alpha, cells=args.cells)
        return {"tau_bar": tau, "alpha": args.alpha, "method": args.method}
    try:
        res = certify.system_max_alpha(A, Bd, args.tau_bar, args.method, tol=args.tol,
                                       cells=args.cells, h_min=args.h_min)
    except ValueError as exc:  # e.g. the polar family on a system that is not 2x2
        raise UsageError(str(exc)) from None
    return {"alpha": res.alpha, "method": args.method, "valid": families.is_valid(args.method),
            "tau_bar": args.tau_bar, "h_min": args.h_min, "n_solves": res.n_solves,
            "solver_failures": res.solver_failures}


def cmd_max_lambda2(args):
    from .spectral import max_lambda2

    if not -1.0 <= args.lambda_min < 1.0:
        raise UsageError("--lambda-min must be in [-1, 1)")
    if not 0 <= args.alpha < 1 / (2 * args.tau_bar):
        raise UsageError(f"--alpha must be in [0, 1/(2 tau_bar)) = [0, {1 / (2 * args.tau_bar):g})")
    A, B = system_matrices(args.kp, args.kd, args.variant)
    lam2 = max_lambda2(A, B, args.tau_bar, args.alpha, args.method, lower=args.lambda_min)
    return {"kp": args.kp, "kd": args.kd, "tau_bar": args.tau_bar, "variant": args.variant,
            "method": args.method, "alpha": args.alpha, "lambda_min": args.lambda_min,
            "max_lambda2": lam2}


def _yes(flag):
    return "-" if flag is None else ("yes" if flag else "NO")


def _num(x, fmt="{:.6f}"):
    return "-" if x is None else fmt.format(x)


def _print_table(records, command):
    if command == "certify":
        print(f"{'graph':<12}{'kp':>7}{'kd':>7}{'tau_bar':>9}  {'variant':<9}{'method':<8}"
              f"{'alpha':>10}{'bound':>10}{'binding λ':>11}  consistent")
        for r in records:
            print(f"{r['graph']:<12}{r['kp']:>7g}{r['kd']:>7g}{r['tau_bar']:>9g}  "
                  f"{r['variant']:<9}{r['method']:<8}{_num(r['alpha']):>10}"
                  f"{_num(r['upper_bound']):>10}{_num(r['binding_lambda'], '{:.4f}'):>11}  "
                  f"{_yes(r['consistent'])}{'' if r['valid'] else ' (no proof)'}")
            for m in r["modes"]:
                print(f"{'':>44}λ = {m['lambda']:+.4f}: alpha {_num(m['alpha']):>9}, "
                      f"bound {_num(m['upper_bound'])}"
                      f"{'  ABOVE THE BOUND' if m['consistent'] is False else ''}")
    else:
        print(f"{'graph':<12}{'kp':>7}{'kd':>7}{'tau_bar':>9}  {'variant':<9}{'bound':>10}")
        for r in records:
            print(f"{r['graph']:<12}{r['kp']:>7g}{r['kd']:>7g}{r['tau_bar']:>9g}  "
                  f"{r['variant']:<9}{_num(r['upper_bound']):>10}")
            for m in r["modes"]:
                print(f"{'':>37}λ = {m['lambda']:+.4f}: bound {_num(m['upper_bound'])} "
                      f"at h = {m['h']:.4g} s")


def cmd_graph(args):
    g, eig = _load_graph(args.graph)
    sp = graphs.spectrum(g.adjacency)
    return {"graph": args.graph, "n": g.n, "edges": int(g.adjacency.sum() // 2),
            "eigenvalues": sp.eigenvalues.tolist(), "pi": sp.pi.tolist()}


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "graph":
            rec = cmd_graph(args)
            if args.json:
                print(json.dumps(rec))
            else:
                print(f"graph {rec['graph']}: {rec['n']} nodes, {rec['edges']} edges")
                print("eigenvalues of W: " + ", ".join(f"{x:.6f}" for x in rec["eigenvalues"]))
            return 0
        if args.command in ("certify-system", "bound-system", "max-lambda2"):
            rec = cmd_system(args) if args.command != "max-lambda2" else cmd_max_lambda2(args)
            if args.json:
                print(json.dumps(rec))
            else:
                print(", ".join(f"{k} = {v}" for k, v in rec.items()))
            return 0
        if getattr(args, "n_grid", 400) < 10:
            raise UsageError("--n-grid must be at least 10")
        if not 0 <= args.soundness_tol <= 0.01:
            raise UsageError("--soundness-tol must be in [0, 0.01]")
        records = cmd_certify(args) if args.command == "certify" else cmd_bound(args)
    except UsageError as exc:
        print(f"sdconsensus: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(records, indent=1))
    else:
        _print_table(records, args.command)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
