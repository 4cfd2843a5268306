#!/usr/bin/env bash
# The measurement behind the default method of `render`, `hits` and
# `bench` (docs/design/defaults.md, "The default method"): whole renders
# (depth 5) of every SPD scene in scenes/ and both paper scenes, with the
# render's own octree rule (--max-objects 8) everywhere, one thread,
# candidate combinations side by side in one run:
# - spp1: 512x512 and 1280x1024 at 1 spp, three repeats;
# - spp16: 512x512 at 16 spp, one repeat (4.2 million primary rays a scene);
# - balls-4-1280-spp16: 1280x1024 at 16 spp on balls-4, the two fastest.
# Writes docs/bench/default/. About 40 minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
out=docs/bench/default
scenes=balls-4,gears-4,lattice-12,mount-6,rings-7,teapot-6,tetra-6,tree-11,paper-random,paper-cluster
common=(--threads 1 --max-objects 8 --quiet)
./target/release/octobeam bench --scenes "$scenes" --methods bvh-sah,octree-links,beam,beam+bvh-sah \
    --resolutions 512x512,1280x1024 --spp 1 --repeats 3 "${common[@]}" --out "$out/spp1" "$@"
./target/release/octobeam bench --scenes "$scenes" --methods bvh-sah,beam,beam+bvh-sah \
    --resolutions 512x512 --spp 16 --repeats 1 "${common[@]}" --out "$out/spp16" "$@"
./target/release/octobeam bench --scenes balls-4 --methods bvh-sah,beam+bvh-sah \
    --resolutions 1280x1024 --spp 16 --repeats 1 "${common[@]}" --out "$out/balls-4-1280-spp16" "$@"
