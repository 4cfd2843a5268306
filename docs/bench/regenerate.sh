#!/usr/bin/env bash
# Regenerates the figures and tables of the README's "Benchmarks" section
# (docs/bench/): the paper's matrix as full renders, the same for primary
# visibility alone, primary visibility at 1, 4 and 16 samples per pixel,
# and the beam tracer's matrix of the README's "Measured: how far the beam
# tracer gets" (docs/bench/beam). About twelve minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
./target/release/octobeam bench --out docs/bench "$@"
./target/release/octobeam bench --primary-only --out docs/bench/primary-only "$@"
./target/release/octobeam bench --primary-only --spp 1,4,16 --resolutions 320x200,640x480 \
    --methods bvh-gs,octree-samet,octree-links,beam,bvh-sah --out docs/bench/spp "$@"
./target/release/octobeam bench --primary-only --scenes paper-random,paper-cluster,balls-4,teapot-6 \
    --methods octree-links,bvh-sah,beam --resolutions 320x200,640x480,1280x1024 --spp 1,4,16 \
    --repeats 3 --out docs/bench/beam "$@"
