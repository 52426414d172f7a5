"""Validation of the pipeline configuration.

:func:`validate_config` fills the schema's defaults, checks types and ranges with
JSON Schema, then checks what a schema cannot express (graph specs that build,
sampling bounds within τ̄, simulated graphs that are also certified).  Every
problem is reported as one :class:`ConfigError` line naming the key.
"""

from __future__ import annotations

import copy
import pathlib

import jsonschema
import jsonschema.exceptions
import yaml

from . import graphs
from .graphs import GraphError, from_spec, slug


class ConfigError(ValueError):
    """A configuration value that the pipeline cannot use."""


def load_schema(path) -> dict:
    """Read a JSON schema written as YAML."""
    return yaml.safe_load(pathlib.Path(path).read_text())


def _resolve(schema, root):
    ref = schema.get("$ref")
    if ref and ref.startswith("#/"):
        node = root
        for part in ref[2:].split("/"):
            node = node[part]
        merged = dict(node)
        merged.update({k: v for k, v in schema.items() if k != "$ref"})
        return merged
    return schema


def _fill_defaults(value, schema, root):
    schema = _resolve(schema, root)
    if not isinstance(value, dict) or schema.get("type") != "object":
        return
    for key, sub in schema.get("properties", {}).items():
        sub = _resolve(sub, root)
        if key not in value and "default" in sub:
            value[key] = copy.deepcopy(sub["default"])
        if key in value:
            _fill_defaults(value[key], sub, root)


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "<top level>"


def validate_config(config, schema) -> dict:
    """Return a validated copy of ``config`` with every default filled in.

    Raises
    ------
    ConfigError
        One line: ``config key 'a.b': reason``.
    """
    if config is None:
        config = {}
    if not isinstance(config, dict):
        raise ConfigError("config key '<top level>': must be a mapping, got "
                          f"{type(config).__name__}")
    cfg = copy.deepcopy(config)
    _fill_defaults(cfg, schema, schema)
    validator = jsonschema.Draft7Validator(schema)
    errors = sorted(validator.iter_errors(cfg), key=lambda e: (len(e.absolute_path),
                                                                list(map(str, e.absolute_path))))
    if errors:
        e = errors[0]
        while e.context:  # a oneOf (list or range): report the alternative that came closest
            # an alternative whose type matched failed deeper: that is the user's mistake
            typed = [c for c in e.context if c.validator != "type" or c.relative_path]
            e = max(typed, key=lambda c: len(c.absolute_path)) if typed else \
                jsonschema.exceptions.best_match(e.context)
        msg = e.message
        if e.validator == "additionalProperties":
            msg = msg.replace("Additional properties are not allowed", "unknown key")
        raise ConfigError(f"config key '{_key(e.absolute_path)}': {msg}")
    cfg = _expand_ranges(cfg)
    _semantic_checks(cfg)
    return _sorted(cfg)


def expand_range(r) -> list:
    """The values of a ``{start, stop, num, spacing}`` range, rounded to 12 digits."""
    import numpy as np

    if r.get("spacing", "linear") == "log":
        vals = np.geomspace(r["start"], r["stop"], r["num"])
    else:
        vals = np.linspace(r["start"], r["stop"], r["num"])
    return [float(v) for v in np.unique(np.round(vals, 12))]


_RANGE_KEYS = ("kp", "kd", "tau_bar", "tau_bars")


def _expand_ranges(value):
    """Every range object under a list-valued numeric key, as its list of values."""
    if isinstance(value, dict):
        return {k: (expand_range(v) if k in _RANGE_KEYS and isinstance(v, dict)
                    else _expand_ranges(v)) for k, v in value.items()}
    if isinstance(value, list):
        return [_expand_ranges(v) for v in value]
    return value


def _sorted(value):
    """Mappings with sorted keys, so that key order in the YAML file never matters
    (Snakemake compares a job's ``params`` as written)."""
    if isinstance(value, dict):
        return {k: _sorted(value[k]) for k in sorted(value)}
    if isinstance(value, list):
        return [_sorted(v) for v in value]
    return value


def _semantic_checks(cfg):
    slugs = {}
    for i, spec in enumerate(cfg["graphs"]):
        try:
            from_spec(spec)
        except GraphError as exc:
            raise ConfigError(f"config key 'graphs.{i}': {exc}") from None
        s = slug(spec)
        if s in slugs:
            raise ConfigError(f"config key 'graphs.{i}': {spec!r} and {slugs[s]!r} map to "
                              f"the same output name {s!r}")
        slugs[s] = spec
    for name, sweep in cfg["sweeps"].items():
        for i, spec in enumerate(sweep.get("graphs", [])):
            try:
                graphs.sparse_from_spec(spec)
            except GraphError as exc:
                raise ConfigError(f"config key 'sweeps.{name}.graphs.{i}': {exc}") from None
    if cfg["curves"]["graph"] not in cfg["graphs"]:
        raise ConfigError(f"config key 'curves.graph': {cfg['curves']['graph']!r} is not "
                          "listed in graphs")
    sim = cfg["simulation"]
    for i, spec in enumerate(sim["graphs"]):
        if spec not in cfg["graphs"]:
            raise ConfigError(f"config key 'simulation.graphs.{i}': {spec!r} is not listed "
                              "in graphs")
    tau = sim["tau_bar"]
    samp = sim["sampling"]
    low = samp.get("low", tau / 10)
    high = samp.get("high", tau)
    if high > tau:
        raise ConfigError(f"config key 'simulation.sampling.high': {high} exceeds "
                          f"simulation.tau_bar = {tau}")
    if low > high:
        raise ConfigError(f"config key 'simulation.sampling.low': {low} exceeds "
                          f"sampling.high = {high}")
    samp["low"], samp["high"] = float(low), float(high)
    for key in ("x", "v"):
        lo, hi = sim["initial"][key]
        if lo > hi:
            raise ConfigError(f"config key 'simulation.initial.{key}': lower end {lo} "
                              f"exceeds upper end {hi}")
