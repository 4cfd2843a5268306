#!/usr/bin/env bash
# octobeam against Embree (build with the `embree` feature; Debian:
# `apt-get install libembree-dev`), one thread, side by side in one run per
# matrix. Writes docs/bench/embree/:
#   packet-N/          embree-native's primary rays by single rays (1) and by
#                      packets of 4, 8 and 16: which is fastest (1280x1024)
#   primary-spp1/16    primary visibility alone, 1280x1024
#   render-spp1        whole renders (depth 5: shadows, reflections,
#                      refractions), 1280x1024
#   render-spp16       the same at 16 spp, 640x480, once
#   single-primary     bvh-wide against Embree's single rays (packet 1):
#   single-shadow      primary visibility, and depth-1 renders (the shading
#                      phase is the shadow rays), 1280x1024
# About 10 minutes on two cores (at aef6c6f); pass extra bench flags after the script's name.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --features embree
out=docs/bench/embree
scenes=balls-4,teapot-6,gears-4,tetra-6,mount-6,paper-random,paper-cluster
bench() { ./target/release/octobeam bench --scenes "$scenes" --threads 1 --quiet "$@"; }
large=(--resolutions 1280x1024)
for packet in 1 4 8 16; do
    bench "${large[@]}" --methods embree-native --primary-only --repeats 3 \
        --embree-packet "$packet" --out "$out/packet-$packet" "$@"
done
methods=beam+bvh-sah,beam,beam+bvh-wide,beam+embree,bvh-sah,bvh-wide,embree,embree-native
bench "${large[@]}" --methods "$methods" --primary-only --spp 1 --repeats 3 --out "$out/primary-spp1" "$@"
bench "${large[@]}" --methods "$methods" --primary-only --spp 16 --repeats 3 --out "$out/primary-spp16" "$@"
methods=beam+bvh-wide,beam+embree,bvh-wide,embree,embree-native
bench "${large[@]}" --methods "$methods" --spp 1 --repeats 3 --out "$out/render-spp1" "$@"
bench --resolutions 640x480 --methods "$methods" --spp 16 --repeats 1 --out "$out/render-spp16" "$@"
bench "${large[@]}" --methods bvh-wide,embree-native --embree-packet 1 --primary-only --repeats 3 \
    --out "$out/single-primary" "$@"
bench "${large[@]}" --methods bvh-wide,embree-native --embree-packet 1 --max-depth 1 --repeats 3 \
    --out "$out/single-shadow" "$@"
