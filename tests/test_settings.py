"""The settings objects (sdconsensus.settings): every class's defaults are the schema's and
the shipped config's, ``from_config`` of the shipped config gives the defaults, the mapping
form for Snakemake round-trips, flags build the same objects, and a bad field is refused
with one line naming it."""

import argparse
import dataclasses

import pytest

from sdconsensus import domains, settings
from sdconsensus.config import validate_config

CLASSES = list(settings.BY_NAME.values())


def _node(tree, keys):
    for k in keys:
        if not isinstance(tree, dict) or k not in tree:
            return None
        tree = tree[k]
    return tree


def _plain(value):
    return list(value) if isinstance(value, tuple) else value


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_defaults_are_the_schemas_and_the_shipped_configs(cls, schema, shipped_config):
    checked = 0
    for f in dataclasses.fields(cls):
        keys = f.metadata["config"]
        default = f.default_factory() if f.default is dataclasses.MISSING else f.default
        if keys is None or default is None:
            continue
        node = schema
        for k in keys:
            node = node["properties"][k]
        assert node["default"] == _plain(default), (cls.__name__, f.name)
        # the hand-written config.yaml states the same value where it states the key
        shipped = _node(shipped_config, keys)
        if shipped is not None:
            assert shipped == _plain(default), (cls.__name__, f.name, keys)
        checked += 1
    assert checked >= 1


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_the_shipped_config_gives_the_defaults(cls, schema, shipped_config):
    cfg = validate_config(shipped_config, schema)
    assert cls.from_config(cfg) == cls()
    # and an empty config, every key filled from the schema
    assert cls.from_config(validate_config({}, schema)) == cls()


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_the_mapping_form_round_trips(cls):
    x = cls()
    params = x.as_params()
    assert list(params) == sorted(params)  # sorted: Snakemake compares it as it is
    assert all(not isinstance(v, tuple) for v in params.values())
    assert cls.from_params(params) == x
    with pytest.raises(TypeError, match="unknown settings"):
        cls.from_params(dict(params, colour="red"))


def test_a_changed_object_round_trips_and_compares():
    c = settings.CertificationSettings(tol=1e-3, cells=16, backend="cvxpy", h_min=0.1)
    assert settings.CertificationSettings.from_params(c.as_params()) == c
    assert c != settings.CertificationSettings()
    assert c.replace(tol=1e-4).tol == 1e-4 and c.tol == 1e-3  # frozen: a copy
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.tol = 1.0
    a = settings.AsyncSettings(laws="uniform")
    assert a.laws == ("uniform",) and settings.AsyncSettings.from_params(a.as_params()) == a


def test_from_config_reads_each_field_from_its_key(schema):
    cfg = validate_config({"certify": {"tol": 1e-3, "lifted_cells": 16}, "h_min": 0.01,
                           "bounds": {"search_seed": 7}}, schema)
    c = settings.CertificationSettings.from_config(cfg)
    assert (c.tol, c.cells, c.h_min) == (1e-3, 16, 0.01)
    assert settings.SearchSettings.from_config(cfg).seed == 7  # search_seed → seed
    assert settings.CertificationSettings.from_config(cfg, tol=1e-2).tol == 1e-2
    with pytest.raises(TypeError, match="unknown settings"):
        settings.CertificationSettings.from_config(cfg, colour="red")


def test_flags_build_the_same_objects():
    args = argparse.Namespace(tol=1e-3, margin=None, backend=None, cells=16, order=None,
                              h_min=None, n_grid=50, json=True)
    assert settings.CertificationSettings.from_args(args) == settings.CertificationSettings(
        tol=1e-3, cells=16)
    # the search's grid has a flag, its sequence lengths have none
    assert settings.SearchSettings.from_args(args) == settings.SearchSettings(n_grid=50)
    d = argparse.Namespace(method=["lifted"], grid=[5, 5], tau_bar=None)
    assert settings.DesignSettings.from_args(d).methods == ("lifted",)
    assert settings.AsyncSettings.from_args(argparse.Namespace(
        no_certificate=True)).certify is False


@pytest.mark.parametrize("cls, field, value, message", [
    (settings.CertificationSettings, "tol", 0.5, "tol: 0.5 is outside [1e-09, 0.01] 1/s"),
    (settings.CertificationSettings, "cells", 1, "cells: 1 is outside [2, 200]"),
    (settings.CertificationSettings, "backend", "mosek", "backend: 'mosek' is not one of"),
    (settings.SearchSettings, "n_grid", 5, "n_grid: 5 is outside [10, 100000]"),
    (settings.BracketSettings, "soundness_tol", -1.0, "soundness_tol: -1.0 is outside"),
    (settings.SimulationSettings, "law", "poisson", "law: 'poisson' is not one of"),
    (settings.SimulationSettings, "high", 2.0, "sampling law: needs 0 < low <= high <= "),
    (settings.EvidenceSettings, "runs", 0, "runs: 0 is outside [1, 1000]"),
    (settings.DesignSettings, "methods", ("printed",), "methods: 'printed' has no proof"),
    (settings.AsyncSettings, "laws", ("poisson",), "laws: 'poisson' is not one of"),
    (settings.AsyncSettings, "horizon", 5.0, "horizon: 5 s is too short"),
])
def test_a_bad_field_is_refused_in_one_line_naming_it(cls, field, value, message):
    with pytest.raises(domains.DomainError) as exc:
        cls(**{field: value})
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_law_bounds_default_to_a_tenth_of_tau_bar_and_tau_bar():
    s = settings.SimulationSettings(tau_bar=2.0)
    assert (s.low, s.high) == (0.2, 2.0)
    e = settings.EvidenceSettings(tau_bar=0.5, low=0.1)
    assert (e.low, e.high) == (0.1, 0.5)


def test_schema_defaults_cover_every_keyed_field_once():
    out = settings.schema_defaults()
    keyed = {f.metadata["config"] for cls in CLASSES for f in dataclasses.fields(cls)
             if f.metadata["config"] is not None}
    # fields read from one key by two classes (the evidence reads the simulation's gains)
    # appear once; keys whose default is computed (the law bounds) not at all
    assert set(out) <= keyed
    assert keyed - set(out) == {("simulation", "sampling", "low"),
                                ("simulation", "sampling", "high")}
    assert out[("certify", "tol")] == 1e-4 and out[("seed",)] == settings.DEFAULT_SEED


def test_a_search_must_admit_the_certifications_intervals():
    from sdconsensus.domains import DomainError
    from sdconsensus.settings import CertificationSettings, SearchSettings

    cert = CertificationSettings(h_min=0.1)
    assert SearchSettings.matching(cert) == SearchSettings(h_min=0.1)
    given = SearchSettings(h_min=0.1, search_length=2)
    assert SearchSettings.matching(cert, given) is given
    with pytest.raises(DomainError, match=r"search: h_min = 0\.0 differs .* h_min = 0\.1"):
        SearchSettings.matching(cert, SearchSettings())
