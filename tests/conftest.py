"""Fixtures shared by several test modules, and the order in which the suite starts.

Expensive results that several modules check are computed once per pytest-xdist worker
(session scope); the tests that use one carry the same ``xdist_group`` mark, so that
``--dist loadgroup`` (pyproject.toml) runs them on one worker and the result is computed
once in all.
"""

import copy
import os
import pathlib

# one BLAS thread per process (see sdconsensus/__init__.py), set before numpy is imported
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402  (after the thread settings)
import pytest  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: test modules that take longest, longest first: they start first, so that the short
#: tests fill the other worker meanwhile and none of the long ones is left for the end
LONGEST_FIRST = (
    "workflow/test_robustness.py",
    "cli/test_cli.py",
    "families/test_intervals.py",
    "asynchronous/test_functional.py",
    "workflow/test_pipeline.py",
    "analysis/test_design.py",
    "workflow/test_workflow.py",
    "cli/test_commands.py",
)


def _module_path(item):
    return pathlib.Path(str(item.path)).resolve().relative_to(ROOT / "tests").as_posix()


def pytest_collection_modifyitems(config, items):
    """Start the longest tests first (a stable sort: the order within a module stays), and
    keep the tests of a module-scoped fixture on one worker.

    ``--dist loadgroup`` sends every test without an ``xdist_group`` mark on its own; a test
    that uses a fixture of module scope gets its module's group here, so that the fixture is
    computed once rather than once per worker.
    """
    for item in items:
        if item.get_closest_marker("xdist_group"):
            continue
        defs = getattr(item, "_fixtureinfo", None)
        scopes = {d[-1].scope for d in (defs.name2fixturedefs.values() if defs else ()) if d}
        if "module" in scopes:
            item.add_marker(pytest.mark.xdist_group(_module_path(item)))

    def rank(item):
        path = _module_path(item)
        return LONGEST_FIRST.index(path) if path in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def schema(root):
    """The config schema, with the settings objects' defaults filled in."""
    from sdconsensus.config import load_schema

    return load_schema(root / "workflow/schemas/config.schema.yaml")


@pytest.fixture(scope="session")
def shipped_config(root):
    """``config.yaml`` as shipped (not validated)."""
    import yaml

    return yaml.safe_load((root / "config.yaml").read_text())


# -- the paper's tables, as the pipeline's jobs write them ---------------------------------
PAPER_TABLE_METHODS = ("printed", "derived", "lifted", "polar")


@pytest.fixture(scope="session")
def paper_tables(tmp_path_factory):
    """The graph, bound, certificate and result tables of the paper's example, every variant
    and method, written by the pipeline's jobs (graph, bounds, certify, tables) without
    Snakemake, with the default settings.

    Returns ``(directory, certificate CSVs, bound CSVs)``.  Tests that use it carry
    ``pytest.mark.xdist_group("paper_tables")``.
    """
    from helpers import table_paths

    from sdconsensus.modes import VARIANTS
    from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings
    from sdconsensus.stages import bound_jobs, certify_jobs, graph_jobs, table_jobs

    d = tmp_path_factory.mktemp("run")
    graph_jobs.graph(sources=[], graph_json=str(d / "paper.json"), spec="paper", graph="paper")
    graph_jobs.graph_figure(graph_json=str(d / "paper.json"), pdf=str(d / "graph.pdf"),
                            png=str(d / "graph.png"), style={}, graph="paper")
    certs, bnds = [], []
    for variant in VARIANTS:  # every variant, so that all expected rows are reproduced
        b = str(d / f"bounds_{variant}.csv")
        bound_jobs.bounds(graph_json=str(d / "paper.json"), table=b, kp=[1.0], kd=[2.0],
                          tau_bar=[1.0], search=SearchSettings(), graph="paper", variant=variant)
        bnds.append(b)
        tables = [str(d / f"cert_{variant}_{method}.csv") for method in PAPER_TABLE_METHODS]
        certify_jobs.certify(graph_json=str(d / "paper.json"), tables=tables, variant=variant,
                             methods=list(PAPER_TABLE_METHODS), kp=[1.0], kd=[2.0],
                             tau_bar=[1.0], certification=CertificationSettings(),
                             graph="paper")
        certs += tables
    table_jobs.tables(certificates=certs, bounds=bnds, modes=table_paths(d, "modes"),
                      network=table_paths(d, "certificates"),
                      brackets=table_paths(d, "brackets"),
                      # the curves' budget at its first order only; the paper point
                      # climbs to its own (bracket.paper_order, 32), as in the pipeline
                      bracket=BracketSettings(max_order=8),
                      certification=CertificationSettings(), search=SearchSettings())
    return d, certs, bnds


@pytest.fixture(scope="session")
def default_settings(root):
    """The settings the article states (``report_settings`` of the workflow), from the
    validated shipped config."""
    import yaml

    from sdconsensus.analysis.decay import FIT_SKIP
    from sdconsensus.config import load_schema, validate_config

    cfg = validate_config(yaml.safe_load((root / "config.yaml").read_text()),
                          load_schema(root / "workflow" / "schemas" / "config.schema.yaml"))
    c, b = cfg["certify"], cfg["bounds"]
    return dict(tol=c["tol"], margin=c["margin"], lifted_cells=c["lifted_cells"],
                polar_order=c["polar_order"], soundness_tol=b["soundness_tol"],
                n_grid=b["n_grid"], sequence_length=b["sequence_length"],
                sequence_grid=b["sequence_grid"], search_length=b["search_length"],
                search_starts=b["search_starts"], evidence_runs=cfg["evidence"]["runs"],
                evidence_horizon=cfg["evidence"]["horizon"],
                simulation_horizon=cfg["simulation"]["horizon"],
                sampling_low=cfg["simulation"]["sampling"]["low"],
                sampling_high=cfg["simulation"]["sampling"]["high"],
                check_atol=cfg["check"]["atol"], curves_tol=cfg["curves"]["tol"],
                seed=cfg["seed"], fit_skip=FIT_SKIP)


@pytest.fixture(scope="session")
def full_lam2():
    """The polar certificate of the full protocol's slowest mode λ₂ (paper's example).

    Returns ``(A, B_d, result)``; tests that use it carry
    ``pytest.mark.xdist_group("polar")``.
    """
    from sdconsensus import families
    from sdconsensus.graphs import from_spec, spectrum
    from sdconsensus.modes import system_matrices

    lam2 = spectrum(from_spec("paper").adjacency).eigenvalues[1]
    A, B = system_matrices(1.0, 2.0, "full")
    res = families.make("polar", A, B, 1.0).max_alpha(lam2)
    return A, lam2 * B, res


@pytest.fixture
def drawn(monkeypatch):
    """Figures the library saves, kept open for inspection, with their layout problems."""
    from sdconsensus.output import evidence_figures, figure_style, figures

    kept = []

    def keep(fig, paths, dpi=150):
        kept.append((fig, figure_style.layout_problems(fig)))

    monkeypatch.setattr(figures, "save", keep)
    monkeypatch.setattr(evidence_figures, "save", keep)
    yield kept
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="session")
def async_paper_certificate():
    """The forward-weighted asynchronous certificate of the paper's example (position
    variant, τ̄ = 1 s) to tolerance 1e-3 (the tests that share it pass 1e-3; the default
    is 1e-4), searched below the synchronous schedule's exact rate 0.17455: about 60 s.
    Tests that use it carry ``pytest.mark.xdist_group("async_paper")``."""
    from sdconsensus import asynchronous, graphs

    return asynchronous.certify_forward(graphs.from_spec("paper").adjacency, 1.0, 2.0,
                                        "position", 1.0, tol=1e-3, alpha_max=0.17455)


@pytest.fixture
def shared_async_certificate(monkeypatch, async_paper_certificate):
    """The asynchronous experiment with that certificate computed once: a call of
    ``certify_forward`` with its arguments and a cap above the certified rate returns it
    (the searches differ only in where they start, and both results are re-checked
    certificates to the same tolerance); any other call computes."""
    from sdconsensus import graphs
    from sdconsensus.asynchronous import experiment

    real, paper = experiment.certify_forward, graphs.from_spec("paper").adjacency

    def once(adj, kp, kd, variant, tau_bar, tol=1e-3, alpha_max=2.0, guess=None, **kw):
        if (not kw and np.array_equal(np.asarray(adj, float), paper)
                and (kp, kd, variant, tau_bar, tol) == (1.0, 2.0, "position", 1.0, 1e-3)
                and alpha_max > async_paper_certificate.alpha + tol):
            return copy.deepcopy(async_paper_certificate)
        return real(adj, kp, kd, variant, tau_bar, tol=tol, alpha_max=alpha_max, guess=guess,
                    **kw)

    monkeypatch.setattr(experiment, "certify_forward", once)


@pytest.fixture(scope="session")
def _lemma1():
    from sdconsensus.analysis.consensus import lemma1_check

    return lemma1_check()


@pytest.fixture
def shared_lemma1(monkeypatch, _lemma1):
    """The claims audit with Lemma 1's check (max |β(h)| over 10⁵ exact interval maps,
    about 6 s) computed once per worker: a constant of the mode matrices, whatever the
    tables audited.  ``tests/analysis/test_consensus.py`` checks the function itself."""
    from sdconsensus.analysis import claims

    monkeypatch.setattr(claims, "lemma1_check", lambda: copy.deepcopy(_lemma1))


@pytest.fixture
def saved(monkeypatch):
    """The figures a job asks the library to save, by path, neither drawn nor written.

    A job's test checks which figures it saves where; how a figure is drawn and saved is
    ``tests/output/``'s (drawing a figure takes about a second).
    """
    import matplotlib.pyplot as plt

    from sdconsensus.output import evidence_figures, figures

    out = {}

    def record(fig, paths, dpi=150):
        for p in paths:
            out[str(p)] = fig

    monkeypatch.setattr(figures, "save", record)
    monkeypatch.setattr(evidence_figures, "save", record)
    yield out
    plt.close("all")


# -- the command line, each command computed once -------------------------------------------
@pytest.fixture(scope="session")
def _command_records():
    return {}


@pytest.fixture
def shared_commands(monkeypatch, _command_records):
    """The CLI's commands, each computing its records once per set of arguments in this
    worker, ``--json`` aside; the printing (a table, or JSON) runs every time.

    The records are a deterministic function of the arguments other than ``--json``
    (which only chooses how they are printed and silences the progress bar, itself
    silent without a terminal), so a command line run plain and then with ``--json``, or
    by two tests, computes the same records twice; this computes them once.  Tests that
    use it carry ``pytest.mark.xdist_group("cli_commands")``.
    """
    from sdconsensus.cli import commands

    def computed_once(name, real):
        def once(args):
            key = (name, repr(sorted((k, v) for k, v in vars(args).items() if k != "json")))
            if key not in _command_records:
                _command_records[key] = real(args)
            return copy.deepcopy(_command_records[key])

        return once

    for name in ("cmd_certify", "cmd_bound", "cmd_design", "cmd_async", "cmd_graph",
                 "cmd_max_lambda2", "cmd_system"):
        monkeypatch.setattr(commands, name, computed_once(name, getattr(commands, name)))
