"""Time a gain design (sdconsensus.analysis.design.design_gains) on one core.

    python benchmarks/bench_design.py [--graph paper] [--tau-bar 1] [--variant full]
                                      [--methods derived lifted] [--grid 9] [--tol 1e-4]
                                      [--polish 0]

For each method, one design over k_p, k_d ∈ [0.1, 10] (log grid, then the Nelder-Mead
refinement), prints the designed gains, their certified network rate against the exact
network bound, the paper's gains (1, 2) for comparison, the speedup, the gain points
certified, the conic solves and the wall time (bounds included).

``--polish N`` adds the design's polish on the tight rate (default 0: the certificate
search alone, which the timings below are; the pipeline's default is 24 points, about a
second each).

Measured on the 2-core development machine (one core, τ̄ = 1 s, full, 9 × 9, tol 1e-4):
derived about 5 s (176 gain points, 28 ms each), lifted about 16 s (225 gain points,
70 ms each).
"""

from __future__ import annotations

import argparse
import time

from sdconsensus.analysis import design
from sdconsensus.settings import CertificationSettings, DesignSettings


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--graph", default="paper")
    ap.add_argument("--tau-bar", type=float, default=1.0)
    ap.add_argument("--variant", default="full")
    ap.add_argument("--methods", nargs="+", default=["derived", "lifted"])
    ap.add_argument("--grid", type=int, default=9)
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--polish", type=int, default=0, help="points of the tight polish")
    ap.add_argument("--verbose", action="store_true", help="print the progress lines")
    args = ap.parse_args()
    for method in args.methods:
        start = time.perf_counter()
        r = design.design_gains(args.graph, args.variant,
                                DesignSettings(tau_bar=args.tau_bar, methods=method,
                                               grid=args.grid, polish=args.polish),
                                CertificationSettings(tol=args.tol),
                                progress=print if args.verbose else None)
        elapsed = time.perf_counter() - start
        c = r.compare
        if r.kp is None:
            print(f"{method:8s} {args.graph} tau_bar={args.tau_bar:g} {args.variant}: "
                  "no gains certified")
            continue
        tight = r.tight or {}
        print(f"{method:8s} {args.graph} tau_bar={args.tau_bar:g} {args.variant}: "
              f"kp={r.kp:.4f} kd={r.kd:.4f} alpha={r.alpha} "
              f"(bound {r.upper_bound.upper_bound:.5f}, binding lambda {r.binding_lambda})"
              f" | (1, 2): alpha={c.alpha} (bound {r.compare_bound.upper_bound:.5f})"
              f" | speedup {r.speedup} | tight {tight.get('lower')} "
              f"({tight.get('lower_method')}), tight speedup {r.tight_speedup}, "
              f"{r.proposed_by}")
        print(f"{'':8s} {r.n_evaluations} gain points, {r.n_solves} solves, "
              f"{r.solver_failures} solver failures, {r.refine_runs} refinement runs, "
              f"{elapsed:.1f} s ({1e3 * elapsed / r.n_evaluations:.0f} ms per point)")


if __name__ == "__main__":
    main()
