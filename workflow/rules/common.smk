# Helpers shared by the rules: the validated config, graph names, target lists.
import os
import re
import shutil
import sys

# one BLAS thread per job: the jobs run in parallel and their matrices are tiny
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

# with --sdm conda the jobs run in workflow/envs/sdconsensus.yaml, which pins the
# dependencies but not this package: the jobs import it from the checkout's src/
try:
    from snakemake.settings.types import DeploymentMethod

    if DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method:
        _src, _path = os.path.join(workflow.basedir, "src"), "PYTHON" + "PATH"
        _old = [p for p in os.environ.get(_path, "").split(os.pathsep) if p]
        # an optional variable, set here for the jobs (not one the user must define)
        os.environ[_path] = os.pathsep.join([_src] + _old)
except (ImportError, AttributeError):  # an older Snakemake: nothing to adjust
    pass

from sdconsensus.config import ConfigError, load_schema, validate_config
from sdconsensus import provenance as provlib
from sdconsensus.analysis import sweeps as sweeplib
from sdconsensus.graphs import check_spec as _check_spec, slug
from sdconsensus.modes import SELF_SAMPLED_VARIANTS, VARIANTS as ALL_VARIANTS
from sdconsensus.settings import BY_NAME as SETTINGS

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
#: the self-sampled variants configured (each gets its own two-panel states figure)
SELF_SAMPLED = [v for v in VARIANTS if v in SELF_SAMPLED_VARIANTS]
METHODS = config["methods"]
CURVE_METHODS = config["curves"]["methods"]
FIG_EXT = ["pdf", "png"]
#: sweep name -> resolved sweep (lists), and -> {chunk name: chunk parameters}
SWEEPS = {name: sweeplib.resolve(sw, config) for name, sw in config["sweeps"].items()}
#: hash of the validated config (results/provenance.json and the article show it)
CONFIG_HASH = provlib.config_hash(config)
#: the checkout's commit now: a parameter of the provenance job, so a new commit reruns it
GIT_STATE = provlib.git_state(workflow.basedir)
SWEEP_CHUNKS = {name: sweeplib.chunks(name, sw) for name, sw in SWEEPS.items()}


wildcard_constraints:
    graph="|".join(sorted(GRAPHS)) or "NONE",
    variant="|".join(ALL_VARIANTS),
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


def settings(name, only=None, drop=(), **overrides):
    """The settings object ``name`` (sdconsensus.settings.BY_NAME) of the validated config,
    as the plain mapping a rule's ``params:`` compare; the job gets the object back.
    ``only`` keeps just the fields a job reads, ``drop`` leaves out fields it does not
    read (the others arrive at their defaults), so that editing a key the job does not
    use reruns nothing."""
    params = SETTINGS[name].from_config(config, **overrides).as_params()
    if only is not None:
        params = {k: params[k] for k in only}
    return {k: v for k, v in params.items() if k not in drop}


def paper_example():
    """The paper's example configuration (graph, gains, tau_bar), as the tables name it."""
    from sdconsensus.paper_facts import paper_facts

    ex = paper_facts()["example"]
    return dict(graph="paper", kp=float(ex["kp"]), kd=float(ex["kd"]), tau_bar=float(ex["tau_bar"]))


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
REPORT_TABLES = ["certificates", "modes", "consensus", "claims", "extensions"]


def report_extra_tables():
    """The tables of what goes beyond the original, where the config computes them."""
    out = []
    if SELF_SAMPLED and "paper" in GRAPHS:
        out.append("results/tables/protocols.csv")
    out += [t for t in async_targets() + design_targets() if t.endswith(".csv")]
    if async_targets():
        # the bracket table: the full protocol's certificates with a minimum interval
        out.append("results/tables/asynchronous_brackets.csv")
    return out


def report_extra_figures():
    """Their figures (PDF), as the article includes them."""
    out = []
    if SELF_SAMPLED and "paper" in GRAPHS:
        out.append("results/figures/protocols.pdf")
        out += [
            f"results/figures/states_{v}_paper.pdf" for v in SELF_SAMPLED if "paper" in SIM_GRAPHS
        ]
    if async_targets():
        out.append("results/figures/async_decay.pdf")
        out += [p for p in async_state_figures() if p.endswith(".pdf")]
    if design_targets():
        out += [p for p in design_figures() if p.endswith(".pdf")]
    return out


def report_settings():
    """The config values the article's text quotes (its generated macros)."""
    c, b, e, s = config["certify"], config["bounds"], config["evidence"], config["simulation"]
    return dict(
        tol=c["tol"],
        margin=c["margin"],
        lifted_cells=c["lifted_cells"],
        polar_order=c["polar_order"],
        soundness_tol=b["soundness_tol"],
        n_grid=b["n_grid"],
        sequence_length=b["sequence_length"],
        sequence_grid=b["sequence_grid"],
        search_length=b["search_length"],
        search_starts=b["search_starts"],
        evidence_runs=e["runs"],
        evidence_horizon=e["horizon"],
        simulation_horizon=s["horizon"],
        sampling_low=s["sampling"]["low"],
        sampling_high=s["sampling"]["high"],
        check_atol=config["check"]["atol"],
        curves_tol=config["curves"]["tol"],
        async_tol=config["asynchronous"]["tol"],
        design_tol=config["design"]["tol"],
        seed=config["seed"],
    )


def figure_files():
    out = expand("results/figures/graph_{graph}.{ext}", graph=GRAPHS, ext=FIG_EXT)
    out += expand(
        "results/figures/fig{n}_{graph}.{ext}", n=[1, 2, 3], graph=SIM_GRAPHS, ext=FIG_EXT
    )
    out += expand(
        "results/figures/states_{variant}_{graph}.{ext}",
        variant=SELF_SAMPLED,
        graph=SIM_GRAPHS,
        ext=FIG_EXT,
    )
    out += expand(
        "results/figures/{name}.{ext}",
        name=["alpha_vs_lambda", "alpha_vs_tau_bar", "brackets", "protocols"],
        ext=FIG_EXT,
    )
    return out


def sweep_chunk_files(wildcards):
    return expand(
        "results/sweeps/{sweep}/{chunk}.csv",
        sweep=wildcards.sweep,
        chunk=SWEEP_CHUNKS[wildcards.sweep],
    )


def sweep_bracket_files(wildcards):
    return expand(
        "results/sweeps/{sweep}/brackets/{chunk}.csv",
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
    names = ["modes", "certificates", "protocols"]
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
    return (
        ["results/provenance.json"]
        + table_files()
        + figure_files()
        + evidence_figures()
        + sweep_outputs()
        + async_targets()
        + design_targets()
        + report_targets()
    )


# -- beyond the paper: asynchronous exchange and gain design ----------------------------
ASYNC = config["asynchronous"]
ASYNC_GRAPHS = [slug(spec) for spec in ASYNC["graphs"]]
DESIGN = config["design"]
DESIGN_GRAPHS = [slug(spec) for spec in DESIGN["graphs"]]


def async_outputs(ext):
    return expand(
        "results/asynchronous/{graph}/{variant}.{ext}",
        graph=ASYNC_GRAPHS,
        variant=ASYNC["variants"],
        ext=ext,
    )


def async_state_figures():
    """``[pdf, png]`` per (graph, variant), the PNGs declared for the Snakemake report."""
    out = []
    for g in ASYNC_GRAPHS:
        for v in ASYNC["variants"]:
            out += reported(
                f"results/figures/async_states_{g}_{v}", "async_states", "Asynchronous exchange"
            )
    return out


def async_targets():
    if not ASYNC_GRAPHS or not ASYNC["variants"]:
        return []
    return ["results/tables/asynchronous.csv", "results/figures/async_decay.pdf"]


def design_outputs():
    return expand(
        "results/design/{graph}/{variant}.json",
        graph=DESIGN_GRAPHS,
        variant=DESIGN["variants"],
    )


def design_figures():
    """``[pdf, png]`` per (graph, variant), the PNGs declared for the Snakemake report."""
    out = []
    for g in DESIGN_GRAPHS:
        for v in DESIGN["variants"]:
            out += reported(f"results/figures/design_{g}_{v}", "design_figure", "Gain design")
    return out


def design_targets():
    if not DESIGN_GRAPHS or not DESIGN["variants"]:
        return []
    return ["results/tables/design.csv"]


# the asynchronous bracket's graphs: any spec (built by the job itself), not only those
# the paper pipeline certifies; refused here with one line if a spec is malformed
try:
    BRACKET_GRAPHS = {slug(_check_spec(g)): g for g in ASYNC["bracket_graphs"]}
except ValueError as exc:
    sys.stderr.write(f"sdconsensus: config key 'asynchronous.bracket_graphs': {exc}\n")
    sys.exit(1)

BRACKET_OUTPUTS = expand(
    "results/asynchronous/brackets/{bgraph}/{variant}.json",
    bgraph=BRACKET_GRAPHS,
    variant=ASYNC["variants"],
)

# the full protocol's certificate with a minimum broadcast interval (docs/asynchronous.md
# 3b): on the experiment's graphs that the bracket table also lists, at the experiment's
# tau_bar, for every bracket_h_min > 0; one job per graph, which compiles its programme
# once for all of them (about 15 s an h_min on six agents)
CLOCKED_GRAPHS = (
    [g for g in ASYNC_GRAPHS if g in BRACKET_GRAPHS and "full" in ASYNC["variants"]]
    if ASYNC["tau_bar"] in ASYNC["bracket_tau_bars"]
    else []
)
CLOCKED_H_MIN = {f"{h:g}": h for h in ASYNC["bracket_h_min"] if 0 < h <= ASYNC["tau_bar"]}
CLOCKED_OUTPUTS = expand(
    "results/asynchronous/clocked/{bgraph}/h{hmin}.json",
    bgraph=CLOCKED_GRAPHS,
    hmin=CLOCKED_H_MIN,
)
# one job's outputs (its graph a wildcard); a placeholder that nothing requests when no
# h_min > 0 is listed, so that the rule keeps its wildcard
CLOCKED_JOB_OUTPUTS = expand(
    "results/asynchronous/clocked/{{bgraph}}/h{hmin}.json", hmin=CLOCKED_H_MIN or ["NONE"]
)
