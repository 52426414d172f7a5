"""Where the numbers came from: code revision, configuration, packages and platform.

:func:`collect` gathers them into one dictionary that the pipeline writes to
``results/provenance.json``; the article and the Snakemake report show it.  Nothing
in it depends on the clock, so an unchanged checkout and config give an unchanged file.
"""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
from importlib import metadata

#: the packages whose versions decide the numbers (solvers, linear algebra, workflow)
PACKAGES = ("sdconsensus", "numpy", "scipy", "cvxpy", "clarabel", "scs", "python-flint",
            "pandas", "matplotlib", "networkx", "snakemake")


def config_hash(config) -> str:
    """SHA-256 (hex, first 16 digits) of the validated config as canonical JSON.

    Key order does not matter; every value the jobs read does.
    """
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def package_versions(names=PACKAGES) -> dict:
    """``{name: version}``; ``None`` for a package that is not installed."""
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    if out.get("sdconsensus") is None and "sdconsensus" in names:
        from sdconsensus import __version__  # imported from a checkout's src/, not installed

        out["sdconsensus"] = f"{__version__} (not installed)"
    return out


def _git(args, cwd):
    try:
        proc = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True,
                              timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return proc.stdout.strip() if proc.returncode == 0 else None


def git_state(root=".") -> dict:
    """Commit, whether tracked files differ from it, and the ``origin`` remote of ``root``.

    Every value is ``None`` outside a git checkout (an unpacked archive, say).
    """
    commit = _git(["rev-parse", "HEAD"], root)
    status = _git(["status", "--porcelain", "--untracked-files=no"], root)
    return {"commit": commit,
            "dirty": None if status is None else bool(status),
            "repository": _git(["config", "--get", "remote.origin.url"], root)}


def collect(config_digest: str, seed: int, root=".", git=None) -> dict:
    """Everything this module records for a run of the config with hash ``config_digest``
    (:func:`config_hash`) and root seed ``seed`` from the checkout ``root``.

    ``git`` is a :func:`git_state` taken earlier (the workflow takes it when it parses the
    Snakefile and passes it as a parameter, so that a new commit reruns the job); by
    default it is taken now.
    """
    git = git_state(root) if git is None else git
    return {
        "config_hash": str(config_digest),
        "seed": int(seed),
        "commit": git.get("commit"), "dirty": git.get("dirty"),
        "repository": git.get("repository"),
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "packages": package_versions(),
        "license": _license(),
    }


def _license():
    try:
        meta = metadata.metadata("sdconsensus")
    except metadata.PackageNotFoundError:
        # run from a checkout's src/ without installing (the conda environment): the
        # project file next to it says
        import pathlib

        try:
            import tomllib
        except ModuleNotFoundError:  # Python 3.10
            return None
        path = pathlib.Path(__file__).resolve().parents[2] / "pyproject.toml"
        try:
            return tomllib.loads(path.read_text())["project"].get("license")
        except (OSError, KeyError, tomllib.TOMLDecodeError):
            return None
    return meta.get("License-Expression") or meta.get("License")
