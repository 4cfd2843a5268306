#!/usr/bin/env bash
# Seeds the fuzz corpus from the SPD scenes in scenes/ (each scene's first
# 200 lines: small inputs mutate faster) and one generated paper scene.
set -euo pipefail
cd "$(dirname "$0")/.."
corpus=fuzz/corpus/parse_nff
mkdir -p "$corpus"
for scene in scenes/*.nff; do
    name=$(basename "$scene" .nff)
    head -n 200 "$scene" > "$corpus/$name-head.nff"
done
./target/release/octobeam gen paper-random -o "$corpus/paper-random.nff" 2>/dev/null \
    || cargo run --release --quiet -- gen paper-random -o "$corpus/paper-random.nff"
echo "seeded $(ls "$corpus" | wc -l) inputs into $corpus"
