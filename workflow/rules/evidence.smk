rule decay:
    input:
        graph_json="results/graphs/{graph}.json",
        bounds_table="results/bounds/{graph}/{variant}.csv",
    output:
        table="results/decay/{graph}/{variant}.csv",
    log:
        "logs/decay/{graph}/{variant}.log",
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=30,
        mem_mb=2000,
    params:
        evidence=settings("evidence"),
        search=settings("search"),
    script:
        "../../scripts/job.py"


rule decay_table:
    input:
        decay=expand(
            "results/decay/{graph}/{variant}.csv",
            graph=SIM_GRAPHS,
            variant=VARIANTS,
        ),
        certificates="results/tables/certificates.csv",
    output:
        tables_out=reported_table("results/tables/decay", "decay", "Evidence"),
        figure=reported("results/figures/decay", "decay", "Evidence"),
    log:
        "logs/decay_table.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        style=config["figures"],
    script:
        "../../scripts/job.py"


rule consensus_value:
    input:
        sims=[first_simulation(v) for v in VARIANTS],
    output:
        tables_out=reported_table("results/tables/consensus", "consensus", "Evidence"),
        figure=reported("results/figures/beta", "consensus", "Evidence"),
    log:
        "logs/consensus_value.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        kp=config["simulation"]["kp"],
        kd=config["simulation"]["kd"],
        tau_bar=config["simulation"]["tau_bar"],
        variants=VARIANTS,
        style=config["figures"],
    script:
        "../../scripts/job.py"


rule claims:
    input:
        certificates="results/tables/certificates.csv",
        modes="results/tables/modes.csv",
        decay="results/tables/decay.csv",
    output:
        tables_out=reported_table("results/tables/claims", "claims", "Claims audit"),
    log:
        "logs/claims.log",
    conda:
        "../envs/sdconsensus.yaml"
    script:
        "../../scripts/job.py"
