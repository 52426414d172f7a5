"""Stage ``asynchronous`` (sdconsensus.stages.async_jobs): the asynchronous experiment of one
graph and variant (runs, slowest schedule, certificate when attempted, one dense run for the
figure), and the asynchronous table and figures."""

import numpy as np
import pandas as pd
import pytest
from helpers import table_paths

from sdconsensus import io
from sdconsensus.asynchronous import async_monte_carlo, async_upper_bound
from sdconsensus.settings import AsyncSettings
from sdconsensus.stages import async_jobs, graph_jobs

#: one short run per law, the schedule search without extra starts, no certificate: the
#: job's files, not the experiment (tests/asynchronous/test_experiment.py), are under test
SETTINGS = AsyncSettings(laws=("uniform", "fast"), runs=1, horizon=10.0, bound_starts=0,
                         certify=False, search_budget=40, bracket_tau_bars=(0.5, 1.0),
                         bracket_h_min=(0.0, 0.2))


def test_experiment_files_and_table(tmp_path, saved, monkeypatch):
    from sdconsensus.output import async_figures

    # the bracket figure is drawn by its own module: record what it saves, as `saved` does
    monkeypatch.setattr(async_figures, "save",
                        lambda fig, paths, dpi=150: saved.update({str(p): fig for p in paths}))
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="ring:4",
                     graph="ring-4")
    out = {k: str(tmp_path / f"a.{k}") for k in ("csv", "json", "npz")}
    async_jobs.asynchronous(graph_json=str(tmp_path / "g.json"), table=out["csv"],
                            json=out["json"], npz=out["npz"], asynchronous=SETTINGS,
                            graph="ring-4", variant="position")
    runs = pd.read_csv(out["csv"])
    rec = io.read_json(out["json"])
    adj = np.array(io.read_json(tmp_path / "g.json")["adjacency"], float)
    # the stored runs and schedule are the library's, seeded the same way
    assert list(runs["law"]) == ["uniform", "fast"]
    mc = async_monte_carlo(adj, "position", SETTINGS, spec="ring:4")
    np.testing.assert_allclose(runs["rate"], [r["rate"] for r in mc], rtol=1e-12)
    slowest = async_upper_bound(adj, 1.0, 2.0, "position", 1.0, np.random.default_rng(
        [SETTINGS.seed, 1]), starts=0, key="disagreement_rate", budget=SETTINGS.search_budget,
        h_floor=SETTINGS.search_h_floor)
    assert rec["slowest_schedule_rate"] == pytest.approx(slowest["rate"])
    assert rec["certified"] is None and rec["certified_attempted"] is False
    assert rec["empirical_min"] == pytest.approx(runs["rate"].min())
    sim = io.read_npz(out["npz"])
    assert sim["x"].shape[1] == 4 and sim["t"][-1] == pytest.approx(10.0)

    certs = tmp_path / "certs.csv"
    pd.DataFrame(dict(graph=["ring:4"], kp=[1.0], kd=[2.0], tau_bar=[1.0],
                      variant=["position"], best_alpha=[0.3], upper_bound=[0.4])).to_csv(
        certs, index=False)
    tables_out = table_paths(tmp_path, "asynchronous")
    decay_fig = [str(tmp_path / "d.pdf"), str(tmp_path / "d.png")]
    states = [str(tmp_path / "s.pdf"), str(tmp_path / "s.png")]
    brackets = {v: str(tmp_path / f"b_{v}.json") for v in ("full", "position")}
    for v, path in brackets.items():
        async_jobs.asynchronous_bracket(bracket=path, asynchronous=SETTINGS, spec="ring:4",
                                        bgraph="ring-4", variant=v)
    brackets_out = table_paths(tmp_path, "asynchronous_brackets")
    bracket_fig = [str(tmp_path / "b.pdf"), str(tmp_path / "b.png")]
    # a certificate of the position protocol at tau_bar = 1, as the experiment writes it
    rec_cert = dict(rec, certified=0.2, certified_attempted=True)
    io.write_json(out["json"], rec_cert)
    # the full protocol's certificate with h_min = 0.2 at the experiment's tau_bar (§3b),
    # below the bracket's slowest schedule there
    # (one job for every h_min, one output each: here 0.2, and 1.0, which the bracket
    # has no schedule for)
    clocked = str(tmp_path / "c.json")
    clocked_1 = str(tmp_path / "c1.json")
    async_jobs.asynchronous_clocked(bracket=brackets["full"], clocked=[clocked, clocked_1],
                                    asynchronous=SETTINGS.replace(clocked_degree=4,
                                                                  clocked_pieces=1,
                                                                  clocked_tol=5e-3),
                                    spec="ring:4", min_interval=[0.2, 1.0], bgraph="ring-4")
    crec, crec_1 = io.read_json(clocked), io.read_json(clocked_1)
    ups = {r["h_min"]: r["upper"] for r in io.read_json(brackets["full"])["rows"]
           if r["tau_bar"] == 1.0}
    assert crec["attempted"] and crec["upper"] == ups[0.2] and 0 < crec["certified"] < ups[0.2]
    assert crec["checked"] > 0 and crec["solver_failures"] == 0
    assert 1.0 not in ups and crec_1["h_min"] == 1.0 and crec_1["upper"] is None
    assert not crec_1["attempted"] and "no positive rate" in crec_1["reason"]
    with pytest.raises(ValueError, match="2 outputs for 1 values"):
        async_jobs.asynchronous_clocked(bracket=brackets["full"], clocked=[clocked, clocked_1],
                                        asynchronous=SETTINGS, spec="ring:4",
                                        min_interval=[0.2], bgraph="ring-4")
    async_jobs.asynchronous_table(tables=[out["csv"]], records=[out["json"]], npz=[out["npz"]],
                                  certificates=str(certs), brackets=list(brackets.values()),
                                  clocked=[clocked], tables_out=tables_out, decay_figure=decay_fig,
                                  states_figures=states, brackets_out=brackets_out,
                                  bracket_figure=bracket_fig, style={"dpi": 40})
    b = pd.read_csv(brackets_out[0])
    assert list(b.columns[:9]) == ["graph", "variant", "tau_bar", "h_min", "lower",
                                   "lower_method", "upper", "width", "worst_schedule"]
    assert len(b) == 2 * 4  # per variant, every (tau_bar, h_min) with h_min <= tau_bar
    full = b[b["variant"] == "full"].set_index(["tau_bar", "h_min"])
    assert full.loc[(1.0, 0.2), "lower"] == pytest.approx(crec["certified"], rel=1e-5)
    assert "3b" in full.loc[(1.0, 0.2), "lower_method"]
    assert full.loc[[(0.5, 0.0), (1.0, 0.0)], "lower_method"].str.contains(r"5\(b\)").all()
    assert full.loc[(0.5, 0.2), "lower_method"].startswith("not computed")
    assert full.loc[[(0.5, 0.0), (0.5, 0.2), (1.0, 0.0)], "lower"].isna().all()
    pos = b[(b["variant"] == "position") & (b["tau_bar"] == 1.0)]
    assert (pos["lower"] == 0.2).all() and (pos["width"] > 0).all()
    assert pos["lower_method"].str.contains(r"\[h_min, tau_bar\]").all()
    assert b[(b["variant"] == "position") & (b["tau_bar"] == 0.5)]["lower"].isna().all()
    # the bracket record's upper sides are the library's sweep, seeded as the job says
    brec = io.read_json(brackets["position"])
    assert [r["h_min"] for r in brec["rows"]] == [0.2, 0.0, 0.2, 0.0]
    assert set(saved) == set(decay_fig + states + bracket_fig)
    row = pd.read_csv(tables_out[0]).iloc[0]
    assert row["runs"] == 2 and row["sync_best"] == 0.3
    assert row["empirical_min"] == pytest.approx(runs["rate"].min())
    assert "graph ring:4" in saved[states[0]]._suptitle.get_text()
