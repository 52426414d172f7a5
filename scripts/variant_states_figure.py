"""Snakemake job `variant_states_figure`: positions and velocities of one variant."""
from typing import TYPE_CHECKING

from sdconsensus.stages import figures, run

if TYPE_CHECKING:
    from snakemake.iocontainers import Snakemake

#: the job's Snakemake object (Snakemake puts it into this script's globals; no
#: ``from __future__`` import here, as Snakemake prepends its own lines)
smk: "Snakemake" = globals()["snakemake"]
run(figures.variant_states_figure, smk)
