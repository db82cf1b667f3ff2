#!/bin/bash
# The merge step of a sharded run, as a job that depends on the array (docs/runs.md "Runs on Slurm"):
#   sbatch --dependency=afterok:$jid cli/slurm/handsynth-merge.sbatch OUT
# Writes the single run's manifest, arrays and records into OUT, or fails naming the missing,
# duplicated or incomplete shard (`handsynth status OUT` lists them).
#SBATCH --job-name=handsynth-merge
#SBATCH --output=%x-%j.log
set -euo pipefail
exec "${HANDSYNTH:-handsynth}" merge "$@"
