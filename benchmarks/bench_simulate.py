"""Throughput of the exact network simulation on a large sparse graph.

    python benchmarks/bench_simulate.py [--agents 10000] [--intervals 1000] [--degree 10]

Builds a seeded sparse graph (a Watts–Strogatz ring with
``degree`` neighbours, rewired with probability 0.1, so it is connected and sparse),
simulates the full protocol over ``intervals`` sampling intervals keeping only the
final state, and prints agents × intervals per second.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

from sdconsensus.graphs import sparse_from_spec
from sdconsensus.simulate import initial_conditions, simulate


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, default=10000)
    ap.add_argument("--intervals", type=int, default=1000)
    ap.add_argument("--degree", type=int, default=10)
    args = ap.parse_args()
    spec = f"watts_strogatz:{args.agents}:{args.degree}:0.1:7"
    t0 = time.perf_counter()
    adj = sparse_from_spec(spec)
    t_graph = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    x0, v0 = initial_conditions(rng, args.agents)
    h = rng.uniform(0.1, 1.0, size=args.intervals)
    tracemalloc.start()
    t0 = time.perf_counter()
    sim = simulate(adj, 1.0, 2.0, "full", x0, v0, h, store="final")
    elapsed = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    spread0 = np.ptp(sim.x[0])
    spread1 = np.ptp(sim.x[-1])
    adj_bytes = adj.data.nbytes + adj.indices.nbytes + adj.indptr.nbytes
    print(f"graph {spec}: {adj.nnz // 2} edges, built in {t_graph:.2f} s")
    print(f"{args.agents} agents x {args.intervals} intervals in {elapsed:.2f} s: "
          f"{args.agents * args.intervals / elapsed:.3g} agent-intervals/s, "
          f"peak extra memory {peak / 2**20:.1f} MiB "
          f"(adjacency {adj_bytes / 2**20:.1f} MiB)")
    print(f"position spread {spread0:.3g} -> {spread1:.3g} after {h.sum():.0f} s")


if __name__ == "__main__":
    main()
