"""sdconsensus.analysis.refinement: brackets refined to a target width, never beyond
what the certificates prove or the sequences attain."""

import numpy as np
import pytest
from helpers import spy

from sdconsensus.analysis import bounds, refinement
from sdconsensus.domains import DomainError
from sdconsensus.families import polar_proof
from sdconsensus.modes import system_matrices
from sdconsensus.settings import BracketSettings

LAM2 = 0.6234898018587336
A, B = system_matrices(1.0, 2.0, "full")


def test_width_orders_and_tolerance():
    assert refinement.width(0.29, 0.30) == pytest.approx(1 / 30)
    assert refinement.width(None, 0.3) is None and refinement.width(0.1, -0.2) is None
    assert refinement.orders(16) == (8, 16) and refinement.orders(32) == (8, 16, 24, 32)
    assert refinement.orders(4) == (4,)
    # a quarter of the target width, clipped to the verification's range
    assert refinement.verify_tol(0.01, 0.3) == pytest.approx(7.5e-4)
    assert refinement.verify_tol(1e-6, 0.3) == refinement.VERIFY_TOL[0]
    assert refinement.verify_tol(0.5, 10.0) == refinement.VERIFY_TOL[1]


@pytest.mark.parametrize("field,value", [("target", 0.0), ("target", 1.0),
                                         ("paper_point", -0.1), ("max_order", 33),
                                         ("max_order", 0), ("search_length", 17),
                                         ("min_rate", float("nan"))])
def test_bad_budgets_are_refused_in_one_line(field, value):
    with pytest.raises(DomainError, match=field) as exc:
        BracketSettings(**{field: value})
    assert "\n" not in str(exc.value)


def test_the_paper_point_is_refined_to_one_percent_by_a_verified_polar_certificate():
    start = refinement.Bracket(0.2651, "lifted", 0.32182, "1")
    out = refinement.refine_mode(A, B, LAM2, 1.0, start, 0.01,
                                 BracketSettings(search_length=8, search_starts=12, max_order=16))
    assert out.refined == "met" and out.width <= 0.01
    assert out.lower_method.startswith("polar:") and 0.2932 <= out.lower <= out.upper
    # the upper side is the exact rate of the stored sequence, below constant sampling
    assert out.upper == pytest.approx(
        bounds.sequence_rate(A, LAM2 * B, bounds.parse_runs(out.worst_sequence)), abs=1e-12)
    assert out.upper == pytest.approx(0.29615, abs=1e-5)
    # the start is not changed
    assert start.lower == 0.2651 and start.refined == "no"


def test_the_refined_lower_side_is_what_polar_proves():
    """The lower side of a refined bracket is a polar certificate's verified rate: the
    same order and tolerance give it again, and its p decays densely at that rate."""
    from sdconsensus.families.polar_search import PolarFamily

    out = refinement.refine_mode(A, B, LAM2, 1.0, refinement.Bracket(0.2651, "lifted",
                                                                       0.29615, "1"), 0.01)
    k = int(out.lower_method.split(":")[1])
    tol = refinement.verify_tol(0.01, 0.2651)  # at the start's lower side
    assert k == 8  # the first order already raises it: the search starts at the start's
    res = PolarFamily(A, B, 1.0, order=k, verify_tol=tol).max_alpha(
        LAM2, tol=tol, alpha_max=out.upper + tol, alpha_min=0.2651)
    assert res.alpha == pytest.approx(out.lower, abs=1e-12)
    c = res.certificate
    hs = np.geomspace(1e-6, 1.0, 400)
    th = np.linspace(0, np.pi, 257)
    U = polar_proof.unit_vectors(th)
    p = polar_proof.basis(th, k) @ c.coef
    from sdconsensus.modes import interval_map

    Y = np.einsum("hab,ib->hia", interval_map(A, LAM2 * B, hs), U)
    V = (Y ** 2).sum(-1) * (polar_proof.basis(np.arctan2(Y[..., 1], Y[..., 0]), k) @ c.coef)
    assert np.all(np.exp(2 * out.lower * hs)[:, None] * V <= p[None] * (1 + 1e-9))


def test_met_brackets_and_brackets_below_the_floor_are_left_alone():
    ok = refinement.Bracket(0.299, "lifted", 0.3, "1")
    assert refinement.refine_mode(A, B, LAM2, 1.0, ok, 0.01).refined == "no"
    low = refinement.Bracket(None, None, 0.01, "1")
    out = refinement.refine_mode(A, B, LAM2, 1.0, low, 0.01)
    assert out.refined == "floor" and out.lower is None and out.upper == 0.01
    net, lam = refinement.refine_network(A, B, [LAM2], [LAM2], 1.0, low, 0.01)
    assert net.refined == "floor" and lam is None


def test_the_budget_is_reported_when_the_target_is_not_reached():
    """Order 1 (quadratic functions) and a 0.1 % target at the paper point: not reached."""
    start = refinement.Bracket(0.2651, "lifted", 0.29615, "1")
    out = refinement.refine_mode(A, B, LAM2, 1.0, start, 0.001,
                                 BracketSettings(max_order=1, search_length=2,
                                                 search_starts=1))
    assert out.refined == "budget" and out.width > 0.001
    assert out.lower >= 0.2651 and out.upper <= 0.29615


def test_network_brackets_are_monotone_in_tau_bar():
    """A certificate valid at τ̄ = 1 holds at 0.5; a sequence admissible at 0.5 is
    admissible at 1: the rows carry them (a wide target, so nothing is refined)."""
    lams = [LAM2, -0.5]
    certs = [{"method": "lifted", "tau_bar": 0.5, "alpha": 0.20, "binding_lambda": LAM2},
             {"method": "lifted", "tau_bar": 1.0, "alpha": 0.25, "binding_lambda": -0.5},
             {"method": "printed", "tau_bar": 1.0, "alpha": 0.5, "binding_lambda": LAM2}]
    bnds = [{"tau_bar": 0.5, "upper_bound": 0.27, "worst_sequence": "0.5"},
            {"tau_bar": 1.0, "upper_bound": 0.28, "worst_sequence": "1"}]
    rows = refinement.tau_brackets(lams, certs, bnds, "g", 1.0, 2.0, "full",
                                   BracketSettings(target=0.9))
    assert [r["refined"] for r in rows] == ["no", "no"]
    # the printed LMI has no proof: never a lower side
    assert rows[1]["lower"] == 0.25 and rows[1]["lower_method"] == "lifted"
    assert rows[0]["lower"] == 0.25 and rows[0]["lambda"] == -0.5
    assert rows[1]["upper"] == 0.27 and rows[1]["worst_sequence"] == "0.5"
    assert rows[1]["width"] == pytest.approx((0.27 - 0.25) / 0.27)
    assert list(rows[0]) == refinement.BRACKET_COLUMNS


def test_lambda_brackets_take_the_best_valid_method():
    certs = [{"method": "derived", "lambda": LAM2, "alpha": 0.2},
             {"method": "lifted", "lambda": LAM2, "alpha": 0.2651},
             {"method": "printed", "lambda": LAM2, "alpha": 0.31}]
    bnds = [{"lambda": LAM2, "upper_bound": 0.29615, "worst_sequence": "1"}]
    rows = refinement.lambda_brackets(certs, bnds, 1.0, 2.0, 1.0, "full",
                                      BracketSettings(target=0.2))
    assert rows[0]["lower"] == 0.2651 and rows[0]["lower_method"] == "lifted"
    assert rows[0]["curve"] == "lambda" and rows[0]["graph"] is None
    assert rows[0]["refined"] == "no"


def test_a_certificate_above_the_bound_is_no_lower_side():
    certs = [{"method": "lifted", "lambda": LAM2, "alpha": 0.31},
             {"method": "derived", "lambda": LAM2, "alpha": 0.14}]
    bnds = [{"lambda": LAM2, "upper_bound": 0.29615, "worst_sequence": "1"}]
    rows = refinement.lambda_brackets(certs, bnds, 1.0, 2.0, 1.0, "full",
                                      BracketSettings(target=0.9))
    assert rows[0]["lower"] == 0.14 and rows[0]["lower_method"] == "derived"
    # a bracket handed over with its lower side above the upper one is flagged
    bad = refinement.refine_mode(A, B, LAM2, 1.0, refinement.Bracket(0.31, "x", 0.3, "1"),
                                 0.9)
    assert bad.refined == "inconsistent"


def test_an_order_that_does_not_raise_the_lower_side_stalls_the_climb():
    """Started from a lower side no polar certificate of order 8 reaches (just below the
    bound), the climb stops there instead of spending orders 16.. on it."""
    start = refinement.Bracket(0.2960, "x", 0.29615, "1")
    out = refinement.refine_mode(A, B, LAM2, 1.0, start, 1e-4,
                                 BracketSettings(max_order=16, search_length=2,
                                                 search_starts=1))
    assert out.refined == "stalled" and out.lower == 0.2960 and out.lower_method == "x"


def test_only_the_modes_that_can_bind_are_refined():
    """A mode the lifted certificate proves at the network's upper bound binds neither
    side: it is dropped, and each dropped mode's own lifted rate is indeed at least that
    bound, while each kept mode's is below it."""
    from sdconsensus import families
    from sdconsensus.graphs import from_spec, spectrum
    from sdconsensus.modes import distinct_modes

    lams, _ = distinct_modes(spectrum(from_spec("paper").adjacency).eigenvalues)
    upper = 0.29615
    keep = refinement.binding_candidates(A, B, lams, 1.0, upper)
    assert [float(lams[i]) for i in keep] == [pytest.approx(LAM2)]  # λ₂ alone binds
    lifted = families.make("lifted", A, B, 1.0)
    for i, lam in enumerate(lams):
        alpha = lifted.max_alpha(float(lam), tol=1e-4).alpha
        assert (alpha < upper) if i in keep else (alpha >= upper - 1e-4)
    # one mode, a bound no mode is proved at, or one every mode is proved at (no upper
    # bound of this network: below its rate) keeps every mode
    every = list(range(len(lams)))
    assert refinement.binding_candidates(A, B, [LAM2], 1.0, upper) == [0]
    assert refinement.binding_candidates(A, B, lams, 1.0, 2.0) == every
    assert refinement.binding_candidates(A, B, lams, 1.0, 0.1) == every


def test_the_longer_search_runs_only_where_polar_alone_falls_short(monkeypatch):
    """Polar of order 8 comes first: where it meets the target the upper side stays the
    start's and the longer search is not run; where it does not, the search runs once
    and lowers the upper side to the stored sequence's exact rate."""
    calls = spy(monkeypatch, refinement.bounds, "mode_upper_bound")
    budget = BracketSettings(max_order=8, search_length=8, search_starts=12)
    start = refinement.Bracket(0.2651, "lifted", 0.2990, "1")
    wide = refinement.refine_mode(A, B, LAM2, 1.0, start, 0.03, budget)
    assert wide.refined == "met" and wide.lower_method == "polar:8" and not calls
    assert wide.upper == 0.2990 and wide.lower > 0.292
    tight = refinement.refine_mode(A, B, LAM2, 1.0, start, 0.01, budget)
    assert len(calls) == 1 and tight.upper == pytest.approx(0.29615, abs=1e-5)
    assert tight.lower_method == "polar:8" and tight.lower > 0.2925
