#!/usr/bin/env bash
# Shadow rays and whole renders, side by side in one run: each render is
# repeated 3 times, the configurations alternating, one thread, 1280x1024.
#   baseline: every ray one by one through the SAH BVH, shadow rays one by
#             one (--primary rays --accel bvh-sah --shadows rays)
#   rays:     the default method (beams + bvh-wide), shadow rays one by one
#   cache:    the default method with the shadow cache (--shadows cache)
#   light-buffer: the default method with the cache, then each light's
#             light buffer (--shadows light-buffer)
# at depth 1 (primary and shadow rays only: the shading phase is the shadow
# phase) and depth 5 (whole renders) at 1 spp, and depth 5 at 4 spp.
# Writes docs/bench/shadows/results.jsonl (one line per render: its
# --stats) and report.md (medians and ratios). About half an hour.
set -euo pipefail
cd "$(dirname "$0")/../.."
# shellcheck source=docs/bench/stats-line.sh
source docs/bench/stats-line.sh
cargo build --release
out=docs/bench/shadows
mkdir -p "$out"
results=$out/results.jsonl.tmp
: > "$results"
declare -A configs=(
    [baseline]="--primary rays --accel bvh-sah --shadows rays"
    [rays]="--shadows rays"
    [cache]="--shadows cache"
    [light-buffer]="--shadows light-buffer"
)
for scene in balls-4 teapot-6 gears-4 paper-random; do
    for setting in "1 1" "5 1" "5 4"; do
        read -r depth spp <<< "$setting"
        for repeat in 1 2 3; do
            for config in baseline rays cache light-buffer; do
                # shellcheck disable=SC2086
                stats_line "{\"config\": \"$config\", \"max_depth\": $depth}" "$scene" \
                    --width 1280 --height 1024 --max-depth "$depth" --spp "$spp" \
                    ${configs[$config]} >> "$results"
            done
        done
    done
done
mv "$results" "$out/results.jsonl"
python3 - "$out" <<'PY'
import json, statistics, subprocess, sys
out = sys.argv[1]
rows = [json.loads(l) for l in open(f"{out}/results.jsonl")]
commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
configs = ["baseline", "rays", "cache", "light-buffer"]
lines = ["# Shadow rays and whole renders, side by side", "",
         f"- source: {commit}; command: `docs/bench/shadows.sh`",
         "- 1280x1024, one thread, medians of 3 renders, configurations alternating;",
         "  baseline = `--primary rays --accel bvh-sah --shadows rays`; rays, cache and light-buffer =",
         "  the default method (beams + bvh-wide) with `--shadows rays`, `cache`, `light-buffer`", ""]
def med(scene, depth, spp, config, key):
    vals = [key(r) for r in rows if r["scene"] == scene and r["max_depth"] == depth
            and r["spp"] == spp and r["config"] == config]
    return statistics.median(vals)
scenes = sorted({r["scene"] for r in rows}, key=lambda s: [r["scene"] for r in rows].index(s))
shading = lambda r: r["seconds"]["shading"]
timed = lambda r: r["seconds"]["shadow_rays_summed_over_threads"]
total = lambda r: r["seconds"]["build"] + r["seconds"]["primary_visibility"] + r["seconds"]["shading"]
for title, key in [("shading phase (the shadow rays, the shading arithmetic and the light buffers' build)", shading),
                   ("shadow rays alone (timed per batch: a tile's segments toward one light)", timed)]:
    lines += [f"## Shadow phase (depth 1, 1 spp), {title}: seconds per million shadow rays", "",
              "| scene | shadow rays | blocked | " + " | ".join(configs) + " | baseline / cache | baseline / light-buffer |",
              "|---|---:|---:|" + "---:|" * (len(configs) + 2)]
    for s in scenes:
        r = next(r for r in rows if r["scene"] == s and r["max_depth"] == 1 and r["config"] == "cache")
        per = {c: med(s, 1, 1, c, key) / r["rays"]["shadow"] * 1e6 for c in configs}
        lines.append(f"| {s} | {r['rays']['shadow']:,} | {r['shadow_blocked']:,} | "
                     + " | ".join(f"{per[c]:.3f}" for c in configs)
                     + f" | {per['baseline'] / per['cache']:.2f} | {per['baseline'] / per['light-buffer']:.2f} |")
    lines.append("")
lines += ["Shadow tests per shadow ray (depth 1): " + ", ".join(
    f"{s} " + " / ".join(f"{next(r for r in rows if r['scene'] == s and r['max_depth'] == 1 and r['config'] == c)['tests_per_shadow_ray']:.2f}"
                         for c in configs) for s in scenes) + " (" + " / ".join(configs) + ")"]
lines += ["", "Light buffers' build, seconds (in the shading phase; median at depth 1): " + ", ".join(
    f"{s} {med(s, 1, 1, 'light-buffer', lambda r: r['seconds']['shadow_setup']):.3f}" for s in scenes)]
for spp in [1, 4]:
    lines += ["", f"## Whole renders (depth 5, {spp} spp): build + primary visibility + shading, seconds", "",
              "| scene | " + " | ".join(configs) + " | baseline / cache | baseline / light-buffer |",
              "|---|" + "---:|" * (len(configs) + 2)]
    for s in scenes:
        t = {c: med(s, 5, spp, c, total) for c in configs}
        lines.append(f"| {s} | " + " | ".join(f"{t[c]:.2f}" for c in configs)
                     + f" | {t['baseline'] / t['cache']:.2f} | {t['baseline'] / t['light-buffer']:.2f} |")
open(f"{out}/report.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
