"""Stage ``curves`` (sdconsensus.stages.curve_jobs): certified α against λ and against τ̄,
the exact bounds along both, and the three figures drawn from them."""

import numpy as np
import pandas as pd
import pytest

from sdconsensus import families
from sdconsensus.analysis import bounds
from sdconsensus.modes import system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings
from sdconsensus.stages import curve_jobs, graph_jobs

CERT = CertificationSettings(tol=1e-3)
#: constant and short periodic sequences only: the rows' contents do not depend on the
#: search's length, and the job stays fast
SEARCH = SearchSettings(n_grid=50, sequence_length=1, search_length=0)


@pytest.fixture
def curves(tmp_path):
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="paper",
                     graph="paper")
    g = str(tmp_path / "g.json")
    paths = {k: str(tmp_path / f"{k}.csv") for k in ("lam", "tau", "lam_bound", "tau_bound")}
    curve_jobs.curve_lambda(table=paths["lam"], kp=1.0, kd=2.0, tau_bar=1.0, points=3,
                            certification=CERT, variant="full", method="derived")
    curve_jobs.curve_tau(graph_json=g, table=paths["tau"], kp=1.0, kd=2.0,
                         tau_bars=[0.5, 1.0], certification=CERT, n_grid=50, variant="full",
                         method="derived")
    curve_jobs.curve_bounds(graph_json=g, lam=paths["lam_bound"], tau=paths["tau_bound"],
                            kp=1.0, kd=2.0, tau_bar=1.0, tau_bars=[0.5, 1.0], points=3,
                            search=SEARCH, variant="full")
    return tmp_path, paths


def test_curve_tables(curves):
    _, paths = curves
    lam = pd.read_csv(paths["lam"])
    np.testing.assert_allclose(lam["lambda"], [-1.0, -0.025, 0.95])
    A, B = system_matrices(1.0, 2.0, "full")
    fam = families.make("derived", A, B, 1.0, CERT)
    for r in lam.to_dict("records"):
        direct = fam.max_alpha(r["lambda"], tol=1e-3).alpha
        if direct is None:  # not certified: an empty cell
            assert pd.isna(r["alpha"])
        else:
            assert r["alpha"] == pytest.approx(direct, abs=1e-12)
    # the full protocol at λ = −1 and λ = 0.95 is not certified by the derived LMI at
    # τ̄ = 1; in between it is
    assert list(lam["alpha"].notna()) == [False, True, False]
    tau = pd.read_csv(paths["tau"])
    assert list(tau["tau_bar"]) == [0.5, 1.0]
    # a longer maximal interval certifies a smaller network rate; the paper's λ₂ binds
    assert tau["alpha"].iloc[0] > tau["alpha"].iloc[1] > 0
    assert tau["binding_lambda"].iloc[1] == pytest.approx(0.6234898, abs=1e-6)
    lb = pd.read_csv(paths["lam_bound"], dtype={"worst_sequence": str})
    for r in lb.to_dict("records"):
        b = bounds.mode_upper_bound(A, r["lambda"] * B, 1.0, SEARCH)
        assert r["upper_bound"] == pytest.approx(b["upper_bound"], abs=1e-12)
    tb = pd.read_csv(paths["tau_bound"])
    # every certified network rate lies below the network bound at its τ̄
    assert np.all(tau["alpha"].to_numpy() <= tb["upper_bound"].to_numpy() + 1e-9)


def test_curve_figures(curves, saved):
    d, paths = curves
    out = {k: [str(d / f"{k}.pdf"), str(d / f"{k}.png")]
           for k in ("alpha_vs_lambda", "alpha_vs_tau_bar", "brackets")}
    curve_jobs.curve_figures(lam=[paths["lam"]], lam_bound=[paths["lam_bound"]],
                             tau=[paths["tau"]], tau_bound=[paths["tau_bound"]],
                             alpha_vs_lambda=out["alpha_vs_lambda"],
                             alpha_vs_tau_bar=out["alpha_vs_tau_bar"],
                             brackets=out["brackets"], title_lambda="one mode",
                             title_tau="the network", style={"dpi": 40})
    assert set(saved) == {p for pair in out.values() for p in pair}
    assert saved[out["alpha_vs_lambda"][0]]._suptitle.get_text() == "one mode"
