#!/bin/bash
# Plans the Table I experiment and submits it to Slurm as a job array (one task per run) plus a report job
# that runs after the array.
#
#   scripts/slurm/submit.sh EXPERIMENT_DIR [spark-trainer experiment options...]
#   e.g. scripts/slurm/submit.sh /shared/exp-paper --budget paper --seeds 5
#
# Environment: SPARK_TRAINER (the binary; default: spark-trainer on PATH), MAX_PARALLEL (array throttle,
# default 8), SBATCH_EXTRA (more sbatch options, e.g. "--partition=cpu --time=48:00:00").
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
experiment="${1:?usage: submit.sh EXPERIMENT_DIR [experiment options]}"
shift
bin="${SPARK_TRAINER:-spark-trainer}"
runs="$("$bin" experiment --out "$experiment" --plan-only "$@" | sed -n 's/^planned \([0-9]*\) runs.*/\1/p')"
[ -n "$runs" ] || { echo "planning failed" >&2; exit 1; }
export EXPERIMENT="$experiment" SPARK_TRAINER="$bin"
array=$(sbatch --parsable --export=ALL ${SBATCH_EXTRA:-} --array="0-$((runs - 1))%${MAX_PARALLEL:-8}" \
  "$here/table1.sbatch")
report=$(sbatch --parsable --export=ALL ${SBATCH_EXTRA:-} --dependency="afterany:${array}" "$here/report.sbatch")
echo "submitted array job $array ($runs runs) and report job $report"
