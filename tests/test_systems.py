"""Certificates of general sampled-data systems, and a benchmark from the literature.

The benchmark is the standard example of aperiodic sampled-data stability analysis
(used e.g. by Fridman, Seuret and Richard 2004; Naghshtabrizi, Hespanha and Teel 2008;
Fridman 2010; Seuret 2012, Automatica 48(1):177-182):
    ẋ = [[0, 1], [0, -0.1]] x + [0, 0.1]ᵀ u,  u = -[3.75, 11.5] x(t_k),
i.e. A = [[0, 1], [0, -0.1]], B_d = [[0, 0], [-0.375, -1.15]].  The maximal sampling
intervals reported for it (as tabulated in Seuret 2012) are 0.869 (Fridman et al.
2004), 1.113 (Naghshtabrizi et al. 2008), 1.695 (Fridman 2010) and 1.723 (Seuret
2012); constant sampling is stable up to h = 1.729.
"""
import json
import subprocess
import sys

import numpy as np
import pytest

from sdconsensus.analysis import bounds
from sdconsensus.analysis import mode_tables as certify

A = np.array([[0.0, 1.0], [0.0, -0.1]])
BD = np.array([[0.0, 0.0], [-0.375, -1.15]])
PUBLISHED = {"Fridman et al. 2004": 0.869, "Naghshtabrizi et al. 2008": 1.113,
             "Fridman 2010": 1.695, "Seuret 2012": 1.723, "constant sampling": 1.729}


def test_benchmark_constant_sampling_limit():
    b = bounds.max_tau_bar_bound(A, BD, 0.0)
    assert b.upper_bound == pytest.approx(PUBLISHED["constant sampling"], abs=1e-3)
    # just below the limit Φ(h) is Schur, just above it is not
    assert bounds.periodic_rate(A, BD, b.upper_bound - 1e-4) > 0 > bounds.periodic_rate(
        A, BD, b.upper_bound + 1e-4)


@pytest.fixture(scope="module")
def benchmark_tau():
    return {m: certify.system_max_tau_bar(A, BD, m, 0.0, rtol=1e-3)
            for m in ("derived", "printed", "lifted")}


def test_benchmark_maximal_intervals(benchmark_tau):
    limit = bounds.max_tau_bar_bound(A, BD, 0.0).upper_bound
    for tau in benchmark_tau.values():
        assert tau <= limit
    # the two readings coincide at α = 0
    assert benchmark_tau["derived"] == pytest.approx(benchmark_tau["printed"], rel=2e-3)
    # the paper's functional: better than the input-delay and looped approaches of
    # 2004/2008, slightly below Fridman 2010
    derived = benchmark_tau["derived"]
    assert PUBLISHED["Naghshtabrizi et al. 2008"] < derived < PUBLISHED["Fridman 2010"]
    assert benchmark_tau["derived"] == pytest.approx(1.689, abs=2e-3)
    # the lifted certificate beats every published LMI value above and sits within
    # 0.2 % of the constant-sampling limit
    assert benchmark_tau["lifted"] > PUBLISHED["Seuret 2012"]
    assert benchmark_tau["lifted"] >= 0.998 * limit


def test_max_tau_bar_for_a_rate():
    b = bounds.max_tau_bar_bound(A, BD, 0.2)
    tau = certify.system_max_tau_bar(A, BD, "derived", 0.2, rtol=1e-3)
    assert 0 < tau <= b.upper_bound
    assert certify.system_max_alpha(A, BD, tau, "derived").alpha >= 0.2 - 1e-3


@pytest.mark.parametrize("method", ["printed", "derived", "lifted"])
def test_three_state_system(method, rng):
    """Any size m: a stable 3-state example, certificate below its exact bound."""
    A3 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-0.5, -1.5, -2.0]])
    B3 = np.zeros((3, 3))
    B3[2] = [-0.3, -0.2, -0.1]
    res = certify.system_max_alpha(A3, B3, 0.5, method)
    bound = bounds.sequence_bound(A3, B3, 0.5).upper_bound
    assert res.alpha is not None and res.alpha > 0
    if method != "printed":
        assert res.alpha <= bound + 1e-6


def _cli(*args):
    proc = subprocess.run([sys.executable, "-m", "sdconsensus.cli", *args],
                          capture_output=True, text=True)
    return proc.returncode, proc.stdout, proc.stderr


def test_cli_certify_system():
    rc, out, _ = _cli("certify-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[0.6,1.2]]",
                      "--tau-bar", "1", "--method", "derived", "--json")
    rec = json.loads(out)
    assert rc == 0 and rec["method"] == "derived" and rec["tau_bar"] == 1.0
    ub = bounds.sequence_bound(np.array([[0, 1], [-1, -2.0]]), np.array([[0, 0], [0.6, 1.2]]),
                               1.0).upper_bound
    assert 0 < rec["alpha"] <= ub


def test_cli_max_tau_bar_and_bound_system():
    rc, out, _ = _cli("certify-system", "--A", json.dumps(A.tolist()), "--Bd",
                      json.dumps(BD.tolist()), "--max-tau-bar", "--json")
    rec = json.loads(out)
    assert rc == 0 and rec["alpha"] == 0.0 and rec["tau_bar"] == pytest.approx(1.689, abs=2e-3)
    rc, out, _ = _cli("bound-system", "--A", json.dumps(A.tolist()), "--Bd",
                      json.dumps(BD.tolist()), "--max-tau-bar", "--alpha", "0", "--json")
    assert rc == 0 and json.loads(out)["tau_bar"] == pytest.approx(1.7294, abs=1e-3)
    rc, out, _ = _cli("bound-system", "--A", json.dumps(A.tolist()), "--Bd",
                      json.dumps(BD.tolist()), "--tau-bar", "1", "--json")
    rec = json.loads(out)
    # the rate of the stored (12-digit) sequence: equal to the constant bound to round-off
    assert rc == 0 and rec["upper_bound"] <= rec["constant_sampling_bound"] + 1e-9
    seq = bounds.parse_sequence(rec["worst_sequence"])
    assert 0 < rec["h"] <= 1.0 and all(0 < h <= 1 for h in seq)


@pytest.mark.parametrize("args,needle", [
    (["certify-system", "--A", "[[0,1]]", "--Bd", "[[0]]", "--tau-bar", "1"], "square"),
    (["certify-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0]]", "--tau-bar", "1"], "--Bd"),
    (["certify-system", "--A", "nope", "--Bd", "[[0]]", "--tau-bar", "1"], "JSON"),
    (["certify-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[1,1]]"], "--tau-bar"),
    (["bound-system", "--A", "[[0,1],[-1,-2]]", "--Bd", "[[0,0],[1,1]]", "--tau-bar", "-1"],
     "--tau-bar"),
    (["max-lambda2", "--alpha", "0.9"], "--alpha"),
])
def test_cli_system_errors(args, needle):
    rc, out, err = _cli(*args)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and needle in err
    assert "Traceback" not in err
