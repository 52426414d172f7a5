"""Stage ``graphs``: the graph's data, and its drawing."""

from __future__ import annotations

from sdconsensus import graphs, io
from sdconsensus.stages import log


def graph(*, sources, graph_json, spec, graph):
    """Adjacency, degrees, W, spectrum and π of one graph (``sources``: a CSV it reads)."""
    rec = graphs.record(spec)
    io.write_json(graph_json, rec)
    log.info("graph %s (%s): %d nodes, %d edges, lambda_2 = %.6f, lambda_n = %.6f", spec,
             graph, rec["n"], rec["edges"], rec["eigenvalues"][1], rec["eigenvalues"][-1])


def graph_figure(*, graph_json, pdf, png, style, graph):
    import numpy as np

    from sdconsensus.output import figures  # matplotlib only in the jobs that draw

    rec = io.read_json(graph_json)
    figures.graph_figure(np.array(rec["adjacency"]), f"graph {rec['name']} (n = {rec['n']})",
                         [pdf, png], style=style)
    log.info("drew graph %s", graph)
