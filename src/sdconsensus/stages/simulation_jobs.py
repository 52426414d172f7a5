"""Stage ``simulate``: the exact sampled-data simulation of one graph and variant."""

from __future__ import annotations

from sdconsensus import io
from sdconsensus import simulate as sim_lib
from sdconsensus.stages import log


def simulate(*, graph_json, npz, sim, seed, graph, variant):
    import numpy as np

    g = io.read_json(graph_json)
    rng = sim_lib.simulation_rng(seed, g["name"])
    x0, v0 = sim_lib.initial_conditions(rng, g["n"], sim["initial"]["x"], sim["initial"]["v"])
    samp = sim["sampling"]
    h = sim_lib.sampling_intervals(rng, sim["tau_bar"], sim["horizon"], samp["law"],
                                   samp.get("low"), samp.get("high"))
    out = sim_lib.simulate(np.array(g["adjacency"], float), sim["kp"], sim["kd"], variant,
                           x0, v0, h, dense=sim["dense"])
    pi = np.array(g["pi"])
    io.write_npz(npz, dict(out.arrays(), pi=pi))
    dx = sim_lib.disagreement(out.x, pi)
    log.info("simulated %s/%s: %d intervals over %.3g s, final disagreement %.3e, "
             "consensus position %.6f", graph, variant, h.size, sim["horizon"],
             np.abs(dx[-1]).max(), float(out.x[-1] @ pi))
