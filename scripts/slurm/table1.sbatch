#!/bin/bash
# One run of the Table I grid per array task: `spark-trainer run` with the task's index. Every run is
# resumable (it continues from its checkpoint), so the array may be requeued or resubmitted freely.
# Submit with scripts/slurm/submit.sh, which plans the experiment and sizes the array.
#SBATCH --job-name=sparkrl-table1
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%A_%a.out
#SBATCH --requeue
set -euo pipefail
: "${EXPERIMENT:?set EXPERIMENT to the experiment directory (made by spark-trainer experiment --plan-only)}"
exec "${SPARK_TRAINER:-spark-trainer}" run --experiment "$EXPERIMENT" --index "$SLURM_ARRAY_TASK_ID"
