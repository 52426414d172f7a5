rule asynchronous:
    input:
        graph_json="results/graphs/{graph}.json",
    output:
        table="results/asynchronous/{graph}/{variant}.csv",
        json="results/asynchronous/{graph}/{variant}.json",
        npz="results/asynchronous/{graph}/{variant}.npz",
    log:
        "logs/asynchronous/{graph}/{variant}.log",
    # among the longest jobs (the position protocol 15-30 s): started early, so that short
    # ones fill the end
    priority: 30
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=30,
        mem_mb=2000,
    params:
        # the full protocol's certificate with a minimum interval has its own jobs
        asynchronous=settings(
            "asynchronous", drop=("clocked_degree", "clocked_pieces", "clocked_tol")
        ),
    script:
        "../../scripts/job.py"


rule asynchronous_bracket:
    output:
        bracket="results/asynchronous/brackets/{bgraph}/{variant}.json",
    log:
        "logs/asynchronous/brackets/{bgraph}/{variant}.log",
    wildcard_constraints:
        bgraph="|".join(sorted(BRACKET_GRAPHS)) or "NONE",
    # the clocked certificate waits for the full protocol's bracket
    priority: 40
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=10,
        mem_mb=1000,
    params:
        # the search's own settings only: the Monte Carlo's keys (laws, runs, horizon) and
        # the certificate's do not rerun it
        asynchronous=settings(
            "asynchronous",
            only=(
                "seed",
                "kp",
                "kd",
                "bound_starts",
                "search_budget",
                "search_h_floor",
                "bracket_tau_bars",
                "bracket_h_min",
            ),
        ),
        spec=lambda wildcards: BRACKET_GRAPHS[wildcards.bgraph],
    script:
        "../../scripts/job.py"


rule asynchronous_clocked:
    input:
        bracket="results/asynchronous/brackets/{bgraph}/full.json",
    output:
        clocked=CLOCKED_JOB_OUTPUTS,
    log:
        "logs/asynchronous/clocked/{bgraph}.log",
    wildcard_constraints:
        bgraph="|".join(sorted(CLOCKED_GRAPHS)) or "NONE",
    # the longest job of the default pipeline (a minute): started as soon as its bracket
    # is there, so that it does not run alone at the end
    priority: 50
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=30,
        mem_mb=2000,
    params:
        asynchronous=settings(
            "asynchronous",
            only=(
                "kp",
                "kd",
                "tau_bar",
                "certify_max_agents",
                "clocked_degree",
                "clocked_pieces",
                "clocked_tol",
            ),
        ),
        spec=lambda wildcards: BRACKET_GRAPHS[wildcards.bgraph],
        # one value per output, in its order
        min_interval=list(CLOCKED_H_MIN.values()),
    script:
        "../../scripts/job.py"


rule asynchronous_table:
    input:
        tables=async_outputs("csv"),
        records=async_outputs("json"),
        npz=async_outputs("npz"),
        certificates="results/tables/certificates.csv",
        brackets=BRACKET_OUTPUTS,
        clocked=CLOCKED_OUTPUTS,
    output:
        tables_out=reported_table(
            "results/tables/asynchronous", "asynchronous", "Asynchronous exchange"
        ),
        decay_figure=reported("results/figures/async_decay", "async_decay", "Asynchronous exchange"),
        states_figures=async_state_figures(),
        brackets_out=reported_table(
            "results/tables/asynchronous_brackets", "async_brackets", "Asynchronous exchange"
        ),
        bracket_figure=reported(
            "results/figures/async_bracket", "async_bracket_figure", "Asynchronous exchange"
        ),
    log:
        "logs/asynchronous_table.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        style=config["figures"],
    script:
        "../../scripts/job.py"
