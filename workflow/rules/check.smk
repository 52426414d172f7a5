rule check:
    input:
        certificates="results/tables/certificates.csv",
        modes="results/tables/modes.csv",
        expected_certificates=config["check"]["expected_certificates"],
        expected_modes=config["check"]["expected_modes"],
    output:
        report="results/checks/bounds.txt",
    log:
        "logs/check.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        atol=config["check"]["atol"],
    script:
        "../../scripts/job.py"
