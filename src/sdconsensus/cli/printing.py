"""What the command line prints: the tables and records of each command, how numbers are
formatted in them, and the progress bar on stderr.

Rates are in 1/s, intervals in s.  A rate is printed with as many decimals as its search
tolerance supports; ``-`` stands where nothing is certified or bounded.
"""

from __future__ import annotations

import math
import sys
import textwrap

from sdconsensus import domains

#: the note under the certify table: what its columns mean
LEGEND = ("α: certified decay rate (1/s), '-' where nothing is certified; bound: best upper "
          "bound (1/s), the exact rate of the slowest admissible sampling sequence found; "
          "valid: the method has a proof (printed has none); consistent: α ≤ bound.")
#: the note under a --lambda-range table: how a piece of the interval is bounded
RANGE_NOTE = ("A piece [a, b] of --lambda-range is bounded by the smallest bound of the λ at "
              "its ends and at the points of the range's λ grid inside it ('at λ': where it "
              "is attained); any λ of the piece may be a mode, so no certificate of the piece "
              "can exceed it.")
#: the note on rates at the cap 1/(2τ̄) of the printed and derived LMIs
CAP_NOTE = ("{cap}: the printed and derived LMIs cannot certify α ≥ 1/(2τ̄) (the functional's "
            "free weighting needs 1 − 2ατ̄ > 0), so a mode they certify up to that cap "
            "reads 1/(2τ̄) − tol/2.")


class Progress:
    """A progress bar on stderr when it is a terminal (tqdm), silent otherwise.

    Parameters
    ----------
    total : int
        Steps to come; a single step shows no bar.
    desc : str
        What a step is, in the plural (``"modes"``); the bar's unit is its singular.
    enabled : bool
        False (``--json``) keeps stderr silent.
    """

    def __init__(self, total, desc, enabled):
        self.bar = None
        if enabled and total > 1 and sys.stderr.isatty():
            import shutil

            from tqdm import tqdm

            width = shutil.get_terminal_size((80, 24)).columns or 80
            self.bar = tqdm(total=total, desc=desc, unit=desc.rstrip("s"), file=sys.stderr,
                            leave=False, ncols=min(max(width, 40), 100))

    def step(self, *_):
        """One step done (any arguments, such as a progress line, are ignored)."""
        if self.bar is not None:
            self.bar.update(1)

    def close(self):
        """Remove the bar."""
        if self.bar is not None:
            self.bar.close()


def stderr_line(text):
    """Print one line of progress on stderr, if stderr is a terminal."""
    if sys.stderr.isatty():
        print(text, file=sys.stderr)


def _digits(tol):
    """Decimals a rate is printed with: what the search tolerance supports."""
    return max(1, min(8, math.ceil(-math.log10(tol))))


def _num(x, digits=4, signed=False):
    """``x`` with ``digits`` decimals, ``-`` for None."""
    if x is None:
        return "-"
    return f"{x:+.{digits}f}" if signed else f"{x:.{digits}f}"


def _yes(flag):
    """yes, NO, or ``-`` where the question has no answer (None)."""
    return "-" if flag is None else ("yes" if flag else "NO")


def _lam(x):
    """An eigenvalue λ, or an interval ``[lo, hi]`` of them, signed to 4 decimals."""
    if isinstance(x, (list, tuple)):
        return f"[{x[0]:+.4f}, {x[1]:+.4f}]"
    return _num(x, 4, signed=True)


def print_certify(records, args):
    """The table of ``certify``: a row per configuration, a line per mode, the notes.

    ``records`` are those of :func:`sdconsensus.cli.commands.cmd_certify`; ``args`` is the
    parsed command line (its ``tol`` sets the decimals, ``summary`` leaves out the modes).
    """
    d = _digits(args.tol)
    gw = max(5, *(len(r["graph"]) for r in records)) if records else 5
    head = (f"{'graph':<{gw}}  {'k_p':>6} {'k_d':>6} {'τ̄ (s)':>7}  {'variant':<8} "
            f"{'method':<7} {'α (1/s)':>{d + 4}} {'bound (1/s)':>{d + 7}} {'binding λ':>10}  "
            f"valid consistent")
    print(head)
    caps, other, ranged = False, False, False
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
            piece = isinstance(m["lambda"], (list, tuple))
            ranged |= piece
            where = f" at λ = {_lam(m['bound_lambda'])}" if piece else ""
            print(f"{'':<{gw}}    λ = {_lam(m['lambda'])}: α {_num(m['alpha'], d)}"
                  f"{'†' if at_cap else ''}, bound {_num(m['upper_bound'], d)}{where}"
                  f"{'  ABOVE THE BOUND' if m['consistent'] is False else ''}")
    _note(LEGEND)
    if ranged:
        _note(RANGE_NOTE)
    if other:
        _note("*: the network bound comes from another mode than the binding λ.")
    if caps:
        _note("†" + CAP_NOTE.format(cap=""))


def _note(text):
    """Print a note of the table, wrapped at 100 columns."""
    print(textwrap.fill(text, width=100))


def print_bound(records, args):
    """The table of ``bound``: a row per configuration and a line per mode.

    ``records`` are those of :func:`sdconsensus.cli.commands.cmd_bound`.
    """
    gw = max(5, *(len(r["graph"]) for r in records)) if records else 5
    print(f"{'graph':<{gw}}  {'k_p':>6} {'k_d':>6} {'τ̄ (s)':>7}  {'variant':<8} "
          f"{'bound (1/s)':>11}  slowest sequence found (s, h*n = n intervals of h)")
    for r in records:
        print(f"{r['graph']:<{gw}}  {r['kp']:>6g} {r['kd']:>6g} {r['tau_bar']:>7g}  "
              f"{r['variant']:<8} {_num(r['upper_bound'], 6):>11}  {r['worst_sequence']}")
        for m in r["modes"]:
            print(f"{'':<{gw}}    λ = {_lam(m['lambda'])}: bound {_num(m['upper_bound'], 6)}"
                  f", sequence {m['worst_sequence']}")


#: significant digits of a τ̄ printed by ``--max-tau-bar`` (certify-system rounds down to
#: them, so that the τ̄ printed is the one certified)
TAU_DIGITS = 5


def print_system(rec, command, args):
    """The one-line answer of ``certify-system``, ``bound-system`` or ``max-lambda2``.

    ``rec`` is the command's record, ``command`` its name, ``args`` the parsed command line
    (``max_tau_bar`` tells a largest τ̄ from a rate).
    """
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
        text = ("unbounded in the range searched" if tau is None
                else f"{tau:.{TAU_DIGITS}g} s")
        if "method" in rec:
            h = f", intervals in [{rec['h_min']:g}, τ̄]" if rec.get("h_min") else ""
            if tau is None:
                which = (f"no τ̄ above h_min = {rec['h_min']:g} s" if rec.get("h_min")
                         else "not even a short τ̄")
                print(f"largest τ̄ for rate {rec['alpha']:g} 1/s: - ({which} is certified; "
                      f"{rec['method']}{h})")
            else:
                print(f"largest τ̄ for rate {rec['alpha']:g} 1/s: {text} ({rec['method']}{h}; "
                      f"at that τ̄ the rate mode certifies α = "
                      f"{rec['alpha_at_tau_bar']:.4g} 1/s)")
        elif tau is None:
            print(f"largest τ̄ for rate {rec['alpha']:g} 1/s: {text} (no admissible sequence "
                  "found below the rate)")
        else:
            const = rec["constant_sampling_tau_bar"]
            print(f"largest τ̄ for rate {rec['alpha']:g} 1/s: below {text}: the sequence "
                  f"{rec['worst_sequence']} (s; h*n = n intervals of h; 0: the limit h → 0) "
                  f"decays at {rec['rate']:.3g} 1/s; constant sampling alone: "
                  + ("-" if const is None else f"{const:.5g} s"))
    else:
        print(f"upper bound {rec['upper_bound']:.6f} 1/s (τ̄ = {rec['tau_bar']:g} s), attained by "
              f"the sequence {rec['worst_sequence']} (s; h*n = n intervals of h; 0: the limit "
              f"h → 0); constant "
              f"sampling alone: {rec['constant_sampling_bound']:.6f}")


def print_graph(rec):
    """The answer of ``graph``: size, then the eigenvalues of W or their enclosure."""
    print(f"graph {rec['graph']}: {rec['n']} nodes, {rec['edges']} edges")
    if rec["eigenvalues"] is None:
        print(f"eigenvalues of W ({rec['enclosure']} enclosure, the graph has over "
              f"{domains.DENSE_LIMIT} nodes): λ_2 ≤ {rec['lambda_2_at_most']:.12g}, "
              f"λ_n ≥ {rec['lambda_n_at_least']:.12g}")
    else:
        print("eigenvalues of W: " + ", ".join(f"{x:.6f}" for x in rec["eigenvalues"]))


def print_design(rec, seconds):
    """The answer of ``design``: designed and compared gains, their rates, the work done.

    ``seconds`` is the wall time of the design (s).
    """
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
        if rec.get("proposed_by") == "tight polish":
            print(f"proposed by the polish on the tight footing ({rec['polish_evaluations']} "
                  "points): its cheap certificate is loose there, the tight one below")
    print(f"compared gains: kp = {cmp.get('kp'):g}, kd = {cmp.get('kd'):g}: alpha = "
          f"{_num(cmp.get('alpha'), d)} 1/s, bound "
          f"{_num((rec['compare_bound'] or {}).get('upper_bound'), d)} 1/s")
    if rec["speedup"] is not None:
        print(f"speed-up of the cheap certificates: {rec['speedup']:.3f}x")
    for name, t in (("designed", rec.get("tight")), ("compared", rec.get("compare_tight"))):
        if t:
            print(f"tight footing, {name} gains: the true rate lies in "
                  f"[{_num(t['lower'], 4)}, {_num(t['upper'], 4)}] 1/s ({t['lower_method']}, "
                  f"refined: {t['refined']})")
    if rec.get("tight_speedup") is not None:
        print(f"speed-up on the tight footing: {rec['tight_speedup']:.3f}x"
              + ("  (the designed gains are slower in truth)" if rec["tight_speedup"] < 1
                 else ""))
    box = rec.get("box")
    if box and rec["kp"] is not None:
        from sdconsensus.analysis.design import edge_sides

        widened = rec.get("widened", 0)
        note = f", widened {widened}x" if widened else ""
        if edge_sides((rec["kp"], rec["kd"]), box):
            print(f"the designed gains lie on the edge of the search box kp in "
                  f"[{box[0][0]:g}, {box[0][1]:g}], kd in [{box[1][0]:g}, {box[1][1]:g}]"
                  f"{note}: larger or smaller gains may do better")
        elif widened:
            print(f"the search box was widened {widened}x to kp in [{box[0][0]:g}, "
                  f"{box[0][1]:g}], kd in [{box[1][0]:g}, {box[1][1]:g}]")
    print(f"{rec['n_evaluations']} gain points, {rec['n_solves']} solves, "
          f"{rec['solver_failures']} solver failures, {seconds:.1f} s")


def print_async(rec):
    """The answer of ``async``: certificate, slowest schedule and fitted Monte Carlo rates."""
    d = _digits(1e-3)
    h_min = rec.get("h_min", 0.0) or 0.0
    print(f"graph {rec['graph']}, {rec['variant']} protocol, kp = {rec['kp']:g}, "
          f"kd = {rec['kd']:g}, intervals in "
          + (f"[{h_min:g}, {rec['tau_bar']:g}]" if h_min > 0 else f"(0, {rec['tau_bar']:g}]")
          + " s (per agent)")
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
