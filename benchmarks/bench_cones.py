"""Clarabel on the engine's programmes with the 2 × 2 blocks as PSD or as second-order cones.

For the derived and lifted families, both protocol variants of the paper's example
(k_p = 1, k_d = 2, τ̄ = 1 s) and the slowest mode λ₂, solves the margin problem at a few
rates α in both forms (:mod:`sdconsensus.engine.soc_form`) and prints, per form, the
median time of Clarabel's own solve call, its iterations, and the largest difference of
the optimal margins t* between the forms.  ``docs/methods.md`` and the engine quote it.

    python benchmarks/bench_cones.py [--repeat 200]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from sdconsensus import families
from sdconsensus.engine import backends
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices

RATES = (0.02, 0.1, 0.2, 0.26)


def solve_times(fam, lam, repeat):
    """Median Clarabel solve time (ms), iterations and margins over :data:`RATES`."""
    prog = fam.program_for(lam)
    times, iters, margins = [], [], []
    for alpha in RATES:
        pts = fam.points(lam, alpha)
        solvers = {}
        sol = backends.solve_clarabel(prog, pts, True, solvers)  # builds the solver
        (solver,) = solvers.values()
        for _ in range(repeat):
            t0 = time.perf_counter()
            raw = solver.solve()
            times.append(time.perf_counter() - t0)
        iters.append(raw.iterations)
        margins.append(sol.t)
    return 1e3 * statistics.median(times), statistics.median(iters), np.array(margins)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200, help="solves per rate (default 200)")
    args = ap.parse_args()
    lam = float(spectrum(from_spec("paper").adjacency).eigenvalues[1])
    print(f"{'family':<10}{'variant':<10}{'PSD ms':>8}{'iter':>6}{'SOC ms':>8}{'iter':>6}"
          f"{'speed-up':>10}{'max |dt*|':>11}")
    for method in ("derived", "lifted"):
        for variant in ("full", "position"):
            A, B = system_matrices(1.0, 2.0, variant)
            out = {}
            try:
                for flag in (False, True):
                    backends.SECOND_ORDER_CONES = flag
                    out[flag] = solve_times(families.make(method, A, B, 1.0), lam, args.repeat)
            finally:
                backends.SECOND_ORDER_CONES = True
            (tp, ip, mp), (ts, is_, ms) = out[False], out[True]
            print(f"{method:<10}{variant:<10}{tp:>8.3f}{ip:>6.0f}{ts:>8.3f}{is_:>6.0f}"
                  f"{tp / ts:>9.2f}x{np.abs(mp - ms).max():>11.1e}")


if __name__ == "__main__":
    main()
