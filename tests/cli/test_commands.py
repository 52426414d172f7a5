"""The command line's commands (sdconsensus.cli.commands): the records of ``certify``,
``bound``, ``design``, ``async``, ``certify-system``, ``bound-system`` and ``max-lambda2``
against the library's numbers, the product of the listed values, the self-sampled
variants, and valid edge cases of the configuration, run in this process."""

import json

import numpy as np
import pytest
from helpers import BENCH_A, BENCH_BD, run_cli

from sdconsensus import cli
from sdconsensus.analysis import bounds
from sdconsensus.cli import main

KEYS = {"graph", "kp", "kd", "tau_bar", "h_min", "variant", "method", "alpha",
        "binding_lambda", "bound_lambda", "upper_bound", "valid", "consistent", "modes"}
A, BD = BENCH_A, BENCH_BD


@pytest.mark.xdist_group("cli_commands")
def test_certify_json_record(capsys, shared_commands):
    """The README's first example (its records shared with the README's test)."""
    assert main(["certify", "--graph", "paper", "--kp", "1", "--kd", "2", "--tau-bar", "1",
                 "--variant", "full", "--method", "derived", "--json"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert len(recs) == 1 and set(recs[0]) == KEYS
    r = recs[0]
    assert r["alpha"] == pytest.approx(0.14177, abs=2e-4)
    assert r["valid"] is True and r["consistent"] is True
    # the same bound as the pipeline's tables: bursts of short intervals included
    assert r["upper_bound"] == pytest.approx(0.2961, abs=5e-4)
    assert r["binding_lambda"] == pytest.approx(0.6234898, abs=1e-6)
    assert len(r["modes"]) == 5
    assert set(r["modes"][0]) == {"lambda", "alpha", "upper_bound", "consistent"}
    assert r["upper_bound"] == pytest.approx(min(m["upper_bound"] for m in r["modes"]))
    # the mode whose bound is the network's is named, apart from the binding certificate's
    low = min(r["modes"], key=lambda m: m["upper_bound"])
    assert r["bound_lambda"] == low["lambda"]


def test_certify_product_of_lists(capsys):
    assert main(["certify", "--graph", "ring:4", "--kp", "1,2", "--tau-bar", "0.5,1",
                 "--variant", "full,position", "--method", "printed,derived", "--json"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert len(recs) == 2 * 2 * 2 * 2
    assert {(r["kp"], r["tau_bar"], r["variant"], r["method"]) for r in recs} == {
        (kp, t, v, m) for kp in (1.0, 2.0) for t in (0.5, 1.0)
        for v in ("full", "position") for m in ("printed", "derived")}


def test_uncertifiable_network_is_null(capsys):
    assert main(["certify", "--graph", "ring:6", "--kp", "1", "--kd", "0.2", "--tau-bar", "3",
                 "--variant", "position", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)[0]
    assert r["alpha"] is None and r["binding_lambda"] is None
    assert any(m["alpha"] is None for m in r["modes"])


def test_bound_records(capsys):
    assert main(["bound", "--graph", "paper", "--variant", "full,position", "--json"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert [r["variant"] for r in recs] == ["full", "position"]
    full = recs[0]
    assert set(full["modes"][0]) == {"lambda", "upper_bound", "h", "worst_sequence"}
    # the burst sequence of the full protocol's λ₂ (the pipeline's bound, not τ̄ alone)
    assert full["upper_bound"] == pytest.approx(0.2961, abs=5e-4)
    assert "*" in full["modes"][0]["worst_sequence"]
    assert recs[1]["upper_bound"] == pytest.approx(0.174546, abs=1e-5)


@pytest.mark.xdist_group("cli_commands")
def test_design_command_finds_the_optimum_and_compares_with_the_paper(capsys, shared_commands):
    """The README's design (derived, the default 9 x 9 grid, the default polish) beats the
    paper's gains on the tight footing and reports both; its records are computed once for
    this test and the README's.  The derived LMI is loose near the paper's gains (0.1418
    against a bound of 0.2961), so its own optimum (0.2204) misleads: the polish on the
    tight rate (polar) proposes gains near (1.26, 1.96)."""
    assert main(["design", "--graph", "paper", "--tau-bar", "1", "--variant", "full",
                 "--method", "derived", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["compare"]["kp"] == 1.0 and rec["compare"]["kd"] == 2.0
    assert rec["compare"]["alpha"] == pytest.approx(0.1418, abs=1.5e-3)
    assert rec["proposed_by"] == "tight polish" and 0 < rec["polish_evaluations"] <= 24
    t, ct = rec["tight"], rec["compare_tight"]
    assert t["lower"] > ct["lower"] >= 0.2929 and t["lower"] == pytest.approx(0.3008, abs=1e-3)
    assert rec["tight_speedup"] == pytest.approx(t["lower"] / ct["lower"])
    assert t["upper"] <= rec["upper_bound"]["upper_bound"] + 1e-12
    assert rec["alpha"] <= rec["upper_bound"]["upper_bound"] + 1e-6
    assert rec["speedup"] == pytest.approx(rec["alpha"] / rec["compare"]["alpha"])
    assert len(rec["landscape"]) == 9 and len(rec["landscape"][0]) == 9
    # the certificate search's optimum, before the polish, is on its path
    assert rec["path"][-1][2] == pytest.approx(0.2204, abs=1e-3)


@pytest.mark.xdist_group("async_paper")
def test_async_command_certifies_the_position_protocol(capsys, shared_async_certificate):
    # tol 1e-3 (the default is 1e-4): the certificate shared with tests/asynchronous
    assert main(["async", "--graph", "paper", "--variant", "position", "--runs", "1",
                 "--laws", "uniform,staggered,fast", "--tol", "1e-3", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    # the forward-weighted certificate: 0.1727 at tol 1e-3 (the sawtooth one proves 0.1671)
    assert rec["certified"] == pytest.approx(0.1727, abs=1e-3)
    assert rec["certified"] <= rec["slowest_schedule"] <= 0.17455 + 1e-4
    assert rec["below_certificate"] == 0
    assert set(rec["runs"]) == {"uniform", "staggered", "fast"}
    assert min(r["min"] for r in rec["runs"].values()) >= rec["certified"]


def test_async_command_with_a_minimum_interval(capsys):
    """--h-min: the full protocol's clock-dependent certificate (docs/asynchronous.md 3b),
    below the slowest schedule with intervals in [h_min, tau_bar], and Monte Carlo laws
    that keep to h_min (the fast agents broadcast every h_min)."""
    assert main(["async", "--graph", "ring:4", "--variant", "full", "--h-min", "0.2",
                 "--runs", "1", "--laws", "uniform,fast", "--horizon", "20", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["h_min"] == 0.2
    # 0.0781 against 0.0814 (a phase-shifted schedule, every agent every 0.2 s)
    assert 0.9 * rec["slowest_schedule"] <= rec["certified"] < rec["slowest_schedule"]
    assert rec["slowest_schedule"] == pytest.approx(0.0814, abs=2e-3)
    assert rec["below_certificate"] == 0
    assert main(["async", "--graph", "ring:4", "--variant", "full", "--h-min", "2"]) == 2
    assert "--h-min 2 is above --tau-bar 1" in capsys.readouterr().err


def test_cli_accepts_the_new_variants(capsys):
    assert cli.main(["certify", "--graph", "ring:4", "--variant",
                     "self_sampled,self_sampled_position", "--json"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert [r["variant"] for r in recs] == ["self_sampled", "self_sampled_position"]
    ss, ssp = recs
    # ring:4 has λ = −1: the full self-sampled mode at factor −2 is unstable at τ̄ = 1
    assert ss["alpha"] is None and ss["upper_bound"] < 0
    assert ssp["alpha"] is not None and 0 < ssp["alpha"] <= ssp["upper_bound"] + 1e-6
    assert cli.main(["max-lambda2", "--variant", "self_sampled_position", "--alpha", "0.1",
                     "--json"]) == 0
    lam2 = json.loads(capsys.readouterr().out)["max_lambda2"]
    assert lam2 is not None and 0.5 < lam2 < 1.0
    assert cli.main(["certify", "--variant", "self_sampled_position", "--json",
                     "--lambda-range=-0.5,0.6"]) == 0
    rec = json.loads(capsys.readouterr().out)[0]
    assert rec["modes"][0]["lambda"][0] == -0.5 and rec["modes"][-1]["lambda"][1] == 0.6
    assert rec["alpha"] <= rec["upper_bound"]
    with pytest.raises(SystemExit) as exc:
        cli.main(["bound", "--graph", "ring:4", "--variant", "nope"])
    assert exc.value.code == 2
    assert "self_sampled_position" in capsys.readouterr().err


def test_cli_certify_system(capfd):
    rc, out, _ = run_cli(["certify-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[0.6,1.2]]",
                          "--tau-bar", "1", "--method", "derived", "--json"], capfd)
    rec = json.loads(out)
    assert rc == 0 and rec["method"] == "derived" and rec["tau_bar"] == 1.0
    ub = bounds.sequence_bound(np.array([[0, 1], [-1, -2.0]]), np.array([[0, 0], [0.6, 1.2]]),
                               1.0).upper_bound
    assert 0 < rec["alpha"] <= ub


def test_cli_max_tau_bar_and_bound_system(capfd):
    rc, out, _ = run_cli(["certify-system", "--A", json.dumps(A.tolist()), "--Bd",
                          json.dumps(BD.tolist()), "--max-tau-bar", "--json"], capfd)
    rec = json.loads(out)
    assert rc == 0 and rec["alpha"] == 0.0 and rec["tau_bar"] == pytest.approx(1.689, abs=2e-3)
    rc, out, _ = run_cli(["bound-system", "--A", json.dumps(A.tolist()), "--Bd",
                          json.dumps(BD.tolist()), "--max-tau-bar", "--alpha", "0", "--json"],
                         capfd)
    assert rc == 0 and json.loads(out)["tau_bar"] == pytest.approx(1.7294, abs=1e-3)
    rc, out, _ = run_cli(["bound-system", "--A", json.dumps(A.tolist()), "--Bd",
                          json.dumps(BD.tolist()), "--tau-bar", "1", "--json"], capfd)
    rec = json.loads(out)
    # the rate of the stored (12-digit) sequence: equal to the constant bound to round-off
    assert rc == 0 and rec["upper_bound"] <= rec["constant_sampling_bound"] + 1e-9
    seq = bounds.parse_sequence(rec["worst_sequence"])
    assert 0 < rec["h"] <= 1.0 and all(0 < h <= 1 for h in seq)


def test_cli_max_tau_bar_honours_h_min_and_its_answer_certifies_again(capfd):
    """The double integrator with intervals in [0.8, τ̄]: lifted reaches 1.2044 s (1.0781
    without the floor); the printed τ̄, given back to the rate mode, certifies α ≥ 0."""
    di = ["--A", "[[0,1],[0,0]]", "--Bd", "[[0,0],[-2,-1.5]]", "--method", "lifted"]
    taus = {}
    for h_min in ("0", "0.8"):
        rc, out, _ = run_cli(["certify-system", *di, "--max-tau-bar", "--h-min", h_min,
                              "--json"], capfd)
        rec = json.loads(out)
        assert rc == 0 and rec["h_min"] == float(h_min) and rec["alpha_at_tau_bar"] >= 0
        rc, out, _ = run_cli(["certify-system", *di, "--tau-bar", f"{rec['tau_bar']:.5g}",
                              "--h-min", h_min, "--json"], capfd)
        again = json.loads(out)
        assert rc == 0 and again["alpha"] == rec["alpha_at_tau_bar"]
        taus[h_min] = rec["tau_bar"]
    assert taus["0"] == pytest.approx(1.0781, abs=2e-4)
    assert taus["0.8"] == pytest.approx(1.2044, abs=2e-4)


@pytest.mark.parametrize("args", [
    ["certify", "--graph", "path:2", "--variant", "full,position", "--method", "derived"],
    ["certify", "--graph", "ring:6", "--variant", "position", "--method", "derived,lifted"],
    ["certify", "--graph", "paper", "--tau-bar", "0.01", "--method", "derived"],
])
def test_valid_edge_cases_run(args, capfd):
    """Edges of the configuration's domains that the CLI accepts too."""
    status, out, err = run_cli([*args, "--json"], capfd)
    assert status == 0, err
    recs = json.loads(out)
    assert recs and all(r["consistent"] in (True, None) for r in recs if r["method"] != "printed")
    assert any(r["alpha"] is not None for r in recs)


@pytest.mark.xdist_group("cli_commands")
def test_lambda_range_pieces_carry_their_own_bounds(capsys, shared_commands):
    """Each piece of --lambda-range is bounded (it printed "bound -"): by the smallest
    bound of the λ at its ends and on the range's grid inside it, the project's
    mode bound; the configuration's bound is the smallest of its pieces'.  The records
    are those of the printing test (``shared_commands``)."""
    from sdconsensus.cli.commands import _range_bound_modes
    from sdconsensus.modes import mode_parameter, system_matrices

    assert main(["certify", "--lambda-range=-0.9,0.62", "--variant", "full,position",
                 "--json"]) == 0
    recs = json.loads(capsys.readouterr().out)
    grid = _range_bound_modes(-0.9, 0.62)[1:]
    for r in recs:
        A, B = system_matrices(r["kp"], r["kd"], r["variant"])

        def bound(lam, variant=r["variant"], A=A, B=B):
            return bounds.mode_upper_bound(A, mode_parameter(variant, lam) * B,
                                           1.0)["upper_bound"]

        pieces = r["modes"]
        assert pieces[0]["lambda"][0] == -0.9 and pieces[-1]["lambda"][1] == 0.62
        for p in pieces:
            lo, hi = p["lambda"]
            assert isinstance(p["upper_bound"], float) and 0 < p["upper_bound"] < 1
            assert lo <= p["bound_lambda"] <= hi
            assert p["upper_bound"] == pytest.approx(bound(p["bound_lambda"]), rel=1e-9)
            # no λ of the piece that was searched has a smaller bound
            inside = [lam for lam in grid if lo <= lam <= hi]
            assert p["upper_bound"] <= min(bound(lam) for lam in [lo, hi, *inside]) + 1e-12
            assert p["alpha"] == r["alpha"] and p["consistent"] is True
            assert p["alpha"] <= p["upper_bound"]
        assert r["upper_bound"] == min(p["upper_bound"] for p in pieces)
        assert r["bound_lambda"] in [p["bound_lambda"] for p in pieces]
    full = next(r for r in recs if r["variant"] == "full")
    # the measured numbers: the last piece ends at λ = 0.62, whose bound is the network's
    assert full["modes"][-1]["lambda"] == [0.525, 0.62]
    assert full["modes"][-1]["upper_bound"] == pytest.approx(0.2989, abs=5e-4)
    assert full["modes"][0]["upper_bound"] == pytest.approx(0.3232, abs=5e-4)
    assert full["upper_bound"] == pytest.approx(0.2989, abs=5e-4)


def test_lambda_range_with_nothing_certified_bounds_the_whole_interval(capsys):
    """With nothing certified the interval is one piece, bounded all the same."""
    assert main(["certify", "--lambda-range=-1,0.9", "--json"]) == 0
    (r,) = json.loads(capsys.readouterr().out)
    assert r["alpha"] is None and r["consistent"] is None
    (p,) = r["modes"]
    assert p["lambda"] == [-1.0, 0.9] and p["alpha"] is None
    assert p["upper_bound"] == r["upper_bound"] == pytest.approx(0.0846, abs=5e-4)
    assert main(["certify", "--lambda-range=-1,0.9"]) == 0
    out = capsys.readouterr().out
    assert "λ = [-1.0000, +0.9000]: α -, bound 0.0846 at λ = +0.9000" in out
    assert "bound -" not in out
