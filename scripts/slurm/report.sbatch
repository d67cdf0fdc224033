#!/bin/bash
# Table I from the finished runs (submitted by submit.sh to start after the whole array).
#SBATCH --job-name=sparkrl-table1-report
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail
: "${EXPERIMENT:?set EXPERIMENT}"
exec "${SPARK_TRAINER:-spark-trainer}" report --experiment "$EXPERIMENT" --out "${TABLE:-$EXPERIMENT/table1.md}"
