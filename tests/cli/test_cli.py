"""The command line's entry (sdconsensus.cli.main): its exit status and one-line errors
for bad arguments, broken pipes, the README's commands, and hostile command lines.

Hostile command lines: every subcommand, extreme numbers, huge sizes, unicode.  Each
generated command runs in a forked child of this (already warm) process, with its stdout
and stderr in files, a 20 s limit and a cap on its address space; the parent reads the
child's own peak memory from ``os.wait4``.  Every case must end in exit status 0 with
valid JSON on stdout, or 2 with exactly one line on stderr; never a traceback, never over
20 s or 2 GB.  The totals (cases, slowest, peak memory) are written to
``SDCONSENSUS_FUZZ_REPORT`` when it is set.

The other tests run ``main`` in this process (:func:`helpers.run_cli`): what they check,
the exit status and the output on the file descriptors, is what a subprocess shows.
"""

import json
import os
import re
import resource
import shlex
import signal
import subprocess
import sys
import tempfile
import time

import pytest
from helpers import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sdconsensus.cli as cli

# warm the imports the commands need before forking, so each child starts at once
import sdconsensus.families  # noqa: F401
import sdconsensus.families.intervals  # noqa: F401

SECONDS = 20.0
PEAK_MB = 2048
#: the children's address-space cap: far above 2 GB of resident memory, so that a
#: runaway allocation fails inside the child instead of taking the machine
ADDRESS_SPACE = 6 * 2 ** 30

STATS = {}


def run_forked(args):
    """(status, stdout, stderr, seconds, peak MiB) of ``sdconsensus ARGS`` in a child."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        pid = os.fork()
        if pid == 0:  # the child: never returns into pytest
            _child(args, out, err)
        deadline = start + SECONDS
        while True:
            done, wstatus, usage = os.wait4(pid, os.WNOHANG)
            if done:
                break
            if time.perf_counter() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.wait4(pid, 0)
                pytest.fail(f"over {SECONDS:g} s: {args}")
            time.sleep(0.005)
        seconds = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        return (os.waitstatus_to_exitcode(wstatus), out.read().decode(errors="replace"),
                err.read().decode(errors="replace"), seconds, usage.ru_maxrss / 1024)


def _child(args, out, err):
    status = 1
    try:
        os.dup2(out.fileno(), 1)
        os.dup2(err.fileno(), 2)
        # pytest's capture objects stand in for sys.stdout/err: write to the files
        sys.stdout = open(1, "w", closefd=False)  # noqa: SIM115
        sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
        resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
        try:
            status = cli.main(list(args))
        except SystemExit as exc:
            status = exc.code if isinstance(exc.code, int) else 1
    except BaseException:
        import traceback

        traceback.print_exc()
        status = 1
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(status if isinstance(status, int) else 1)


def check(args):
    status, out, err, seconds, peak = run_forked(args)
    stats = STATS.setdefault(args[0], {"cases": 0, "answered": 0, "slowest": (0.0, None),
                                       "peak_mb": (0.0, None)})
    stats["cases"] += 1
    stats["answered"] += status == 0
    if seconds > stats["slowest"][0]:
        stats["slowest"] = (seconds, args)
    if peak > stats["peak_mb"][0]:
        stats["peak_mb"] = (peak, args)
    assert "Traceback" not in err, (args, err[-2000:])
    assert peak <= PEAK_MB, (args, peak)
    if status == 0:
        json.loads(out)  # valid JSON, nothing else on stdout
        assert "Warning" not in err, (args, err[-500:])
    else:
        assert status == 2, (args, status, err[-2000:])
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sdconsensus"), (args, err[-2000:])


# -- what a hostile user types ----------------------------------------------------------
EXTREME = ["1e308", "-1e308", "1e-300", "-1e-300", "nan", "-nan", "inf", "-inf", "0", "-0",
           "-1", "1e-17", "1e20", "1e400", "0x10", " 1 ", "1_000", "\u0661", "\u0663",
           "", ",", "1,,2", "1,nan", "99999999999999999999999", "2", "0.5", "1", "1.5"]
#: values inside the domains, their edges included: these reach the numerics
PLAUSIBLE = ["1e-6", "1e-5", "0.001", "0.05", "0.3", "1", "2", "3.7", "10", "100", "1000",
             "1e6", "1e-9", "0.01", "400", "100000"]
plausible = st.one_of(st.sampled_from(PLAUSIBLE),
                      st.floats(1e-6, 1e3).map(lambda x: f"{x:.6g}"))
numbers = st.one_of(
    plausible, plausible, plausible, plausible,
    st.sampled_from(EXTREME),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10 ** 30, 10 ** 30).map(str),
    st.text(max_size=6),
)
number_lists = st.one_of(numbers, st.lists(st.sampled_from(EXTREME + PLAUSIBLE), min_size=2,
                                           max_size=3).map(",".join))
SPECS = ["paper", "ring:5", "ring:100000000", "ring:30000", "erdos_renyi:100000000:0.0000001:1",
         "erdos_renyi:20:nan:1", "geometric:20:inf:1", "ring:\u0663", "ring:-3", "ring:3.5",
         "grid:100000x100000", "complete:5000", "file:/nonexistent.csv", "file:", "ring:",
         "star:2", "barabasi_albert:40:2:1", "watts_strogatz:30:4:0.1:2", "\u211d", "",
         "ring:5\u202e", "paper:1"]
specs = st.one_of(st.sampled_from(SPECS), st.text(max_size=12))
BIG_MATRIX = json.dumps([[float(i == j) for j in range(40)] for i in range(40)])
MATRICES = ["[[0,1],[-1,-2]]", "[[0,1],[-1e6,-1e6]]", "[[1e6,1e6],[1e6,1e6]]",
            "[[0,1,0],[0,0,1],[-1,-2,-2]]", "[[0,0,0],[0,0,0],[1,1,1]]", "[[0,0],[0.6,1.2]]",
            "[[1e308,0],[0,1]]", "[[nan,0],[0,1]]", "[[0]]", "[]", "[[1,2,3]]",
            "[[0,1],[0,-0.1]]", "[[1e-300,0],[0,1e-300]]", BIG_MATRIX,
            "[[0,1],[-1e6,-1e6]]", "[[\"a\",0],[0,1]]", "9" * 400]
matrices = st.one_of(st.sampled_from(MATRICES), st.text(max_size=10))

#: per subcommand: a valid base command and the options a case may replace
COMMANDS = {
    "certify": (["--graph", "paper", "--method", "derived"],
                {"--graph": specs, "--kp": number_lists, "--kd": number_lists,
                 "--tau-bar": number_lists, "--h-min": numbers, "--tol": numbers,
                 "--margin": numbers, "--n-grid": numbers, "--soundness-tol": numbers,
                 "--max-seconds": numbers, "--lambda-range": number_lists,
                 "--method": st.sampled_from(["derived", "lifted", "polar", "printed",
                                              "lifted,polar", "x", ""]),
                 "--variant": st.sampled_from(["full", "position", "full,position", "ü"])}),
    "bound": (["--graph", "paper"],
              {"--graph": specs, "--kp": number_lists, "--kd": number_lists,
               "--tau-bar": number_lists, "--h-min": numbers, "--n-grid": numbers,
               "--max-seconds": numbers, "--lambda-range": number_lists}),
    "certify-system": (["--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[0.6,1.2]]",
                        "--tau-bar", "1"],
                       {"--A": matrices, "--Bd": matrices, "--tau-bar": numbers,
                        "--alpha": numbers, "--h-min": numbers, "--tol": numbers,
                        "--cells": numbers, "--max-seconds": numbers,
                        "--method": st.sampled_from(["derived", "lifted", "polar", "nope"])}),
    "bound-system": (["--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[0.6,1.2]]", "--tau-bar", "1"],
                     {"--A": matrices, "--Bd": matrices, "--tau-bar": numbers,
                      "--alpha": numbers, "--h-min": numbers, "--max-seconds": numbers}),
    "max-lambda2": (["--kp", "1", "--kd", "2", "--tau-bar", "1"],
                    {"--kp": numbers, "--kd": numbers, "--tau-bar": numbers,
                     "--alpha": numbers, "--lambda-min": numbers, "--max-seconds": numbers,
                     "--method": st.sampled_from(["derived", "lifted", "bad"])}),
    "graph": (["--graph", "paper"], {"--graph": specs}),
}
FLAGS = {"certify-system": ["--max-tau-bar"], "bound-system": ["--max-tau-bar"],
         "certify": ["--summary"], "bound": [], "max-lambda2": [], "graph": []}


@st.composite
def command_lines(draw, command):
    base, options = COMMANDS[command]
    args = dict(zip(base[::2], base[1::2], strict=True))
    for name in draw(st.lists(st.sampled_from(sorted(options)), min_size=1, max_size=2,
                              unique=True)):
        args[name] = draw(options[name])
    if "--lambda-range" in args:
        args.pop("--graph", None)
    line = [command]
    for k, v in args.items():
        line.append(f"{k}={v}")  # '=' so that a value starting with '-' stays a value
    line += [f for f in FLAGS[command] if draw(st.booleans())]
    return line + ["--json"]


#: cases per command (280 in all); ``SDCONSENSUS_FUZZ_SCALE=4`` runs four times as many
SCALE = float(os.environ.get("SDCONSENSUS_FUZZ_SCALE", "1"))
CASES = {c: max(1, round(n * SCALE)) for c, n in
         {"certify": 60, "bound": 40, "certify-system": 60, "bound-system": 40,
          "max-lambda2": 40, "graph": 40}.items()}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_hostile_command_lines(command):
    @settings(max_examples=CASES[command], deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))
    @given(command_lines(command))
    def one(args):
        check(args)

    one()
    report = os.environ.get("SDCONSENSUS_FUZZ_REPORT")
    if report:
        stats = STATS[command]
        with open(report, "a") as fh:
            fh.write(json.dumps({"command": command, "cases": stats["cases"],
                                 "answered": stats["answered"],
                                 "slowest_s": round(stats["slowest"][0], 3),
                                 "slowest": stats["slowest"][1],
                                 "peak_mb": round(stats["peak_mb"][0], 1),
                                 "peak": stats["peak_mb"][1]}) + "\n")


@pytest.mark.parametrize("args", [
    # the findings of the adversarial pass, each once, by name
    ["certify", "--graph", "paper", "--tol=1e-300", "--json"],
    ["certify", "--graph", "paper", "--tau-bar=1e-300", "--json"],
    ["certify", "--graph", "paper", "--tau-bar=1e308", "--json"],
    ["certify", "--graph", "paper", "--kp=1e308", "--json"],
    ["certify-system", "--A=[[1e308,0],[0,1]]", "--Bd=[[0,0],[1,1]]", "--tau-bar=1",
     "--method=lifted", "--json"],
    ["certify-system", "--A=[[0,1],[-1,-2]]", "--Bd=[[0,0],[0.6,1.2]]", "--tau-bar=1",
     "--cells=100000000", "--method=lifted", "--json"],
    ["bound", "--graph", "paper", "--n-grid=1000000000", "--json"],
    ["graph", "--graph=ring:100000000", "--json"],
    ["graph", "--graph=erdos_renyi:100000000:0.0000001:1", "--json"],
    ["graph", "--graph=ring:\u0663", "--json"],
    ["bound-system", "--A=[[0,1],[-1,-2]]", "--Bd=[[0,0],[0.6,1.2]]", "--alpha=nan",
     "--max-tau-bar", "--json"],
    ["certify-system", "--A=" + BIG_MATRIX, "--Bd=" + BIG_MATRIX, "--tau-bar=1", "--json"],
])
def test_findings_end_in_one_line(args):
    status, out, err, seconds, peak = run_forked(args)
    assert status == 2 and len(err.strip().splitlines()) == 1, (status, err[-1000:])
    assert "Traceback" not in err and out == "" and seconds < 10 and peak < PEAK_MB


def test_big_graph_answers_from_its_sparse_enclosure():
    status, out, err, seconds, _ = run_forked(["graph", "--graph=ring:30000", "--json"])
    assert status == 0, err
    rec = json.loads(out)
    assert rec["n"] == 30000 and seconds < 15


# -- one-line errors ---------------------------------------------------------------------
@pytest.mark.parametrize("args,needle", [
    (["certify", "--graph", "ring:x"], "whole number"),
    (["certify", "--graph", "paper", "--kp", "0"], "--kp"),
    (["certify", "--graph", "paper", "--kd", "abc"], "--kd"),
    (["certify", "--graph", "paper", "--tau-bar", "nan"], "--tau-bar"),
    (["certify", "--graph", "paper", "--variant", "velocity"], "--variant"),
    (["certify", "--graph", "paper", "--method", "lifted2"], "--method"),
    (["certify", "--graph", "paper", "--tol", "0"], "--tol"),
    (["certify"], "--graph"),
    (["bound", "--graph", "file:/does/not/exist.csv"], "does not exist"),
    (["bound", "--graph", "paper", "--n-grid", "2"], "--n-grid"),
    (["frobnicate"], "invalid choice"),
    (["graph", "--graph", "ring:x"], "whole number"),
    (["graph", "--graph", "erdos_renyi:40:0.01:1"], "isolated"),
    (["graph"], "--graph"),
    (["certify", "--lambda-range=-0.5,0.5", "--method", "lifted"], "one mode at a time"),
    (["certify", "--lambda-range=0.5,-0.5"], "--lambda-range"),
])
def test_bad_arguments_exit_2_with_one_line(args, needle, capfd):
    status, out, err = run_cli(args, capfd)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0]
    assert "Traceback" not in err and out == ""


@pytest.mark.parametrize("argv, words", [
    (["design", "--graph", "paper", "--grid", "9"], "two comma-separated"),
    (["design", "--graph", "paper", "--method", "printed"], "not one of"),
    (["design", "--graph", "paper", "--kp-range", "0,1"], "--kp-range"),
    (["async", "--graph", "paper", "--variant", "self_sampled"], "invalid choice"),
    (["async", "--graph", "ring:12"], "at most 10 agents"),
    (["async", "--graph", "paper", "--runs", "0"], "--runs"),
])
def test_design_and_async_refuse_bad_input_in_one_line(argv, words, capfd):
    status, out, err = run_cli(argv, capfd)
    assert status == 2
    err = err.strip()
    assert words in err and "\n" not in err and "Traceback" not in err and out == ""


def test_unknown_graph_names_every_family(capfd):
    status, _, err = run_cli(["graph", "--graph", "hypercube:3"], capfd)
    assert status == 2
    assert "erdos_renyi:N:P:SEED" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args,needle", [
    (["certify-system", "--A", "[[0,1]]", "--Bd", "[[0]]", "--tau-bar", "1"], "square"),
    (["certify-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0]]", "--tau-bar", "1"], "--Bd"),
    (["certify-system", "--A", "nope", "--Bd", "[[0]]", "--tau-bar", "1"], "JSON"),
    (["certify-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[1,1]]"], "--tau-bar"),
    (["bound-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[1,1]]", "--tau-bar", "-1"],
     "--tau-bar"),
    (["max-lambda2", "--alpha", "0.9"], "--alpha"),
])
def test_cli_system_errors(args, needle, capfd):
    rc, out, err = run_cli(args, capfd)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and needle in err
    assert "Traceback" not in err


# -- pipes -------------------------------------------------------------------------------
def test_a_broken_pipe_ends_quietly(monkeypatch, capfd):
    """`sdconsensus certify … | head -3`: the reader leaves, the command ends without a word."""
    r, w = os.pipe()
    os.close(r)
    out = os.fdopen(w, "w")
    monkeypatch.setattr(sys, "stdout", out)
    assert cli.main(["graph", "--graph", "ring:200"]) == 0
    _, err = capfd.readouterr()
    assert "Traceback" not in err and "BrokenPipe" not in err


def test_head_in_a_shell_pipe():
    """The JSON (about 70 kB) is longer than a pipe holds, so the command writes after
    `head` has left."""
    proc = subprocess.run(f"{shlex.quote(sys.executable)} -m sdconsensus.cli graph --graph "
                          "ring:1700 --json | head -c 50", shell=True, capture_output=True,
                          text=True)
    assert proc.returncode == 0 and proc.stderr == ""


# -- the README's commands --------------------------------------------------------------
def _readme_commands(root):
    text = (root / "README.md").read_text()
    cmds = []
    for block in re.findall(r"```bash\n(.*?)```", text, re.S):
        for line in block.splitlines():
            if line.startswith(".venv/bin/sdconsensus "):
                cmds.append(shlex.split(line)[1:])
    return cmds


def test_readme_cli_examples_use_the_environment(root):
    text = (root / "README.md").read_text()
    assert not re.search(r"^sdconsensus ", text, re.M)
    assert len(_readme_commands(root)) >= 8


@pytest.mark.slow
@pytest.mark.xdist_group("cli_commands")
def test_every_readme_command_runs_with_and_without_json(root, shared_commands, capfd):
    """In this process; each command line's records are computed once (``shared_commands``
    in tests/conftest.py) and printed both ways, as a table and as JSON."""
    for args in _readme_commands(root):
        plain = [a for a in args if a != "--json"]
        for variant in (plain, plain + ["--json"]):
            status, out, err = run_cli(variant, capfd)
            assert status == 0, (variant, err[-500:])
            assert "Traceback" not in err and out.strip()
            if "--json" in variant:
                json.loads(out)
