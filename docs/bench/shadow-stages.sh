#!/usr/bin/env bash
# The shadow stages side by side in whole renders, in one `octobeam bench`
# run: eight scenes at 640x480 and 1280x1024, 1 and 4 spp, depth 5, one
# thread, the default method (beams for primary visibility, bvh-wide for
# the other rays) with each stage: rays (one occlusion query per segment),
# cache (the last occluder first), light-buffer (the cache, then the
# light's light buffer; the default) and beam (a tile's segments toward a
# light traced together as shadow beams through an octree). Three repeats
# in rounds, medians, and a phase-timing run per cell (seconds of shadow
# rays and of reflected and refracted rays). Writes
# docs/bench/shadow-stages/ (results.csv, results.json, report.md and the
# SVG figures). About forty minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
./target/release/octobeam bench --quiet --out docs/bench/shadow-stages \
    --scenes balls-4,teapot-6,gears-4,mount-6,rings-7,tetra-6,paper-random,paper-cluster \
    --methods beam+bvh-wide --shadows rays,cache,light-buffer,beam \
    --resolutions 640x480,1280x1024 --spp 1,4 --max-depth 5 --repeats 3 --threads 1
