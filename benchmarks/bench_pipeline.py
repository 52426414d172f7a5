"""The whole pipeline from clean, and what a config edit reruns.

    python benchmarks/bench_pipeline.py [--cores 2] [--json] [--no-run] [--keep DIR]
                                        [--scheduler greedy|ilp]

Copies the workflow (Snakefile, workflow/, profiles/, scripts/, paper/, config.yaml,
tests/expected) into a temporary directory (or ``--keep DIR``, kept), runs
``snakemake -c<cores>`` there from clean (with the workflow profile's scheduler, or
``--scheduler``'s) and reports: the wall time, the machine (cores, memory, CPU model,
load before the run), the jobs per rule and each rule's summed job time (from Snakemake's
own start and end stamps in ``.snakemake/metadata``, so a job's interpreter start is
included), and the wall time in modes of the naive yardstick of ``bench_certify.py``,
timed before and after the run (the machine's speed drifts by up to a factor of two),
and Snakemake's own start-up (``snakemake --version``), which depends on the plugins
installed.  Then, on the finished run, it dry-runs a few edits of ``config.yaml`` and
counts the jobs each would rerun, by rule.  Nothing in the checkout is touched.
``--no-run`` skips the timed run (the dry runs then count from nothing done, which is
not what an edit reruns; use it only to try the script).  The numbers the README quotes
come from this command.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import json
import os
import pathlib
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time

import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
COPIED = ("Snakefile", "workflow", "profiles", "scripts", "paper", "config.yaml")

#: config edits whose reruns the README states: name -> function of the loaded config
EDITS = {
    "tau_bar: [1.0, 0.5]": lambda c: c.update(tau_bar=[1.0, 0.5]),
    "kd: [2.5]": lambda c: c.update(kd=[2.5]),
    "sweeps.gains.kp num 13 -> 14": lambda c: c["sweeps"]["gains"]["kp"].update(num=14),
    "curves.lambda_points 81 -> 41": lambda c: c["curves"].update(lambda_points=41),
    "bracket.target 0.01 -> 0.02": lambda c: c["bracket"].update(target=0.02),
    "figures.width 6.4 -> 7.0": lambda c: c["figures"].update(width=7.0),
    "asynchronous.runs 4 -> 5": lambda c: c["asynchronous"].update(runs=5),
}


def machine() -> dict:
    """Cores, memory, CPU model and the 1-minute load before the run."""
    info = {"cores": os.cpu_count(), "python": platform.python_version(),
            "system": platform.platform(terse=True)}
    try:
        mem = pathlib.Path("/proc/meminfo").read_text().split("\n")[0].split()[1]
        info["memory_gib"] = round(int(mem) / 2 ** 20, 1)
        cpu = re.search(r"model name\s*:\s*(.+)", pathlib.Path("/proc/cpuinfo").read_text())
        info["cpu"] = cpu.group(1).strip() if cpu else None
    except OSError:
        pass
    info["load_1min_before"] = os.getloadavg()[0]
    return info


def copy_workflow(dest: pathlib.Path):
    for item in COPIED:
        src = ROOT / item
        (shutil.copytree if src.is_dir() else shutil.copy)(src, dest / item)
    shutil.copytree(ROOT / "tests" / "expected", dest / "tests" / "expected")


def snakemake(cwd, *args, check=True):
    cmd = [sys.executable, "-m", "snakemake", *args]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    if check and proc.returncode != 0:
        raise SystemExit(f"snakemake {' '.join(args)} failed:\n{proc.stderr[-2000:]}")
    return proc


def snakemake_startup(cwd, repeat=2) -> float:
    """Seconds ``snakemake --version`` takes (median of ``repeat``): Snakemake's start-up,
    paid once by the run and included in its wall time.  It loads every installed executor
    plugin; the SLURM plugin asks ``scontrol show config`` on loading, which waits about
    9 s where a SLURM client is installed but no controller answers."""
    import statistics

    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        snakemake(cwd, "--version")
        times.append(time.perf_counter() - t0)
    return round(statistics.median(times), 2)


def rule_times(cwd) -> dict:
    """rule -> (jobs, summed job seconds) from ``.snakemake/metadata`` (one record per
    output file; a job with several outputs is counted once, by its job hash)."""
    seen, out = set(), collections.defaultdict(lambda: [0, 0.0])
    for f in sorted((pathlib.Path(cwd) / ".snakemake" / "metadata").iterdir()):
        try:
            rec = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        key = (rec.get("rule"), rec.get("job_hash"))
        if key in seen or rec.get("starttime") is None:
            continue
        seen.add(key)
        out[rec["rule"]][0] += 1
        out[rec["rule"]][1] += float(rec["endtime"]) - float(rec["starttime"])
    return {r: (n, round(t, 1)) for r, (n, t) in sorted(out.items(), key=lambda x: -x[1][1])}


def dry_run_jobs(cwd) -> dict:
    """rule -> jobs of a dry run (Snakemake's job-stats table)."""
    text = snakemake(cwd, "-n", "--quiet", "rules").stdout
    jobs = {}
    for line in text.splitlines():
        m = re.match(r"^(\w+)\s+(\d+)\s*$", line.strip())
        if m and m.group(1) != "total":
            jobs[m.group(1)] = int(m.group(2))
    return jobs


def rerun_counts(cwd) -> dict:
    """Jobs each edit of :data:`EDITS` would rerun (by rule), the config restored after."""
    path = pathlib.Path(cwd) / "config.yaml"
    original = path.read_text()
    counts = {}
    for name, edit in EDITS.items():
        cfg = yaml.safe_load(original)
        edit(cfg)
        path.write_text(yaml.safe_dump(cfg, sort_keys=False))
        counts[name] = dry_run_jobs(cwd)
    path.write_text(original)
    return counts


def naive_yardstick(repeat=2) -> float:
    """Seconds a mode of the naive yardstick takes now (:func:`bench_certify.naive_derived`,
    the paper's λ₂ and λ₆ of the full protocol, median of ``repeat`` runs each): the
    pipeline's wall time in these units carries over between machines and hours."""
    import statistics

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_certify import naive_derived

    from sdconsensus.graphs import from_spec, spectrum
    from sdconsensus.modes import system_matrices

    A, B = system_matrices(1.0, 2.0, "full")
    times = []
    for _ in range(repeat):
        for lam in spectrum(from_spec("paper").adjacency).eigenvalues[[1, -1]]:
            t0 = time.perf_counter()
            naive_derived(A, B, 1.0, lam)
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--json", action="store_true", help="print one JSON record")
    ap.add_argument("--no-run", action="store_true", help="skip the timed run")
    ap.add_argument("--scheduler", choices=("greedy", "ilp"),
                    help="Snakemake's scheduler (default: profiles/default's, greedy)")
    ap.add_argument("--keep", metavar="DIR", type=pathlib.Path,
                    help="run in DIR (which must not exist) and keep it: its results, logs "
                         "and .snakemake/metadata, to look at single jobs")
    args = ap.parse_args()
    if args.keep is not None and args.keep.exists():
        raise SystemExit(f"--keep: {args.keep} exists; give a new directory")
    report = {"machine": machine()}
    with contextlib.ExitStack() as stack:
        if args.keep is None:
            tmp = stack.enter_context(tempfile.TemporaryDirectory(prefix="sdconsensus-bench-"))
        else:
            args.keep.mkdir(parents=True)
            tmp = str(args.keep.resolve())
        copy_workflow(pathlib.Path(tmp))
        report["snakemake_startup_s"] = snakemake_startup(tmp)
        if not args.no_run:
            before = naive_yardstick()
            print(f"running the pipeline with -c{args.cores} in {tmp} ...", file=sys.stderr)
            start = time.perf_counter()
            extra = () if args.scheduler is None else ("--scheduler", args.scheduler)
            snakemake(tmp, f"-c{args.cores}", "--quiet", "rules", *extra)
            report["scheduler"] = args.scheduler or "profile"
            report["wall_s"] = round(time.perf_counter() - start, 1)
            # the yardstick before and after the run: the machine's speed drifts
            report["naive_s_per_mode"] = round(0.5 * (before + naive_yardstick()), 3)
            report["wall_naive_modes"] = round(report["wall_s"] / report["naive_s_per_mode"], 1)
            report["rules"] = rule_times(tmp)
            report["jobs"] = sum(n for n, _ in report["rules"].values())
            report["job_seconds"] = round(sum(t for _, t in report["rules"].values()), 1)
        report["reruns"] = rerun_counts(tmp)
    if args.json:
        print(json.dumps(report, indent=1))
        return
    m = report["machine"]
    print(f"machine: {m['cores']} cores, {m.get('memory_gib')} GiB, {m.get('cpu')}, "
          f"Python {m['python']}, load {m['load_1min_before']:.2f} before the run")
    if "wall_s" in report:
        print(f"pipeline from clean, -c{args.cores}, scheduler {report['scheduler']}: "
              f"{report['wall_s']} s wall, "
              f"{report['jobs']} jobs, {report['job_seconds']} s of job time")
        print(f"naive yardstick (benchmarks/bench_certify.py) {report['naive_s_per_mode']} s a "
              f"mode: the wall time is {report['wall_naive_modes']} naive modes")
        print(f"{'rule':32s} {'jobs':>5s} {'job s':>8s}")
        for rule, (n, t) in report["rules"].items():
            print(f"{rule:32s} {n:5d} {t:8.1f}")
    print(f"Snakemake's start-up (snakemake --version, in the wall time): "
          f"{report['snakemake_startup_s']} s")
    print("\nwhat an edit of config.yaml reruns (dry run after the full run):")
    for name, jobs in report["reruns"].items():
        total = sum(v for k, v in jobs.items() if k != "all")
        detail = ", ".join(f"{k} {v}" for k, v in jobs.items() if k != "all")
        print(f"  {name}: {total} jobs ({detail})")


if __name__ == "__main__":
    main()
