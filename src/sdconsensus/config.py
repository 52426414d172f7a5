"""Validation of the pipeline configuration.

:func:`validate_config` fills the schema's defaults, checks types with JSON Schema,
checks every number against its domain (a schema node's ``x-domain`` names an entry
of :data:`sdconsensus.domains.DOMAINS`, the one place where ranges live, shared with
the command line and the library; any number anywhere must be finite), then checks
what a schema cannot express (graph specs that parse within the memory budget,
h_min below every τ̄, sampling bounds within τ̄, sweep chunks with distinct names,
simulated graphs that are also certified).  Every problem is reported as one
:class:`ConfigError` line naming the key.
"""

from __future__ import annotations

import copy
import math
import pathlib

import jsonschema
import jsonschema.exceptions
import yaml

from sdconsensus import domains, graphs
from sdconsensus.graphs import GraphError, from_spec, slug


class ConfigError(ValueError):
    """A configuration value that the pipeline cannot use."""


def load_schema(path) -> dict:
    """Read a JSON schema written as YAML, with the defaults of the settings objects.

    The keys that a settings object carries (:func:`sdconsensus.settings.schema_defaults`)
    take their defaults from its dataclass, the one place they are written; the schema
    file must not state them again.
    """
    from sdconsensus.settings import schema_defaults

    schema = yaml.safe_load(pathlib.Path(path).read_text())
    for keys, default in schema_defaults().items():
        node = schema
        for k in keys:
            node = node["properties"][k]
        if "default" in node:
            raise ConfigError(f"schema {path}: '{'.'.join(keys)}' states a default; it comes "
                              "from sdconsensus.settings")
        node["default"] = copy.deepcopy(default)
    _fill_enums(schema)
    return schema


def enum_lists() -> dict:
    """The lists a schema node names with ``x-enum``, from the modules that own them."""
    from sdconsensus import families, modes
    from sdconsensus.asynchronous import ASYNC_LAWS
    from sdconsensus.asynchronous import VARIANTS as ASYNC_VARIANTS
    from sdconsensus.settings import CertificationSettings
    from sdconsensus.simulate import SAMPLING_LAWS

    return {"variants": modes.VARIANTS, "methods": families.METHODS,
            "valid_methods": families.VALID_METHODS, "backends": CertificationSettings.BACKENDS,
            "sampling_laws": SAMPLING_LAWS, "async_laws": ASYNC_LAWS,
            "async_variants": ASYNC_VARIANTS}


def _fill_enums(node, lists=None):
    """Give every node with ``x-enum: name`` the allowed values of that list."""
    lists = enum_lists() if lists is None else lists
    if isinstance(node, dict):
        if "x-enum" in node:
            node["enum"] = list(lists[node["x-enum"]])
        for v in node.values():
            _fill_enums(v, lists)
    elif isinstance(node, list):
        for v in node:
            _fill_enums(v, lists)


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
    _finite_numbers(cfg, [])
    cfg = _expand_ranges(cfg)
    _domain_checks(cfg, schema, schema, [])
    _semantic_checks(cfg)
    return _sorted(cfg)


def _finite_numbers(value, path):
    """Every number of the config is finite (JSON Schema's bounds let nan through)."""
    if isinstance(value, dict):
        for k, v in value.items():
            _finite_numbers(v, path + [k])
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _finite_numbers(v, path + [i])
    elif isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"config key '{_key(path)}': {value!r} is not a finite number")


def _domain_checks(value, schema, root, path):
    """Check each value under a schema node with ``x-domain`` against that domain."""
    schema = _resolve(schema, root)
    kind = schema.get("x-domain")
    if kind is not None:
        values = value if isinstance(value, list) else [value]
        for i, v in enumerate(values):
            where = _key(path + [i]) if isinstance(value, list) else _key(path)
            try:
                domains.check(kind, v, f"config key '{where}'")
            except domains.DomainError as exc:
                raise ConfigError(str(exc)) from None
        return
    if isinstance(value, dict):
        props = schema.get("properties", {})
        extra = schema.get("additionalProperties")
        for k, v in value.items():
            sub = props.get(k, extra if isinstance(extra, dict) else None)
            if sub is not None:
                _domain_checks(v, sub, root, path + [k])


def expand_range(r) -> list:
    """The values of a ``{start, stop, num, spacing}`` range, to 12 significant digits.

    (Significant digits, not decimals: a range of small values keeps them.)
    """
    import numpy as np

    if r.get("spacing", "linear") == "log":
        vals = np.geomspace(r["start"], r["stop"], r["num"])
    else:
        vals = np.linspace(r["start"], r["stop"], r["num"])
    return sorted({float(f"{v:.12g}") for v in vals})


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
    from sdconsensus.analysis import sweeps as sweeplib

    for name, sweep in cfg["sweeps"].items():
        for i, spec in enumerate(sweep.get("graphs", [])):
            try:
                # parsed and budgeted, not built: a sweep's big graphs are built by its jobs
                graphs.check_spec(spec)
            except GraphError as exc:
                raise ConfigError(f"config key 'sweeps.{name}.graphs.{i}': {exc}") from None
        try:
            sweeplib.chunks(name, sweeplib.resolve(sweep, cfg))
        except ValueError as exc:
            raise ConfigError(f"config key 'sweeps.{name}': {exc}") from None
    h_min = cfg["h_min"]
    taus = [("tau_bar", cfg["tau_bar"]), ("curves.tau_bar", cfg["curves"]["tau_bar"]),
            ("curves.tau_bars", cfg["curves"]["tau_bars"]),
            ("simulation.tau_bar", cfg["simulation"]["tau_bar"])]
    taus += [(f"sweeps.{n}.tau_bar", sw["tau_bar"]) for n, sw in cfg["sweeps"].items()
             if "tau_bar" in sw]
    for key, values in taus:
        listed = isinstance(values, list)
        for i, tau in enumerate(values if listed else [values]):
            where = f"{key}.{i}" if listed else key
            try:
                domains.check_h_min(h_min, tau, f"config key '{where}'")
            except domains.DomainError:
                raise ConfigError(f"config key '{where}': {tau!r} is not above h_min = "
                                  f"{h_min!r} (every tau_bar must exceed h_min)") from None
    if cfg["curves"]["graph"] not in cfg["graphs"]:
        raise ConfigError(f"config key 'curves.graph': {cfg['curves']['graph']!r} is not "
                          "listed in graphs")
    sim = cfg["simulation"]
    for i, spec in enumerate(sim["graphs"]):
        if spec not in cfg["graphs"]:
            raise ConfigError(f"config key 'simulation.graphs.{i}': {spec!r} is not listed "
                              "in graphs")
    _check_beyond(cfg)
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
    # the evidence's worst sequences hold bursts of intervals max(h_min, tau_bar/1000)
    burst = min(samp["low"], max(cfg["h_min"], tau / 1000))
    for key, horizon, shortest in (("simulation.horizon", sim["horizon"], samp["low"]),
                                   ("evidence.horizon", cfg["evidence"]["horizon"], burst)):
        try:
            domains.check("sampling_instants", horizon / shortest,
                          f"config key '{key}' (sampling instants of one run)")
        except domains.DomainError as exc:
            raise ConfigError(str(exc)) from None
    for key in ("x", "v"):
        lo, hi = sim["initial"][key]
        if lo > hi:
            raise ConfigError(f"config key 'simulation.initial.{key}': lower end {lo} "
                              f"exceeds upper end {hi}")


def key_table(schema) -> str:
    """Every key of the configuration, as a Markdown table (the README's is this).

    Rows follow the schema: dotted key, what it means (the schema's description), default.
    """
    rows = []

    def fmt(value):
        if isinstance(value, dict) and not value:
            return "`{}`"
        text = yaml.safe_dump(value, default_flow_style=True, width=1000).strip()
        text = text.removesuffix("...").strip()
        return f"`{text}`"

    def walk(node, prefix):
        node = _resolve(node, schema)
        props = node.get("properties")
        if node.get("type") == "object" and props:
            for key, sub in props.items():
                walk(sub, f"{prefix}{key}.")
            return
        extra = node.get("additionalProperties")
        if node.get("type") == "object" and isinstance(extra, dict):
            walk(extra, f"{prefix}<name>.")
            return
        desc = " ".join(str(node.get("description", "")).split())
        if not desc and "oneOf" in node:
            desc = " ".join(str(_resolve(node["oneOf"][0], schema).get("description", ""))
                            .split())
        if "x-domain" in node:
            desc = f"{desc} Domain {domains.DOMAINS[node['x-domain']].describe()}."
        default = fmt(node["default"]) if "default" in node else "(none)"
        desc = desc.replace("|", "\\|")
        rows.append(f"| `{prefix[:-1]}` | {desc} | {default} |")

    for key, sub in schema["properties"].items():
        walk(sub, f"{key}.")
    return "\n".join(["| key | meaning | default |", "|---|---|---|"] + rows) + "\n"


def _check_beyond(cfg):
    """Cross-key checks of the ``asynchronous`` and ``design`` sections."""
    for section in ("asynchronous", "design"):
        if cfg[section]["graphs"] is None:
            cfg[section]["graphs"] = list(cfg["simulation"]["graphs"])
        for i, spec in enumerate(cfg[section]["graphs"]):
            if spec not in cfg["graphs"]:
                raise ConfigError(f"config key '{section}.graphs.{i}': {spec!r} is not listed "
                                  "in graphs")
    a = cfg["asynchronous"]
    if a["graphs"] and a["variants"]:
        if a["low"] is None:
            a["low"] = a["tau_bar"] / 10
        if a["high"] is None:
            a["high"] = a["tau_bar"]
        try:
            domains.check_horizon(a["horizon"], a["tau_bar"], "config key 'asynchronous.horizon'")
        except domains.DomainError:
            least = domains.MIN_HORIZON_TAU_BARS
            raise ConfigError(f"config key 'asynchronous.horizon': {a['horizon']} s is too short "
                              f"to fit a decay rate (at least {least} tau_bar = "
                              f"{least * a['tau_bar']:g} s)") from None
        if not 0 < a["low"] <= a["high"] <= a["tau_bar"]:
            raise ConfigError(f"config key 'asynchronous.low': the law needs 0 < low <= high "
                              f"<= tau_bar, got low={a['low']}, high={a['high']}, "
                              f"tau_bar={a['tau_bar']}")
        try:
            domains.check("sampling_instants", a["horizon"] / a["low"],
                          "config key 'asynchronous.horizon' (broadcasts of one agent in "
                          "one run)")
        except domains.DomainError as exc:
            raise ConfigError(str(exc)) from None
    d = cfg["design"]
    for key in ("kp_range", "kd_range"):
        lo, hi = d[key]
        if not lo < hi:
            raise ConfigError(f"config key 'design.{key}': {d[key]!r} needs low < high")
    for i, x in enumerate(d["compare"]):
        try:
            domains.check("gain", x, f"config key 'design.compare.{i}'")
        except domains.DomainError as exc:
            raise ConfigError(str(exc)) from None
