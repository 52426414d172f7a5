"""The record of what produced the results (sdconsensus.provenance): a config hash that
ignores key order but no value, the packages and the checkout's commit, nothing outside a
checkout, and nothing that depends on the clock."""
import json
import re
import subprocess

from sdconsensus import provenance


def test_config_hash_ignores_key_order_but_not_values():
    a = {"seed": 1, "certify": {"tol": 1e-4, "margin": 1e-7}}
    b = {"certify": {"margin": 1e-7, "tol": 1e-4}, "seed": 1}
    c = {"certify": {"margin": 1e-7, "tol": 1e-3}, "seed": 1}
    assert provenance.config_hash(a) == provenance.config_hash(b)
    assert provenance.config_hash(a) != provenance.config_hash(c)
    assert re.fullmatch(r"[0-9a-f]{16}", provenance.config_hash(a))


def test_provenance_record(root):
    from importlib import metadata

    rec = provenance.collect("0123456789abcdef", 7, root)
    assert rec["config_hash"] == "0123456789abcdef" and rec["seed"] == 7
    for name in ("numpy", "scipy", "cvxpy", "clarabel", "scs", "snakemake"):
        assert rec["packages"][name] == metadata.version(name)
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                          text=True)
    if head.returncode == 0:
        assert rec["commit"] == head.stdout.strip()
        assert isinstance(rec["dirty"], bool)
    json.dumps(rec)  # JSON-ready


def test_provenance_outside_a_checkout(tmp_path):
    rec = provenance.collect("x", 1, tmp_path)
    assert rec["commit"] is None and rec["dirty"] is None and rec["repository"] is None


def test_the_record_is_the_same_twice_and_takes_a_given_git_state(root):
    git = dict(commit="c0ffee", dirty=True, repository=None)
    a = provenance.collect("x", 1, root, git=git)
    b = provenance.collect("x", 1, root, git=git)
    assert a == b  # no clock in it
    assert (a["commit"], a["dirty"], a["repository"]) == ("c0ffee", True, None)
    assert a["license"] == "BSD-3-Clause"


def test_versions_of_missing_packages_are_none():
    versions = provenance.package_versions(("numpy", "no-such-package-here"))
    assert versions["no-such-package-here"] is None
    assert re.fullmatch(r"\d+\.\d+.*", versions["numpy"])
