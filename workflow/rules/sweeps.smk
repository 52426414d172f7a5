rule sweep_chunk:
    output:
        table="results/sweeps/{sweep}/{chunk}.csv",
        brackets="results/sweeps/{sweep}/brackets/{chunk}.csv",
    log:
        "logs/sweeps/{sweep}/{chunk}.log",
    # the gains map's chunks feed its figure and the report, the last jobs of the DAG:
    # ahead of the short jobs, so that the last of them does not end the run alone
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=60,
        mem_mb=2000,
    params:
        values=lambda wildcards: SWEEP_CHUNKS[wildcards.sweep][wildcards.chunk],
        certification=lambda wildcards: settings(
            "certification", tol=SWEEPS[wildcards.sweep]["tol"]
        ),
        search=settings("search"),
        # the refinement's target and budget; the paper point's own are the certificate
        # tables'
        bracket=settings(
            "bracket",
            only=(
                "soundness_tol",
                "target",
                "max_order",
                "min_rate",
                "search_length",
                "search_starts",
            ),
        ),
    script:
        "../../scripts/job.py"


rule sweep_aggregate:
    input:
        chunks=sweep_chunk_files,
        brackets=sweep_bracket_files,
    output:
        table="results/sweeps/{sweep}.csv",
    log:
        "logs/sweeps/{sweep}.log",
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    params:
        # the rows' consistency, judged again against a refined (lower) upper side
        bracket=settings("bracket", only=("soundness_tol",)),
    script:
        "../../scripts/job.py"


rule sweep_figure:
    input:
        table="results/sweeps/{sweep}.csv",
    output:
        figure=reported("results/figures/sweep_{sweep}_{kind}", "sweep", "Sweeps"),
    log:
        "logs/sweeps/{sweep}_{kind}_figure.log",
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    params:
        style=config["figures"],
    script:
        "../../scripts/job.py"
