# Snakemake's default workflow profile. Snakemake looks for profiles/default/ next to the
# Snakefile (and in the working directory) and applies it to every run of this workflow:
# `snakemake -c2` needs nothing else. A key given on the command line wins, and
# `--workflow-profile none` turns the profile off. It combines with a general profile such
# as workflow/profiles/slurm (a key set in both takes this file's value).

# Snakemake's greedy scheduler instead of its default, the ILP one. Every job here is one
# thread with small memory, so the two pick the same jobs; the ILP scheduler solves an
# integer programme (pulp and its CBC solver, in processes of their own) at every step,
# which on 2 cores competes with the jobs for the CPU (README, "Running it").
scheduler: greedy
