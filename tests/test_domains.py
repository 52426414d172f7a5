"""The domain of every numeric input (sdconsensus.domains): values outside their domain
refused in one line naming the input, the value and the range; systems that overflow over
one interval; the rules between values (h_min below τ̄, sampling laws, horizons, pairs and
ranges); and the memory and time budgets, the memory one from the environment."""

import math

import numpy as np
import pytest

from sdconsensus import domains, families, graphs
from sdconsensus.analysis import bounds
from sdconsensus.modes import system_matrices
from sdconsensus.settings import SearchSettings


def test_a_system_that_overflows_over_one_interval_is_refused():
    A = np.full((2, 2), 1e6)
    B = np.array([[0.0, 0.0], [0.6, 1.2]])
    for call in (lambda: families.make("lifted", A, B, 1.0),
                 lambda: bounds.mode_upper_bound(A, B, 1.0)):
        with pytest.raises(domains.DomainError, match="grows like"):
            call()
    # the same matrix over a short enough interval is fine
    assert np.isfinite(bounds.mode_upper_bound(A, B, 1e-5)["upper_bound"])
    with pytest.raises(domains.DomainError, match="entry of A"):
        families.make("derived", np.array([[1e308, 0], [0, 1.0]]), B, 1.0)


def test_bound_grid_and_gain_domains():
    A, B = system_matrices(1.0, 2.0, "full")
    with pytest.raises(domains.DomainError, match="n_grid"):
        bounds.mode_upper_bound(A, B, 1.0, SearchSettings(n_grid=10 ** 9))
    for gain in (1e308, 1e5, 0.0, float("inf")):
        with pytest.raises(domains.DomainError):
            domains.check("gain", gain, "kp")


def test_budget_follows_the_environment(monkeypatch):
    monkeypatch.setenv("SDCONSENSUS_MEMORY_MB", "1")
    with pytest.raises(graphs.GraphError, match="budget of 1 MiB"):
        graphs.from_spec("complete:400")
    monkeypatch.setenv("SDCONSENSUS_MEMORY_MB", "nan")
    with pytest.raises(domains.DomainError, match="SDCONSENSUS_MEMORY_MB"):
        domains.memory_budget_mb()


@pytest.mark.parametrize("kind, value, name, message", [
    ("gain", "abc", "--kp", "--kp: 'abc' is not a number"),
    ("gain", float("nan"), "kp", "kp: nan is not a finite number"),
    ("gain", True, "kp", "kp: True is not a finite number"),
    ("cells", 2.5, "cells", "cells: 2.5 is not a whole number"),
    ("tau_bar", 1e-9, "tau_bar", "tau_bar: 1e-09 is outside [1e-06, 1000] s (shorter "),
    ("check_atol", 0.0, "atol", "atol: 0.0 is outside (0, 0.1] 1/s"),
    ("seed", -1, "seed", "seed: -1 is outside [0, 9223372036854775807]"),
])
def test_values_outside_their_domain_name_input_value_and_range(kind, value, name, message):
    with pytest.raises(domains.DomainError) as exc:
        domains.check(kind, value, name)
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_values_inside_their_domain_come_back_as_numbers():
    assert domains.check("gain", "2", "kp") == 2.0
    assert domains.check("cells", 32.0, "cells") == 32 and isinstance(
        domains.check("cells", 32.0, "cells"), int)
    assert domains.check("h_min", 0, "h_min") == 0.0
    # the edges of a closed domain are inside, of an open one outside
    assert domains.check("tol", 1e-2, "tol") == 1e-2
    assert domains.check("check_atol", 0.1, "atol") == 0.1
    assert domains.DOMAINS["check_atol"].describe() == "(0, 0.1] 1/s"
    assert domains.DOMAINS["cells"].describe() == "[2, 200]"


def test_rules_between_values():
    assert domains.check_h_min(0.5, [1.0, 2.0]) == 0.5
    with pytest.raises(domains.DomainError, match="h_min: 1.0 is not below tau_bar = 1.0"):
        domains.check_h_min(1.0, [2.0, 1.0])
    domains.check_sampling_law(0.1, 1.0, 1.0)
    for low, high in ((0.0, 1.0), (0.6, 0.5), (0.1, 1.5)):
        with pytest.raises(domains.DomainError, match="needs 0 < low <= high <= tau_bar"):
            domains.check_sampling_law(low, high, 1.0)
    domains.check_horizon(10.0, 1.0)
    with pytest.raises(domains.DomainError, match="give at least 10 tau_bar = 20 s"):
        domains.check_horizon(19.0, 2.0)
    assert domains.check_pair([1, 2], "gain", "compare") == (1.0, 2.0)
    with pytest.raises(domains.DomainError, match="compare kd: -2.0 is outside"):
        domains.check_pair((1.0, -2.0), "gain", "compare")
    with pytest.raises(domains.DomainError, match="is not a pair"):
        domains.check_pair(3.0, "gain", "compare")
    assert domains.check_range((0.1, 10), "gain", "kp_range") == (0.1, 10.0)
    with pytest.raises(domains.DomainError, match="low end 5 is not below high end 1"):
        domains.check_range((5, 1), "gain", "kp_range")


def test_time_and_memory_budgets():
    domains.check_work(9.0, 10.0, "certify")
    with pytest.raises(domains.DomainError, match="certify would take about 12 s, over the "
                                                 "time budget of 10 s"):
        domains.check_work(12.0, 10.0, "certify")
    budget = domains.memory_budget_mb() * 2 ** 20
    domains.check_memory(budget, "a graph")
    with pytest.raises(domains.DomainError, match="a graph needs about .* GiB, over the "
                                                 "budget .*; use less"):
        domains.check_memory(2 * budget, "a graph", "use less")


def test_growth_over_one_interval_is_the_largest_real_part():
    A = np.diag([1.0, -3.0])
    domains.check_growth(A, domains.MAX_GROWTH - 1)  # e^(1·τ̄) below e^300: accepted
    with pytest.raises(domains.DomainError, match=r"grows like e\^\(1 t\)"):
        domains.check_growth(A, domains.MAX_GROWTH + 1)
    assert math.isclose(domains.EPS, np.finfo(float).eps)
