#!/usr/bin/env bash
# Build seconds of the default method (`octobeam stats SCENE`'s
# build_seconds: all it builds before rendering, the beams' octree, links
# and cells and bvh-wide) of two octobeam binaries side by side, runs
# alternating, medians of REPEATS (5): a markdown table on stdout, for the
# eight SPD scenes of scenes/, balls-5, teapot-12, teapot-24 and both paper
# scenes (and balls-6 with BALLS6, as in beam-all.sh). Build the binaries
# first, e.g. from two worktrees, each with `cargo build --release`.
#
# Usage: docs/bench/builds.sh OLD_BINARY NEW_BINARY [REPEATS]
set -euo pipefail
caller=$PWD
absolute() { case $1 in /*) echo "$1" ;; *) echo "$caller/$1" ;; esac; }
[ $# -ge 2 ] || { echo "usage: builds.sh OLD_BINARY NEW_BINARY [REPEATS]" >&2; exit 2; }
old=$(absolute "$1")
new=$(absolute "$2")
repeats=${3:-5}
# shellcheck source=docs/bench/balls6.sh
source "$(dirname "$0")/balls6.sh"
balls6_from_env builds.sh
cd "$(dirname "$0")/../.."
scenes="balls-4 gears-4 lattice-12 mount-6 rings-7 teapot-6 tetra-6 tree-11"
scenes="$scenes balls-5 teapot-12 teapot-24 paper-random paper-cluster"
if [ -n "$balls6" ]; then
    link_balls6
    scenes="$scenes balls-6"
fi
seconds() { "$1" stats "$2" --primary beam | sed -n 's/^  "build_seconds": \([0-9.e-]*\),*$/\1/p'; }
objects() { "$new" stats "$1" --primary rays --accel brute | sed -n 's/^  "objects": \([0-9]*\),*$/\1/p'; }
echo "| scene | objects | old build s | new build s | old / new |"
echo "|---|---:|---:|---:|---:|"
for scene in $scenes; do
    runs=()
    for _ in $(seq "$repeats"); do
        runs+=("old $(seconds "$old" "$scene")" "new $(seconds "$new" "$scene")")
    done
    printf '%s\n' "${runs[@]}" | python3 -c "
import statistics, sys
runs = {}
for line in sys.stdin:
    which, s = line.split()
    runs.setdefault(which, []).append(float(s))
old, new = statistics.median(runs['old']), statistics.median(runs['new'])
print(f'| $scene | $(objects "$scene") | {old:.3f} | {new:.3f} | {old / new:.2f} |')"
done
