"""Stage ``provenance``: code revision, config hash, packages and platform of the run."""

from __future__ import annotations

from sdconsensus import io
from sdconsensus import provenance as prov
from sdconsensus.stages import log


def provenance(*, config_hash, seed, root, commit, dirty, repository, json):
    record = prov.collect(config_hash, seed, root,
                          git=dict(commit=commit, dirty=dirty, repository=repository))
    io.write_json(json, record)
    log.info("commit %s (dirty: %s), config %s, packages %s", record["commit"],
             record["dirty"], record["config_hash"], record["packages"])
