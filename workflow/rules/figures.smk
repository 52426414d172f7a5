rule state_figures:
    input:
        full="results/simulations/{graph}/full.npz",
        position="results/simulations/{graph}/position.npz",
    output:
        fig1=reported("results/figures/fig1_{graph}", "fig1", "Figures of the paper"),
        fig2=reported("results/figures/fig2_{graph}", "fig2", "Figures of the paper"),
        fig3=reported("results/figures/fig3_{graph}", "fig3", "Figures of the paper"),
    log:
        "logs/figures/{graph}.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        spec=graph_spec,
        style=config["figures"],
    script:
        "../../scripts/job.py"


rule variant_states_figure:
    input:
        npz="results/simulations/{graph}/{variant}.npz",
    output:
        figure=reported(
            "results/figures/states_{variant}_{graph}", "states_variant", "Self-sampled protocol"
        ),
    log:
        "logs/figures/states_{variant}_{graph}.log",
    conda:
        "../envs/sdconsensus.yaml"
    params:
        spec=graph_spec,
        style=config["figures"],
    script:
        "../../scripts/job.py"
