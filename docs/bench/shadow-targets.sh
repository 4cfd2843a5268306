#!/usr/bin/env bash
# The whole-render targets of the shadow issue in one `octobeam bench` run:
# depth-5 renders at 1280x1024, 1 and 4 spp, one thread, of balls-4,
# teapot-6, gears-4 and paper-random, every ray one by one through the SAH
# BVH (`bvh-sah`) and the default method (`beam+bvh-wide`: beams, then
# bvh-wide), each with shadow rays one by one (`rays`) and with the
# default stage (`light-buffer`). The baseline of the targets is bvh-sah
# with rays, the default is beam+bvh-wide with light-buffer; the other two
# rows separate what the stage and the method each bring. The repeats are
# untimed inside (medians of 3); the phase-timing run gives the seconds
# inside shadow queries. Writes docs/bench/shadow-targets/. About
# twenty-five minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
./target/release/octobeam bench --quiet --out docs/bench/shadow-targets \
    --scenes balls-4,teapot-6,gears-4,paper-random \
    --methods bvh-sah,beam+bvh-wide --shadows rays,light-buffer \
    --resolutions 1280x1024 --spp 1,4 --max-depth 5 --repeats 3 --threads 1
