"""Stage ``figures`` (sdconsensus.stages.figure_jobs): the paper's three state figures and
the self-sampled protocol's, drawn from stored simulations."""

import pytest

from sdconsensus.settings import SimulationSettings
from sdconsensus.stages import figure_jobs, graph_jobs, simulation_jobs


@pytest.fixture
def sims(tmp_path):
    graph_jobs.graph(sources=[], graph_json=str(tmp_path / "g.json"), spec="paper",
                     graph="paper")
    out = {}
    for variant in ("full", "position", "self_sampled_position"):
        out[variant] = str(tmp_path / f"{variant}.npz")
        simulation_jobs.simulate(graph_json=str(tmp_path / "g.json"), npz=out[variant],
                                 simulation=SimulationSettings(horizon=5.0, dense=4),
                                 graph="paper", variant=variant)
    return tmp_path, out


def _pair(d, stem):
    return [str(d / f"{stem}.pdf"), str(d / f"{stem}.png")]


def test_state_figures(sims, saved):
    d, npz = sims
    figs = {k: _pair(d, k) for k in ("fig1", "fig2", "fig3")}
    figure_jobs.state_figures(full=npz["full"], position=npz["position"], **figs,
                              spec="paper", style={"dpi": 40}, graph="paper")
    assert set(saved) == {p for pair in figs.values() for p in pair}
    titles = [saved[figs[k][0]]._suptitle.get_text() for k in ("fig1", "fig2", "fig3")]
    for title, start in zip(titles, ("Full protocol: positions and velocities sent (paper)",
                                     "Held samples sent to neighbours, full protocol (paper)",
                                     "Position-only protocol B' (paper)"), strict=True):
        assert title.startswith(start)


def test_variant_states_figure(sims, saved):
    d, npz = sims
    fig = _pair(d, "self")
    figure_jobs.variant_states_figure(npz=npz["self_sampled_position"], figure=fig,
                                      spec="paper", style={"dpi": 40}, graph="paper",
                                      variant="self_sampled_position")
    assert set(saved) == set(fig)
    assert "own state sampled too (paper)" in saved[fig[0]]._suptitle.get_text()
