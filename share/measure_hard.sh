#!/usr/bin/env bash
# Produces the README's hard-case table (issues 12, 13): the PSS's defaults (the cell scheme), the
# same fits drawn by the slice passes, its fit-point variants and the paper's scheme against the ray caster (plain and --smooth) on anisotropic spheres and tori
# (1:1, 3:1, 5:1 at noise 0, 0.05, 0.10), Marschner-Lobb (41^3, 64^3), sharp profiles
# (blur 0.1, 0.3) and a two-voxel wall cut at half and at 70 % of its peak, all against analytic
# truth at 256^2.
# Usage: share/measure_hard.sh [build/isopoint] [out/hard] [jobs]
set -euo pipefail
exe=${1:-build/isopoint}
out=${2:-out/hard}
jobs=${3:-2}
mkdir -p "$out"

inputs=()
for shape in sphere torus; do
  key=$([ "$shape" = sphere ] && echo "radius=12" || echo "R=12,r=4")
  for sz in 0.5 1.5 2.5; do
    for noise in 0 0.05 0.1; do
      inputs+=("${shape}_sz${sz}_n${noise}|synthetic:$shape,n=64,$key,sx=0.5,sy=0.5,sz=$sz,noise=$noise")
    done
  done
done
inputs+=("ml_41|synthetic:ml,n=41" "ml_64|synthetic:ml,n=64")
inputs+=("blur_0.1|synthetic:sphere,n=64,radius=20,blur=0.1" "blur_0.3|synthetic:sphere,n=64,radius=20,blur=0.3")
inputs+=("shell_0.5|synthetic:shell,n=64,radius=20,thickness=2,blur=0.75" "shell_0.7|synthetic:shell,n=64,radius=20,thickness=2,blur=0.75,level=0.7")

variants=("pss|--method pss" "slices|--method pss --scheme slices" "projected|--method pss --fit-points projected"
  "paper|--method pss --scheme slices --fit-points centres --window box --band 0 --fallback off --length-unit min"
  "raycast|--method raycast" "raycast_smooth|--method raycast --smooth")

commands=()
for i in "${inputs[@]}"; do
  for v in "${variants[@]}"; do
    commands+=("$exe render --view orbit --camera distance=3 ${i#*|} ${v#*|} --size 256x256 --no-count --report $out/${i%%|*}__${v%%|*}.json -o $out/${i%%|*}__${v%%|*}.png")
  done
done
printf '%s\n' "${commands[@]}" | xargs -P "$jobs" -I{} sh -c '{} > /dev/null'

python3 - "$out" <<'PY'
import json, sys, glob, os
out = sys.argv[1]
rows = {}
for f in sorted(glob.glob(os.path.join(out, "*.json"))):
    name, variant = os.path.basename(f)[:-5].split("__")
    rows.setdefault(name, {})[variant] = json.load(open(f))
print("| input | variant | rms (vox) | normal (deg) | coverage | fallback share | extract (ms) |")
print("|---|---|--:|--:|--:|--:|--:|")
for name, vs in rows.items():
    for v in ("pss", "slices", "projected", "paper", "raycast", "raycast_smooth"):
        if v not in vs: continue
        r = vs[v]; e = r["error"]
        fr = r.get("fragments", {})
        share = f"{fr['fallback'] / max(1, r['hit_pixels']):.4f}" if "fallback" in fr else "–"
        print(f"| {name} | {v} | {e['rms_vox']:.4f} | {e['normal_mean_deg']:.2f} | {e['coverage']:.4f} | {share} | {r['timings_ms']['extract']:.0f} |")
PY
