"""Stacked matrix exponentials: :func:`sdconsensus.matexp.expm`'s one-pass path against
SciPy's ``expm`` (one matrix at a time), per stack size.

    python benchmarks/bench_matexp.py [--n 4] [--repeat 100]

Prints the microseconds a stack of random ``n × n`` matrices takes each way; the
crossover is where :data:`sdconsensus.matexp.BATCH_MIN` belongs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.linalg import expm as scipy_expm

from sdconsensus import matexp


def per_call(f, M, repeat):
    f(M)
    t0 = time.perf_counter()
    for _ in range(repeat):
        f(M)
    return (time.perf_counter() - t0) / repeat * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=4, help="matrix size (default 4)")
    ap.add_argument("--repeat", type=int, default=100)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    print(f"{args.n} x {args.n} matrices; BATCH_MIN = {matexp.BATCH_MIN}")
    print(f"{'stack':>6s} {'scipy (us)':>11s} {'one pass (us)':>14s}")
    for count in (4, 8, 16, 24, 32, 100, 1000):
        M = rng.normal(size=(count, args.n, args.n))
        print(f"{count:6d} {per_call(scipy_expm, M, args.repeat):11.0f} "
              f"{per_call(matexp._pade13_stack, M, args.repeat):14.0f}")


if __name__ == "__main__":
    main()
