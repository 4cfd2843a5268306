#!/usr/bin/env bash
# Whole renders (depth 5) of eight scenes at 640x480 and 1280x1024, 1 and 4
# spp, one thread, two configurations alternating render by render, 3 times:
#   baseline: every ray one by one through the SAH BVH, shadow rays one by
#             one (--primary rays --accel bvh-sah --shadows rays)
#   default:  the default method and shadow stage (beams, bvh-wide, the
#             light buffer behind the shadow cache)
# Every render runs with --stats, which times each shadow query and each
# reflected or refracted ray's first hit (seconds.shadow_rays_summed_over_
# threads, seconds.secondary_rays_summed_over_threads); those timers slow
# both configurations by the same few tens of nanoseconds a ray.
# Writes docs/bench/whole-renders/results.jsonl and report.md. About twenty
# minutes on two cores. SCENES, SETTINGS ("WIDTH HEIGHT SPP" per line) and
# OUT narrow the run, e.g. SCENES="balls-4 teapot-6 gears-4"
# SETTINGS=$'1280 1024 1\n1280 1024 4' OUT=docs/bench/whole-renders-targets.
set -euo pipefail
cd "$(dirname "$0")/../.."
# shellcheck source=docs/bench/stats-line.sh
source docs/bench/stats-line.sh
cargo build --release
out=${OUT:-docs/bench/whole-renders}
scenes=${SCENES:-balls-4 teapot-6 gears-4 mount-6 rings-7 tetra-6 paper-random paper-cluster}
settings=${SETTINGS:-$'640 480 1\n640 480 4\n1280 1024 1\n1280 1024 4'}
mkdir -p "$out"
results=$out/results.jsonl.tmp
: > "$results"
declare -A configs=(
    [baseline]="--primary rays --accel bvh-sah --shadows rays"
    [default]=""
)
for scene in $scenes; do
    while read -r width height spp; do
        for repeat in 1 2 3; do
            for config in baseline default; do
                # shellcheck disable=SC2086
                stats_line "{\"config\": \"$config\"}" "$scene" --width "$width" \
                    --height "$height" --spp "$spp" ${configs[$config]} < /dev/null >> "$results"
            done
        done
    done <<< "$settings"
done
mv "$results" "$out/results.jsonl"
python3 - "$out" <<'PY'
import json, statistics, subprocess, sys
out = sys.argv[1]
rows = [json.loads(l) for l in open(f"{out}/results.jsonl")]
commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
scenes = list(dict.fromkeys(r["scene"] for r in rows))
settings = list(dict.fromkeys((r["width"], r["height"], r["spp"]) for r in rows))
def pick(scene, setting, config):
    return [r for r in rows if r["scene"] == scene and (r["width"], r["height"], r["spp"]) == setting
            and r["config"] == config]
def med(scene, setting, config, key):
    return statistics.median(key(r) for r in pick(scene, setting, config))
total = lambda r: r["seconds"]["build"] + r["seconds"]["primary_visibility"] + r["seconds"]["shading"]
lines = ["# Whole renders, depth 5: the default method against every ray through bvh-sah", "",
         f"- source: {commit}; command: `docs/bench/whole-renders.sh`",
         "- one thread, medians of 3 renders, the two configurations alternating;",
         "  baseline = `--primary rays --accel bvh-sah --shadows rays`, default = no method options",
         "  (beams + bvh-wide, `--shadows light-buffer`)",
         "- seconds: build + primary visibility + shading = total; shadow and secondary are the",
         "  time inside shadow queries and inside reflected/refracted rays' first-hit searches",
         "  (shadow rays timed per batch, a tile's toward one light; reflected and refracted rays",
         "  timed per ray; summed; part of shading)", ""]
for setting in settings:
    w, h, spp = setting
    lines += [f"## {w}x{h}, {spp} spp", "",
              "| scene | config | primary | shadow | secondary | shading | total | baseline / default | "
              "primary rays | shadow rays | reflected | refracted | tests per shadow ray |",
              "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for s in scenes:
        t = {c: med(s, setting, c, total) for c in ["baseline", "default"]}
        for c in ["baseline", "default"]:
            r = pick(s, setting, c)[0]
            sec = lambda k: med(s, setting, c, lambda r: r["seconds"][k])
            ratio = f"**{t['baseline'] / t['default']:.2f}**" if c == "default" else ""
            lines.append(f"| {s} | {c} | {sec('primary_visibility'):.3f} | "
                         f"{sec('shadow_rays_summed_over_threads'):.3f} | "
                         f"{sec('secondary_rays_summed_over_threads'):.3f} | {sec('shading'):.3f} | "
                         f"{t[c]:.3f} | {ratio} | {r['rays']['primary']:,} | {r['rays']['shadow']:,} | "
                         f"{r['rays']['reflected']:,} | {r['rays']['refracted']:,} | "
                         f"{r['tests_per_shadow_ray']:.2f} |")
    lines.append("")
open(f"{out}/report.md", "w").write("\n".join(lines))
print("\n".join(lines))
PY
