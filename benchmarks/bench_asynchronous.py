"""Cost of the asynchronous simulator and of the asynchronous certificate.

    python benchmarks/bench_asynchronous.py [--agents 2000] [--horizon 20] [--degree 10]
                                            [--skip-certificate]

Simulates the full protocol on a seeded sparse Watts–Strogatz graph with independent
uniform per-agent broadcast intervals on [τ̄/10, τ̄] (τ̄ = 1 s) and prints events per
second (every event is one agent's broadcast, so there are about
``agents · horizon / 0.55`` of them).  Then builds the asynchronous LKF programme of the
paper's example (position variant) and times the search for its largest rate at τ̄ = 1 s.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sdconsensus import graphs
from sdconsensus.asynchronous import AsyncLKF, async_intervals, simulate_async
from sdconsensus.simulate import initial_conditions


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, default=2000)
    ap.add_argument("--horizon", type=float, default=20.0)
    ap.add_argument("--degree", type=int, default=10)
    ap.add_argument("--skip-certificate", action="store_true")
    args = ap.parse_args()
    spec = f"watts_strogatz:{args.agents}:{args.degree}:0.1:7"
    adj = graphs.sparse_from_spec(spec)
    rng = np.random.default_rng(1)
    x0, v0 = initial_conditions(rng, args.agents)
    iv = async_intervals(rng, args.agents, 1.0, args.horizon, "uniform")
    t0 = time.perf_counter()
    sim = simulate_async(adj, 1.0, 2.0, "full", x0, v0, iv, args.horizon)
    elapsed = time.perf_counter() - t0
    events = sim.t_events.size - 1
    print(f"graph {spec}: {events} events over {args.horizon:g} s in {elapsed:.2f} s "
          f"({events / elapsed:.3g} events/s, {args.agents * events / elapsed:.3g} "
          f"agent-events/s)")
    if args.skip_certificate:
        return
    adj = graphs.from_spec("paper").adjacency
    t0 = time.perf_counter()
    fam = AsyncLKF(adj, 1.0, 2.0, "position", 1.0)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = fam.max_alpha(tol=1e-3)
    t_search = time.perf_counter() - t0
    print(f"certificate (paper, position, tau_bar = 1 s): {fam.layout.size} variables, "
          f"assembled in {t_build:.2f} s; alpha = {res.alpha:.4f} after {res.n_solves} "
          f"solves in {t_search:.2f} s ({t_search / res.n_solves:.2f} s per solve)")


if __name__ == "__main__":
    main()
