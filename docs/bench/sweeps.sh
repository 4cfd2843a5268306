#!/usr/bin/env bash
# Reproduces the sweeps behind octobeam's defaults (docs/design/defaults.md
# says what each one measured, and what was found): one benchmark run, or
# one callgrind run, per option value, each into a directory of its own, so
# that the reports can be compared side by side.
#
#   docs/bench/sweeps.sh [OUT [SWEEP...]]
#
# OUT (default: sweeps-out, relative to the directory you run the script
# from) receives OUT/SWEEP/VALUE/ with the benchmark's report.md,
# results.csv, results.json and SVG figures. The callgrind sweeps also write
# OUT/SWEEP/callgrind.tsv (instructions per primary ray inside
# render::trace_primary, one line per run), with the callgrind output files
# in OUT/SWEEP/callgrind/.
#
# SWEEP is any of: octree-rule mailbox grid-lambda insertion-order sah-bins
# beam-threshold beam-cells tile (default: all of them, in that order). The
# whole set takes hours; run it on a quiet machine, a sweep at a time if
# need be.
#
# Environment:
#   REPEATS  timed runs per benchmark cell (default 3)
#   BALLS6   an NFF file of SPD's balls at size 6 (597 thousand spheres; not
#            shipped in scenes/, generate it with SPD's balls program as
#            scenes/README.md describes, size 6). Used by insertion-order and
#            beam-cells when set; skipped otherwise.
#   CALLGRIND_FUNCTION  the function whose inclusive count is taken
#            (default 'render::trace_primary')
#
# Beyond the forms of `octobeam bench` and `octobeam render` that
# docs/design/defaults.md lists, this script uses the bench options
# --octree-max-depth, --max-depth and --tile, and
# `octobeam stats SCENE --accel NAME` for structure reports.
set -euo pipefail

caller=$PWD
out=${1:-sweeps-out}
case $out in /*) ;; *) out=$caller/$out ;; esac
if [ $# -gt 0 ]; then shift; fi
requested=("$@")

all_sweeps=(octree-rule mailbox grid-lambda insertion-order sah-bins beam-threshold beam-cells tile)
for s in ${requested[@]+"${requested[@]}"}; do
    case " ${all_sweeps[*]} " in
        *" $s "*) ;;
        *) echo "sweeps.sh: unknown sweep '$s' (expected one of: ${all_sweeps[*]})" >&2; exit 2 ;;
    esac
done

# shellcheck source=docs/bench/balls6.sh
source "$(dirname "$0")/balls6.sh"
balls6_from_env sweeps.sh

cd "$(dirname "$0")/../.."
cargo build --release

bin=./target/release/octobeam
repeats=${REPEATS:-3}
function_name=${CALLGRIND_FUNCTION:-render::trace_primary}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

have_valgrind=yes
if ! command -v valgrind >/dev/null || ! command -v callgrind_annotate >/dev/null; then
    have_valgrind=no
    echo "sweeps.sh: valgrind or callgrind_annotate not found; the callgrind runs are skipped" >&2
fi

# want SWEEP: whether SWEEP is to run.
want() {
    local s
    [ ${#requested[@]} -eq 0 ] && return 0
    for s in ${requested[@]+"${requested[@]}"}; do
        [ "$s" = "$1" ] && return 0
    done
    return 1
}

# bench DIR OPTION...: one benchmark run into DIR.
bench() {
    local dir=$1
    shift
    mkdir -p "$dir"
    echo "== bench -> $dir" >&2
    "$bin" bench "$@" --repeats "$repeats" --threads 1 --quiet --out "$dir"
}

# callgrind SWEEP LABEL SCENE WIDTH HEIGHT SPP OPTION...: one render of
# primary and shadow rays under callgrind, the paper's configuration (beams
# for primary rays, octree-links for the rest), without --stats (it turns on
# the beam tracer's phase timers, which the recorded counts did not have).
# Appends the instructions per primary ray inside the function to
# OUT/SWEEP/callgrind.tsv.
callgrind() {
    local sweep=$1 label=$2 scene=$3 width=$4 height=$5 spp=$6
    shift 6
    [ "$have_valgrind" = yes ] || return 0
    local dir=$out/$sweep/callgrind
    local table=$out/$sweep/callgrind.tsv
    local name
    name=$(basename "$scene" .nff)
    local file=$dir/$label-$name-${width}x$height-spp$spp.out
    mkdir -p "$dir"
    [ -f "$table" ] || printf 'configuration\tscene\tresolution\tspp\tinstructions\tprimary_rays\tper_primary_ray\n' >"$table"
    echo "== callgrind $sweep $label $name ${width}x$height spp $spp" >&2
    valgrind --tool=callgrind --callgrind-out-file="$file" \
        "$bin" render "$scene" --width "$width" --height "$height" --spp "$spp" \
        --max-depth 1 --threads 1 -o "$tmp/render.ppm" \
        --primary beam --accel octree-links "$@" >"$file.log" 2>&1
    local instructions
    instructions=$(callgrind_annotate --inclusive=yes "$file" |
        grep -F "$function_name " | head -n 1 | awk '{ gsub(",", "", $1); print $1 }') || true
    local rays=$((width * height * spp))
    local per_ray=?
    if [ -n "$instructions" ]; then
        per_ray=$(awk -v i="$instructions" -v r="$rays" 'BEGIN { printf "%.0f", i / r }')
    else
        instructions=?
        echo "sweeps.sh: '$function_name' not found in $file" >&2
    fi
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$label" "$name" "${width}x$height" "$spp" \
        "$instructions" "$rays" "$per_ray" >>"$table"
}

# The four scenes of the octree-rule and mailbox sweeps, and the five of the
# grid and bvh-sah sweeps; the beam tracer's four.
rule_scenes=balls-4,teapot-6,gears-4,paper-random
grid_scenes=balls-4,teapot-6,gears-4,paper-random,paper-cluster
beam_scenes=paper-random,paper-cluster,balls-4,teapot-6

# Primary and shadow rays (--max-depth 1) at 512x512, one sample per pixel.
render_cell=(--resolutions 512x512 --spp 1 --max-depth 1)

# Octree build rule: max objects per leaf by depth limit, octree-links.
# Warning: 1 and 2 objects per leaf grow to millions of nodes on teapot-6
# and gears-4 at depths 10 and 12 (teapot-6 at 2 objects, depth 10: 6.3
# million nodes, 800 MB); this is why they lose, and it needs the memory.
if want octree-rule; then
    for depth in 6 8 10 12; do
        for objects in 1 2 4 8; do
            bench "$out/octree-rule/objects-$objects-depth-$depth" \
                --scenes "$rule_scenes" --methods octree-links "${render_cell[@]}" \
                --max-objects "$objects" --octree-max-depth "$depth"
        done
    done
    for objects in 12 16; do
        bench "$out/octree-rule/objects-$objects-depth-10" \
            --scenes "$rule_scenes" --methods octree-links "${render_cell[@]}" \
            --max-objects "$objects" --octree-max-depth 10
    done
fi

# Mailboxing on and off (the recorded numbers are octree-links'; the grid
# shares the option). --max-objects 8 keeps the default octree rule on
# paper-random, where the benchmark would otherwise take the paper's rule.
if want mailbox; then
    for mailbox in on off; do
        bench "$out/mailbox/$mailbox" \
            --scenes "$rule_scenes" --methods octree-links,grid "${render_cell[@]}" \
            --max-objects 8 --mailbox "$mailbox"
    done
fi

# Grid cells per object.
if want grid-lambda; then
    for lambda in 1 2 4 8 16 32; do
        bench "$out/grid-lambda/$lambda" \
            --scenes "$grid_scenes" --methods grid "${render_cell[@]}" \
            --grid-lambda "$lambda"
    done
fi

# bvh-gs insertion order: renders, and the structure report (max_depth,
# sah_cost) of each tree.
if want insertion-order; then
    order_scenes=(balls-4 teapot-6 tetra-6)
    if [ -n "$balls6" ]; then order_scenes+=("$balls6"); fi
    for order in file shuffled; do
        dir=$out/insertion-order/$order
        bench "$dir" --scenes "$(IFS=,; echo "${order_scenes[*]}")" --methods bvh-gs \
            "${render_cell[@]}" --insertion-order "$order"
        for scene in "${order_scenes[@]}"; do
            "$bin" stats "$scene" --primary rays --accel bvh-gs --insertion-order "$order" \
                >"$dir/structure-$(basename "$scene" .nff).json"
        done
    done
fi

# bvh-sah bins per axis (2 to 32): renders and structure reports.
if want sah-bins; then
    for bins in 4 8 12 16 24 32; do
        dir=$out/sah-bins/$bins
        bench "$dir" --scenes "$grid_scenes" --methods bvh-sah "${render_cell[@]}" \
            --sah-bins "$bins"
        for scene in ${grid_scenes//,/ }; do
            "$bin" stats "$scene" --primary rays --accel bvh-sah --sah-bins "$bins" \
                >"$dir/structure-$scene.json"
        done
    done
fi

# Beam threshold: instructions per primary ray (the measure the default was
# chosen by) at 640x480 (the recorded balls-4 and paper-scene runs) and at
# 320x240 (the first choice of 32, over four scenes), then wall-clock
# primary visibility. The beam sweeps keep the default octree rule on every
# scene (--max-objects 8), as `render` does.
if want beam-threshold; then
    for threshold in 1 4 8 32 128 1000000; do
        for scene in balls-4 paper-random paper-cluster; do
            callgrind beam-threshold "threshold-$threshold" "$scene" 640 480 1 \
                --beam-threshold "$threshold"
        done
        for scene in balls-4 teapot-6 paper-random paper-cluster; do
            callgrind beam-threshold "threshold-$threshold" "$scene" 320 240 1 \
                --beam-threshold "$threshold"
        done
        bench "$out/beam-threshold/$threshold" --primary-only \
            --scenes "$beam_scenes" --methods beam --resolutions 640x480,1280x1024 \
            --spp 1,16 --max-objects 8 --beam-threshold "$threshold"
    done
fi

# Beam cells: objects per cell (0: the octree's own leaves, the paper's
# cells). The three callgrind configurations of the recorded table, then
# wall-clock primary visibility, then balls-6 if given.
if want beam-cells; then
    for cells in 0 64 512 2048 8192; do
        callgrind beam-cells "cells-$cells" balls-4 640 480 1 --beam-cell-objects "$cells"
        callgrind beam-cells "cells-$cells" balls-4 320 200 16 --beam-cell-objects "$cells"
        callgrind beam-cells "cells-$cells" teapot-6 320 200 16 --beam-cell-objects "$cells"
        bench "$out/beam-cells/$cells" --primary-only \
            --scenes "$beam_scenes" --methods beam --resolutions 640x480,1280x1024 \
            --spp 1,16 --max-objects 8 --beam-cell-objects "$cells"
    done
    if [ -n "$balls6" ]; then
        bench "$out/beam-cells/balls-6-ray-by-ray" --primary-only --scenes "$balls6" \
            --methods octree-links,bvh-sah --resolutions 640x480 --spp 1 --max-objects 8
        for cells in 2048 8192 32768; do
            bench "$out/beam-cells/balls-6-$cells" --primary-only --scenes "$balls6" \
                --methods beam --resolutions 640x480 --spp 1 --max-objects 8 \
                --beam-cell-objects "$cells"
        done
    fi
fi

# Screen tile side in pixels: the default method's primary visibility on
# every scene of the beam's benchmark at 1 spp (tiles of 16 to 128) and at
# 16 spp (16 to 64, one run each), and its whole renders (16 and 64).
if want tile; then
    all_scenes=balls-4,gears-4,lattice-12,mount-6,rings-7,teapot-6,tetra-6,tree-11
    all_scenes=$all_scenes,balls-5,teapot-12,teapot-24,paper-random,paper-cluster
    for tile in 16 32 64 128; do
        bench "$out/tile/primary/$tile" --primary-only --scenes "$all_scenes" \
            --methods beam+bvh-wide --resolutions 640x480,1280x1024 --tile "$tile"
    done
    for tile in 16 32 64; do
        repeats=1 bench "$out/tile/primary-16spp/$tile" --primary-only --scenes "$all_scenes" \
            --methods beam+bvh-wide --resolutions 1280x1024 --spp 16 --tile "$tile"
    done
    for tile in 16 64; do
        bench "$out/tile/render/$tile" --scenes "$all_scenes" \
            --methods beam+bvh-wide --resolutions 1280x1024 --tile "$tile"
    done
fi

echo "sweeps.sh: results in $out" >&2
