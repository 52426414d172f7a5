# Helpers shared by the rules: the validated config, graph names, target lists.
import os
import shutil
import sys

# one BLAS thread per job: the jobs run in parallel and their matrices are tiny
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from sdconsensus.config import ConfigError, load_schema, validate_config
from sdconsensus import sweeps as sweeplib
from sdconsensus.graphs import slug

try:
    config = validate_config(
        config, load_schema(workflow.source_path("../schemas/config.schema.yaml"))
    )
except ConfigError as exc:
    sys.stderr.write(f"sdconsensus: {exc}\n")
    sys.exit(1)

#: graph output name (wildcard value) -> spec
GRAPHS = {slug(spec): spec for spec in config["graphs"]}
SIM_GRAPHS = [slug(spec) for spec in config["simulation"]["graphs"]]
VARIANTS = config["variants"]
METHODS = config["methods"]
CURVE_METHODS = config["curves"]["methods"]
FIG_EXT = ["pdf", "png"]
#: sweep name -> resolved sweep (lists), and -> {chunk name: chunk parameters}
SWEEPS = {name: sweeplib.resolve(sw, config) for name, sw in config["sweeps"].items()}
SWEEP_CHUNKS = {name: sweeplib.chunks(name, sw) for name, sw in SWEEPS.items()}


wildcard_constraints:
    graph="|".join(sorted(GRAPHS)) or "NONE",
    variant="full|position",
    method="printed|derived|lifted|polar",
    ext="pdf|png",
    sweep="|".join(sorted(SWEEPS)) or "NONE",
    chunk="[A-Za-z0-9_.-]+",
    kind="tau|gains|size",


def reported(stem, caption, category):
    """``stem.pdf`` and ``stem.png``, the PNG declared for the Snakemake report."""
    png = report(f"{stem}.png", caption=f"../report/{caption}.rst", category=category)
    return [f"{stem}.pdf", png]


def reported_table(stem, caption, category):
    """``stem.{csv,md,tex}``, the CSV declared for the Snakemake report."""
    csv = report(f"{stem}.csv", caption=f"../report/{caption}.rst", category=category)
    return [csv, f"{stem}.md", f"{stem}.tex"]


def graph_spec(wildcards):
    return GRAPHS[wildcards.graph]


def graph_sources(wildcards):
    """Files a graph is built from (an adjacency CSV), so editing one reruns it."""
    spec = GRAPHS[wildcards.graph]
    return [spec[5:]] if spec.startswith("file:") else []


def certificate_files(wildcards=None):
    return expand(
        "results/certificates/{graph}/{variant}_{method}.csv",
        graph=GRAPHS,
        variant=VARIANTS,
        method=METHODS,
    )


def bound_files(wildcards=None):
    return expand("results/bounds/{graph}/{variant}.csv", graph=GRAPHS, variant=VARIANTS)


def curve_graph_json(wildcards):
    return f"results/graphs/{slug(config['curves']['graph'])}.json"


def curve_title_lambda():
    c = config["curves"]
    return (
        rf"Certified rate of one mode, $k_p = {c['kp']:g}$, $k_d = {c['kd']:g}$, "
        rf"$\bar\tau = {c['tau_bar']:g}$ s"
    )


def curve_title_tau():
    c = config["curves"]
    return (
        rf"Certified network rate, graph {c['graph']}, $k_p = {c['kp']:g}$, "
        rf"$k_d = {c['kd']:g}$"
    )


def worst_sequence_search():
    """How the Monte Carlo's worst-sequence law finds its sequence: as the bounds do."""
    b = config["bounds"]
    return dict(
        n_grid=b["n_grid"],
        sequence_length=b["sequence_length"],
        sequence_grid=b["sequence_grid"],
        search_length=b["search_length"],
        search_starts=b["search_starts"],
        seed=b["search_seed"],
        h_min=config["h_min"],
    )


def first_simulation(variant):
    """The first simulated graph's run of ``variant`` (the consensus-value check)."""
    return f"results/simulations/{SIM_GRAPHS[0]}/{variant}.npz" if SIM_GRAPHS else []


#: figures and generated tables of the replication report
REPORT_FIGURES = [
    "alpha_vs_tau_bar",
    "alpha_vs_lambda",
    "brackets",
    "fig1_paper",
    "fig2_paper",
    "fig3_paper",
    "decay",
    "beta",
]
REPORT_TABLES = ["certificates", "modes", "consensus", "claims"]


def figure_files():
    out = expand("results/figures/graph_{graph}.{ext}", graph=GRAPHS, ext=FIG_EXT)
    out += expand(
        "results/figures/fig{n}_{graph}.{ext}", n=[1, 2, 3], graph=SIM_GRAPHS, ext=FIG_EXT
    )
    out += expand(
        "results/figures/{name}.{ext}",
        name=["alpha_vs_lambda", "alpha_vs_tau_bar", "brackets"],
        ext=FIG_EXT,
    )
    return out


def sweep_chunk_files(wildcards):
    return expand(
        "results/sweeps/{sweep}/{chunk}.csv",
        sweep=wildcards.sweep,
        chunk=SWEEP_CHUNKS[wildcards.sweep],
    )


def sweep_outputs():
    out = expand("results/sweeps/{sweep}.csv", sweep=SWEEPS)
    for name, sw in SWEEPS.items():
        out += expand(
            "results/figures/sweep_{sweep}_{kind}.{ext}",
            sweep=name,
            kind=sweeplib.figure_kinds(sw),
            ext=FIG_EXT,
        )
    return out


def table_files():
    names = ["modes", "certificates"]
    if SIM_GRAPHS:
        names += ["decay", "consensus", "claims"]
    return expand("results/tables/{name}.{ext}", name=names, ext=["csv", "md", "tex"])


def evidence_figures():
    if not SIM_GRAPHS:
        return []
    return expand("results/figures/{name}.{ext}", name=["decay", "beta"], ext=FIG_EXT)


#: the report needs latexmk and the paper's example among the simulated graphs
REPORT = (
    "paper" in SIM_GRAPHS and "paper" in GRAPHS and {"printed", "derived", "lifted"} <= set(METHODS)
)
HAVE_LATEXMK = shutil.which("latexmk") is not None


def report_targets():
    return ["results/paper/replication.pdf"] if REPORT and HAVE_LATEXMK else []


def all_targets():
    return table_files() + figure_files() + evidence_figures() + sweep_outputs() + report_targets()
