"""Time the certification of single modes: the pipeline's hot loop.

For every family (printed, derived, lifted) and both protocol variants of the paper's
example, prints the median wall time to certify one mode (search tolerance 1e-4) over
``--repeat`` runs, the solves per mode, the share of the time spent inside Clarabel's
own solve call, and the one-off compile time of the family.  The modes timed are the
non-saturated ones (λ_2 and λ_6; the others reach the LMI's cap 1/(2τ̄) in one solve
and would flatter the median).  The last rows are the naive yardstick measured in the
same run: the derived LMI written in cvxpy and rebuilt at every bisection step, which
is how the problem is usually coded; the ratio column divides by its time.

    python benchmarks/bench_certify.py [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from sdconsensus import families
from sdconsensus.families import enclosures, lmi
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices


class _Timed:
    """A Clarabel solver whose ``solve`` adds its wall time to a clock."""

    def __init__(self, solver, clock):
        self._s, self._clock = solver, clock

    def update(self, **kw):
        return self._s.update(**kw)

    def solve(self):
        t0 = time.perf_counter()
        out = self._s.solve()
        self._clock[0] += time.perf_counter() - t0
        return out


def time_family(method, variant, lams, repeat):
    A, B = system_matrices(1.0, 2.0, variant)
    t0 = time.perf_counter()
    fam = families.make(method, A, B, 1.0)
    compile_ms = 1e3 * (time.perf_counter() - t0)
    fam.max_alpha(lams[0])  # warm: the solver objects are built on first use
    clock = [0.0]
    # the polar family drives its own programs: its solver share is not measured
    solvers = fam.program._solvers if hasattr(fam, "program") else {}
    for key in list(solvers):
        solvers[key] = _Timed(solvers[key], clock)
    times, solves = [], []
    for _ in range(repeat):
        # the polar family keeps the exponentials e^{Ah}, Γ(h) between modes of one drift:
        # each repetition certifies the two modes from nothing, as a network's run would
        enclosures.clear_cache()
        for lam in lams:
            t0 = time.perf_counter()
            res = fam.max_alpha(lam)
            times.append(time.perf_counter() - t0)
            solves.append(res.n_solves)
    return dict(compile_ms=compile_ms, median_ms=1e3 * statistics.median(times),
                solves=statistics.median(solves),
                share=clock[0] / sum(times) if solvers else float("nan"))


def naive_derived(A, B, tau_bar, lam, tol=1e-4):
    """The yardstick: a cvxpy problem built anew at every bisection step."""
    import cvxpy as cp

    m = A.shape[0]
    solves = 0

    def feasible(alpha):
        nonlocal solves
        solves += 1
        P, R, S = (cp.Variable((m, m), symmetric=True) for _ in range(3))
        Q = cp.Variable((2 * m, m))
        t = cp.Variable()
        Bd = lam * B
        L1, L2 = lmi.lmi_blocks(P, R, S, Q[:m], Q[m:], A, Bd, Bd.T @ R @ Bd, alpha, tau_bar,
                                "derived", cp.bmat)
        cons = [P >> t * np.eye(m), R >> t * np.eye(m), S >> t * np.eye(m),
                0.5 * (L1 + L1.T) << -t * np.eye(2 * m), 0.5 * (L2 + L2.T) << -t * np.eye(3 * m),
                cp.trace(P) + cp.trace(R) + cp.trace(S) == 1, t <= 1]
        prob = cp.Problem(cp.Maximize(t), cons)
        prob.solve(solver="CLARABEL")
        return prob.status == cp.OPTIMAL and t.value is not None and t.value > 1e-7

    lo, hi = 0.0, 1.0 / (2 * tau_bar)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return lo, solves


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--naive-repeat", type=int, default=2)
    args = ap.parse_args()
    lams = spectrum(from_spec("paper").adjacency).eigenvalues[[1, -1]]

    naive = {}
    for variant in ("full", "position"):
        A, B = system_matrices(1.0, 2.0, variant)
        times = []
        for _ in range(args.naive_repeat):
            for lam in lams:
                t0 = time.perf_counter()
                _, n = naive_derived(A, B, 1.0, lam)
                times.append(time.perf_counter() - t0)
        naive[variant] = (1e3 * statistics.median(times), n)

    print(f"{'family':<9}{'variant':<10}{'compile ms':>11}{'median ms/mode':>16}"
          f"{'solves/mode':>13}{'solver share':>14}{'naive / this':>14}")
    for method in families.METHODS:
        for variant in ("full", "position"):
            r = time_family(method, variant, lams, args.repeat)
            print(f"{method:<9}{variant:<10}{r['compile_ms']:>11.1f}{r['median_ms']:>16.1f}"
                  f"{r['solves']:>13.0f}{r['share']:>14.0%}"
                  f"{naive[variant][0] / r['median_ms']:>13.0f}x")
    for variant in ("full", "position"):
        ms, n = naive[variant]
        print(f"{'naive':<9}{variant:<10}{'-':>11}{ms:>16.1f}{n:>13d}{'':>14}{'1':>13}x")
    print("naive: the derived LMI written in cvxpy and rebuilt at every bisection step")


if __name__ == "__main__":
    main()
