"""Curves (sdconsensus.analysis.scans): certified α against λ and against τ̄, and the exact
bounds along both, against the per-mode tables and bounds computed independently."""

import numpy as np
import pytest

from sdconsensus import graphs
from sdconsensus.analysis import bounds, scans
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.modes import system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings

CERT = CertificationSettings(tol=1e-3)
#: constant sampling and short periodic sequences only: the curves are compared with the
#: bounds of the same search, whatever its length
SEARCH = SearchSettings(n_grid=50, sequence_length=1, search_length=0)
EIG = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues


def test_lambda_grid():
    np.testing.assert_allclose(scans.lambda_grid(3), [-1.0, -0.025, 0.95])
    grid = scans.lambda_grid(81)
    assert grid.size == 81 and grid[0] == -1.0 and grid[-1] == 0.95
    assert np.all(np.diff(grid) > 0)


@pytest.mark.parametrize("variant", ["full", "self_sampled_position"])
def test_lambda_curve_at_the_papers_lambda2_is_its_mode_table(variant):
    lam2 = 0.6235
    row = scans.lambda_curve(1.0, 2.0, 1.0, variant, "derived", [lam2], CERT)[0]
    assert (row["variant"], row["method"], row["lambda"]) == (variant, "derived", lam2)
    # the paper's graph: λ₂ = 0.6234898...; its mode's certificate in the network table
    table = certify.certify_modes_table("paper", EIG, [1.0], [2.0], [1.0], variant, "derived",
                                        CERT)
    mode = next(r for r in table if r["lambda"] == pytest.approx(lam2, abs=1e-4))
    assert row["alpha"] == pytest.approx(mode["alpha"], abs=CERT.tol)
    assert row["solver_failures"] == 0


def test_tau_curve_is_the_network_minimum_at_each_tau_bar():
    rows = scans.tau_curve(EIG, 1.0, 2.0, [1.0, 0.5], "position", "derived", CERT, n_grid=50)
    assert [r["tau_bar"] for r in rows] == [0.5, 1.0]  # sorted
    for r in rows:
        table = certify.certify_modes_table("paper", EIG, [1.0], [2.0], [r["tau_bar"]],
                                            "position", "derived", CERT)
        lowest = min(table, key=lambda m: m["alpha"])
        assert r["alpha"] == pytest.approx(lowest["alpha"], abs=CERT.tol)
        assert r["binding_lambda"] == pytest.approx(lowest["lambda"])
    assert rows[0]["alpha"] > rows[1]["alpha"]


def test_bounds_along_lambda_and_tau_bar():
    A, B = system_matrices(1.0, 2.0, "full")
    rows = scans.lambda_bounds(1.0, 2.0, 1.0, "full", [0.6, -0.9, 0.0], SEARCH)
    assert [r["lambda"] for r in rows] == [-0.9, 0.0, 0.6]
    for r in rows:
        b = bounds.mode_upper_bound(A, r["lambda"] * B, 1.0, SEARCH)
        assert (r["upper_bound"], r["worst_sequence"]) == (b["upper_bound"],
                                                          b["worst_sequence"])
        assert r["constant_bound"] == b["constant_bound"]
    taus = scans.tau_bounds(EIG, 1.0, 2.0, [1.0, 0.5], "full", SEARCH)
    assert [t["tau_bar"] for t in taus] == [0.5, 1.0]
    lams = np.unique(EIG[1:])
    for t in taus:
        each = [bounds.mode_upper_bound(A, lam * B, t["tau_bar"], SEARCH)["upper_bound"]
                for lam in lams]
        assert t["upper_bound"] <= min(each)
        # the bound is the exact rate of its sequence at one of the modes, and the
        # sequence is admissible at this τ̄
        seq = bounds.parse_sequence(t["worst_sequence"])
        assert seq.max() <= t["tau_bar"] + 1e-12
        rates = [bounds.sequence_rate(A, lam * B, seq) for lam in lams]
        assert min(rates) == pytest.approx(t["upper_bound"], rel=1e-12)


def test_bounds_and_certificates_are_monotone_in_tau_bar():
    """Along τ̄ the bound never rises (a sequence admissible at τ̄ is admissible at every
    larger τ̄) and the certificate never rises either (one valid up to τ̄' holds below it),
    where each point on its own was not monotone: constant sampling at the network level
    dips and rises with τ̄."""
    taus = np.round(np.arange(0.25, 1.2501, 0.05), 12).tolist()
    rows = scans.tau_bounds(EIG, 1.0, 2.0, taus, "full", SearchSettings())
    ub = np.array([r["upper_bound"] for r in rows])
    assert np.all(np.diff(ub) <= 0)
    A, B = system_matrices(1.0, 2.0, "full")
    lams = np.unique(EIG[1:])
    alone = np.array([min(bounds.mode_upper_bound(A, lam * B, t)["upper_bound"] for lam in lams)
                      for t in taus])
    assert np.all(ub <= alone + 1e-15)
    cert = scans.tau_curve(EIG, 1.0, 2.0, taus[::4], "full", "derived", CERT, n_grid=50)
    # certified up to τ̄ = 1.05, nothing at 1.25: "not certified" only at the large end
    alpha = [r["alpha"] for r in cert]
    assert alpha[-1] is None and None not in alpha[:-1]
    assert np.all(np.diff(alpha[:-1]) <= 0)
    assert all(r["from_tau_bar"] >= r["tau_bar"] for r in cert)
    assert all(a <= u + 1e-6 for a, u in zip(alpha[:-1], ub[::4], strict=False))


def test_a_point_takes_the_certificate_of_a_larger_tau_bar(monkeypatch):
    """Where the certificate of a larger τ̄ is better (a family's search can fall short at
    one point), the smaller τ̄ reports it, and says whose it is."""
    own = {0.5: 0.2, 0.75: 0.3, 1.0: None}
    floors = []

    def stub(fam, lams, ub, tol, factors, alpha_min=0.0):
        # as network_max_alpha: nothing where the family cannot reach alpha_min
        floors.append((fam.tau_bar, alpha_min))
        a = own[fam.tau_bar]
        return (a, 0.6) if a is not None and a >= alpha_min else (None, 0.6)

    monkeypatch.setattr(scans.certify, "network_max_alpha", stub)
    rows = scans.tau_curve(EIG, 1.0, 2.0, [1.0, 0.75, 0.5], "full", "derived", CERT, n_grid=50)
    assert [(r["alpha"], r["from_tau_bar"]) for r in rows] == [(0.3, 0.75), (0.3, 0.75),
                                                                (None, 1.0)]
    # from the largest τ̄ down, each point searched above what it inherits
    assert floors == [(1.0, 0.0), (0.75, 0.0), (0.5, 0.3)]
    # a point certified at the inherited rate itself keeps its own certificate
    own[0.5] = 0.3
    rows = scans.tau_curve(EIG, 1.0, 2.0, [1.0, 0.75, 0.5], "full", "derived", CERT, n_grid=50)
    assert [(r["alpha"], r["from_tau_bar"]) for r in rows][0] == (0.3, 0.5)
