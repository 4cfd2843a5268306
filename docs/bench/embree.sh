#!/usr/bin/env bash
# octobeam against Embree (build with the `embree` feature; Debian:
# `apt-get install libembree-dev`), one thread, 1280x1024, side by side in
# one run per matrix. Writes docs/bench/embree/:
#   packet-N/         embree-native's primary rays by single rays (1) and by
#                     packets of 4, 8 and 16: which is fastest
#   primary-spp1/16   primary visibility alone
#   render-spp1/16    whole renders (depth 5: shadows, reflections, refractions;
#                     16 spp once, also at 640x480)
# About an hour on two cores; pass extra bench flags after the
# script's name (the packet sweep runs first: NativeOptions' default).
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --features embree
out=docs/bench/embree
scenes=balls-4,teapot-6,gears-4,tetra-6,mount-6,paper-random,paper-cluster
common=(--scenes "$scenes" --resolutions 1280x1024 --threads 1 --quiet)
bench() { ./target/release/octobeam bench "${common[@]}" "$@"; }
for packet in 1 4 8 16; do
    bench --methods embree-native --primary-only --repeats 3 --embree-packet "$packet" \
        --out "$out/packet-$packet" "$@"
done
methods=beam+bvh-sah,beam,beam+bvh-wide,beam+embree,bvh-sah,bvh-wide,embree,embree-native
bench --methods "$methods" --primary-only --spp 1 --repeats 3 --out "$out/primary-spp1" "$@"
methods=beam+bvh-sah,beam+bvh-wide,beam+embree,bvh-sah,bvh-wide,embree,embree-native
bench --methods "$methods" --spp 1 --repeats 3 --out "$out/render-spp1" "$@"
methods=beam+bvh-sah,beam,beam+bvh-wide,beam+embree,bvh-sah,bvh-wide,embree,embree-native
bench --methods "$methods" --primary-only --spp 16 --repeats 3 --out "$out/primary-spp16" "$@"
# Whole renders at 16 spp: the default, the fastest exact combinations and
# Embree's own, once each (a 1280x1024 one takes up to minutes), at
# 1280x1024 and also 640x480 (the --resolutions given add to common's).
methods=beam+bvh-sah,beam+embree,bvh-sah,embree,embree-native
bench --methods "$methods" --spp 16 --repeats 1 --resolutions 640x480 --out "$out/render-spp16" "$@"
