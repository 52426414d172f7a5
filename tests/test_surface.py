"""What a new user meets: the command line's help, output, pipes and progress, the README."""
import json
import os
import re
import shlex
import subprocess
import sys

import pytest

from sdconsensus import cli
from sdconsensus.config import key_table, load_schema

COMMANDS = ["certify", "bound", "certify-system", "bound-system", "max-lambda2", "graph"]


def _run(args, **kw):
    return subprocess.run([sys.executable, "-m", "sdconsensus.cli", *args], capture_output=True,
                          text=True, **kw)


# -- help --------------------------------------------------------------------------------
def test_top_level_help_lists_every_command_without_markup(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for cmd in COMMANDS:
        assert cmd in out
    assert "``" not in out and "`" not in out


def test_version(capsys):
    from sdconsensus import __version__

    with pytest.raises(SystemExit):
        cli.main(["--version"])
    assert capsys.readouterr().out.strip() == f"sdconsensus {__version__}"


@pytest.mark.parametrize("command", COMMANDS)
def test_every_subcommand_has_help_examples_and_described_options(command, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "examples:" in out and f"sdconsensus {command}" in out
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    for action in sub._actions:
        if action.dest != "help":
            assert action.help, (command, action.dest)
    if command == "bound":
        assert "certify" not in sub.description
    if command in ("certify", "bound", "graph"):
        # every graph family is named, the random ones included
        assert "erdos_renyi:N:P:SEED" in out and "watts_strogatz" in out


def test_unknown_graph_names_every_family():
    proc = _run(["graph", "--graph", "hypercube:3"])
    assert proc.returncode == 2
    assert "erdos_renyi:N:P:SEED" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


# -- output -----------------------------------------------------------------------------
def test_readable_certify_table_units_legend_and_precision(capsys):
    assert cli.main(["certify", "--graph", "paper", "--method", "derived,lifted"]) == 0
    out = capsys.readouterr().out
    assert "α (1/s)" in out and "bound (1/s)" in out and "τ̄ (s)" in out
    assert "α: certified decay rate (1/s), '-' where nothing is certified" in out
    assert "†" in out and "1/(2τ̄)" in out  # the LMI cap is explained where it shows
    # rates to the tolerance's precision (1e-4: four decimals), never 17 digits
    rates = re.findall(r"\b0\.\d+\b", out)
    assert rates and all(len(r) == 6 for r in rates)


def test_summary_prints_network_rows_only(capsys):
    assert cli.main(["certify", "--graph", "ring:8", "--method", "derived", "--summary"]) == 0
    out = capsys.readouterr().out
    assert "λ =" not in out
    assert len([line for line in out.splitlines() if line.startswith("ring:8")]) == 1


def test_long_graph_names_keep_the_columns_aligned(capsys):
    assert cli.main(["certify", "--graph", "watts_strogatz:10:4:0.2:7", "--method", "derived",
                     "--summary"]) == 0
    lines = capsys.readouterr().out.splitlines()
    head, row = lines[0], lines[1]
    # every column of the row ends where its heading does
    for col in ("k_p", "k_d", "τ̄ (s)"):
        end = head.index(col) + len(col)
        assert row[end - 1] != " " and row[end] == " ", col


def test_lambda_range_prints_readably_with_and_without_json(capsys):
    """The README's --lambda-range example crashed (a list formatted as a number)."""
    args = ["certify", "--lambda-range=-0.9,0.62", "--variant", "full,position"]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert "[-0.9000, -0.5200]" in out
    assert cli.main(args + ["--json"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert len(recs) == 2 and recs[0]["alpha"] > 0


def test_system_commands_print_to_the_tolerance(capsys):
    assert cli.main(["certify-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[0.6,1.2]]",
                     "--tau-bar", "1"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"α = 0\.\d{4} 1/s", out) and "0.27409" not in out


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
    proc = subprocess.run(f"{shlex.quote(sys.executable)} -m sdconsensus.cli graph --graph "
                          "ring:2500 --json | head -c 50", shell=True, capture_output=True,
                          text=True)
    assert proc.returncode == 0 and proc.stderr == ""


# -- progress ---------------------------------------------------------------------------
def _with_tty_stderr(args):
    """Run the CLI with stderr on a pseudo-terminal; read it while the command runs."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    # a fresh pty is 0x0; tqdm draws no bar on a terminal without rows
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    proc = subprocess.Popen([sys.executable, "-m", "sdconsensus.cli", *args],
                            stdout=subprocess.PIPE, stderr=slave, text=True)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # EIO: every writer of the terminal has closed it
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    proc.communicate(timeout=120)
    return proc, b"".join(chunks).decode(errors="replace")


def test_progress_bar_on_a_terminal_only():
    args = ["certify", "--graph", "paper", "--method", "lifted"]
    proc, err = _with_tty_stderr(args)
    assert proc.returncode == 0 and "mode" in err and "%" in err
    # in a pipe, and with --json, stderr stays silent
    assert _run(args).stderr == ""
    proc, err = _with_tty_stderr(args + ["--json"])
    assert proc.returncode == 0 and "%" not in err


# -- the README -------------------------------------------------------------------------
def test_config_key_table_is_the_schemas(root):
    table = key_table(load_schema(root / "workflow/schemas/config.schema.yaml"))
    readme = (root / "README.md").read_text()
    assert readme.split("<!-- config-keys -->")[1].strip() == table.strip()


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
def test_every_readme_command_runs_with_and_without_json(root):
    for args in _readme_commands(root):
        plain = [a for a in args if a != "--json"]
        for variant in (plain, plain + ["--json"]):
            proc = _run(variant, timeout=300)
            assert proc.returncode == 0, (variant, proc.stderr[-500:])
            assert "Traceback" not in proc.stderr and proc.stdout.strip()
            if "--json" in variant:
                json.loads(proc.stdout)


def test_slurm_profile_has_one_config(root):
    files = sorted(p.name for p in (root / "workflow/profiles/slurm").iterdir())
    assert files == ["config.yaml"]
