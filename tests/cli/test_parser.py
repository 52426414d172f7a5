"""The command line's parser (sdconsensus.cli.parser): help without markup, examples and a
description for every option, the version, and the argument types (numbers in their
domains, lists without repeats, pairs, matrices, λ intervals) with the settings objects
built from the parsed flags."""

import numpy as np
import pytest

from sdconsensus import cli
from sdconsensus.cli.parser import build_parser
from sdconsensus.settings import CertificationSettings, SearchSettings

COMMANDS = ["certify", "bound", "certify-system", "bound-system", "max-lambda2", "graph"]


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


def test_numbers_lists_and_pairs_are_parsed_into_their_domains():
    p = build_parser()
    a = p.parse_args(["certify", "--graph", "paper", "--kp", "1,2,1", "--tau-bar", "0.5",
                      "--method", "derived,lifted,derived", "--tol", "1e-3"])
    assert a.kp == [1.0, 2.0] and a.kd == [2.0] and a.tau_bar == [0.5]  # repeats dropped
    assert a.method == ["derived", "lifted"] and a.tol == 1e-3 and a.json is False
    # the settings objects from the parsed flags: the given ones, the defaults otherwise
    assert CertificationSettings.from_args(a) == CertificationSettings(tol=1e-3)
    assert SearchSettings.from_args(a) == SearchSettings()
    d = p.parse_args(["design", "--graph", "paper", "--grid", "5,7", "--kp-range", "0.5,4"])
    assert d.grid == [5, 7] and d.kp_range == [0.5, 4.0]
    r = p.parse_args(["certify", "--lambda-range=-0.9,0.62"])
    assert r.lambda_range == (-0.9, 0.62) and r.graph is None


def test_matrices_are_square_json_in_their_domain():
    p = build_parser()
    a = p.parse_args(["certify-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[0.6,1.2]]",
                      "--tau-bar", "1"])
    np.testing.assert_array_equal(a.A, [[0.0, 1.0], [-1.0, -2.0]])
    assert a.Bd.shape == (2, 2) and a.tau_bar == 1.0


@pytest.mark.parametrize("argv, option", [
    (["certify", "--graph", "paper", "--kp", "0"], "--kp"),
    (["certify", "--graph", "paper", "--kd", "1,x"], "--kd"),
    (["certify", "--graph", "paper", "--tau-bar", "inf"], "--tau-bar"),
    (["certify", "--graph", "paper", "--method", "lifted2"], "--method"),
    (["certify", "--lambda-range=0.5,-0.5"], "--lambda-range"),
    (["design", "--graph", "paper", "--grid", "9"], "--grid"),
    (["certify-system", "--A", "[[0,1]]", "--Bd", "[[0]]", "--tau-bar", "1"], "--A"),
    (["certify-system", "--A", "[[1e7,0],[0,1]]", "--Bd", "[[0,0],[1,1]]", "--tau-bar", "1"],
     "--A"),
])
def test_a_bad_value_is_a_usage_error_naming_its_option(argv, option, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sdconsensus") and option in err[0]
