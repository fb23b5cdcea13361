#!/usr/bin/env bash
# Produces the README's frame table (issue 13): the default PSS (the cell scheme), the predictor,
# the paper's slice passes and the ray caster on the 64^3 and 256^3 spheres, the demo phantom and
# the CT tooth (when ../shared/data is there), at 256^2 and 512^2, 3 frames (medians of 2); the
# frame ratio against the ray caster on the same volume, camera and resolution, the view-independent
# build, and the error against analytic truth where there is one.
# Usage: share/measure_speed.sh [build/isopoint] [out/speed] [../shared/data]
set -euo pipefail
exe=${1:-build/isopoint}
out=${2:-out/speed}
data=${3:-../shared/data}
mkdir -p "$out"

inputs=("sphere64|synthetic:sphere,n=64,radius=20" "sphere256|synthetic:sphere,n=256,radius=80" "phantom|synthetic:phantom")
[ -f "$data/volumes/tooth/tooth.nhdr" ] && inputs+=("tooth|$data/volumes/tooth/tooth.nhdr")
variants=("pss|--method pss" "predictor|--method predictor" "raycast|--method raycast" "slices|--method pss --scheme slices")
for i in "${inputs[@]}"; do
  for size in 256 512; do
    for v in "${variants[@]}"; do
      # The slice passes take seconds a frame: one frame, and at 256^2 only.
      frames=3
      if [ "${v%%|*}" = slices ]; then
        [ "$size" = 512 ] && continue
        frames=1
      fi
      "$exe" render --view orbit --camera distance=3 ${i#*|} ${v#*|} --size ${size}x${size} --frames $frames --no-count \
        --report "$out/${i%%|*}_${size}__${v%%|*}.json" > /dev/null
    done
  done
done

python3 - "$out" <<'PY'
import json, sys, glob, os
out = sys.argv[1]
rows = {}
for f in sorted(glob.glob(os.path.join(out, "*.json"))):
    key, variant = os.path.basename(f)[:-5].split("__")
    rows.setdefault(key, {})[variant] = json.load(open(f))
print("| input | size | variant | extract (ms) | × ray caster | build (ms) | fields (ms) | upload (ms) | rms (vox) | normal (deg) | coverage |")
print("|---|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|")
for key, vs in rows.items():
    name, size = key.rsplit("_", 1)
    rc = vs["raycast"]["timings_ms"]["extract"]
    for v in ("pss", "predictor", "slices", "raycast"):
        if v not in vs: continue
        r = vs[v]; t = r["timings_ms"]; e = r.get("error")
        err = f"{e['rms_vox']:.4f} | {e['normal_mean_deg']:.2f} | {e['coverage']:.4f}" if e else "– | – | –"
        print(f"| {name} | {size}² | {v} | {t['extract']:.0f} | {t['extract'] / rc:.2f} | {t.get('build', 0):.0f} | {t['fields']:.0f} | {t['upload']:.0f} | {err} |")
PY
