#!/bin/bash
# One shard of a handsynth run per array task (docs/runs.md "Runs on Slurm").
#   jid=$(sbatch --parsable --array=0-7 cli/slurm/handsynth-array.sbatch OUT generate-args...)
#   sbatch --dependency=afterok:$jid cli/slurm/handsynth-merge.sbatch OUT
# Task I of N writes shard I/N (--shard slurm) into OUT, a directory on the cluster file system
# that every task shares. --resume: a resubmitted array continues each shard after its last
# complete pose (a shard that never started starts). --signal: Slurm sends SIGTERM 120 s
# before the time limit; handsynth finishes the chunks in flight, lists them and exits 143, so
# nothing is lost but the time. HANDSYNTH: the program (default: handsynth on PATH).
#SBATCH --job-name=handsynth
#SBATCH --output=%x-%A_%a.log
#SBATCH --signal=B:TERM@120
#SBATCH --cpus-per-task=2
set -euo pipefail
out=$1
shift
exec "${HANDSYNTH:-handsynth}" generate "$@" --out "$out" --shard slurm --resume \
  --threads "${SLURM_CPUS_PER_TASK:-0}"
