"""Where the pipeline's job time goes, from the per-job profiles of one run.

    SDCONSENSUS_PROFILE=/tmp/profiles python benchmarks/bench_pipeline.py --keep /tmp/run
    python benchmarks/profile_summary.py /tmp/profiles [--top 30]

With ``SDCONSENSUS_PROFILE`` set, every job runs under cProfile and writes
``<rule>.<pid>.prof`` there (:func:`sdconsensus.stages.run_job`).  This prints the
profiled time of each rule (the job function only: the interpreter's start and the
stage's imports are not in it, so a rule's time in ``bench_pipeline.py`` less this is
its start-up) and the functions with the most time of their own over all jobs.
Profiling slows Python-heavy code down, so read the shares, not the seconds.
"""

from __future__ import annotations

import argparse
import collections
import io
import pathlib
import pstats


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("directory", type=pathlib.Path)
    ap.add_argument("--top", type=int, default=30, help="functions to list (default 30)")
    args = ap.parse_args(argv)
    files = sorted(args.directory.glob("*.prof"))
    if not files:
        raise SystemExit(f"no .prof files in {args.directory}")
    per_rule = collections.defaultdict(lambda: [0, 0.0])
    total = None
    for f in files:
        stats = pstats.Stats(str(f), stream=io.StringIO())
        rule = f.name.split(".")[0]
        per_rule[rule][0] += 1
        per_rule[rule][1] += max(v[3] for v in stats.stats.values())
        total = stats if total is None else total.add(str(f))
    grand = sum(t for _, t in per_rule.values())
    print(f"{len(files)} jobs, {grand:.1f} s profiled\n")
    print(f"{'rule':28s} jobs   seconds  share")
    for rule, (n, t) in sorted(per_rule.items(), key=lambda kv: -kv[1][1]):
        print(f"{rule:28s}{n:5d}{t:10.1f}{100 * t / grand:6.1f} %")
    out = io.StringIO()
    total.stream = out
    total.sort_stats("tottime").print_stats(args.top)
    text = out.getvalue()
    print("\n" + text[text.index("   ncalls"):].rstrip())


if __name__ == "__main__":
    main()
