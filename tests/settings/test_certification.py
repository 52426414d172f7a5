"""The settings of certificates, bounds, brackets and the design
(sdconsensus.settings.certification): a bad field is refused in one line naming it, a
search must admit the certification's intervals, and the design's grid takes one number
for both gains."""

import pytest

from sdconsensus import domains, settings


@pytest.mark.parametrize("cls, field, value, message", [
    (settings.CertificationSettings, "tol", 0.5, "tol: 0.5 is outside [1e-09, 0.01] 1/s"),
    (settings.CertificationSettings, "cells", 1, "cells: 1 is outside [2, 200]"),
    (settings.CertificationSettings, "backend", "mosek", "backend: 'mosek' is not one of"),
    (settings.SearchSettings, "n_grid", 5, "n_grid: 5 is outside [10, 100000]"),
    (settings.BracketSettings, "soundness_tol", -1.0, "soundness_tol: -1.0 is outside"),
    (settings.DesignSettings, "methods", ("printed",), "methods: 'printed' has no proof"),
])
def test_a_bad_field_is_refused_in_one_line_naming_it(cls, field, value, message):
    with pytest.raises(domains.DomainError) as exc:
        cls(**{field: value})
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_a_search_must_admit_the_certifications_intervals():
    from sdconsensus.domains import DomainError
    from sdconsensus.settings import CertificationSettings, SearchSettings

    cert = CertificationSettings(h_min=0.1)
    assert SearchSettings.matching(cert) == SearchSettings(h_min=0.1)
    given = SearchSettings(h_min=0.1, search_length=2)
    assert SearchSettings.matching(cert, given) is given
    with pytest.raises(DomainError, match=r"search: h_min = 0\.0 differs .* h_min = 0\.1"):
        SearchSettings.matching(cert, SearchSettings())


def test_the_design_grid_takes_one_number_for_both_gains():
    assert settings.DesignSettings(grid=5).grid == (5, 5)
    assert settings.DesignSettings(grid=(5, 7)).grid == (5, 7)
    with pytest.raises(domains.DomainError, match="grid"):
        settings.DesignSettings(grid=(5, 1))
