"""Settings objects: the only defaults of the library, the pipeline and the CLI.

Each group of settings that travels together is one frozen dataclass.  It is built by
one function from the validated ``config.yaml`` (:meth:`Settings.from_config`) and by one
from the command line's parsed flags (:meth:`Settings.from_args`); the stages, the library
and the CLI pass it whole instead of its fields one by one.  Every field is checked
against its domain (:data:`sdconsensus.domains.DOMAINS`) when the object is made, so a
bad value is refused with one line naming it, wherever it comes from.

Each field names the config key it is read from (:func:`setting`).  The config schema
(``workflow/schemas/config.schema.yaml``) takes the defaults of those keys from here
(:func:`schema_defaults`, used by :func:`sdconsensus.config.load_schema`), so the two
cannot disagree.

Snakemake passes a settings object to a job as a plain mapping (:meth:`Settings.as_params`),
which is what its ``params:`` compare to decide a rerun; the job entry
(:func:`sdconsensus.stages.run_job`) turns it back into the object by the parameter's name
(:data:`BY_NAME`).

The classes live in :mod:`~sdconsensus.settings.certification` (certificates, bounds,
brackets, the design) and :mod:`~sdconsensus.settings.runs` (simulations, the Monte Carlo
evidence, the asynchronous exchange), their common ground in
:mod:`~sdconsensus.settings.base`; all are imported from here.
"""

from __future__ import annotations

import dataclasses

from sdconsensus.settings.base import DEFAULT_SEED, Settings, setting
from sdconsensus.settings.certification import (
    BracketSettings,
    CertificationSettings,
    DesignSettings,
    SearchSettings,
)
from sdconsensus.settings.runs import AsyncSettings, EvidenceSettings, SimulationSettings

__all__ = ["DEFAULT_SEED", "BY_NAME", "AsyncSettings", "BracketSettings",
           "CertificationSettings", "DesignSettings", "EvidenceSettings", "SearchSettings",
           "Settings", "SimulationSettings", "schema_defaults", "setting"]

#: a ``params:`` name -> the settings class it carries (see the module docstring)
BY_NAME = {"certification": CertificationSettings, "search": SearchSettings,
           "bracket": BracketSettings, "simulation": SimulationSettings,
           "evidence": EvidenceSettings, "design": DesignSettings,
           "asynchronous": AsyncSettings}


def schema_defaults() -> dict:
    """Config key path -> default value (lists for tuples) of every settings field.

    A key read by two classes (the evidence reads the simulation's gains) has one default:
    the second class refers to the first one's, and this checks that they agree.  Keys whose
    default is ``None`` (computed from other keys) and fields without a config key are left
    out.
    """
    out = {}
    for cls in BY_NAME.values():
        for f in dataclasses.fields(cls):
            default = f.default_factory() if f.default is dataclasses.MISSING else f.default
            if default is None or f.metadata["config"] is None:
                continue
            default = list(default) if isinstance(default, tuple) else default
            key = f.metadata["config"]
            if out.setdefault(key, default) != default:
                raise AssertionError(f"config key {'.'.join(key)}: two defaults, "
                                     f"{out[key]!r} and {default!r}")
    return out
