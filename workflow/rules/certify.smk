rule certify:
    input:
        graph_json="results/graphs/{graph}.json",
    output:
        tables=expand("results/certificates/{{graph}}/{{variant}}_{method}.csv", method=METHODS),
    log:
        "logs/certify/{graph}/{variant}.log",
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=30,
        mem_mb=1000,
    params:
        kp=config["kp"],
        kd=config["kd"],
        tau_bar=config["tau_bar"],
        methods=METHODS,
        certification=settings("certification"),
    script:
        "../../scripts/job.py"
