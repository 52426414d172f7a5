"""Snakemake job `check`: the reproduced bounds against the stored expectations."""
from typing import TYPE_CHECKING

from sdconsensus.stages import check, run

if TYPE_CHECKING:
    from snakemake.iocontainers import Snakemake

#: the job's Snakemake object (Snakemake puts it into this script's globals; no
#: ``from __future__`` import here, as Snakemake prepends its own lines)
smk: "Snakemake" = globals()["snakemake"]
run(check.check, smk)
