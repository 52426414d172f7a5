"""Sweep throughput: mode certifications per second on one core.

    python benchmarks/bench_sweep.py [--grid 20] [--method derived] [--graph paper]

Runs the sweep chunks of a ``grid × grid`` (k_p, k_d) grid on ``[0.25, 3]²``, both
variants, τ̄ = 1, in this one process (one core), as the pipeline's ``sweep_chunk``
jobs certify them (network rate with the modes taken in order of their bound; the jobs
then refine the brackets, which is not timed here).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sdconsensus.analysis import sweeps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=20)
    ap.add_argument("--method", default="derived")
    ap.add_argument("--graph", default="paper")
    args = ap.parse_args()
    gains = np.round(np.linspace(0.25, 3.0, args.grid), 6).tolist()
    sweep = {"graphs": [args.graph], "kp": gains, "kd": gains, "tau_bar": [1.0],
             "variants": ["full", "position"], "methods": [args.method]}
    chunks = sweeps.chunks("bench", sweep)
    start = time.perf_counter()
    rows = []
    for chunk in chunks.values():
        rows += sweeps.run_chunk(chunk)
    elapsed = time.perf_counter() - start
    modes = sum(r["modes"] for r in rows)
    certified = sum(r["alpha"] is not None for r in rows)
    print(f"{len(rows)} configurations ({len(chunks)} chunks), {modes} mode certifications, "
          f"{certified} networks certified, in {elapsed:.1f} s on one core")
    print(f"{modes / elapsed:.1f} mode certifications per second per core, "
          f"{len(rows) / elapsed:.1f} configurations per second")


if __name__ == "__main__":
    main()
