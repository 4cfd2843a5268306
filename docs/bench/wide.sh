#!/usr/bin/env bash
# The wide BVH against the binary SAH BVH it is collapsed from, ray by ray,
# one thread, 1280x1024, side by side in one run per width: primary
# visibility alone, and renders of depth 1 (primary and shadow rays: the
# shading phase is the shadow rays). Writes docs/bench/wide/. About ten
# minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
out=docs/bench/wide
scenes=balls-4,teapot-6,gears-4,mount-6,paper-random,paper-cluster
common=(--scenes "$scenes" --methods bvh-sah,bvh-wide --resolutions 1280x1024 --threads 1
        --repeats 3 --max-objects 8 --quiet)
for width in 4 8; do
    ./target/release/octobeam bench "${common[@]}" --primary-only --wide-width "$width" \
        --out "$out/primary-width-$width" "$@"
    ./target/release/octobeam bench "${common[@]}" --max-depth 1 --wide-width "$width" \
        --out "$out/shadow-width-$width" "$@"
done
