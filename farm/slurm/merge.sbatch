#!/usr/bin/env bash
#SBATCH --job-name=octobeam-merge
#SBATCH --cpus-per-task=1
# The merge of the N parts written by render-part.sbatch into OUTPUT (PNG,
# PPM, PFM or a region file, by its name), with their summed counters in
# OUTPUT.stats.json. Submit it to run after the array:
#
#   sbatch --dependency=afterok:ARRAY_JOB --kill-on-invalid-dep=yes \
#       merge.sbatch PARTS_DIR N OUTPUT [MERGE OPTIONS...]
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: sbatch merge.sbatch PARTS_DIR N OUTPUT [MERGE OPTIONS...]" >&2
    exit 2
fi
dir=$1
parts=$2
output=$3
shift 3
files=()
for ((i = 1; i <= parts; i++)); do
    files+=("$dir/part-$i-of-$parts.region")
done
"${OCTOBEAM:-octobeam}" merge "${files[@]}" -o "$output" --stats "$@" > "$output.stats.json.tmp"
mv "$output.stats.json.tmp" "$output.stats.json"
