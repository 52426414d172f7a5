"""Stage ``simulate``: the exact sampled-data simulation of one graph and variant."""

from __future__ import annotations

from sdconsensus import io
from sdconsensus import simulate as sim_lib
from sdconsensus.stages import log


def simulate(*, graph_json, npz, simulation, graph, variant):
    import numpy as np

    s = simulation
    g = io.read_json(graph_json)
    rng = sim_lib.simulation_rng(s.seed, g["name"])
    x0, v0 = sim_lib.initial_conditions(rng, g["n"], s.x_range, s.v_range)
    h = sim_lib.sampling_intervals(rng, s.tau_bar, s.horizon, s.law, s.low, s.high)
    out = sim_lib.simulate(np.array(g["adjacency"], float), s.kp, s.kd, variant, x0, v0, h,
                           dense=s.dense)
    pi = np.array(g["pi"])
    io.write_npz(npz, dict(out.arrays(), pi=pi))
    dx = sim_lib.disagreement(out.x, pi)
    log.info("simulated %s/%s: %d intervals over %.3g s, final disagreement %.3e, "
             "consensus position %.6f", graph, variant, h.size, s.horizon,
             np.abs(dx[-1]).max(), float(out.x[-1] @ pi))
