#!/usr/bin/env bash
# Regenerates the figures and tables of the README's "Benchmarks" section
# (docs/bench/): the paper's matrix as full renders, the same for primary
# visibility alone, and primary visibility at 1, 4 and 16 samples per
# pixel. About seven minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
./target/release/octobeam bench --out docs/bench "$@"
./target/release/octobeam bench --primary-only --out docs/bench/primary-only "$@"
./target/release/octobeam bench --primary-only --spp 1,4,16 --resolutions 320x200,640x480 \
    --accels bvh-gs,octree-samet,octree-links,beam,bvh-sah --out docs/bench/spp "$@"
