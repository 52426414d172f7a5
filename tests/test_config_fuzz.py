"""Property-based checks of the configuration validation (hypothesis)."""
import copy
import json
import subprocess
import sys

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sdconsensus.config import ConfigError, load_schema, validate_config

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
SCHEMA = load_schema(ROOT / "workflow/schemas/config.schema.yaml")
BASE = yaml.safe_load((ROOT / "config.yaml").read_text())

# (key path, generator of bad values for it)
NOT_NUMBER = st.one_of(st.text(min_size=1, max_size=5), st.booleans(), st.none(),
                       st.lists(st.text(min_size=1, max_size=3), min_size=1, max_size=2))
NON_POSITIVE = st.one_of(st.just(0), st.floats(max_value=0, allow_nan=False),
                         st.integers(max_value=0))
BAD = {
    ("kp",): st.one_of(st.just([]), st.lists(NON_POSITIVE, min_size=1, max_size=3), NOT_NUMBER,
                       st.lists(st.text(min_size=1, max_size=3), min_size=1, max_size=2)),
    ("kd",): st.one_of(st.just([]), st.lists(NON_POSITIVE, min_size=1, max_size=3)),
    ("tau_bar",): st.one_of(st.just([]), st.lists(NON_POSITIVE, min_size=1, max_size=3)),
    ("variants",): st.one_of(st.just([]), st.lists(st.sampled_from(["velocity", "Full", ""]),
                                                   min_size=1, max_size=2)),
    ("methods",): st.one_of(st.just([]), st.lists(st.sampled_from(["lifted2", "PRINTED", "x"]),
                                                  min_size=1, max_size=2)),
    ("graphs",): st.one_of(st.just([]), st.lists(st.sampled_from(
        ["ring:2", "ring:x", "grid:3", "hypercube:3", "file:/nope.csv", "path:1", "star:0",
         "erdos_renyi:30:0.01:1", "erdos_renyi:30:2:1", "nope"]), min_size=1, max_size=2,
        unique=True)),
    ("seed",): st.one_of(st.integers(max_value=-1), NOT_NUMBER,
                         st.floats(allow_nan=False).filter(lambda x: not float(x).is_integer())),
    ("certify", "tol"): st.one_of(st.floats(min_value=0.011, max_value=1e6), NON_POSITIVE,
                                  NOT_NUMBER),
    ("certify", "margin"): st.one_of(st.floats(min_value=0.0011, max_value=10), NON_POSITIVE),
    ("certify", "backend"): st.sampled_from(["mosek", "", "CLARABEL"]),
    ("certify", "lifted_cells"): st.one_of(st.integers(max_value=1), st.integers(min_value=201)),
    ("bounds", "n_grid"): st.one_of(st.integers(max_value=9), NOT_NUMBER),
    ("bounds", "soundness_tol"): st.one_of(st.floats(min_value=0.0101, max_value=5),
                                           st.floats(max_value=-1e-9, allow_nan=False)),
    ("bounds", "sequence_length"): st.one_of(st.integers(max_value=0), st.integers(min_value=5)),
    ("simulation", "horizon"): st.one_of(NON_POSITIVE, NOT_NUMBER),
    ("simulation", "tau_bar"): NON_POSITIVE,
    ("simulation", "sampling", "high"): st.floats(min_value=1.001, max_value=100),
    ("simulation", "sampling", "low"): st.one_of(NON_POSITIVE,
                                                 st.floats(min_value=1.01, max_value=50)),
    ("simulation", "sampling", "law"): st.sampled_from(["poisson", "", "Uniform"]),
    ("simulation", "graphs"): st.just(["ring:7"]),
    ("simulation", "initial", "x"): st.one_of(st.just([1.0]), st.just([5.0, -5.0]), st.just("a")),
    ("figures", "dpi"): st.one_of(st.integers(max_value=29), st.integers(min_value=1201)),
    ("curves", "graph"): st.just("ring:9"),
    ("evidence", "runs"): st.one_of(st.integers(max_value=0), NOT_NUMBER),
    ("sweeps", "s", "tau_bar"): st.lists(NON_POSITIVE, min_size=1, max_size=2),
    ("sweeps", "s", "graphs"): st.just(["ring:1"]),
    ("sweeps", "s", "colour"): st.just("red"),
}
# finite numbers only, each in its domain: nan and inf pass JSON Schema's bounds
EXTREME = st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e308, -1e308])
for _path in [("kp",), ("kd",), ("tau_bar",), ("sweeps", "s", "tau_bar"), ("sweeps", "s", "kp")]:
    BAD[_path] = st.one_of(BAD.get(_path, EXTREME.map(lambda x: [x])),
                           st.lists(EXTREME, min_size=1, max_size=2))
for _path in [("h_min",), ("certify", "tol"), ("certify", "margin"), ("curves", "tau_bar"),
              ("curves", "kp"), ("simulation", "horizon"), ("simulation", "tau_bar"),
              ("simulation", "kd"), ("figures", "width"), ("check", "atol"),
              ("evidence", "horizon"), ("sweeps", "s", "tol")]:
    BAD[_path] = st.one_of(BAD[_path], EXTREME) if _path in BAD else EXTREME
UNKNOWN = st.sampled_from([("colour",), ("certify", "tolerance"), ("simulation", "seed"),
                           ("bounds", "grid")])


def _set(cfg, path, value):
    node = cfg
    for k in path[:-1]:
        node = node.setdefault(k, {})
    node[path[-1]] = value


@st.composite
def malformed(draw):
    cfg = copy.deepcopy(BASE)
    path = draw(st.sampled_from(sorted(BAD)))
    value = draw(BAD[path])
    if draw(st.integers(0, 9)) == 0:
        path, value = draw(UNKNOWN), 1
    if path[0] == "sweeps":
        cfg["sweeps"] = {"s": {}}
    _set(cfg, path, value)
    return cfg, path


def _named(msg, path):
    """The message names the key (a list index or the parent for unknown keys may follow)."""
    key = ".".join(path)
    parent = ".".join(path[:-1]) or "<top level>"
    return f"config key '{key}" in msg or (f"config key '{parent}'" in msg and path[-1] in msg)


@settings(max_examples=250, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(malformed())
def test_malformed_configs_are_rejected_with_the_key_named(case):
    cfg, path = case
    with pytest.raises(ConfigError) as exc:
        validate_config(cfg, SCHEMA)
    msg = str(exc.value)
    assert "\n" not in msg and _named(msg, path), (path, msg)


@pytest.mark.parametrize("patch", [
    {"graphs": ["path:2"], "simulation": {"graphs": ["path:2"]}, "curves": {"graph": "path:2"}},
    {"graphs": ["ring:6"], "simulation": {"graphs": []}, "curves": {"graph": "ring:6"}},
    {"tau_bar": [1e-3], "kp": [0.01], "kd": [100.0]},
    {"simulation": {"tau_bar": 0.01, "sampling": {"low": 0.001, "high": 0.01}}},
])
def test_valid_edge_cases_are_accepted(patch):
    cfg = copy.deepcopy(BASE)
    for k, v in patch.items():
        if isinstance(v, dict):
            cfg.setdefault(k, {}).update(v)
        else:
            cfg[k] = v
    validate_config(cfg, SCHEMA)


@pytest.mark.parametrize("args", [
    ["certify", "--graph", "path:2", "--variant", "full,position", "--method", "derived"],
    ["certify", "--graph", "ring:6", "--variant", "position", "--method", "derived,lifted"],
    ["certify", "--graph", "paper", "--tau-bar", "0.01", "--method", "derived"],
])
def test_valid_edge_cases_run(args):
    proc = subprocess.run([sys.executable, "-m", "sdconsensus.cli", *args, "--json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    recs = json.loads(proc.stdout)
    assert recs and all(r["consistent"] in (True, None) for r in recs if r["method"] != "printed")
    assert any(r["alpha"] is not None for r in recs)
