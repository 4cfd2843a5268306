"""Summary of docs/bench/beam-all (run by docs/bench/beam-all.sh): per scene and setting, the default
method's beams against the fastest ray-by-ray method of the run and
against embree-native (primary visibility, medians). Writes summary.md."""
import csv, subprocess, sys
out = sys.argv[1]
commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
rows = []
for part in ["spp1", "spp16"]:
    try:
        rows += list(csv.DictReader(open(f"{out}/{part}/results.csv")))
    except FileNotFoundError:
        pass
rows = [r for r in rows if r["status"] == "measured"]
def key(r):
    return (r["scene"], int(r["width"]), int(r["height"]), int(r["spp"]))
cells = {}
for r in rows:
    cells.setdefault(key(r), {})[r["method"]] = float(r["primary_s_median"])
scenes = list(dict.fromkeys(r["scene"] for r in rows))
settings = sorted({k[1:] for k in cells}, key=lambda s: (s[2], s[0]))
ray_methods = ["octree-links", "bvh-sah", "bvh-wide"]
lines = ["# The beam tracer on every scene: primary visibility", "",
         f"- source: {commit}; command: `docs/bench/beam-all.sh`",
         "- one thread; seconds of primary visibility, medians of 3 (16 spp: one run);",
         "  beams = the default method (beam+bvh-wide); best rays = the fastest of",
         "  octree-links, bvh-sah and bvh-wide measured in the same cell", ""]
for (w, h, spp) in settings:
    lines += [f"## {w}x{h}, {spp} spp", "",
              "| scene | beams (s) | " + " | ".join(f"{m} (s)" for m in ray_methods) +
              " | embree-native (s) | best rays / beams | embree-native / beams |",
              "|---|" + "---:|" * (len(ray_methods) + 4)]
    for s in scenes:
        c = cells.get((s, w, h, spp))
        if not c or "beam+bvh-wide" not in c:
            continue
        beam = c["beam+bvh-wide"]
        best = min((c[m] for m in ray_methods if m in c), default=None)
        emb = c.get("embree-native")
        f = lambda v: f"{v:.4f}" if v is not None else ""
        lines.append(f"| {s} | {beam:.4f} | " + " | ".join(f(c.get(m)) for m in ray_methods) +
                     f" | {f(emb)} | **{best / beam:.2f}** | " +
                     (f"{emb / beam:.2f}" if emb else "") + " |")
    lines.append("")
open(f"{out}/summary.md", "w").write("\n".join(lines))
print("\n".join(lines))
