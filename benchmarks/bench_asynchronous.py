"""Cost of the asynchronous simulator and of the asynchronous certificate.

    python benchmarks/bench_asynchronous.py [--agents 2000] [--horizon 20] [--degree 10]
                                            [--skip-certificate] [--tol 1e-3]
    python benchmarks/bench_asynchronous.py --reach
    python benchmarks/bench_asynchronous.py --schedules 300

Simulates the full protocol on a seeded sparse Watts–Strogatz graph with independent
uniform per-agent broadcast intervals on [τ̄/10, τ̄] (τ̄ = 1 s) and prints events per
second (every event is one agent's broadcast, so there are about
``agents · horizon / 0.55`` of them).  Then builds the asynchronous certificates' programmes
of the paper's example (position variant; the sawtooth functional of docs/asynchronous.md §3
and the forward-weighted one of §3a, at h_min = 0 and 0.5 s) and times the search for their
largest rate at τ̄ = 1 s (the forward one also at tol 1e-4).  ``--reach`` instead prints
what the forward-weighted certificate reaches on that example: its rate at τ̄ = 0.25, 0.5,
1 and 2 s (tol 1e-3) and its largest τ̄ at rates 0 and 0.05 (tol 0.01 s), the table of
docs/asynchronous.md §6.  ``--schedules N`` instead times the exact rate of a periodic
schedule (``periodic_schedule_rate``) on N seeded random schedules per graph (paper, ring:5,
star:6) and variant, and one slowest-schedule search of the default budget (150
schedules) on the paper graph, best of three repetitions each.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sdconsensus import graphs
from sdconsensus.asynchronous import AsyncLKF, ForwardLKF, async_intervals, simulate_async
from sdconsensus.simulate import initial_conditions


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, default=2000)
    ap.add_argument("--horizon", type=float, default=20.0)
    ap.add_argument("--degree", type=int, default=10)
    ap.add_argument("--skip-certificate", action="store_true")
    ap.add_argument("--tol", type=float, default=1e-3, help="the searches' tolerance (1/s)")
    ap.add_argument("--reach", action="store_true",
                    help="the forward certificate's rates over tau_bar and its largest tau_bar")
    ap.add_argument("--schedules", type=int, default=0, metavar="N",
                    help="time the exact rates of N random periodic schedules per graph")
    args = ap.parse_args()
    if args.reach:
        return reach()
    if args.schedules:
        return schedules(args.schedules)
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
    # the forward searches below the synchronous schedule's exact rate, also at tol 1e-4
    for name, build, search, tols in (
            ("sawtooth (docs/asynchronous.md 3)",
             lambda: AsyncLKF(adj, 1.0, 2.0, "position", 1.0), {}, (args.tol,)),
            ("forward-weighted (3a)", lambda: ForwardLKF(adj, 1.0, 2.0, "position", 1.0),
             dict(alpha_max=0.17455), (args.tol, 1e-4)),
            ("forward-weighted (3a), h_min = 0.5 s",
             lambda: ForwardLKF(adj, 1.0, 2.0, "position", 1.0, h_min=0.5),
             dict(alpha_max=0.17455), (args.tol, 1e-4))):
        for tol in tols:
            t0 = time.perf_counter()
            fam = build()
            t_build = time.perf_counter() - t0
            t0 = time.perf_counter()
            res = fam.max_alpha(tol=tol, **search)
            t_search = time.perf_counter() - t0
            print(f"{name} certificate (paper, position, tau_bar = 1 s, tol {tol:g}): "
                  f"{fam.layout.size} variables, assembled in {t_build:.2f} s; "
                  f"alpha = {res.alpha:.4f} after {res.n_solves} solves in {t_search:.2f} s "
                  f"({t_search / res.n_solves:.2f} s per solve)", flush=True)


def schedules(count):
    from sdconsensus.asynchronous import async_upper_bound, periodic_schedule_rate

    rng = np.random.default_rng(1)
    cases = []
    for spec in ("paper", "ring:5", "star:6"):
        adj = graphs.from_spec(spec).adjacency
        for variant in ("full", "position"):
            for _ in range(count):
                period = rng.uniform(0.5, 3.0)
                inst = [np.sort(rng.uniform(0.0, period, rng.integers(1, 5)))
                        for _ in range(adj.shape[0])]
                cases.append((adj, variant, inst, period))
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for adj, variant, inst, period in cases:
            periodic_schedule_rate(adj, 1.0, 2.0, variant, inst, period)
        best = min(best, time.perf_counter() - t0)
    print(f"periodic_schedule_rate: {len(cases)} random schedules (paper, ring:5, star:6; full "
          f"and position) in {best:.2f} s, {1e3 * best / len(cases):.2f} ms each")
    adj = graphs.from_spec("paper").adjacency
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        res = async_upper_bound(adj, 1.0, 2.0, "position", 1.0, np.random.default_rng(0))
        best = min(best, time.perf_counter() - t0)
    print(f"slowest-schedule search (paper, position, tau_bar = 1 s, budget 150): "
          f"{res['rate']:.6f} 1/s after {res['evaluations']} schedules in {best:.3f} s")


def reach():
    adj = graphs.from_spec("paper").adjacency
    fam = ForwardLKF(adj, 1.0, 2.0, "position", 1.0)
    for tau_bar in (0.25, 0.5, 1.0, 2.0):
        t0 = time.perf_counter()
        res = fam.max_alpha(tol=1e-3, tau_bar=tau_bar, alpha_max=1.0)
        print(f"tau_bar = {tau_bar:g} s: certified {res.alpha:.4f} 1/s "
              f"({res.n_solves} solves, {time.perf_counter() - t0:.1f} s)", flush=True)
    for alpha in (0.0, 0.05):
        t0 = time.perf_counter()
        res = fam.max_tau_bar(alpha=alpha, tau_hi=10.0, tol=0.01)
        print(f"largest tau_bar certified at rate {alpha:g}: {res.alpha:.2f} s "
              f"({res.n_solves} solves, {time.perf_counter() - t0:.1f} s)", flush=True)


if __name__ == "__main__":
    main()
