"""The argument parser of the command line: argument types, option groups, help.

Every numeric option is parsed against its domain in :data:`sdconsensus.domains.DOMAINS`
and its help names that domain (:func:`build_parser`); a bad value exits with status 2
and one line on stderr, before any command runs.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from sdconsensus import __version__, domains, families, graphs
from sdconsensus.asynchronous import ASYNC_LAWS
from sdconsensus.asynchronous import VARIANTS as ASYNC_VARIANTS
from sdconsensus.domains import DomainError
from sdconsensus.families import METHODS
from sdconsensus.modes import VARIANTS
from sdconsensus.settings import (
    AsyncSettings,
    BracketSettings,
    CertificationSettings,
    DesignSettings,
    SearchSettings,
)

#: the flags' defaults are the settings objects' own
CERT = CertificationSettings()
SEARCH = SearchSettings()
BRACKET = BracketSettings()
DESIGN = DesignSettings()
ASYNC = AsyncSettings()

#: the top-level help: its first paragraph is the description, the rest the epilog
OVERVIEW = """\
Command line of sdconsensus: certified decay rates of sampled-data consensus.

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
  sdconsensus async --graph ring:5 --variant full --runs 2 --no-certificate --json
  sdconsensus async --graph ring:4 --variant full --h-min 0.2 --runs 1""",
}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2."""

    def error(self, message):  # one line, status 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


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
    """An argparse type: comma-separated names out of ``allowed``, without repeats."""

    def parse(text):
        out = [p.strip() for p in text.split(",")]
        for p in out:
            if p not in allowed:
                raise argparse.ArgumentTypeError(f"{p!r} is not one of {', '.join(allowed)}")
        return list(dict.fromkeys(out))
    return parse


def _matrix(text):
    """An argparse type: a square JSON matrix (m x m, m in the ``matrix_size`` domain)."""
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
    """An argparse type: an interval ``A,B`` of eigenvalues with -1 <= A <= B < 1."""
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
    """``--graph``, the communication graph of a command."""
    p.add_argument("--graph", metavar="SPEC",
                   help=f"the communication graph: {graphs.SPEC_HELP}")


def _common_options(p, with_method):
    """The options of ``certify`` (``with_method``) and ``bound``."""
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
    p.add_argument("--h-min", type=_number("h_min", "--h-min"), default=CERT.h_min, metavar="S",
                   help="smallest admissible sampling interval in s, below every τ̄ "
                        "(default 0: any interval in (0, τ̄])")
    p.add_argument("--variant", type=_choices(VARIANTS), default=["full"], metavar="LIST",
                   help="full (positions and velocities sent), position (positions only), "
                        "self_sampled and/or self_sampled_position (the same, with the "
                        "agent's own state sampled too) (default full)")
    if with_method:
        p.add_argument("--method", type=_choices(METHODS), default=["derived"], metavar="LIST",
                       help="printed, derived, lifted and/or polar (default derived)")
        p.add_argument("--tol", type=_number("tol", "--tol"), default=CERT.tol, metavar="X",
                       help="search tolerance on α in 1/s (default 1e-4)")
        p.add_argument("--margin", type=_number("margin", "--margin"), default=CERT.margin,
                       metavar="X", help="strict-feasibility margin (default 1e-7)")
        p.add_argument("--backend", choices=CERT.BACKENDS, default=CERT.backend,
                       help="Clarabel through its own API (default) or the cvxpy model")
        p.add_argument("--summary", action="store_true",
                       help="print the network rows only, not every mode")
    p.add_argument("--n-grid", type=_number("n_grid", "--n-grid"), default=SEARCH.n_grid,
                   metavar="N",
                   help="constant sampling intervals tried by the bound (default 400)")
    p.add_argument("--soundness-tol", type=_number("soundness_tol", "--soundness-tol"),
                   default=BRACKET.soundness_tol, metavar="X",
                   help="excess of a certificate over its bound still counted consistent "
                        "(default 1e-6)")
    _budget_and_json(p)


def _budget_and_json(p):
    """``--max-seconds`` (the time budget, s) and ``--json``, shared by every command."""
    p.add_argument("--max-seconds", type=float, default=600.0, metavar="S",
                   help="refuse work estimated to take longer (default 600)")
    p.add_argument("--json", action="store_true", help="print JSON records")


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``sdconsensus`` and its eight commands.

    Returns
    -------
    argparse.ArgumentParser
        ``parse_args`` yields a namespace whose ``command`` names the command; numeric
        options are already checked against their domains.
    """
    doc = OVERVIEW.split("\n\n", 1)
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
        q.add_argument("--h-min", type=_number("h_min", "--h-min"), default=CERT.h_min, metavar="S",
                       help="smallest admissible sampling interval in s (default 0)")
        if name == "certify-system":
            q.add_argument("--method", choices=METHODS, default="derived",
                           help="the certificate (default derived; polar needs a 2x2 system)")
            q.add_argument("--tol", type=_number("tol", "--tol"), default=CERT.tol, metavar="X",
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
                      "rate: a coarse grid, a local refinement and, where the cheap "
                      "certificates may mislead, a polish on the tight rate")
    d.add_argument("--graph", required=True, metavar="SPEC",
                   help=f"the communication graph: {graphs.SPEC_HELP}")
    d.add_argument("--tau-bar", type=_number("tau_bar", "--tau-bar"), default=DESIGN.tau_bar,
                   metavar="S", help="maximal sampling interval τ̄ in s (default 1)")
    d.add_argument("--variant", choices=VARIANTS, default="full",
                   help="the protocol (default full)")
    d.add_argument("--method", type=_choices(families.VALID_METHODS), default=["lifted"],
                   metavar="LIST", help="valid methods, each mode taking the best of them: "
                                        "derived, lifted and/or polar (default lifted)")
    d.add_argument("--kp-range", type=_pair("gain", "--kp-range"), default=list(DESIGN.kp_range),
                   metavar="LO,HI", help="search box of k_p (default 0.1,10)")
    d.add_argument("--kd-range", type=_pair("gain", "--kd-range"), default=list(DESIGN.kd_range),
                   metavar="LO,HI", help="search box of k_d (default 0.1,10)")
    d.add_argument("--grid", type=_pair("design_grid", "--grid"), default=list(DESIGN.grid),
                   metavar="NP,ND",
                   help="coarse grid points in k_p and k_d (default 9,9)")
    d.add_argument("--compare", type=_pair("gain", "--compare"), default=list(DESIGN.compare),
                   metavar="KP,KD", help="gains to compare with (default the paper's 1,2)")
    d.add_argument("--tol", type=_number("tol", "--tol"), default=CERT.tol, metavar="X",
                   help="search tolerance on α in 1/s (default 1e-4)")
    d.add_argument("--polish", type=_count("--polish", 0, 1000), default=DESIGN.polish,
                   metavar="N", help="gain points of the final polish on the tight rate "
                   "(polar included, about 1 s each), where the cheap certificates may "
                   f"mislead; 0: none (default {DESIGN.polish})")
    _budget_and_json(d)
    a = add("async", "asynchronous exchange (each agent broadcasts at its own instants): "
                     "certificate, slowest periodic schedule and Monte Carlo rates")
    a.add_argument("--graph", required=True, metavar="SPEC",
                   help=f"the communication graph: {graphs.SPEC_HELP}")
    a.add_argument("--kp", type=_number("gain", "--kp"), default=ASYNC.kp, metavar="X",
                   help="proportional gain k_p (default 1)")
    a.add_argument("--kd", type=_number("gain", "--kd"), default=ASYNC.kd, metavar="X",
                   help="derivative gain k_d (default 2)")
    a.add_argument("--tau-bar", type=_number("tau_bar", "--tau-bar"), default=ASYNC.tau_bar,
                   metavar="S", help="largest broadcast interval of every agent in s "
                                     "(default 1)")
    a.add_argument("--variant", choices=ASYNC_VARIANTS, default="position",
                   help="the paper's protocol: full or position (default position)")
    a.add_argument("--laws", type=_choices(ASYNC_LAWS), default=list(ASYNC_LAWS),
                   metavar="LIST", help="per-agent laws of the Monte Carlo runs: "
                                        + ", ".join(ASYNC_LAWS) + " (default all)")
    a.add_argument("--runs", type=_count("--runs", 1, 1000), default=ASYNC.runs, metavar="N",
                   help="seeded runs per law (default 4)")
    a.add_argument("--horizon", type=_number("horizon", "--horizon"), default=ASYNC.horizon,
                   metavar="S", help="simulated time of a run in s (default 60)")
    a.add_argument("--seed", type=_number("seed", "--seed"), default=ASYNC.seed, metavar="N",
                   help="root seed (default the pipeline's)")
    a.add_argument("--tol", type=_number("tol", "--tol"), default=ASYNC.tol, metavar="X",
                   help="search tolerance of the certificate in 1/s (default 1e-4)")
    a.add_argument("--h-min", type=_number("h_min", "--h-min"), default=0.0, metavar="S",
                   help="minimum broadcast interval of every agent in s, at most --tau-bar "
                        "(default 0); with the full protocol the certificate then exists "
                        "(docs/asynchronous.md 3b), and the Monte Carlo laws keep to it")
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
