#!/usr/bin/env bash
# Beams or rays by samples per object: the default primary stage's rule
# (beams from 16 primary samples per object, rays below;
# `PrimaryKind::default_for`). Primary visibility alone of beam+bvh-wide
# against bvh-wide, one thread, medians of 3, side by side in one run, on
# small images of the scenes of scenes/ and on balls-5 and teapot-24 from
# 480x360 to 1280x1024; then whole renders (depth 5, build included) of
# balls-5 and teapot-24 at 640x480, where the rule picks rays. Writes
# docs/bench/beams-or-rays/ with summary.md. About one minute on two
# cores (at aef6c6f).
#
# BALLS6: balls-6 as in beam-all.sh (docs/bench/balls6.sh), when set also
# measured from 640x480 to 1920x1536, at 640x480 with 16 spp, and in the
# whole renders (about one minute more).
set -euo pipefail
# shellcheck source=docs/bench/balls6.sh
source "$(dirname "$0")/balls6.sh"
balls6_from_env beams-or-rays.sh
cd "$(dirname "$0")/../.."
cargo build --release
out=docs/bench/beams-or-rays
octobeam=./target/release/octobeam
primary=(--primary-only --methods beam+bvh-wide,bvh-wide --threads 1 --repeats 3 --quiet)
whole_scenes=balls-5,teapot-24
"$octobeam" bench "${primary[@]}" --scenes gears-4,teapot-12,balls-4,tetra-6,teapot-6 \
    --resolutions 160x120,320x240 --out "$out/small" "$@"
"$octobeam" bench "${primary[@]}" --scenes balls-5,teapot-24 \
    --resolutions 480x360,640x480,960x720,1280x1024 --out "$out/large" "$@"
if [ -n "$balls6" ]; then
    link_balls6
    whole_scenes=$whole_scenes,balls-6
    "$octobeam" bench "${primary[@]}" --scenes balls-6 \
        --resolutions 640x480,960x720,1280x1024,1920x1536 --out "$out/balls-6" "$@"
    "$octobeam" bench "${primary[@]}" --scenes balls-6 --resolutions 640x480 --spp 16 \
        --out "$out/balls-6-spp16" "$@"
fi
"$octobeam" bench --methods beam+bvh-wide,bvh-wide --scenes "$whole_scenes" \
    --resolutions 640x480 --threads 1 --repeats 3 --quiet --out "$out/whole" "$@"
python3 docs/bench/beams-or-rays-summary.py "$out"
