rule bounds:
    input:
        graph_json="results/graphs/{graph}.json",
    output:
        table="results/bounds/{graph}/{variant}.csv",
    log:
        "logs/bounds/{graph}/{variant}.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        kp=config["kp"],
        kd=config["kd"],
        tau_bar=config["tau_bar"],
        search=settings("search"),
    script:
        "../../scripts/job.py"
