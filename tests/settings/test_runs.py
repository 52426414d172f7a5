"""The settings of simulated runs (sdconsensus.settings.runs): a bad field is refused in one
line naming it, the sampling law's bounds default to τ̄/10 and τ̄, and the asynchronous
settings refuse an odd clock degree, a value listed twice and an ``h_min`` above every τ̄."""

import pytest

from sdconsensus import domains, settings


@pytest.mark.parametrize("cls, field, value, message", [
    (settings.SimulationSettings, "law", "poisson", "law: 'poisson' is not one of"),
    (settings.SimulationSettings, "high", 2.0, "sampling law: needs 0 < low <= high <= "),
    (settings.EvidenceSettings, "runs", 0, "runs: 0 is outside [1, 1000]"),
    (settings.AsyncSettings, "laws", ("poisson",), "laws: 'poisson' is not one of"),
    (settings.AsyncSettings, "horizon", 5.0, "horizon: 5 s is too short"),
])
def test_a_bad_field_is_refused_in_one_line_naming_it(cls, field, value, message):
    with pytest.raises(domains.DomainError) as exc:
        cls(**{field: value})
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_law_bounds_default_to_a_tenth_of_tau_bar_and_tau_bar():
    s = settings.SimulationSettings(tau_bar=2.0)
    assert (s.low, s.high) == (0.2, 2.0)
    e = settings.EvidenceSettings(tau_bar=0.5, low=0.1)
    assert (e.low, e.high) == (0.1, 0.5)


@pytest.mark.parametrize("changes, message", [
    (dict(clocked_degree=4 + 1), "clocked_degree: 5 must be even"),
    (dict(bracket_tau_bars=(0.5, 0.5)), "bracket_tau_bars: [0.5, 0.5] lists a value twice"),
    (dict(bracket_tau_bars=(0.5,), bracket_h_min=(0.0, 0.7)), "bracket_h_min: 0.7 is above"),
])
def test_the_asynchronous_settings_refuse_inconsistent_fields(changes, message):
    with pytest.raises(domains.DomainError) as exc:
        settings.AsyncSettings(**changes)
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_the_asynchronous_bracket_pairs_keep_h_min_below_tau_bar():
    a = settings.AsyncSettings(bracket_tau_bars=(0.5, 1.0), bracket_h_min=(0.0, 0.2, 0.7))
    assert a.bracket_pairs() == [(0.5, 0.0), (0.5, 0.2), (1.0, 0.0), (1.0, 0.2), (1.0, 0.7)]
