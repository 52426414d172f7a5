rule tables:
    input:
        certificates=certificate_files,
        bounds=bound_files,
    output:
        modes=reported_table("results/tables/modes", "tables", "Certificates"),
        network=reported_table("results/tables/certificates", "tables", "Certificates"),
        brackets=reported_table("results/tables/brackets", "brackets", "Certificates"),
    log:
        "logs/tables.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        bracket=settings("bracket"),
        certification=settings("certification"),
        search=settings("search"),
    script:
        "../../scripts/job.py"


rule protocols:
    input:
        certificates="results/tables/certificates.csv",
    output:
        tables_out=reported_table("results/tables/protocols", "protocols", "Self-sampled protocol"),
        figure=reported("results/figures/protocols", "protocols", "Self-sampled protocol"),
    log:
        "logs/protocols.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        style=config["figures"],
        example=paper_example(),
    script:
        "../../scripts/job.py"
