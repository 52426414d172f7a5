"""How the article typesets values (sdconsensus.output.latex): numbers as TeX, the digits a
tolerance supports, escaped text, rates that round to zero, sequences, variants and
booktabs tables."""

import pandas as pd
import pytest

from sdconsensus.output import latex


@pytest.mark.parametrize("x, tex", [(1e-4, "10^{-4}"), (1e-7, "10^{-7}"), (2.5e-3,
                                    "2.5\\times 10^{-3}"), (400, "400"), (0.25, "0.25"),
                                    (5e-4, "5\\times 10^{-4}"), (0, "0"), (60.0, "60")])
def test_tex_number(x, tex):
    assert latex.tex_number(x) == tex


def test_digits_follow_the_tolerance():
    assert [latex.digits_for(t) for t in (1e-4, 1e-3, 5e-4, 1e-2)] == [4, 3, 4, 2]


def test_tex_escape_makes_identifiers_safe():
    assert latex.tex_escape("Linux-6.1_x86_64 #1 50%") == r"Linux-6.1\_x86\_64 \#1 50\%"
    assert latex.tex_escape(r"a\b{c}") == r"a\textbackslash{}b\{c\}"


def test_rates_that_round_to_zero_print_as_zero():
    assert latex.tex_fixed(-5.8e-15) == "0.0000" and latex.tex_fixed(-0.2) == "$-$0.2000"


def test_rates_percentages_sequences_and_missing_values():
    assert latex.tex_rate(None, 4) == "not certified"
    assert latex.tex_rate(float("nan"), 3) == "not certified"
    assert latex.tex_rate(0.29287, 3) == "0.293"
    assert latex.tex_fixed(None) == "--" and latex.tex_fixed(0.12345, 2) == "0.12"
    assert latex.tex_percent(0.4713) == "47\\,\\%"
    assert latex.tex_sequence("1*3;0.001*2941;0.21875") == (
        r"1 ($\times$3), 0.001 ($\times$2941), 0.21875")
    assert latex.tex_sequence("0") == r"$h\to 0$"
    assert latex.is_missing(None) and latex.is_missing(float("nan"))
    assert not latex.is_missing(0.0) and not latex.is_missing("")
    # a variant by its prose name (modes.VARIANT_LABELS)
    assert latex.variant_name("position") == "position-only"
    assert latex.variant_name("self_sampled") == "self-sampled"
    assert latex.variant_name("x_y") == r"x\_y"  # unknown: escaped as it is


def test_booktabs_table():
    df = pd.DataFrame(dict(variant=["full", "self_sampled"], alpha=[0.29287, None],
                           valid=[True, False]))
    tex = latex.tex_table(df, ["variant", "alpha", "valid"], ["variant", r"$\alpha$", "valid"])
    assert tex.splitlines() == [r"\begin{tabular}{lll}", r"\toprule",
                                r"variant & $\alpha$ & valid \\", r"\midrule",
                                r"full & 0.2929 & yes \\", r"self\_sampled & -- & no \\",
                                r"\bottomrule", r"\end{tabular}"]
    wide = latex.tex_table(df, ["variant"], ["v"], fmt={"variant": str.upper},
                           spec="X", width=r"\linewidth")
    assert wide.startswith(r"\begin{tabularx}{\linewidth}{X}") and "SELF_SAMPLED" in wide
    assert wide.rstrip().endswith(r"\end{tabularx}")
