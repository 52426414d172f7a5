"""Stage ``curves`` (sdconsensus.stages.curve_jobs): certified α against λ and against τ̄,
the exact bounds along both, and the three figures drawn from them."""

import numpy as np
import pandas as pd
import pytest

from sdconsensus import families
from sdconsensus.analysis import bounds, refinement
from sdconsensus.modes import system_matrices
from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings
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
    curve_jobs.curve_lambda(tables=[paths["lam"]], kp=1.0, kd=2.0, tau_bar=1.0, points=3,
                            methods=["derived"], certification=CERT, variant="full")
    curve_jobs.curve_tau(graph_json=g, tables=[paths["tau"]], kp=1.0, kd=2.0,
                         tau_bars=[0.5, 1.0], methods=["derived"], certification=CERT,
                         n_grid=50, variant="full")
    curve_jobs.curve_bounds(graph_json=g, lam=paths["lam_bound"], tau=paths["tau_bound"],
                            kp=1.0, kd=2.0, tau_bar=1.0, tau_bars=[0.5, 1.0], points=3,
                            search=SEARCH, variant="full")
    # a wide target and a high floor: the brackets are only assembled here (the
    # refinement itself is tested in tests/analysis/test_refinement.py)
    wide = BracketSettings(target=0.5, min_rate=10.0)
    for curve in ("lambda", "tau"):
        paths[f"br_{curve}"] = str(tmp_path / f"brackets_{curve}.csv")
    curve_jobs.curve_brackets_lambda(certs=[paths["lam"]], bound=paths["lam_bound"],
                                     table=paths["br_lambda"], kp=1.0, kd=2.0, tau_bar=1.0,
                                     bracket=wide, certification=CERT, search=SEARCH,
                                     variant="full")
    curve_jobs.curve_brackets_tau(graph_json=g, certs=[paths["tau"]], bound=paths["tau_bound"],
                                  table=paths["br_tau"], graph="paper", kp=1.0, kd=2.0,
                                  bracket=wide, certification=CERT, search=SEARCH,
                                  variant="full")
    paths["brackets"] = str(tmp_path / "brackets.csv")
    curve_jobs.curve_brackets_table(tables=[paths["br_lambda"], paths["br_tau"]],
                                    table=paths["brackets"])
    return tmp_path, paths


def test_bracket_table(curves):
    _, paths = curves
    br = pd.read_csv(paths["brackets"], dtype={"worst_sequence": str})
    assert list(br.columns) == refinement.BRACKET_COLUMNS
    assert list(br["curve"]) == ["lambda"] * 3 + ["tau_bar"] * 2
    lam = pd.read_csv(paths["lam"])
    lb = pd.read_csv(paths["lam_bound"])
    part = br[br["curve"] == "lambda"]
    np.testing.assert_allclose(part["upper"], lb["upper_bound"])
    # the derived LMI is the only method here: it is each point's lower side
    np.testing.assert_array_equal(part["lower"].isna(), lam["alpha"].isna())
    ok = part["lower"].notna()
    np.testing.assert_allclose(part["lower"][ok], lam["alpha"][ok.to_numpy()])
    assert set(part["refined"]) <= {"no", "floor"}
    assert set(part.loc[part["lower"].isna(), "refined"]) == {"floor"}
    w = (part["upper"] - part["lower"]) / part["upper"]
    np.testing.assert_allclose(part["width"][ok], w[ok])
    tau = br[br["curve"] == "tau_bar"]
    assert list(tau["graph"]) == ["paper", "paper"] and list(tau["tau_bar"]) == [0.5, 1.0]
    # monotone in τ̄: the lower side does not rise, and never exceeds the upper side
    assert tau["lower"].iloc[0] >= tau["lower"].iloc[1]
    assert np.all(tau["lower"] <= tau["upper"])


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
                             bracket_table=paths["brackets"],
                             alpha_vs_lambda=out["alpha_vs_lambda"],
                             alpha_vs_tau_bar=out["alpha_vs_tau_bar"],
                             brackets=out["brackets"], title_lambda="one mode",
                             title_tau="the network", style={"dpi": 40})
    assert set(saved) == {p for pair in out.values() for p in pair}
    assert saved[out["alpha_vs_lambda"][0]]._suptitle.get_text() == "one mode"


def test_one_curve_job_writes_one_table_per_method(tmp_path):
    """A variant's curve job computes every method, each into its own table in the order
    of the methods, as a job per method would."""
    both = [str(tmp_path / f"{m}.csv") for m in ("lifted", "derived")]
    curve_jobs.curve_lambda(tables=both, kp=1.0, kd=2.0, tau_bar=1.0, points=2,
                            methods=["lifted", "derived"], certification=CERT,
                            variant="position")
    alone = str(tmp_path / "alone.csv")
    curve_jobs.curve_lambda(tables=[alone], kp=1.0, kd=2.0, tau_bar=1.0, points=2,
                            methods=["derived"], certification=CERT, variant="position")
    lifted, derived = (pd.read_csv(t) for t in both)
    assert set(lifted["method"]) == {"lifted"} and set(derived["method"]) == {"derived"}
    pd.testing.assert_frame_equal(derived, pd.read_csv(alone))
    assert (lifted["alpha"] >= derived["alpha"] - 1e-3).all()  # lifted certifies more
