#!/usr/bin/env bash
# Produces the README's scale table (issue 13): the default PSS and the ray caster on spheres of
# 128^3, 256^3 and 512^3 voxels at the same on-screen size (radius 0.3125 n), 512^2, 3 frames
# (the extract is the median of the last two), each in a fresh process, and the 512^3 phantom;
# the stage times, the frame's growth against 128^3, the peak resident memory and its bytes a
# voxel against the goal (12 bytes a voxel + 350 MB, + 400 MB at 512^3), and the fields stage's
# voxel rate.
# Usage: share/measure_scale.sh [build/isopoint] [out/scale]
set -euo pipefail
exe=${1:-build/isopoint}
out=${2:-out/scale}
mkdir -p "$out"

for n in 128 256 512; do
  r=$((n * 5 / 16))
  for m in pss raycast; do
    "$exe" render --view orbit --camera distance=3 "synthetic:sphere,n=$n,radius=$r" --method $m --size 512x512 --frames 3 --no-count \
      --report "$out/sphere${n}__$m.json" > /dev/null
  done
done
"$exe" render --view orbit --camera distance=3 synthetic:phantom,n=512 --size 512x512 --frames 3 --no-count --report "$out/phantom512__pss.json" > /dev/null

python3 - "$out" <<'PY'
import json, sys, glob, os
out = sys.argv[1]
runs = {}
for f in sorted(glob.glob(os.path.join(out, "*.json"))):
    key, method = os.path.basename(f)[:-5].split("__")
    runs[(key, method)] = json.load(open(f))
print("| input | method | fields (ms) | M voxels/s | build (ms) | upload (ms) | extract (ms) | × 128³ | peak RSS (MB) | goal (MB) | B/voxel | gradient kept |")
print("|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
for (key, method), r in sorted(runs.items(), key=lambda kv: (kv[0][0].startswith("phantom"), int(''.join(c for c in kv[0][0] if c.isdigit())), kv[0][1])):
    t, m = r["timings_ms"], r["memory"]
    voxels = r["dims"][0] * r["dims"][1] * r["dims"][2]
    base = runs.get(("sphere128", method))
    growth = t["extract"] / base["timings_ms"]["extract"] if base and key.startswith("sphere") else float("nan")
    goal = (12 * voxels + 350e6 + (400e6 if voxels >= 512 ** 3 else 0)) / 1e6
    rate = voxels / (t["fields"] / 1e3) / 1e6 if t["fields"] > 0 else float("nan")
    print(f"| {key} | {method} | {t['fields']:.0f} | {rate:.0f} | {t.get('build', 0):.0f} | {t['upload']:.0f} | "
          f"{t['extract']:.0f} | {growth:.2f} | {m['peak_rss_bytes'] / 1e6:.0f} | {goal:.0f} | {m['bytes_per_voxel']:.1f} | "
          f"{m.get('gradient_stored_fraction', 1):.2f} |")
PY
