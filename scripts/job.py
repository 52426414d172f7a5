"""The one Snakemake ``script:`` of every rule: hand the job to its stage by rule name.

:func:`sdconsensus.stages.run_job` finds the job function named like the rule, passes it
the rule's named inputs, outputs, params (settings objects rebuilt by name), logs and
wildcards, and reports a failure in one line with the full reason in the rule's log.
"""
from typing import TYPE_CHECKING

from sdconsensus.stages import run_job

if TYPE_CHECKING:
    from snakemake.script import Snakemake

#: the job's Snakemake object (Snakemake puts it into this script's globals; no
#: ``from __future__`` import here, as Snakemake prepends its own lines)
smk: "Snakemake" = globals()["snakemake"]
run_job(smk)
