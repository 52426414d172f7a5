"""Time the sequence search behind every upper bound, and `certify` with its bounds.

Per mode of the paper's example (λ_2 and λ_6, both protocol variants of the paper), prints
the median wall time of :func:`sdconsensus.analysis.bounds.mode_upper_bound` with the
default search (constant sampling, periodic sequences of up to three intervals, burst
sequences of up to eight letters from twelve starts), and of the CLI's
``certify --method derived`` per mode, bounds included.  Both are divided by the naive
yardstick measured in the same run: the derived LMI written in cvxpy and rebuilt at
every bisection step (``bench_certify.naive_derived``).

    python benchmarks/bench_bounds.py [--repeat N]
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from bench_certify import naive_derived  # noqa: E402

from sdconsensus.analysis import bounds  # noqa: E402
from sdconsensus.cli import parser as cli_parser  # noqa: E402
from sdconsensus.cli.commands import cmd_certify  # noqa: E402
from sdconsensus.graphs import from_spec, spectrum  # noqa: E402
from sdconsensus.modes import distinct_modes, system_matrices  # noqa: E402
from sdconsensus.settings import SearchSettings  # noqa: E402


def median_ms(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--naive-repeat", type=int, default=2)
    args = ap.parse_args()
    eig = spectrum(from_spec("paper").adjacency).eigenvalues
    lams = eig[[1, -1]]
    n_modes = distinct_modes(eig)[0].size
    search = SearchSettings()

    print(f"{'variant':<10}{'what':<34}{'median ms/mode':>16}{'/ naive':>10}")
    for variant in ("full", "position"):
        A, B = system_matrices(1.0, 2.0, variant)
        naive = statistics.median(
            median_ms(lambda lam=lam, A=A, B=B: naive_derived(A, B, 1.0, lam),
                      args.naive_repeat)
            for lam in lams)
        search_ms = statistics.median(
            median_ms(lambda lam=lam, A=A, B=B: bounds.mode_upper_bound(A, lam * B, 1.0,
                                                                         search),
                      args.repeat) for lam in lams)
        cli_args = cli_parser.build_parser().parse_args(
            ["certify", "--graph", "paper", "--variant", variant, "--method", "derived"])
        cmd_certify(cli_args)  # warm: the family's program is compiled on first use
        certify_ms = median_ms(lambda a=cli_args: cmd_certify(a), max(1, args.repeat // 3))
        certify_ms /= n_modes
        for what, ms in (("sequence search (bound), one mode", search_ms),
                         ("certify derived + bounds, per mode", certify_ms),
                         ("naive yardstick (derived LMI)", naive)):
            print(f"{variant:<10}{what:<34}{ms:>16.1f}{ms / naive:>10.3f}")
    print(f"certify: the paper's graph, {n_modes} distinct modes; naive: the derived LMI "
          "written in cvxpy and rebuilt at every bisection step")


if __name__ == "__main__":
    main()
