"""Interrupted runs and determinism of the whole pipeline, run by Snakemake (slow: two small
runs from clean and one partial rerun): a second clean run, killed twice and resumed, gives
the reference run's bytes and never leaves a partial file; another seed reruns and changes
only what depends on it."""
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
import yaml

# one worker runs the three runs one after the other
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("pipeline_runs")]

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
COMPARED = ("results/tables", "results/figures", "results/simulations", "results/decay",
            "results/certificates", "results/bounds", "results/curves", "results/sweeps")


def _small_config(root, seed=None):
    """The shipped config cut down to every rule once or twice, each as small as its
    domain allows: what is checked here (byte-identical reruns, files after a kill, what a
    seed changes) holds for any size, and every job costs mostly its interpreter's start."""
    cfg = yaml.safe_load((root / "config.yaml").read_text())
    cfg["methods"] = ["printed", "derived"]
    # one protocol of the paper's and one self-sampled: every rule (the protocols' table,
    # the self-sampled states figure) still runs
    cfg["variants"] = ["full", "self_sampled"]
    cfg["sweeps"] = {"t": {"tau_bar": [0.5, 1.0], "variants": ["full"], "methods": ["derived"]}}
    cfg["curves"].update(lambda_points=3, tau_bars=[1.0], methods=["derived"])
    cfg["evidence"].update(runs=1, horizon=10.0)
    cfg["simulation"]["horizon"] = 10.0
    cfg["asynchronous"].update(runs=1, laws=["uniform", "fast"], horizon=10.0,
                               certify_max_agents=0, bound_starts=0, variants=["position"],
                               bracket_graphs=["paper"], bracket_tau_bars=[1.0],
                               bracket_h_min=[0.0, 0.5], search_budget=10)
    cfg["design"].update(grid=[2, 2], methods=["derived"], variants=["full"], tol=1e-2,
                         widen=0, polish=2)
    # the refinement's smallest budget: quadratic polar certificates, no longer search
    cfg["bracket"] = {"max_order": 1, "paper_order": 1, "search_length": 0, "search_starts": 1}
    # constant and short periodic sequences only, a coarse bisection, small images
    cfg["bounds"].update(n_grid=50, sequence_length=1, search_length=0)
    cfg["certify"]["tol"] = 1e-3
    cfg["figures"]["dpi"] = 40
    if seed is not None:
        cfg["seed"] = seed
    return cfg


def _workdir(base, root, name, cfg):
    d = base / name
    d.mkdir()
    for item in ("Snakefile", "workflow", "profiles", "scripts", "paper"):
        src = root / item
        (shutil.copytree if src.is_dir() else shutil.copy)(src, d / item)
    shutil.copytree(root / "tests" / "expected", d / "tests" / "expected")
    (d / "config.yaml").write_text(yaml.safe_dump(cfg))
    return d


def _env():
    return dict(os.environ, MPLBACKEND="Agg")


def _run(d, *extra):
    proc = subprocess.run(SNAKEMAKE + ["-c2", *extra], cwd=d, capture_output=True, text=True,
                          env=_env())
    assert proc.returncode == 0, proc.stderr[-3000:]


def _digest(d):
    out = {}
    for sub in COMPARED:
        for p in sorted((d / sub).rglob("*")):
            if p.is_file() and not p.name.startswith("."):
                out[str(p.relative_to(d))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory, root):
    base = tmp_path_factory.mktemp("robust")
    d = _workdir(base, root, "ref", _small_config(root))
    _run(d)
    return base, d, _digest(d)


#: the kills: after this many jobs of the run have finished (and 1 s more, so that others
#: are mid-way); counted from Snakemake's own lines, not from the start, whose length
#: (building the DAG, loading executor plugins) varies between machines
KILLS = (2, 8)


def _finished(path):
    try:
        return path.read_text().count("Finished jobid")
    except OSError:
        return 0


@pytest.fixture(scope="module")
def killed(reference, root):
    """A second run from clean, killed (SIGKILL, the whole process group) once 2 jobs have
    finished; then, as the README says to do after a kill, ``--unlock`` and
    ``--rerun-incomplete``, killed once 8 more have; then resumed to the end.

    Returns ``({kill: digest of the files left}, digest at the end)``.  The run starts in
    a directory of its own from nothing, so every file it ends with, whether written
    before a kill or after it, is a second clean run's output.
    """
    base, _, _ = reference
    d = _workdir(base, root, "killed", _small_config(root))
    left = {}
    for k, jobs in enumerate(KILLS):
        resume = ["--rerun-incomplete"] if k else []
        out = d / f"run{k}.log"
        with out.open("w") as fh:
            proc = subprocess.Popen(SNAKEMAKE + ["-c2", *resume], cwd=d, stdout=fh,
                                    stderr=subprocess.STDOUT, env=_env(),
                                    start_new_session=True)
            deadline = time.monotonic() + 300
            while proc.poll() is None and _finished(out) < jobs and time.monotonic() < deadline:
                time.sleep(0.2)
            time.sleep(1.0)
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        left[jobs] = _digest(d)
        subprocess.run(SNAKEMAKE + ["--unlock"], cwd=d, capture_output=True, env=_env())
    _run(d, "--rerun-incomplete")
    return left, _digest(d)


def test_a_second_clean_run_is_byte_identical(reference, killed):
    _, _, ref = reference
    _, final = killed
    assert len(ref) > 40
    assert final == ref  # tables, arrays, PNG and PDF figures, byte for byte


@pytest.mark.parametrize("after", KILLS)
def test_sigkill_leaves_only_finished_results(reference, killed, after):
    _, _, ref = reference
    left, _ = killed
    # whatever was there after the kill is either a finished result or nothing
    for name, digest in left[after].items():
        assert ref.get(name) == digest, f"partial or wrong file left after kill: {name}"
    assert 0 < len(left[KILLS[-1]]) < len(ref), "the kills must fall inside the run"


def test_another_seed_reruns_and_changes_only_what_depends_on_it(reference, root):
    """The reference run's directory, copied with Snakemake's records, then the seed
    edited: the rerun (Snakemake sees the changed ``params:``) must change the simulations
    and leave every certificate, bound and sweep as it was."""
    base, d_ref, ref = reference
    d = base / "seed"
    shutil.copytree(d_ref, d, symlinks=True)
    (d / "config.yaml").write_text(yaml.safe_dump(_small_config(root, seed=12345)))
    _run(d)
    new = _digest(d)
    assert set(new) == set(ref)
    changed = {k for k in ref if ref[k] != new[k]}
    seeded = ("results/simulations/", "results/decay/", "results/tables/decay.",
              "results/tables/consensus.", "results/figures/fig", "results/figures/decay.",
              "results/tables/claims.", "results/asynchronous/",
              "results/tables/asynchronous", "results/figures/async_",
              "results/figures/states_", "results/provenance.json", "results/paper/")
    assert any(k.startswith("results/simulations/") for k in changed), \
        "a new seed must change the simulations"
    assert all(k.startswith(seeded) for k in changed), sorted(changed)
    for k in ref:
        if k.startswith(("results/tables/certificates", "results/tables/modes",
                         "results/certificates", "results/bounds", "results/sweeps")):
            assert ref[k] == new[k], k
