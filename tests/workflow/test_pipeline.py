"""The pipeline's jobs chained as the workflow chains them (graph, bounds, certify,
tables), without Snakemake, on the paper's example: the result tables against the stored
expectations (``tests/expected/``), their contents, the brackets, and the README's results
tables.  The jobs one by one are tested in ``tests/stages/``.
"""
import re

import numpy as np
import pandas as pd
import pytest

from sdconsensus.modes import PAPER_VARIANTS, VARIANTS
from sdconsensus.output import tables

# one worker computes the shared tables (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("paper_tables")


def test_tables_reproduce_expected_values(paper_tables, root):
    d, _, _ = paper_tables
    for table, expected, key in [("certificates", "paper_certificates", tables.KEY),
                                 ("modes", "paper_modes", tables.KEY + ["lambda"])]:
        ok, lines = tables.check_expected(pd.read_csv(d / f"{table}.csv"),
                                          pd.read_csv(root / f"tests/expected/{expected}.csv"),
                                          5e-4, key)
        assert ok, lines


def test_certificate_table_contents(paper_tables):
    d, _, _ = paper_tables
    df = pd.read_csv(d / "certificates.csv")
    assert list(df.columns) == tables.CERT_COLUMNS
    assert len(df) == 4 * len(VARIANTS)
    # the paper's protocol here (the self-sampled one: tests/analysis/test_mode_tables.py)
    assert df.loc[~df["variant"].isin(PAPER_VARIANTS), "paper_claim"].isna().all()
    df = df[df["variant"].isin(PAPER_VARIANTS)]
    row = df.set_index(["variant", "method"])
    assert row.loc[("full", "printed"), "paper_claim"] == 0.38
    assert row.loc[("position", "derived"), "paper_claim"] == 0.21
    # valid: the method has a proof; consistent: within the bound. The printed LMI is
    # neither here; every valid method is consistent
    for (variant, method), r in row.iterrows():
        assert bool(r["valid"]) == (method != "printed"), (variant, method)
        assert bool(r["consistent"]) == (method != "printed"), (variant, method)
    # the best valid certificate: polar for the full protocol, lifted for B'
    best = {"full": ("polar", 0.2929), "position": ("lifted", 0.1745)}
    for variant, (method, value) in best.items():
        assert row.loc[(variant, "derived"), "best_alpha"] == pytest.approx(
            row.loc[(variant, method), "alpha"], abs=1e-6)
        assert row.loc[(variant, method), "alpha"] == pytest.approx(value, abs=1e-3)
        # within 5 % of the best upper bound (the target of the bracket)
        assert row.loc[(variant, method), "alpha"] >= 0.95 * row.loc[(variant, method),
                                                                     "upper_bound"]
    assert row.loc[("full", "derived"), "gap_ratio"] == pytest.approx(
        row.loc[("full", "polar"), "alpha"] / row.loc[("full", "polar"), "upper_bound"],
        abs=1e-5)
    modes = pd.read_csv(d / "modes.csv")
    assert len(modes) == 4 * len(VARIANTS) * 5
    modes = modes[modes["variant"].isin(PAPER_VARIANTS)]
    assert list(modes.columns[:11]) == ["graph", "kp", "kd", "tau_bar", "variant", "method",
                                        "lambda", "alpha", "upper_bound", "valid",
                                        "consistent"]
    assert len(modes) == 8 * 5
    # per mode, the best certificate of a valid method, never the printed one, never
    # above the bound, and at least 95 % of it
    ok = modes[modes["valid"] & (modes["consistent"] == True)]  # noqa: E712
    for _, grp in modes.groupby(["variant", "lambda"]):
        best_v = ok.loc[grp.index.intersection(ok.index), "alpha"].max()
        assert grp["best_alpha"].nunique() == 1
        assert grp["best_alpha"].iloc[0] == pytest.approx(best_v, abs=1e-6)
        assert set(grp["best_method"]) <= {"derived", "lifted", "polar"}
        assert np.all(grp["best_alpha"] <= grp["upper_bound"] + 1e-6)
        assert np.all(grp["best_alpha"] >= 0.95 * grp["upper_bound"])
    # network values are the minimum over modes
    for (v, m), grp in modes.groupby(["variant", "method"]):
        assert row.loc[(v, m), "alpha"] == pytest.approx(grp["alpha"].min(), abs=1e-6)
        assert row.loc[(v, m), "upper_bound"] == pytest.approx(grp["upper_bound"].min(), abs=1e-6)


def test_bracket_table(paper_tables):
    d, _, _ = paper_tables
    br = pd.read_csv(d / "brackets.csv", dtype={"worst_sequence": str})
    assert list(br.columns) == tables.BRACKET_COLUMNS
    assert len(br) == len(VARIANTS) * (5 + 1)
    certs = pd.read_csv(d / "certificates.csv").set_index(["variant", "method"])
    net = br[br["scope"] == "network"].set_index("variant")
    for variant in ("full", "position"):
        r = net.loc[variant]
        # the tables' best valid certificate, or a refinement's polar certificate above it
        best = certs.loc[(variant, "derived"), "best_alpha"]
        if r["refined"] == "no":
            assert r["lower"] == pytest.approx(best)
        else:
            assert r["lower"] > best and r["lower_method"].startswith("polar:")
        assert r["upper"] <= certs.loc[(variant, "derived"), "upper_bound"] + 1e-9
        # the table rounds to 6 digits: the width agrees to that precision
        assert r["width"] == pytest.approx((r["upper"] - r["lower"]) / r["upper"], abs=2e-5)
        assert 0 <= r["width"] <= 0.05
    # every mode's bracket: lower ≤ upper and the stored sequence attains the upper end
    from sdconsensus.analysis import bounds as bounds_lib
    from sdconsensus.modes import mode_parameter, system_matrices

    for r in br[br["scope"] == "mode"].to_dict("records"):
        assert pd.isna(r["lower"]) or r["lower"] <= r["upper"] + 1e-9
        A, B = system_matrices(1.0, 2.0, r["variant"])
        rate = bounds_lib.sequence_rate(A, mode_parameter(r["variant"], r["lambda"]) * B,
                                        bounds_lib.parse_runs(r["worst_sequence"]))
        # the table keeps 6 digits (a rate of exactly 0 to round-off: absolute)
        assert rate == pytest.approx(r["upper"], rel=5e-6, abs=1e-12)


def test_readme_results_table_matches_pipeline(paper_tables, root):
    """Every number in the README's results and bracket tables is the pipeline's own."""
    d, _, _ = paper_tables
    text = (root / "README.md").read_text()
    block = text.split("<!-- results-table -->")[1]
    rows = [r for r in block.splitlines() if re.match(r"\|\s*(full|position)", r)]
    assert len(rows) == 8
    df = pd.read_csv(d / "certificates.csv").set_index(["variant", "method"])
    modes = pd.read_csv(d / "modes.csv")
    yes = {"yes": True, "no": False}
    for r in rows:
        cells = [c.strip() for c in r.strip("|").split("|")]
        variant, method = cells[0], cells[1]
        net = df.loc[(variant, method)]
        lam2 = modes[(modes.variant == variant) & (modes.method == method)].iloc[0]
        assert yes[cells[2]] == bool(net["valid"])
        assert float(cells[3]) == pytest.approx(lam2["alpha"], abs=5e-4)
        assert float(cells[4]) == pytest.approx(lam2["upper_bound"], abs=5e-4)
        assert float(cells[5]) == pytest.approx(net["alpha"], abs=5e-4)
        assert float(cells[6]) == pytest.approx(net["upper_bound"], abs=5e-4)
        assert yes[cells[7]] == bool(net["consistent"])
        assert float(cells[8]) == net["paper_claim"]
    br = pd.read_csv(d / "brackets.csv", dtype={"worst_sequence": str})
    block = text.split("<!-- bracket-table -->")[1]
    rows = [r for r in block.splitlines() if re.match(r"\|\s*(full|position)", r)]
    assert len(rows) == 2
    for r in rows:
        cells = [c.strip() for c in r.strip("|").split("|")]
        net = br[(br.variant == cells[0]) & (br.scope == "network")].iloc[0]
        lo, hi = (float(x) for x in cells[1].strip("[]").split(","))
        assert lo == pytest.approx(net["lower"], abs=5e-5)
        assert hi == pytest.approx(net["upper"], abs=5e-5)
        assert cells[3] == net["lower_method"]


