"""The network rate and bound at one gain point (sdconsensus.analysis.network_rate): several
methods take the best per mode, the bound is the smallest mode bound, and the inputs are
refused in one line when they cannot be used."""

import numpy as np
import pytest

from sdconsensus import domains, families, graphs
from sdconsensus.analysis import bounds
from sdconsensus.analysis import network_rate as network_rate_module
from sdconsensus.analysis.network_rate import (
    SEARCH_ORDER,
    RateEvaluator,
    graph_eigenvalues,
    network_bound,
    network_rate,
)
from sdconsensus.modes import system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings

TOL = 1e-3
TAU = 1.0
VARIANT = "full"
#: constant and short periodic sequences: the bound is compared with the same search's
SEARCH = SearchSettings(n_grid=50, sequence_length=1, search_length=0)


def test_several_methods_take_the_best_per_mode():
    cert = CertificationSettings(tol=TOL)
    one = network_rate("paper", 1.0, 2.0, TAU, VARIANT, "lifted", cert)
    both = network_rate("paper", 1.0, 2.0, TAU, VARIANT, ("derived", "lifted"), cert)
    assert both.alpha >= one.alpha - TOL
    assert both.alpha > 0.2  # beyond what derived alone certifies (0.1418)
    assert both.binding_method == "lifted"


def test_the_methods_are_searched_lifted_first_in_any_configured_order(monkeypatch):
    """Either configured order runs the same searches, lifted first: derived then costs a
    solve or two a mode.  Searched derived first, the rate is the same to the search
    tolerance, at more solves."""
    assert set(families.VALID_METHODS) <= set(SEARCH_ORDER)
    eig = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues
    cert = CertificationSettings(tol=1e-4)

    def run(methods):
        ev = RateEvaluator(eig, TAU, VARIANT, methods, cert)
        return ev(1.0, 2.0), ev.n_solves

    (a, solves_a), (b, solves_b) = run(("derived", "lifted")), run(("lifted", "derived"))
    assert a == b and solves_a == solves_b
    lifted, solves_lifted = run(("lifted",))
    assert a.alpha == lifted.alpha and a.binding_method == "lifted"
    assert solves_lifted < solves_a <= solves_lifted + 2 * len(np.unique(eig[1:]))
    monkeypatch.setattr(network_rate_module, "SEARCH_ORDER", ("derived", "lifted", "polar"))
    derived_first, solves_d = run(("lifted", "derived"))
    assert derived_first.binding_method == "lifted"
    assert derived_first.alpha == pytest.approx(a.alpha, abs=1e-4)
    assert solves_d > solves_a


def test_the_network_bound_is_the_smallest_mode_bound():
    eig = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues
    A, B = system_matrices(1.0, 2.0, "position")
    each = {float(lam): bounds.mode_upper_bound(A, lam * B, TAU, SEARCH)["upper_bound"]
            for lam in np.unique(eig[1:])}
    b = network_bound("paper", 1.0, 2.0, TAU, "position", SEARCH)
    assert b.upper_bound == min(each.values())
    assert each[b.binding_lambda] == b.upper_bound
    # the same from the eigenvalues themselves
    assert network_bound(eig, 1.0, 2.0, TAU, "position", SEARCH) == b


def test_an_evaluator_remembers_its_gain_points():
    eig = graphs.spectrum(graphs.from_spec("ring:4").adjacency).eigenvalues
    ev = RateEvaluator(eig, TAU, VARIANT, ("derived",),
                       CertificationSettings(tol=TOL))
    a = ev(1.0, 2.0)
    solves = ev.n_solves
    assert ev(1.0, 2.0) == a and ev.n_solves == solves  # the second call is remembered
    assert ev.n_evaluations == 1
    assert a == network_rate(eig, 1.0, 2.0, TAU, VARIANT, "derived",
                             CertificationSettings(tol=TOL))


@pytest.mark.parametrize("graph, match", [
    ([0.5, 0.2], "the largest eigenvalue"),
    ([1.0, 2.0], "graph eigenvalue"),
    ([[1.0, 0.5]], "expected all n eigenvalues"),
    (object(), "neither a graph spec"),
])
def test_bad_graphs_are_refused_in_one_line(graph, match):
    with pytest.raises(domains.DomainError, match=match) as exc:
        graph_eigenvalues(graph)
    assert "\n" not in str(exc.value)


def test_bad_gain_points_are_refused_in_one_line():
    for kwargs, match in ((dict(kp=0.0), "gains kp"), (dict(variant="bogus"), "variant"),
                          (dict(tau_bar=-1.0), "tau_bar"), (dict(methods="printed"),
                                                             "has no proof")):
        args = dict(graph="paper", kp=1.0, kd=2.0, tau_bar=TAU, variant=VARIANT) | kwargs
        with pytest.raises(domains.DomainError, match=match):
            network_rate(**args)
