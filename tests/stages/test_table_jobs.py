"""Stage ``tables`` (sdconsensus.stages.table_jobs): the per-mode, network and bracket
tables from the certificate and bound tables, byte-identical on a rerun; and ``protocols``,
the paper's protocol against the self-sampled one."""

import pandas as pd
import pytest
from helpers import table_paths

from sdconsensus.output import tables
from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings
from sdconsensus.stages import table_jobs as tables_stage

# one worker computes the shared tables (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("paper_tables")


def test_tables_are_byte_identical_on_rerun(paper_tables, tmp_path):
    d, certs, bnds = paper_tables
    tables_stage.tables(certificates=certs, bounds=bnds, modes=table_paths(tmp_path, "modes"),
                        network=table_paths(tmp_path, "certificates"),
                        brackets=table_paths(tmp_path, "brackets"),
                        bracket=BracketSettings(max_order=8),
                        certification=CertificationSettings(), search=SearchSettings())
    for name in ("modes", "certificates", "brackets"):
        for ext in ("csv", "md", "tex"):
            assert (tmp_path / f"{name}.{ext}").read_bytes() == (d / f"{name}.{ext}").read_bytes()


def test_the_paper_point_is_refined_towards_its_own_target(paper_tables):
    """At the paper's operating point the brackets aim at bracket.paper_point (0.1 %)
    with the budget bracket.paper_order (32): the full protocol's slowest mode climbs the
    polar orders to 32, verified to a quarter of that width, and meets the target."""
    d, _, _ = paper_tables
    br = pd.read_csv(d / "brackets.csv", dtype={"worst_sequence": str})
    certs = pd.read_csv(d / "certificates.csv")
    net = br[(br["scope"] == "network") & (br["variant"] == "full")].iloc[0]
    polar = certs[(certs["variant"] == "full") & (certs["method"] == "polar")].iloc[0]
    assert net["lower_method"] == "polar:32" and net["lower"] > polar["alpha"] + 2e-3
    assert net["lower"] >= 0.2958 and net["upper"] == pytest.approx(0.29615, abs=1e-5)
    # order 8 alone stopped at 0.84 %; order 32 reaches 0.1 %, and the row says so
    assert net["refined"] == "met" and 0.0005 < net["width"] <= 0.001
    # the table rounds to 6 digits: the width agrees to that precision
    assert net["width"] == pytest.approx((net["upper"] - net["lower"]) / net["upper"], abs=2e-5)
    # modes far above the network's bound need no refinement
    modes = br[(br["scope"] == "mode") & (br["variant"] == "full")]
    assert set(modes.loc[modes["lower"] > 0.31, "refined"]) == {"no"}


def test_protocols_job_writes_the_comparison_and_its_figure(paper_tables, tmp_path, saved):
    d, _, _ = paper_tables
    out = table_paths(tmp_path, "protocols")
    figure = [str(tmp_path / "protocols.pdf"), str(tmp_path / "protocols.png")]
    tables_stage.protocols(certificates=str(d / "certificates.csv"), tables_out=out,
                           figure=figure, style={"dpi": 40},
                           example=dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0))
    got = pd.read_csv(out[0])
    # the library's comparison of the same certificate table, written to 6 digits
    want = tables.protocol_comparison(pd.read_csv(d / "certificates.csv"))
    assert list(got.columns) == list(want.columns)
    assert list(got["variant"]) == list(want["variant"])
    pd.testing.assert_series_equal(got["upper_bound"], want["upper_bound"], rtol=1e-5,
                                   check_dtype=False)
    # a self-sampled variant's bound over that of the paper's protocol exchanging the same
    # state, from the certificate table; the paper's own rows have no ratio
    certs = pd.read_csv(d / "certificates.csv").groupby("variant")["upper_bound"].first()
    rows = got.set_index("variant")
    assert rows.loc["self_sampled_position", "bound_vs_paper"] == pytest.approx(
        certs["self_sampled_position"] / certs["position"], rel=1e-5)
    assert rows.loc[["full", "position"], "bound_vs_paper"].isna().all()
    assert (tmp_path / "protocols.md").read_text().startswith("| ")
    assert set(saved) == set(figure)
