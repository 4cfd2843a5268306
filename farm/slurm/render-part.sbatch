#!/usr/bin/env bash
#SBATCH --job-name=octobeam-part
#SBATCH --cpus-per-task=1
# One part of an image, as one task of a Slurm job array: part
# $SLURM_ARRAY_TASK_ID of N, where the array is 1-N (a throttle such as
# 1-N%8 is fine).
#
#   sbatch --array=1-N render-part.sbatch PARTS_DIR SCENE [RENDER OPTIONS...]
#
# writes PARTS_DIR/part-I-of-N.region. The render options must be the same
# for every part (`octobeam merge` checks it). A part that is already there
# and complete is skipped (--skip-existing), so submitting the array again
# finishes a render whose tasks were cut short. The octobeam binary is
# $OCTOBEAM, or `octobeam` on the PATH.
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: sbatch --array=1-N render-part.sbatch PARTS_DIR SCENE [RENDER OPTIONS...]" >&2
    exit 2
fi
dir=$1
scene=$2
shift 2
: "${SLURM_ARRAY_TASK_ID:?submit as a job array: sbatch --array=1-N}"
if [ "${SLURM_ARRAY_TASK_MIN:-}" != 1 ]; then
    echo "render-part.sbatch: expected the array 1-N, found ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?}" >&2
    exit 2
fi
parts=$SLURM_ARRAY_TASK_MAX
exec "${OCTOBEAM:-octobeam}" render "$scene" \
    --region-of "$SLURM_ARRAY_TASK_ID/$parts" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --skip-existing \
    -o "$dir/part-$SLURM_ARRAY_TASK_ID-of-$parts.region" \
    "$@"
