"""The settings classes' common ground (sdconsensus.settings.base): the mapping form for
Snakemake round-trips, objects are frozen and compare by value, ``from_config`` reads each
field from its key, and flags build the same objects."""

import argparse
import dataclasses

import pytest

from sdconsensus import settings
from sdconsensus.config import validate_config

CLASSES = list(settings.BY_NAME.values())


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


def test_a_field_names_its_key_domain_and_flag():
    from sdconsensus.settings.base import setting

    f = setting("certify", "tol", default=1e-4, domain="tol", flag="")
    assert f.default == 1e-4
    assert dict(f.metadata) == {"config": ("certify", "tol"), "domain": "tol", "flag": ""}
    g = setting(factory=list)
    assert g.default_factory() == [] and g.metadata["config"] is None
