"""The design's tight footing (sdconsensus.analysis.design_tight): the refined bracket at a
gain point against its cheap certificate and its exact bound, the dropping of a cheap
certificate above the bound, and the tight evaluator's memo."""
import dataclasses

import pytest

from sdconsensus import graphs
from sdconsensus.analysis.design_tight import TightEvaluator, tight_bracket
from sdconsensus.analysis.network_rate import RateEvaluator, bound_over_modes
from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings

LAMS = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues
CERT = CertificationSettings(tol=1e-3)


@pytest.fixture(scope="module")
def ev():
    return RateEvaluator(LAMS, 1.0, "full", ("derived",), CERT)


def test_the_bracket_at_the_papers_gains_is_refined_by_polar(ev):
    """At (1, 2) the derived LMI certifies 0.1418 against a bound of 0.2961: the bracket
    refined to 1 % takes a polar certificate, whose bound side is the exact one."""
    rate = ev(1.0, 2.0)
    bound = bound_over_modes(LAMS, 1.0, 2.0, 1.0, "full", SearchSettings())
    br = tight_bracket(ev, rate, bound, BracketSettings(), CERT, SearchSettings())
    assert rate.alpha == pytest.approx(0.1418, abs=2e-3)
    assert br["upper"] == pytest.approx(bound.upper_bound, abs=1e-12)
    assert br["lower_method"].startswith("polar:") and br["refined"] == "met"
    assert 0.2929 <= br["lower"] <= br["upper"]
    assert br["width"] == pytest.approx((br["upper"] - br["lower"]) / br["upper"])
    assert br["width"] <= 0.01


def test_a_cheap_certificate_above_the_bound_is_no_start(ev):
    """A cheap rate above the exact bound (by more than the soundness tolerance) is not
    a result: the refined bracket never reports it."""
    rate = ev(1.0, 2.0)
    bound = bound_over_modes(LAMS, 1.0, 2.0, 1.0, "full", SearchSettings())
    wrong = dataclasses.replace(rate, alpha=bound.upper_bound + 0.05)
    br = tight_bracket(ev, wrong, bound, BracketSettings(), CERT, SearchSettings())
    assert br["lower"] is None or br["lower"] <= br["upper"] <= bound.upper_bound + 1e-12


def test_the_evaluator_memoises_and_counts_new_points_only(ev):
    tev = TightEvaluator(ev, BracketSettings(), CERT, SearchSettings())
    p = tev(0.8, 2.1)
    assert tev.n_evaluations == 1 and tev(0.8, 2.1) is p and tev.n_evaluations == 1
    assert p.rate == ev(0.8, 2.1) and p.alpha == p.bracket["lower"]
    assert p.bound.upper_bound == pytest.approx(
        bound_over_modes(LAMS, 0.8, 2.1, 1.0, "full", SearchSettings()).upper_bound, abs=0)
    assert p.alpha is not None and p.alpha >= p.rate.alpha - 1e-12
    known = tev.add(ev(1.0, 2.0), p.bound, dict(p.bracket, lower=0.25))
    assert tev(1.0, 2.0) is known and known.alpha == 0.25 and tev.n_evaluations == 1
    # a bracket whose lower side exceeds its bound gives the point no tight rate
    bad = tev.add(ev(1.1, 2.0), p.bound, dict(p.bracket, lower=9.0, refined="inconsistent"))
    assert bad.alpha is None and bad.bracket["lower"] == 9.0
