#!/usr/bin/env bash
# One clip's segments as a Slurm job array: task K runs segment K of a plan made beforehand
# on a shared file system; the join runs once every task succeeded (docs/segments.md):
#
#   retarget plan --input ref.mp4 --rig subject/ --segments 8 -o plan.json
#   id=$(sbatch --parsable --array=0-7 engines/slurm/segments.sbatch plan.json)
#   sbatch --dependency=afterok:$id --wrap "retarget join plan.json -o ref.retargeted.mp4"
#
# --array must cover the plan's segments (0 to N-1). A requeued or rerun task whose segment
# is complete skips it. For a batch list, run `retarget batch jobs.csv --row
# "$SLURM_ARRAY_TASK_ID"` instead, with --array=0-(rows-1).
#SBATCH --job-name=retarget-segments
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --requeue
#SBATCH --output=retarget-%A_%a.log
set -euo pipefail
plan=${1:?usage: sbatch --array=0-N segments.sbatch plan.json}
: "${SLURM_ARRAY_TASK_ID:?run this as a Slurm job array (sbatch --array=0-N)}"
exec "${RETARGET:-retarget}" -q --plan "$plan" --segment "$SLURM_ARRAY_TASK_ID"
