"""Stage ``figures``: the paper's three two-panel figures for one simulated graph."""

from __future__ import annotations

from sdconsensus import io
from sdconsensus.stages import log


def state_figures(*, full, position, fig1, fig2, fig3, spec, style, graph):
    from sdconsensus.output import figures  # matplotlib only in the jobs that draw

    f, p = io.read_npz(full), io.read_npz(position)
    figures.states_figure(f, f"Full protocol: positions and velocities sent ({spec})", fig1,
                          style)
    figures.held_figure(f, f"Held samples sent to neighbours, full protocol ({spec})", fig2,
                        style)
    figures.states_figure(p, f"Position-only protocol B' ({spec})", fig3, style)
    log.info("figures 1-3 of %s drawn", graph)


def variant_states_figure(*, npz, figure, spec, style, graph, variant):
    """Positions and velocities of one variant (the self-sampled protocol's figure)."""
    from sdconsensus.modes import variant_label
    from sdconsensus.output import figures

    sim = io.read_npz(npz)
    figures.states_figure(sim, f"{variant_label(variant).capitalize()} protocol: own state "
                          f"sampled too ({spec})", figure, style)
    log.info("states figure of %s/%s drawn", graph, variant)
