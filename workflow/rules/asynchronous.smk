rule asynchronous:
    input:
        graph_json="results/graphs/{graph}.json",
    output:
        table="results/asynchronous/{graph}/{variant}.csv",
        json="results/asynchronous/{graph}/{variant}.json",
        npz="results/asynchronous/{graph}/{variant}.npz",
    log:
        "logs/asynchronous/{graph}/{variant}.log",
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=30,
        mem_mb=2000,
    params:
        asynchronous=settings("asynchronous"),
    script:
        "../../scripts/job.py"


rule asynchronous_table:
    input:
        tables=async_outputs("csv"),
        records=async_outputs("json"),
        npz=async_outputs("npz"),
        certificates="results/tables/certificates.csv",
    output:
        tables_out=reported_table(
            "results/tables/asynchronous", "asynchronous", "Asynchronous exchange"
        ),
        decay_figure=reported("results/figures/async_decay", "async_decay", "Asynchronous exchange"),
        states_figures=async_state_figures(),
    log:
        "logs/asynchronous_table.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        style=config["figures"],
    script:
        "../../scripts/job.py"
