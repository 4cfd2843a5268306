#!/usr/bin/env bash
# Single rays, one thread, 1280x1024, side by side in one run per table:
# the binary SAH BVH, the wide BVH and Embree's own single rays
# (embree-native with --embree-packet 1; build with the `embree` feature).
# Primary visibility alone, and renders of depth 1 (primary and shadow rays:
# the shading phase is the shadow rays, each one by one through the
# accelerator: --shadows rays). Writes docs/bench/single-rays/.
# About two minutes on two cores (at aef6c6f).
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --features embree
out=docs/bench/single-rays
common=(--scenes balls-4,teapot-6,gears-4,mount-6,paper-random,paper-cluster
        --methods bvh-sah,bvh-wide,embree-native --embree-packet 1
        --resolutions 1280x1024 --threads 1 --repeats 3 --quiet)
./target/release/octobeam bench "${common[@]}" --primary-only --out "$out/primary" "$@"
./target/release/octobeam bench "${common[@]}" --max-depth 1 --shadows rays --out "$out/shadow" "$@"
