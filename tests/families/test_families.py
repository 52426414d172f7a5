"""The certificate families by name (sdconsensus.families): the one list of methods, which
have a proof, which certify intervals, ``make`` refusing inputs outside their domains, and
no certificate of a valid method above any upper bound, on random systems."""
import numpy as np
import pytest

from sdconsensus import domains, families
from sdconsensus.analysis import bounds
from sdconsensus.modes import system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings


def _random_system(rng, m):
    """A sampled-data system ẏ = A y + B_d y(t_k) that is stable for small intervals."""
    while True:
        A = rng.normal(size=(m, m))
        Bd = rng.normal(size=(m, m))
        if bounds.continuous_rate(A, Bd) > 0.05:
            return A, Bd


@pytest.mark.parametrize("m,count", [(2, 10), (3, 5)])
def test_valid_certificates_never_exceed_the_bounds(m, count):
    rng = np.random.default_rng(20261215 + m)
    checked = 0
    for _ in range(count):
        A, Bd = _random_system(rng, m)
        tau = float(rng.uniform(0.1, 1.0))
        ub = bounds.mode_upper_bound(A, Bd, tau, SearchSettings())["upper_bound"]
        for method in families.VALID_METHODS:
            if method == "polar" and m != 2:
                continue
            res = families.make(method, A, Bd, tau).max_alpha(1.0, tol=1e-3)
            if res.alpha is not None:
                checked += 1
                assert res.alpha <= ub + 1e-6, (method, A, Bd, tau, res.alpha, ub)
    assert checked >= count  # most draws are certified by at least one method


@pytest.mark.parametrize("kw,match", [
    ({"tau_bar": 1e-300}, "tau_bar"), ({"tau_bar": 1e308}, "tau_bar"),
    ({"tau_bar": float("nan")}, "tau_bar"), ({"cells": 3000}, "cells"),
    ({"cells": 100000000}, "cells"), ({"order": 100}, "order"), ({"h_min": 2.0}, "h_min"),
    ({"margin": 0.0}, "margin"),
])
def test_the_library_refuses_values_outside_their_domains(kw, match):
    A, B = system_matrices(1.0, 2.0, "full")
    args = dict(tau_bar=1.0) | kw
    tau = args.pop("tau_bar")
    with pytest.raises(domains.DomainError, match=match):
        families.make("lifted", A, B, tau, CertificationSettings(**args))


def test_the_registry_lists_every_method_once():
    assert families.METHODS == ("printed", "derived", "lifted", "polar")
    # the printed LMI has no proof: computed and judged, never a result
    assert families.VALID_METHODS == ("derived", "lifted", "polar")
    assert [families.is_valid(m) for m in families.METHODS] == [False, True, True, True]
    # the LMIs certify intervals of λ (one certificate for several vertices), the others not
    assert [families.supports_vertices(m) for m in families.METHODS] == [True, True, False,
                                                                          False]
    A, B = system_matrices(1.0, 2.0, "full")
    for method in families.METHODS:
        fam = families.make(method, A, B, 1.0)
        assert type(fam) is families.FAMILIES[method] and fam.valid == families.is_valid(method)


@pytest.mark.parametrize("methods, want", [("derived", ("derived",)),
                                           (["lifted", "derived", "lifted"],
                                            ("lifted", "derived"))])
def test_valid_methods_are_checked_in_order_without_repeats(methods, want):
    assert families.check_valid_methods(methods) == want


@pytest.mark.parametrize("methods, match", [((), "methods: empty"),
                                            ("printed", "'printed' has no proof"),
                                            (["derived", "x"], "'x' is not a method")])
def test_invalid_methods_are_refused_in_one_line(methods, match):
    with pytest.raises(domains.DomainError, match=match) as exc:
        families.check_valid_methods(methods)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("A, B, match", [
    (np.eye(2), np.eye(3), "shapes"),
    (np.eye(9), np.eye(9), "size of A"),
    (np.array([[0.0, 1.0], [-1.0, -2.0]]), np.array([[0.0, 0.0], [2e6, 0.0]]), "entry of B"),
])
def test_make_refuses_systems_it_cannot_certify(A, B, match):
    with pytest.raises(domains.DomainError, match=match):
        families.make("derived", A, B, 1.0)
    with pytest.raises(ValueError, match="method must be one of"):
        families.make("lifted2", np.eye(2), np.eye(2), 1.0)
