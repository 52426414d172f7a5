rule simulate:
    input:
        graph_json="results/graphs/{graph}.json",
    output:
        npz="results/simulations/{graph}/{variant}.npz",
    log:
        "logs/simulate/{graph}/{variant}.log",
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=10,
        mem_mb=2000,
    params:
        simulation=settings("simulation"),
    script:
        "../../scripts/job.py"
