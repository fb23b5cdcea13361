#!/usr/bin/env bash
# Produces the README's spline tables (issue 16, paper 000's Tables 1 and 2 on this machine): per
# model the pre-sampling (time, samples), and at 512^2 with 90 000 points a frame (10 frames, the
# median of the last nine) the points drawn, their sizes, the selection's time, the frame rate,
# the error against the dense tessellation of the same camera, and the same with uniform (u, v)
# grids of as many points (--spline-sampling uniform); the tessellation itself as the baseline.
# Usage: share/measure_spline.sh [build/isopoint] [out/spline] [../shared/data]
set -euo pipefail
exe=${1:-build/isopoint}
out=${2:-out/spline}
data=${3:-../shared/data}
mkdir -p "$out"

inputs=("teapot|synthetic-patches:teapot")
for f in teacup teaspoon sphere; do
  [ -f "$data/bezier/bpt/$f.bpt" ] && inputs+=("$f|$data/bezier/bpt/$f.bpt")
done
inputs+=("teapot-8192|synthetic-patches:teapot,split=16")
for r in "${inputs[@]}"; do
  IFS='|' read -r key input <<< "$r"
  "$exe" render --view orbit --camera distance=3 "$input" --method spline --budget 90000 --size 512x512 --frames 10 --report "$out/$key.spline.json" -o "$out/$key.spline.png" > /dev/null
  "$exe" render --view orbit --camera distance=3 "$input" --method spline --budget 90000 --size 512x512 --point-size-offset -1 -o "$out/$key.smaller.png" > /dev/null
  "$exe" render --view orbit --camera distance=3 "$input" --method spline --spline-sampling uniform --budget 90000 --size 512x512 --frames 10 --report "$out/$key.uniform.json" -o "$out/$key.uniform.png" > /dev/null
  "$exe" render --view orbit --camera distance=3 "$input" --method tessellate --size 512x512 --frames 10 --report "$out/$key.tessellate.json" -o "$out/$key.tessellate.png" > /dev/null
done

python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
def load(name):
    p = os.path.join(out, name)
    return json.load(open(p)) if os.path.exists(p) else None
print("| model | patches | sampling | pre-sampling (ms) | samples | points drawn | point size | select (ms) | frame (ms) | fps | error mean / max (px) | holes vs tessellation |")
print("|---|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
for key in ["teapot", "teacup", "teaspoon", "sphere", "teapot-8192"]:
    for variant in ("spline", "uniform"):
        r = load(f"{key}.{variant}.json")
        if not r: continue
        s, t = r["spline"], r["timings_ms"]
        frame = t["prepare"] + t["extract"]
        size = f"{s['point_size_min']}" if s["point_size_min"] == s["point_size_max"] else f"{s['point_size_min']}-{s['point_size_max']}"
        print(f"| {key} | {s['patches']} | {'paper 000' if variant == 'spline' else 'uniform (u, v)'} | {t['build']:.0f} | {s['samples']} | "
              f"{s['points_drawn']} | {size} | {s['select_ms']:.3f} | {frame:.1f} | {1000 / frame:.0f} | "
              f"{s['screen_error_mean_px']:.2f} / {s['screen_error_max_px']:.2f} | {s['reference_holes']} ({100 * (1 - s['reference_coverage']):.3f} %) |")
    r = load(f"{key}.tessellate.json")
    if r:
        t = r["timings_ms"]
        print(f"| {key} | | tessellated, {r['mesh_triangles']} triangles | {t['mesh']:.0f} | | | | | {t['prepare'] + t['extract']:.1f} | "
              f"{1000 / (t['prepare'] + t['extract']):.0f} | reference | |")
PY
