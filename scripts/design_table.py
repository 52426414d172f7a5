"""Snakemake job `design_table`: the designed gains tabulated, with their landscapes."""
from typing import TYPE_CHECKING

from sdconsensus.stages import design, run

if TYPE_CHECKING:
    from snakemake.iocontainers import Snakemake

#: the job's Snakemake object (Snakemake puts it into this script's globals; no
#: ``from __future__`` import here, as Snakemake prepends its own lines)
smk: "Snakemake" = globals()["snakemake"]
run(design.design_table, smk)
