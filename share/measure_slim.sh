#!/usr/bin/env bash
# Produces the README's SLIM table (issue 14): the model fitted to point clouds (synthetic spheres
# with and without noise at degrees 1-3, the CGAL kitten and oni and the bunny's zipper mesh
# vertices, its normals estimated, when ../shared/data is there) and
# to volumes through their PSS samples (the 64^3 sphere and torus, the CT tooth), drawn at 512^2
# by the GL stages (3 frames, the median of the last two) with the CPU reference's curvature and
# the PSS and ray caster frames on the same volumes for comparison.
# Usage: share/measure_slim.sh [build/isopoint] [out/slim] [../shared/data]
set -euo pipefail
exe=${1:-build/isopoint}
out=${2:-out/slim}
data=${3:-../shared/data}
mkdir -p "$out"

runs=(
  "pts-sphere-0.1-d1|synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0.1|--degree 1 --t-err 1.5"
  "pts-sphere-0.1-d2|synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0.1|--degree 2 --t-err 1.5"
  "pts-sphere-0.1-d3|synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0.1|--degree 3 --t-err 1.5"
  "pts-sphere-0-d2|synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0|--degree 2"
  "vol-sphere64|synthetic:sphere,n=64|"
  "vol-torus64|synthetic:torus,n=64|"
)
[ -f "$data/points/cgal/kitten.xyz" ] && runs+=("kitten|$data/points/cgal/kitten.xyz|")
[ -f "$data/points/cgal/oni.pwn" ] && runs+=("oni|$data/points/cgal/oni.pwn|")
[ -f "$data/points/bunny/bun_zipper.ply" ] && runs+=("bunny|$data/points/bunny/bun_zipper.ply|")
[ -f "$data/volumes/tooth/tooth.nhdr" ] && runs+=("vol-tooth|$data/volumes/tooth/tooth.nhdr|")
for r in "${runs[@]}"; do
  IFS='|' read -r key input opts <<< "$r"
  "$exe" render --view orbit --camera distance=3 "$input" --method slim $opts --size 512x512 --frames 3 --report "$out/$key.gpu.json" > /dev/null 2>&1 || echo "$key: failed" >&2
  "$exe" render --view orbit --camera distance=3 "$input" --method slim $opts --size 512x512 --backend cpu --report "$out/$key.cpu.json" > /dev/null 2>&1 || true
  case $key in vol-*)
    for m in pss raycast; do
      "$exe" render --view orbit --camera distance=3 "$input" --method $m --size 512x512 --frames 3 --no-count --report "$out/$key.$m.json" > /dev/null 2>&1
    done;;
  esac
done

python3 - "$out" <<'PY'
import json, sys, os, glob
out = sys.argv[1]
def load(p):
    return json.load(open(p)) if os.path.exists(p) else None
print("| input | points | surfels (leaves) | build (ms) | points/s | fit points/s | GL frame (ms) | CPU frame (ms) | rms | normal (deg) | coverage | mean H | PSS frame | ray-cast frame | PSS rms |")
print("|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
for f in sorted(glob.glob(os.path.join(out, "*.gpu.json"))):
    key = os.path.basename(f)[:-9]
    g, c = load(f), load(os.path.join(out, key + ".cpu.json"))
    p, ray = load(os.path.join(out, key + ".pss.json")), load(os.path.join(out, key + ".raycast.json"))
    fr = g["fragments"]
    pts = fr.get("slim_points", 0)
    build = g["timings_ms"].get("build", 0)
    fit = build - g["timings_ms"].get("build_samples", 0)  # the fit alone: a volume's sampling (its PSS extraction) left out
    e = g.get("error") or {}
    fmt = lambda v, d=4: ("%." + str(d) + "f") % v if isinstance(v, (int, float)) else "–"
    H = (c or {}).get("curvature", {}).get("mean_H")
    print(f"| {key} | {pts} | {fr.get('surfels', 0)} ({fr.get('leaves', 0)}) | {build:.0f} | {pts / (build / 1e3) if build else 0:.0f} | {pts / (fit / 1e3) if fit > 0 else 0:.0f} | "
          f"{g['timings_ms']['extract']:.0f} | {c['timings_ms']['extract'] if c else float('nan'):.0f} | {fmt(e.get('rms_vox'))} | "
          f"{fmt(e.get('normal_mean_deg'), 2)} | {fmt(e.get('coverage'))} | {fmt(H, 5)} | "
          f"{p['timings_ms']['extract'] if p else float('nan'):.0f} | {ray['timings_ms']['extract'] if ray else float('nan'):.0f} | "
          f"{fmt((p.get('error') or {}).get('rms_vox')) if p else '–'} |")
PY
