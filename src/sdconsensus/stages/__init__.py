"""The pipeline's jobs, one module per stage of ``workflow/rules/<stage>.smk``.

Every rule runs the one entry script ``scripts/job.py``, which calls :func:`run_job`:
it finds the job by the rule's name (:data:`STAGE_OF_RULE`), sends the log to the
rule's log file, collects the named items of the ``snakemake`` object, turns every
parameter named like a settings object (:data:`sdconsensus.settings.BY_NAME`) back
into that object, calls the job, and turns a failure into one line on the console
with the full reason in the log.

A job is a function of keyword-only arguments named exactly like its rule's ``input``,
``output``, ``params``, named ``log`` and ``wildcards``.  It reads its inputs, calls
the library, writes its outputs (through :mod:`sdconsensus.io`, which writes to a
temporary name and renames) and logs what it did; it holds no computation of its own.
"""

from __future__ import annotations

import importlib
import logging
import os
import sys
import traceback

from sdconsensus.settings import BY_NAME

log = logging.getLogger("sdconsensus")

#: rule name -> the stage module (``sdconsensus.stages.<module>``) holding its job
STAGE_OF_RULE = {
    "graph": "graph_jobs", "graph_figure": "graph_jobs",
    "certify": "certify_jobs",
    "bounds": "bound_jobs",
    "tables": "table_jobs", "protocols": "table_jobs",
    "curve_lambda": "curve_jobs", "curve_tau": "curve_jobs", "curve_bounds": "curve_jobs",
    "curve_brackets_lambda": "curve_jobs", "curve_brackets_tau": "curve_jobs",
    "curve_brackets_table": "curve_jobs",
    "curve_figures": "curve_jobs",
    "sweep_chunk": "sweep_jobs", "sweep_aggregate": "sweep_jobs",
    "sweep_figure": "sweep_jobs",
    "simulate": "simulation_jobs",
    "state_figures": "figure_jobs", "variant_states_figure": "figure_jobs",
    "decay": "evidence_jobs", "decay_table": "evidence_jobs",
    "consensus_value": "evidence_jobs", "claims": "evidence_jobs",
    "asynchronous": "async_jobs", "asynchronous_bracket": "async_jobs",
    "asynchronous_clocked": "async_jobs",
    "asynchronous_table": "async_jobs",
    "design": "design_jobs", "design_table": "design_jobs",
    "provenance": "provenance_jobs",
    "paper": "paper_jobs", "benchmark": "paper_jobs",
    "check": "check_jobs",
}


#: environment variable naming a directory: each job then writes its cProfile statistics
#: there as ``<rule>.<pid>.prof`` (a developer's tool, read by ``benchmarks/profile_summary.py``)
PROFILE_ENV = "SDCONSENSUS_PROFILE"


def _profiled(job, kwargs, directory, rule):
    """Run ``job(**kwargs)`` under cProfile and write its statistics into ``directory``."""
    import cProfile

    os.makedirs(directory, exist_ok=True)
    profile = cProfile.Profile()
    try:
        profile.runcall(job, **kwargs)
    finally:
        profile.dump_stats(os.path.join(directory, f"{rule}.{os.getpid()}.prof"))


def job_for(rule: str):
    """The job function of ``rule`` (imported on demand: only drawing jobs load matplotlib)."""
    try:
        module = STAGE_OF_RULE[rule]
    except KeyError:
        raise KeyError(f"rule {rule!r} has no job in sdconsensus.stages.STAGE_OF_RULE") from None
    return getattr(importlib.import_module(f"sdconsensus.stages.{module}"), rule)


def setup_logging(path=None, level=logging.INFO):
    """Send the package's log lines to ``path`` (a job's log file) or stderr."""
    handler = logging.FileHandler(path, mode="w") if path else logging.StreamHandler()
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    root = logging.getLogger("sdconsensus")
    root.handlers[:] = [handler]
    root.setLevel(level)
    # warnings (a figure's layout, a solver's) belong in the job's log, not lost on a console
    logging.captureWarnings(True)
    logging.getLogger("py.warnings").handlers[:] = [handler]
    return root


def figure_pairs(paths):
    """``[[pdf_1, png_1], [pdf_2, png_2], ...]`` from a rule's flat list of figure files."""
    paths = list(paths)
    return [paths[i:i + 2] for i in range(0, len(paths), 2)]


def job_arguments(smk) -> dict:
    """The named input, output, params, log and wildcards of a Snakemake job, as keywords.

    Named log files are passed too (the first, unnamed log is the job's own log).  A
    parameter named like a settings object arrives as that object.

    A name used twice (say an input and a wildcard both called ``graph``) is an error
    in the rule, reported here rather than silently overwritten.
    """
    kwargs = {}
    for part in ("input", "output", "params", "wildcards", "log"):
        items = getattr(smk, part)
        for name, value in items.items():
            if name in kwargs:
                raise TypeError(f"rule {smk.rule}: {part} name {name!r} is used twice")
            if part in ("input", "output", "log"):
                value = str(value) if isinstance(value, str) else [str(v) for v in value]
            elif part == "params" and name in BY_NAME:
                value = BY_NAME[name].from_params(value)
            kwargs[name] = value
    return kwargs


def run_job(smk):
    """Run the job of the Snakemake job ``smk`` (see the module docstring)."""
    setup_logging(smk.log[0] if smk.log else None)
    try:
        job = job_for(smk.rule)
        kwargs = job_arguments(smk)
        profile_dir = os.environ.get(PROFILE_ENV)
        if profile_dir:
            _profiled(job, kwargs, profile_dir, smk.rule)
        else:
            job(**kwargs)
    except Exception as exc:
        log.error("job %s failed: %s\n%s", smk.rule, exc, traceback.format_exc())
        sys.stderr.write(f"sdconsensus: {smk.rule} failed: {type(exc).__name__}: {exc} "
                         f"(full reason in {smk.log[0] if smk.log else 'the log'})\n")
        sys.exit(1)
