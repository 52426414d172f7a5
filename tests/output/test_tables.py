"""The result tables (sdconsensus.output.tables): comparison with the stored expectations
(drift, missing rows, flipped flags), the protocols side by side, and the tables written as
CSV, Markdown and LaTeX."""

import pandas as pd
import pytest

from sdconsensus.output import tables


@pytest.mark.xdist_group("paper_tables")
def test_check_detects_drift_and_missing_rows(paper_tables):
    d, _, _ = paper_tables
    got = pd.read_csv(d / "certificates.csv")
    drift = got.copy()
    drift.loc[0, "alpha"] += 0.01
    ok, lines = tables.check_expected(got, drift, 5e-4)
    assert not ok and sum(line.startswith("FAIL") for line in lines) == 1
    extra = pd.concat([got, got.iloc[[0]].assign(graph="ring:9")])
    ok, lines = tables.check_expected(got, extra, 5e-4)
    assert not ok and any(line.startswith("MISSING") for line in lines)
    flipped = got.assign(valid=~got["valid"].astype(bool))
    assert not tables.check_expected(got, flipped, 5e-4)[0]


def test_a_row_may_carry_its_own_tolerance():
    """An expected row with an ``atol`` value is judged by it, every other row by the
    table's tolerance (an empty ``atol`` is no tolerance of its own)."""
    key = dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, h_min=0.0, variant="full",
               valid=True, consistent=True, upper_bound=1.0)
    got = pd.DataFrame([dict(key, method="lifted", alpha=0.9915),
                        dict(key, method="derived", alpha=0.4995)])
    for drift, tol, ok in [(1e-3, 2e-3, True), (3e-3, 2e-3, False), (1e-3, float("nan"), False)]:
        exp = got.assign(alpha=got["alpha"] + drift, atol=[tol, float("nan")])
        exp.loc[1, "alpha"] = got.loc[1, "alpha"]  # the other row exact
        good, lines = tables.check_expected(got, exp, 5e-4)
        assert good is ok, lines
        assert lines[1].startswith("ok")


def test_protocol_comparison_table():
    certs = pd.DataFrame([
        dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, h_min=0.0, variant=v, method=m,
             alpha=a, binding_lambda=0.62, upper_bound=ub, best_alpha=best, paper_claim=None)
        for v, ub, best, rows in (
            ("position", 0.1745, 0.1745, (("derived", 0.1719), ("lifted", 0.1745))),
            ("self_sampled_position", 0.2104, 0.2104, (("derived", 0.1983), ("lifted", 0.2104))),
            ("self_sampled", -1.1974, None, (("derived", None), ("lifted", None))))
        for m, a in rows])
    df = tables.protocol_comparison(certs).set_index("variant")
    assert list(df.index) == ["position", "self_sampled", "self_sampled_position"]
    assert df.loc["self_sampled_position", "bound_vs_paper"] == pytest.approx(0.2104 / 0.1745)
    assert df.loc["self_sampled_position", "best_method"] == "lifted"
    assert df.loc["self_sampled_position", "own_state"] == "sampled"
    assert df.loc["self_sampled", "protocol"] == "self-sampled (full)"
    assert pd.isna(df.loc["self_sampled", "bound_vs_paper"])  # no full row in this table


def test_tables_in_three_formats(tmp_path):
    df = pd.DataFrame(dict(graph=["paper", "paper"], variant=["full", "self_sampled"],
                           alpha=[0.29287654321, None], valid=[True, False]))
    tables.write_tables(df, tmp_path / "t")  # a stem: .csv, .md and .tex beside it
    csv = (tmp_path / "t.csv").read_text().splitlines()
    assert csv == ["graph,variant,alpha,valid", "paper,full,0.292877,True",
                   "paper,self_sampled,,False"]  # six significant digits
    md = (tmp_path / "t.md").read_text().splitlines()
    assert md[0] == "| graph | variant | alpha | valid |" and md[1] == "|---|---|---|---|"
    assert len(md) == 4 and "| self_sampled |" in md[3]
    tex = (tmp_path / "t.tex").read_text()
    assert tex.startswith(r"\begin{tabular}{llrr}") and r"$\alpha$" in tex
    assert r"self\_sampled" in tex and tex.rstrip().endswith(r"\end{tabular}")
    with pytest.raises(ValueError, match="unknown table format"):
        tables.write_tables(df, [str(tmp_path / "t.xlsx")])
