"""The settings package (sdconsensus.settings): every class's defaults are the schema's and
the shipped config's, ``from_config`` of the shipped config gives the defaults, each config
key has one default, and ``BY_NAME`` names every class the jobs receive."""

import dataclasses

import pytest

from sdconsensus import settings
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


def test_by_name_holds_every_settings_class_of_the_package():
    from sdconsensus.settings import base, certification, runs

    defined = {obj for mod in (certification, runs) for obj in vars(mod).values()
               if isinstance(obj, type) and issubclass(obj, base.Settings)
               and obj is not base.Settings}
    assert set(settings.BY_NAME.values()) == defined and len(defined) == 7
    # each is re-exported under its own name, as the jobs and the CLI import it
    assert all(getattr(settings, cls.__name__) is cls for cls in defined)
