"""The article's generated section beyond the original (sdconsensus.output.extensions): empty
without extensions, the design's certified speedup and box edge, an inconsistent optimum
refused, the asynchronous and self-sampled texts following their data, and the templates'
fragments."""

import pandas as pd
import pytest

from sdconsensus.output import extensions


def _design_row(**kw):
    row = dict(graph="paper", variant="full", tau_bar=1.0, methods="derived+lifted",
               kp=0.709, kd=2.26, alpha=0.2762, method="lifted", binding_lambda=0.62,
               upper_bound=0.2763, bound_lambda=-0.9, consistent=True, compare_kp=1.0,
               compare_kd=2.0, compare_alpha=0.2651, compare_bound=0.2961, speedup=1.042,
               gain_points=200, solver_failures=0, at_box_edge=False)
    row.update(kw)
    return row


def _async_row(**kw):
    row = dict(graph="paper", variant="position", kp=1.0, kd=2.0, tau_bar=1.0,
               certified=0.1671, certified_attempted=True, slowest_schedule=0.1745,
               empirical_min=0.1745, empirical_min_law="periodic", runs=24,
               below_certificate=0, sync_best=0.1745, sync_bound=0.1745)
    row.update(kw)
    return row


def test_extensions_are_empty_without_extensions():
    assert extensions.extensions_text({}) == ""
    assert extensions.beyond_macro("") == "\\newcommand{\\beyondSentence}{}\n"


def test_design_text_states_the_certified_speedup_and_the_box_edge():
    text = extensions.extensions_text({"design": pd.DataFrame([_design_row(),
                                                           _design_row(variant="position",
                                                                       at_box_edge=True)])})
    assert "1.04 times the 0.2651 certified" in text
    assert "time constant 3.62\\,s instead of 3.77\\,s" in text
    assert text.count("edge of the search box") == 1
    assert "provably" not in text


def test_design_text_judges_a_polished_design_on_the_tight_footing():
    """A design row with tight rates (each point's bracket refined) is stated on that
    footing, with the method that proves it; a polish's proposal says so, with its cheap
    certificate beside."""
    row = _design_row(kp=1.256, kd=1.958, alpha=0.2664, speedup=1.0047, upper_bound=0.3021,
                      tight_alpha=0.3001, tight_method="polar:8", compare_tight_alpha=0.2932,
                      compare_tight_method="polar:8", tight_speedup=1.0235,
                      proposed_by="tight polish", polish_points=23)
    text = extensions.extensions_text({"design": pd.DataFrame([row])})
    assert "are certified at 0.3001 (polar:8; bound 0.3021), 1.02 times the 0.2932" in text
    assert "The polish found these gains; the cheap certificates alone give them 0.2664." \
        in text
    assert "time constant 3.33\\,s instead of 3.41\\,s" in text
    assert "1.00 times" not in text  # the cheap ratio is not the design's claim
    cheap = extensions.extensions_text({"design": pd.DataFrame([
        dict(row, proposed_by="certificate search")])})
    assert "The polish found" not in cheap and "1.02 times the 0.2932" in cheap


def test_design_text_refuses_an_inconsistent_optimum():
    text = extensions.extensions_text({"design": pd.DataFrame([_design_row(consistent=False)])})
    assert "not sound" in text and "times the" not in text


@pytest.mark.parametrize("row, words, absent", [
    (_async_row(), "the certificate gives 0.167", "no rate"),
    (_async_row(certified=None, certified_attempted=False, below_certificate=None),
     "no certificate was attempted", "none can be"),
    (_async_row(variant="full", certified=None, below_certificate=None),
     "none can be with this functional", "certificate gives"),
    (_async_row(variant="full", graph="ring:5", certified=None, below_certificate=None),
     "none can be with this functional", "twice as often"),
    (_async_row(certified=None, below_certificate=None), "no rate is certified;",
     "none can be"),
])
def test_async_text_follows_the_data(row, words, absent):
    text = extensions.extensions_text({"asynchronous": pd.DataFrame([row])}, settings={
        "async_tol": 1e-3})
    assert words in text and absent not in text


def test_async_text_states_the_minimum_interval_certificates():
    full = _async_row(variant="full", certified=None, below_certificate=None)
    brackets = pd.DataFrame([
        dict(graph="paper", variant="full", tau_bar=1.0, h_min=h, lower=lo, upper=up)
        for h, lo, up in ((0.0, None, 0.0049), (0.05, 0.0230, 0.0237), (0.5, 0.1516, 0.1611))]
        + [dict(graph="paper", variant="full", tau_bar=2.0, h_min=0.5, lower=0.01, upper=0.02)])
    text = extensions.extensions_text({"asynchronous": pd.DataFrame([full]),
                                       "asynchronous_brackets": brackets},
                                      settings={"async_tol": 1e-3})
    assert "0.023 against a slowest schedule of 0.024 for $h_{\\min}=0.05$" in text
    assert "0.152 against a slowest schedule of 0.161 for $h_{\\min}=0.5$" in text
    assert "0.010" not in text  # another tau_bar
    # without certified rows the sentence is left out
    none = brackets.assign(lower=None)
    text = extensions.extensions_text({"asynchronous": pd.DataFrame([full]),
                                       "asynchronous_brackets": none},
                                      settings={"async_tol": 1e-3})
    assert "minimum interval" not in text


def test_self_sampled_text_branches():
    base = dict(graph="paper", kp=1, kd=2, tau_bar=1, h_min=0.0, own_state="sampled",
                sends="positions", printed=float("nan"), derived=float("nan"),
                lifted=float("nan"), polar=float("nan"), best_method=None,
                binding_lambda=float("nan"), paper_claim=float("nan"), bound_vs_paper=1.0)
    unstable = dict(base, variant="self_sampled", protocol="x", best_alpha=float("nan"),
                    upper_bound=-1.1974)
    stable = dict(base, variant="self_sampled", protocol="x", best_alpha=float("nan"),
                  upper_bound=0.05)
    orig = dict(base, variant="position", protocol="p", own_state="continuous",
                best_alpha=0.1745, upper_bound=0.1745)
    pos = dict(base, variant="self_sampled_position", protocol="y", best_alpha=0.2104,
               best_method="lifted", lifted=0.2104, upper_bound=0.2104)
    text = extensions.extensions_text({"protocols": pd.DataFrame([unstable, orig, pos])})
    assert "grows at 1.1974" in text and "1.21 times the bound" in text
    assert "position-only & continuous" in text
    text = extensions.extensions_text({"protocols": pd.DataFrame([stable, orig])})
    assert "No valid method certifies" in text and "certifies not certified" not in text
