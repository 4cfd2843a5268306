#!/usr/bin/env bash
# Regenerates the figures and tables of the README's "Benchmarks" section
# (docs/bench/): the paper's matrix as full renders, then primary
# visibility alone. About seven minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
./target/release/octobeam bench --out docs/bench "$@"
./target/release/octobeam bench --primary-only --out docs/bench/primary-only "$@"
