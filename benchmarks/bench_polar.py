"""The polar certificate by order on the paper's slowest mode: what its search and its
verification reach, and at what cost.

For the full protocol's mode λ₂ = 0.6235 of the paper's example (k_p = 1, k_d = 2,
τ̄ = 1 s) and each order K, prints the largest α the search's linear programme accepts
on its grid (no proof), the rate the verification proves for the search's candidates
(``PolarFamily.max_alpha``), the relative width against the best upper bound, the search
grid (θ points × h cells), the verification's boxes and the wall time of the mode, at
the verification tolerance ``--verify-tol`` (1/s).  ``docs/polar.md`` quotes this table.

    python benchmarks/bench_polar.py [--verify-tol 1e-3] [--orders 1,2,4,8,16,24,32]
"""

from __future__ import annotations

import argparse
import time

from sdconsensus.analysis.bounds import mode_upper_bound
from sdconsensus.families.polar_search import PolarFamily
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices
from sdconsensus.settings import SearchSettings


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--verify-tol", type=float, default=1e-3)
    ap.add_argument("--orders", default="1,2,4,6,8,12,16,24,32")
    args = ap.parse_args()
    lam = float(spectrum(from_spec("paper").adjacency).eigenvalues[1])
    A, B = system_matrices(1.0, 2.0, "full")
    upper = mode_upper_bound(A, lam * B, 1.0, SearchSettings())["upper_bound"]
    print(f"mode lambda = {lam:.4f}, best upper bound {upper:.6f}, "
          f"verification tolerance {args.verify_tol:g}")
    print(f"{'K':>3}{'grid':>10}{'search':>10}{'verified':>10}{'width':>9}{'boxes':>9}"
          f"{'time s':>8}")
    for k in (int(x) for x in args.orders.split(",")):
        fam = PolarFamily(A, B, 1.0, order=k, verify_tol=args.verify_tol)
        t0 = time.perf_counter()
        res = fam.max_alpha(lam, tol=min(1e-4, args.verify_tol))
        dt = time.perf_counter() - t0
        top = max((a for a, _ in res.accepted), default=float("nan"))
        got = res.alpha if res.alpha is not None else float("nan")
        boxes = res.certificate.boxes if res.certificate is not None else 0
        print(f"{k:>3}{f'{fam.theta}x{fam.cells}':>10}{top:>10.4f}{got:>10.4f}"
              f"{(upper - got) / upper:>9.2%}{boxes:>9d}{dt:>8.2f}")


if __name__ == "__main__":
    main()
