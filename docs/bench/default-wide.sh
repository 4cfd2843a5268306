#!/usr/bin/env bash
# The measurement that made bvh-wide the default method's accelerator
# (docs/design/defaults.md, "The default method"): whole renders (depth 5)
# of every SPD scene in scenes/ and both paper scenes, --max-objects 8
# everywhere, one thread, the previous default (beam+bvh-sah), beams with
# bvh-wide, and the paper's beam (octree-links for the other rays), side by
# side in one run:
# - spp1: 1280x1024 at 1 spp, three repeats;
# - spp16: 512x512 at 16 spp, one repeat, the first two.
# Writes docs/bench/default-wide/. About 15 minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
out=docs/bench/default-wide
scenes=balls-4,gears-4,lattice-12,mount-6,rings-7,teapot-6,tetra-6,tree-11,paper-random,paper-cluster
common=(--scenes "$scenes" --threads 1 --max-objects 8 --quiet)
./target/release/octobeam bench "${common[@]}" --methods beam+bvh-sah,beam+bvh-wide,beam \
    --resolutions 1280x1024 --spp 1 --repeats 3 --out "$out/spp1" "$@"
./target/release/octobeam bench "${common[@]}" --methods beam+bvh-sah,beam+bvh-wide \
    --resolutions 512x512 --spp 16 --repeats 1 --out "$out/spp16" "$@"
