rule design:
    input:
        graph_json="results/graphs/{graph}.json",
    output:
        json="results/design/{graph}/{variant}.json",
    log:
        "logs/design/{graph}/{variant}.log",
    # among the longest jobs (30-45 s): started early, so that short ones fill the end
    priority: 30
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=60,
        mem_mb=2000,
    params:
        design=settings("design"),
        certification=settings("certification", tol=config["design"]["tol"]),
        search=settings("search"),
        bracket=settings("bracket"),
    script:
        "../../scripts/job.py"


rule design_table:
    input:
        designs=design_outputs(),
    output:
        tables_out=reported_table("results/tables/design", "design", "Gain design"),
        figures=design_figures(),
    log:
        "logs/design_table.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        style=config["figures"],
    script:
        "../../scripts/job.py"
