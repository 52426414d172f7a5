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
        n_grid=config["bounds"]["n_grid"],
        sequence_length=config["bounds"]["sequence_length"],
        sequence_grid=config["bounds"]["sequence_grid"],
    script:
        "../../scripts/bounds.py"
