"""Summary of docs/bench/beams-or-rays (run by docs/bench/beams-or-rays.sh):
per cell, samples per object, the stage the default's rule picks, and
bvh-wide's time over beam+bvh-wide's, for primary visibility alone and for
build plus primary visibility; then the whole renders. Writes summary.md."""
import csv, glob, subprocess, sys
out = sys.argv[1]
SAMPLES_PER_OBJECT = 16  # method::BEAM_SAMPLES_PER_OBJECT
commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
def cells(parts):
    found = {}
    for part in parts:
        for r in csv.DictReader(open(part)):
            if r["status"] != "measured":
                continue
            key = (r["scene"], int(r["objects"]), int(r["width"]), int(r["height"]), int(r["spp"]))
            found.setdefault(key, {})[r["method"]] = r
    return found
primary = cells(p for p in sorted(glob.glob(f"{out}/*/results.csv")) if "/whole/" not in p)
lines = ["# Beams or rays by samples per object", "",
         f"- source: {commit}; command: `docs/bench/beams-or-rays.sh`",
         "- one thread, medians of 3; ratios are bvh-wide's seconds over beam+bvh-wide's",
         f"  (above 1: beams faster); the rule takes beams from {SAMPLES_PER_OBJECT} samples per object", "",
         "| scene | objects | image | samples per object | rule | primary: beams (s) | rays (s) | rays / beams | build + primary: beams (s) | rays (s) | rays / beams |",
         "|---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|"]
rows = []
for (scene, objects, w, h, spp), m in primary.items():
    if "beam+bvh-wide" not in m or "bvh-wide" not in m:
        continue
    b, r = m["beam+bvh-wide"], m["bvh-wide"]
    bp, rp = float(b["primary_s_median"]), float(r["primary_s_median"])
    bt, rt = bp + float(b["build_s_median"]), rp + float(r["build_s_median"])
    per = w * h * spp / objects
    rows.append((per, f"| {scene} | {objects} | {w}x{h}" + (f", {spp} spp" if spp > 1 else "") +
                 f" | {per:.1f} | {'beams' if per >= SAMPLES_PER_OBJECT else 'rays'} | {bp:.4f} | {rp:.4f} | {rp / bp:.2f}"
                 f" | {bt:.4f} | {rt:.4f} | {rt / bt:.2f} |"))
lines += [row for _, row in sorted(rows)]
whole = cells(glob.glob(f"{out}/whole/results.csv"))
lines += ["", "## Whole renders (depth 5, build included)", "",
          "| scene | image | beam+bvh-wide (s) | bvh-wide (s) | beams / rays |", "|---|---|---:|---:|---:|"]
for (scene, objects, w, h, spp), m in sorted(whole.items()):
    b, r = float(m["beam+bvh-wide"]["total_s_median"]), float(m["bvh-wide"]["total_s_median"])
    lines.append(f"| {scene} | {w}x{h} | {b:.3f} | {r:.3f} | {b / r:.2f} |")
lines.append("")
open(f"{out}/summary.md", "w").write("\n".join(lines))
print("\n".join(lines))
