#!/usr/bin/env bash
# The beam tracer on every scene: primary visibility alone, one thread, of
# the default method (beams, beam+bvh-wide) against the ray-by-ray
# accelerators octree-links, bvh-sah and bvh-wide and Embree's own
# (embree-native, packets of 8), side by side in one run: the eight SPD
# scenes of scenes/, the larger balls-5, teapot-12 and teapot-24, and both
# paper scenes, at 640x480 and 1280x1024 with 1 spp (medians of 3), then at
# 1280x1024 with 16 spp the default against bvh-wide, the fastest
# ray-by-ray method (one run each). Writes docs/bench/beam-all/. Build with
# the `embree` feature (Debian's libembree-dev). About two minutes on two
# cores (at aef6c6f).
#
# BALLS6: an NFF file of SPD's balls at size 6 (597,871 spheres, 25 MB; not
# shipped in scenes/, generate it with SPD's `balls -s 6 -r 1` as
# scenes/README.md says), linked as scenes/balls-6.nff (ignored by git) and
# run after the others when set (about one minute more).
set -euo pipefail
# shellcheck source=docs/bench/balls6.sh
source "$(dirname "$0")/balls6.sh"
balls6_from_env beam-all.sh
cd "$(dirname "$0")/../.."
cargo build --release --features embree
out=docs/bench/beam-all
scenes=balls-4,gears-4,lattice-12,mount-6,rings-7,teapot-6,tetra-6,tree-11
scenes=$scenes,balls-5,teapot-12,teapot-24,paper-random,paper-cluster
if [ -n "$balls6" ]; then
    link_balls6
    scenes=$scenes,balls-6
fi
./target/release/octobeam bench --primary-only --scenes "$scenes" \
    --methods beam+bvh-wide,octree-links,bvh-sah,bvh-wide,embree-native \
    --resolutions 640x480,1280x1024 --spp 1 --threads 1 --repeats 3 --quiet \
    --out "$out/spp1" "$@"
./target/release/octobeam bench --primary-only --scenes "$scenes" \
    --methods beam+bvh-wide,bvh-wide --resolutions 1280x1024 --spp 16 \
    --threads 1 --repeats 1 --quiet --out "$out/spp16" "$@"
python3 docs/bench/beam-all-summary.py "$out"
