rule graph:
    input:
        sources=graph_sources,
    output:
        graph_json="results/graphs/{graph}.json",
    log:
        "logs/graph/{graph}.log",
    # under a second, and most jobs wait for it (certificates, bounds, curves, design,
    # simulations): first, ahead of the long jobs that need no graph
    priority: 60
    conda:
        "../envs/sdconsensus.yaml"
    params:
        spec=graph_spec,
    script:
        "../../scripts/job.py"


rule graph_figure:
    input:
        graph_json="results/graphs/{graph}.json",
    output:
        pdf="results/figures/graph_{graph}.pdf",
        png=report(
            "results/figures/graph_{graph}.png",
            caption="../report/graph.rst",
            category="Graphs",
        ),
    log:
        "logs/graph/{graph}_figure.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        style=config["figures"],
    script:
        "../../scripts/job.py"
