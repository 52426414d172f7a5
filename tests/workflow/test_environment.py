"""The environment the workflow runs in: the installed packages are the lock file's
(requirements.lock), and so are the conda environment's of ``--sdm conda``."""

import importlib.metadata as md
import re

import pytest
from helpers import ROOT
from packaging.utils import canonicalize_name


def _locked():
    pins = {}
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9_.\-]+)==([^\s;]+)", line)
        if m:
            pins[canonicalize_name(m.group(1))] = m.group(2)
    return pins


@pytest.mark.lock
def test_installed_versions_are_the_locked_ones():
    """Fails when an installed package differs from its pin: deselect with ``-m "not lock"``
    if you chose newer versions on purpose (``pip install -e .`` with the ranges)."""
    pins = _locked()
    assert {"cvxpy", "clarabel", "scs", "numpy", "scipy", "snakemake"} <= set(pins)
    installed = {canonicalize_name(d.metadata["Name"]): d.version for d in md.distributions()}
    missing = sorted(n for n in pins if n not in installed)
    differ = sorted(f"{n} {installed[n]} (lock {v})" for n, v in pins.items()
                    if n in installed and installed[n] != v)
    assert not missing and not differ, f"missing: {missing}; different: {differ}"


def test_conda_environment_pins_the_locked_versions():
    """``workflow/envs/sdconsensus.yaml`` installs the lock's versions, no editable path."""
    import yaml

    env = yaml.safe_load((ROOT / "workflow" / "envs" / "sdconsensus.yaml").read_text())
    pip = next(d["pip"] for d in env["dependencies"] if isinstance(d, dict))
    pins = {}
    for item in pip:
        assert not item.startswith("-e") and ".." not in item, item
        name, _, version = item.partition("==")
        assert version, f"{item} is not pinned"
        pins[canonicalize_name(name)] = version
    locked = _locked()
    assert {n: v for n, v in pins.items() if locked.get(n) != v} == {}
    # every runtime requirement of the package is there
    tomllib = pytest.importorskip("tomllib")
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    names = {canonicalize_name(re.split(r"[<>=!~\[; ]", d, maxsplit=1)[0]) for d in deps}
    assert names <= set(pins), names - set(pins)
    assert "python=3.11" in env["dependencies"]
