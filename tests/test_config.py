"""Validation of the pipeline configuration (sdconsensus.config): defaults filled, the shipped
config valid and equal to the defaults, every bad value (hand-picked, extreme, or generated)
refused in one line naming its key, valid edge cases accepted, sweeps of big graphs checked
without building them, colliding output names refused, and the README's key table."""
import copy
import re
import time

import pytest
import yaml
from helpers import ROOT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sdconsensus.config import (
    ConfigError,
    expand_range,
    key_table,
    load_schema,
    validate_config,
)

SCHEMA = load_schema(ROOT / "workflow/schemas/config.schema.yaml")
BASE = yaml.safe_load((ROOT / "config.yaml").read_text())


@pytest.fixture(scope="module")
def default_config(shipped_config):
    return copy.deepcopy(shipped_config)


def test_defaults_fill_an_empty_config(schema):
    cfg = validate_config({}, schema)
    assert cfg["graphs"] == ["paper"] and cfg["kp"] == [1.0] and cfg["kd"] == [2.0]
    assert cfg["certify"]["tol"] == 1e-4
    assert cfg["simulation"]["sampling"] == {"law": "uniform", "low": 0.1, "high": 1.0}


def test_shipped_config_is_valid_and_equals_defaults(schema, default_config):
    shipped = validate_config(default_config, schema)
    defaults = validate_config({}, schema)
    # the shipped file adds small example sweeps; everything else is the defaults
    assert set(shipped.pop("sweeps")) == {"tau", "gains", "size"} and defaults.pop("sweeps") == {}
    assert shipped == defaults


@pytest.mark.parametrize("patch,key", [
    ({"kp": [0.0]}, "kp.0"),
    ({"kp": []}, "kp"),
    ({"kd": ["two"]}, "kd.0"),
    ({"tau_bar": [-1]}, "tau_bar.0"),
    ({"variants": ["velocity"]}, "variants.0"),
    ({"colour": "red"}, "<top level>"),
    ({"certify": {"tol": 0.5}}, "certify.tol"),
    ({"certify": {"tolerance": 1e-4}}, "certify"),
    ({"graphs": ["ring:2"]}, "graphs.0"),
    ({"graphs": ["file:missing.csv"]}, "graphs.0"),
    ({"simulation": {"sampling": {"high": 2.0}}}, "simulation.sampling.high"),
    ({"simulation": {"sampling": {"low": 0.8, "high": 0.5}}}, "simulation.sampling.low"),
    ({"simulation": {"graphs": ["ring:5"]}}, "simulation.graphs.0"),
    ({"seed": -3}, "seed"),
    ({"asynchronous": {"graphs": ["ring:5"]}}, "asynchronous.graphs.0"),
    ({"asynchronous": {"variants": ["self_sampled"]}}, "asynchronous.variants.0"),
    ({"asynchronous": {"low": 0.5, "high": 0.2}}, "asynchronous.low"),
    ({"asynchronous": {"horizon": 1e300}}, "asynchronous.horizon"),
    ({"asynchronous": {"certify_max_agents": 11}}, "asynchronous.certify_max_agents"),
    ({"design": {"graphs": ["ring:5"]}}, "design.graphs.0"),
    ({"design": {"kp_range": [2.0, 1.0]}}, "design.kp_range"),
    ({"design": {"kd_range": [0.1, 1e9]}}, "design.kd_range.1"),
    ({"design": {"methods": ["printed"]}}, "design.methods.0"),
    ({"design": {"grid": [1, 9]}}, "design.grid.0"),
    ({"design": {"compare": [1.0]}}, "design.compare"),
])
def test_bad_values_name_the_key(schema, patch, key):
    with pytest.raises(ConfigError) as exc:
        validate_config(copy.deepcopy(patch), schema)
    msg = str(exc.value)
    assert f"config key '{key}'" in msg and "\n" not in msg


# -- generated bad values (hypothesis) ----------------------------------------------------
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


# -- extreme values ----------------------------------------------------------------------
def _config(**top):
    cfg = copy.deepcopy(BASE)
    for k, v in top.items():
        cfg[k] = v
    return cfg


@pytest.mark.parametrize("cfg,key", [
    (_config(tau_bar=[float("inf")]), "tau_bar.0"),
    (_config(tau_bar=[1e308]), "tau_bar.0"),
    (_config(sweeps={"s": {"tau_bar": [float("nan")]}}), "sweeps.s.tau_bar.0"),
    (_config(sweeps={"s": {"tau_bar": [1e308]}}), "sweeps.s.tau_bar.0"),
    (_config(h_min=0.5, tau_bar=[0.4, 1.0]), "tau_bar.0"),
    (_config(sweeps={"s": {"graphs": ["ring:100000000"]}}), "sweeps.s.graphs.0"),
    (_config(figures={"width": float("nan")}), "figures.width"),
    (_config(simulation={"horizon": 1e5, "sampling": {"low": 1e-6}}), "simulation.horizon"),
])
def test_extreme_config_values_name_their_key(cfg, key):
    with pytest.raises(ConfigError, match=re.escape(f"config key '{key}'")) as exc:
        validate_config(cfg, SCHEMA)
    assert "\n" not in str(exc.value)


def test_a_sweep_of_big_graphs_validates_without_building_them():
    cfg = _config(sweeps={"big": {"graphs": ["ring:1000000", "grid:1000x1000"]}})
    start = time.perf_counter()
    validate_config(cfg, SCHEMA)
    assert time.perf_counter() - start < 2.0


def test_colliding_output_names_are_refused(tmp_path):
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "g.csv").write_text("0,1\n1,0\n")
    cfg = _config(sweeps={"s": {"graphs": [f"file:{tmp_path}/a/g.csv",
                                           f"file:{tmp_path}/b/g.csv"]}})
    with pytest.raises(ConfigError, match="would share the output name"):
        validate_config(cfg, SCHEMA)


# -- the README's table of keys ----------------------------------------------------------
def test_config_key_table_is_the_schemas(root):
    table = key_table(load_schema(root / "workflow/schemas/config.schema.yaml"))
    readme = (root / "README.md").read_text()
    assert readme.split("<!-- config-keys -->")[1].strip() == table.strip()


# -- ranges ------------------------------------------------------------------------------
def test_ranges_expand_to_their_values(schema):
    assert expand_range({"start": 0.5, "stop": 1.5, "num": 3}) == [0.5, 1.0, 1.5]
    assert expand_range({"start": 1e-3, "stop": 1e-1, "num": 3, "spacing": "log"}) == [
        0.001, 0.01, 0.1]
    # a range in the config is validated as its list of values
    cfg = validate_config({"tau_bar": {"start": 0.5, "stop": 1.0, "num": 2}}, schema)
    assert cfg["tau_bar"] == [0.5, 1.0]
