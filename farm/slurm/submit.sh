#!/usr/bin/env bash
# Renders SCENE as N parts on a Slurm cluster and merges them into OUTPUT:
# a job array of N tasks (render-part.sbatch), then one merge job that runs
# when every task has succeeded (merge.sbatch); it is cancelled if one fails.
#
#   farm/slurm/submit.sh [--wait] N SCENE OUTPUT [RENDER OPTIONS...]
#
# The parts and the jobs' logs go to OUTPUT.parts/. With --wait, waits for
# the merge and exits with its status. Slurm's own options (partition,
# account, time) go in SBATCH_* environment variables (SBATCH_PARTITION,
# SBATCH_ACCOUNT, SBATCH_TIMELIMIT), which sbatch reads; the octobeam binary
# is $OCTOBEAM or `octobeam` on the PATH of the compute nodes, and OUTPUT's
# directory must be shared by them. To finish a render whose tasks were cut
# short, run the same command again: finished parts are skipped.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
wait=()
if [ "${1:-}" = --wait ]; then
    wait=(--wait)
    shift
fi
if [ $# -lt 3 ]; then
    echo "usage: $0 [--wait] N SCENE OUTPUT [RENDER OPTIONS...]" >&2
    exit 2
fi
parts=$1
scene=$2
output=$3
shift 3
case $parts in
    '' | *[!0-9]* | 0) echo "$0: expected a number of parts from 1, found '$parts'" >&2; exit 2 ;;
esac
dir=$output.parts
mkdir -p "$dir"
array=$(sbatch --parsable --array="1-$parts" --output="$dir/part-%a.log" \
    "$here/render-part.sbatch" "$dir" "$scene" "$@")
array=${array%%;*}
echo "render: job array $array ($parts parts in $dir)"
if ! merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
    --output="$dir/merge.log" "${wait[@]}" "$here/merge.sbatch" "$dir" "$parts" "$output"); then
    echo "$0: the render or the merge failed; see the logs in $dir" >&2
    exit 1
fi
if [ ${#wait[@]} -gt 0 ]; then
    echo "merge: job ${merge%%;*} wrote $output and $output.stats.json"
else
    echo "merge: job ${merge%%;*} will write $output and $output.stats.json"
fi
