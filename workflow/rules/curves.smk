rule curve_lambda:
    output:
        tables=expand("results/curves/lambda_{{variant}}_{method}.csv", method=CURVE_METHODS),
    log:
        "logs/curves/lambda_{variant}.log",
    # the curves' chain (certificates, bounds, brackets, their table and figures) ends at
    # the report: ahead of the short jobs, so that it does not end the run alone
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=30,
        mem_mb=1000,
    params:
        kp=config["curves"]["kp"],
        kd=config["curves"]["kd"],
        tau_bar=config["curves"]["tau_bar"],
        points=config["curves"]["lambda_points"],
        methods=CURVE_METHODS,
        certification=settings("certification", tol=config["curves"]["tol"]),
    script:
        "../../scripts/job.py"


rule curve_tau:
    input:
        graph_json=curve_graph_json,
    output:
        tables=expand("results/curves/tau_{{variant}}_{method}.csv", method=CURVE_METHODS),
    log:
        "logs/curves/tau_{variant}.log",
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=30,
        mem_mb=1000,
    params:
        kp=config["curves"]["kp"],
        kd=config["curves"]["kd"],
        tau_bars=config["curves"]["tau_bars"],
        methods=CURVE_METHODS,
        certification=settings("certification", tol=config["curves"]["tol"]),
        n_grid=config["bounds"]["n_grid"],
    script:
        "../../scripts/job.py"


rule curve_bounds:
    input:
        graph_json=curve_graph_json,
    output:
        lam="results/curves/lambda_{variant}_bound.csv",
        tau="results/curves/tau_{variant}_bound.csv",
    log:
        "logs/curves/bounds_{variant}.log",
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    params:
        kp=config["curves"]["kp"],
        kd=config["curves"]["kd"],
        tau_bar=config["curves"]["tau_bar"],
        tau_bars=config["curves"]["tau_bars"],
        points=config["curves"]["lambda_points"],
        search=settings(
            "search",
            search_length=config["curves"]["search_length"],
            search_starts=config["curves"]["search_starts"],
        ),
    script:
        "../../scripts/job.py"


rule curve_brackets_lambda:
    input:
        certs=expand("results/curves/lambda_{{variant}}_{method}.csv", method=CURVE_METHODS),
        bound="results/curves/lambda_{variant}_bound.csv",
    output:
        table="results/curves/brackets_lambda_{variant}.csv",
    log:
        "logs/curves/brackets_lambda_{variant}.log",
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=60,
        mem_mb=1000,
    params:
        kp=config["curves"]["kp"],
        kd=config["curves"]["kd"],
        tau_bar=config["curves"]["tau_bar"],
        bracket=settings("bracket"),
        certification=settings("certification", tol=config["curves"]["tol"]),
        search=settings(
            "search",
            search_length=config["curves"]["search_length"],
            search_starts=config["curves"]["search_starts"],
        ),
    script:
        "../../scripts/job.py"


rule curve_brackets_tau:
    input:
        graph_json=curve_graph_json,
        certs=expand("results/curves/tau_{{variant}}_{method}.csv", method=CURVE_METHODS),
        bound="results/curves/tau_{variant}_bound.csv",
    output:
        table="results/curves/brackets_tau_{variant}.csv",
    log:
        "logs/curves/brackets_tau_{variant}.log",
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    resources:
        runtime=60,
        mem_mb=1000,
    params:
        graph=config["curves"]["graph"],
        kp=config["curves"]["kp"],
        kd=config["curves"]["kd"],
        bracket=settings("bracket"),
        certification=settings("certification", tol=config["curves"]["tol"]),
        search=settings(
            "search",
            search_length=config["curves"]["search_length"],
            search_starts=config["curves"]["search_starts"],
        ),
    script:
        "../../scripts/job.py"


rule curve_brackets_table:
    input:
        tables=expand(
            "results/curves/brackets_{curve}_{variant}.csv",
            curve=["lambda", "tau"],
            variant=VARIANTS,
        ),
    output:
        table="results/curves/brackets.csv",
    log:
        "logs/curves/brackets.log",
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    script:
        "../../scripts/job.py"


rule curve_figures:
    input:
        bracket_table="results/curves/brackets.csv",
        lam=expand(
            "results/curves/lambda_{variant}_{method}.csv", variant=VARIANTS, method=CURVE_METHODS
        ),
        lam_bound=expand("results/curves/lambda_{variant}_bound.csv", variant=VARIANTS),
        tau=expand(
            "results/curves/tau_{variant}_{method}.csv", variant=VARIANTS, method=CURVE_METHODS
        ),
        tau_bound=expand("results/curves/tau_{variant}_bound.csv", variant=VARIANTS),
    output:
        alpha_vs_lambda=reported("results/figures/alpha_vs_lambda", "curves", "Certificates"),
        alpha_vs_tau_bar=reported("results/figures/alpha_vs_tau_bar", "curves", "Certificates"),
        brackets=reported("results/figures/brackets", "brackets_figure", "Certificates"),
    log:
        "logs/curves/figures.log",
    priority: 10
    conda:
        "../envs/sdconsensus.yaml"
    params:
        title_lambda=curve_title_lambda(),
        title_tau=curve_title_tau(),
        style=config["figures"],
    script:
        "../../scripts/job.py"
