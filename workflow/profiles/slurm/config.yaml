# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm).
#
#   pip install snakemake-executor-plugin-slurm      # once, in the pipeline's environment
#   snakemake --profile workflow/profiles/slurm      # instead of `snakemake -c2`
#
# Snakemake (8 and later, which pyproject.toml requires) looks in a profile directory for
# profile.yaml or config.yaml, and takes either; this profile keeps one file, config.yaml,
# the name every Snakemake version since 8 reads (snakemake/cli.py: get_profile_dir). Every key is a command-line option without its leading dashes, so any of
# them can be overridden on the command line. Per-rule resources (runtime in minutes,
# mem_mb) are set in the rules themselves (workflow/rules/*.smk); the defaults below
# apply to every other rule. To point the profile at your own cluster, change
# slurm_partition (and usually remove slurm-no-account and set slurm_account).

# Submit every job with sbatch and poll its state.
executor: slurm

# At most this many jobs queued or running at once.
jobs: 50

# Seconds to wait for an output file to appear on a shared file system after its job ends.
latency-wait: 30

# Resources of rules that do not set their own.
default-resources:
  # Partition (queue) to submit to: the one-node test cluster's is "debug".
  slurm_partition: debug
  # Wall-clock limit per job, minutes.
  runtime: 30
  # Memory per job, MB.
  mem_mb: 2000
  # Cores per job: every job of this workflow is single-threaded.
  cpus_per_task: 1

# Submit without an account (clusters without accounting). Remove it, and set
# slurm_account under default-resources, where your cluster requires one.
slurm-no-account: true

# Poll job states with squeue: works without SLURM's accounting database, where the
# default (sacct) would wait forever.
slurm-status-command: squeue

# First status check after this many seconds (the default is tuned for large clusters).
slurm-init-seconds-before-status-checks: 5

# Keep the SLURM logs of each job next to the workflow's own logs.
slurm-logdir: logs/slurm

# A job killed by the scheduler leaves incomplete outputs: rerun them.
rerun-incomplete: true

# Print the reason for each job and the scheduler's job ids.
printshellcmds: false
