"""The Snakemake workflow itself: what reruns after a config edit (dry runs), a bad config
stopped before any job, and the SLURM profile (run on a cluster by ``slurm/check_slurm.sh``)."""
import os
import re
import shutil
import subprocess
import sys

import pytest
import yaml

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
TARGETS = ["results/sweeps/t.csv", "results/figures/sweep_t_tau.pdf",
           "results/asynchronous/brackets/paper/position.json"]


def _counts(text):
    """Job counts per rule from the 'Job stats' table of a (dry) run."""
    block = text.split("Job stats:")[1].split("total")[0]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", block, re.M)}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory, root):
    d = tmp_path_factory.mktemp("wf")
    shutil.copy(root / "Snakefile", d)
    shutil.copytree(root / "workflow", d / "workflow")
    shutil.copytree(root / "profiles", d / "profiles")
    shutil.copytree(root / "scripts", d / "scripts")
    shutil.copytree(root / "tests" / "expected", d / "tests" / "expected")
    cfg = yaml.safe_load((root / "config.yaml").read_text())
    cfg["sweeps"] = {"t": {"tau_bar": [0.5, 1.0], "variants": ["full"], "methods": ["derived"]}}
    cfg["asynchronous"].update(bracket_graphs=["paper"], bracket_tau_bars=[1.0],
                               bracket_h_min=[0.0, 0.5], search_budget=20)
    (d / "config.yaml").write_text(yaml.safe_dump(cfg))
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(SNAKEMAKE + ["-c2", *TARGETS], cwd=d, capture_output=True,
                          text=True, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return d, cfg


def _dry(d, cfg):
    (d / "edited.yaml").write_text(yaml.safe_dump(cfg))
    # targets first: --configfile takes every argument that follows it
    proc = subprocess.run(SNAKEMAKE + [*TARGETS, "-n", "--configfile", "edited.yaml"], cwd=d,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout + proc.stderr


@pytest.mark.slow
def test_unchanged_config_has_nothing_to_do(workdir):
    d, cfg = workdir
    assert "Nothing to be done" in _dry(d, cfg)


@pytest.mark.slow
def test_adding_a_tau_bar_reruns_one_chunk_and_the_aggregation(workdir):
    d, cfg = workdir
    edited = yaml.safe_load(yaml.safe_dump(cfg))
    edited["sweeps"]["t"]["tau_bar"].append(1.5)
    assert _counts(_dry(d, edited)) == {"sweep_chunk": 1, "sweep_aggregate": 1,
                                        "sweep_figure": 1}


@pytest.mark.slow
def test_changing_kd_reruns_every_chunk(workdir):
    d, cfg = workdir
    edited = yaml.safe_load(yaml.safe_dump(cfg))
    edited["sweeps"]["t"]["kd"] = [2.0, 3.0]
    assert _counts(_dry(d, edited)) == {"sweep_chunk": 2, "sweep_aggregate": 1,
                                        "sweep_figure": 1}


@pytest.mark.slow
def test_figure_style_reruns_only_figures(workdir):
    d, cfg = workdir
    edited = yaml.safe_load(yaml.safe_dump(cfg))
    edited["figures"]["dpi"] = 90
    assert _counts(_dry(d, edited)) == {"sweep_figure": 1}


@pytest.mark.slow
def test_keys_a_job_does_not_read_rerun_nothing(workdir):
    """The asynchronous bracket reads only its search's settings, a sweep chunk (which
    refines its brackets) not the paper point's target and budget: editing the Monte
    Carlo's runs or those reruns none of them; the refinement's target reruns the
    chunks."""
    d, cfg = workdir
    edited = yaml.safe_load(yaml.safe_dump(cfg))
    edited["asynchronous"]["runs"] = 5
    edited["bracket"]["paper_point"] = 0.002
    edited["bracket"]["paper_order"] = 16
    assert "Nothing to be done" in _dry(d, edited)
    edited["bracket"]["target"] = 0.02
    assert _counts(_dry(d, edited)) == {"sweep_chunk": 2, "sweep_aggregate": 1,
                                        "sweep_figure": 1}
    edited["asynchronous"]["search_budget"] = 30
    edited["bounds"]["soundness_tol"] = 2e-6
    assert _counts(_dry(d, edited)) == {"asynchronous_bracket": 1, "sweep_chunk": 2,
                                        "sweep_aggregate": 1, "sweep_figure": 1}


@pytest.mark.slow
def test_key_order_in_the_config_does_not_matter(workdir):
    d, cfg = workdir
    reordered = {k: cfg[k] for k in reversed(list(cfg))}
    reordered["figures"] = {k: cfg["figures"][k] for k in reversed(list(cfg["figures"]))}
    assert "Nothing to be done" in _dry(d, reordered)


@pytest.mark.slow
def test_bad_config_stops_before_any_job(workdir):
    d, cfg = workdir
    edited = yaml.safe_load(yaml.safe_dump(cfg))
    edited["sweeps"]["t"]["tau_bar"] = [0.5, -1.0]
    (d / "bad.yaml").write_text(yaml.safe_dump(edited))
    proc = subprocess.run(SNAKEMAKE + [*TARGETS, "-c1", "--configfile", "bad.yaml"], cwd=d,
                          capture_output=True, text=True)
    assert proc.returncode != 0
    assert "config key 'sweeps.t.tau_bar.1'" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_touching_docs_or_tests_triggers_nothing(workdir):
    d, cfg = workdir
    for name in ("README.md", "tests/test_something.py"):
        p = d / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("touched\n")
        os.utime(p, None)
    assert "Nothing to be done" in _dry(d, cfg)


def test_slurm_profile_has_one_config(root):
    files = sorted(p.name for p in (root / "workflow/profiles/slurm").iterdir())
    assert files == ["config.yaml"]
