#!/usr/bin/env bash
# Produces the README's tables: stage times and counts (demo phantom and a 256^3 volume at 512^2,
# predictor, predictor-corrector, the slice passes, the ray caster) and the error against analytic truth (sphere, torus at
# noise 0, 0.02, 0.05, 0.10). Usage: share/measure.sh [build/isopoint] [out/measure]
set -euo pipefail
exe=${1:-build/isopoint}
out=${2:-out/measure}
mkdir -p "$out"

run() {  # name, then isopoint render arguments
  local name=$1
  shift
  "$exe" render --view orbit --camera distance=3 "$@" --report "$out/$name.json" > /dev/null
}

# Stage times and counts: the cell scheme (the default), the slice passes, the ray caster.
for m in predictor pss raycast; do
  run "demo_$m" --method "$m" --size 512x512
  run "sphere256_$m" synthetic:sphere,n=256 --method "$m" --size 512x512
done
run "demo_slices" --method pss --scheme slices --size 512x512
run "sphere256_slices" synthetic:sphere,n=256 --method pss --scheme slices --size 512x512

# Error against the truth: the cell scheme with the smooth window (the default on clean data),
# with the paper's box (the default under noise: --window auto), the same fits by the slice
# passes, and the paper's scheme (slices, voxel centres, box, no distance band).
for shape in sphere torus; do
  for noise in 0 0.02 0.05 0.1; do
    for m in predictor pss; do
      run "err_${shape}_${noise}_$m" "synthetic:$shape,n=64,noise=$noise" --method "$m" --size 256x256 --no-count \
        --window smooth
      run "err_${shape}_${noise}_${m}_box" "synthetic:$shape,n=64,noise=$noise" --method "$m" --size 256x256 --no-count \
        --window box
      run "err_${shape}_${noise}_${m}_slices" "synthetic:$shape,n=64,noise=$noise" --method "$m" --size 256x256 --no-count \
        --scheme slices
      run "err_${shape}_${noise}_${m}_paper" "synthetic:$shape,n=64,noise=$noise" --method "$m" --size 256x256 --no-count \
        --scheme slices --fit-points centres --window box --band 0
    done
    run "err_${shape}_${noise}_raycast" "synthetic:$shape,n=64,noise=$noise" --method raycast --size 256x256
    run "err_${shape}_${noise}_raycast_smooth" "synthetic:$shape,n=64,noise=$noise" --method raycast --smooth --size 256x256
  done
done

python3 - "$out" <<'PY'
import json, sys, glob, os
out = sys.argv[1]
def load(n): return json.load(open(os.path.join(out, n + ".json")))
print("| input | method | load | fields | build | upload | extract | shade | total (ms) | cells | cell fits | slice candidates | hits | fallback |")
print("|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
for inp, label in (("demo", "synthetic:phantom (128³)"), ("sphere256", "synthetic:sphere,n=256")):
    for m in ("predictor", "pss", "slices", "raycast"):
        r = load(f"{inp}_{m}"); t = r["timings_ms"]; f = r["fragments"]
        c = lambda k: str(f[k]) if k in f else "–"
        print(f"| {label} | {'pss --scheme slices' if m == 'slices' else m} | {t['load']:.0f} | {t['fields']:.0f} | {t['build']:.0f} | {t['upload']:.0f} | {t['extract']:.0f} | {t['shade']:.0f} | {t['total']:.0f} "
              f"| {c('cells')} | {c('cell_fits')} | {c('candidates')} | {r['hit_pixels']} | {c('fallback')} |")
print()
print("| shape | noise | method | variant | rms (vox) | p95 | max | normal (deg) | coverage | false hits | extract (ms) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for shape in ("sphere", "torus"):
    for noise in ("0", "0.02", "0.05", "0.1"):
        runs = [(m, var, f"err_{shape}_{noise}_{m}{suffix}") for m in ("predictor", "pss")
                for var, suffix in (("smooth window", ""), ("box window", "_box"), ("slices", "_slices"), ("paper", "_paper"))]
        runs += [("raycast", "plain", f"err_{shape}_{noise}_raycast"), ("raycast", "--smooth", f"err_{shape}_{noise}_raycast_smooth")]
        for m, var, name in runs:
                r = load(name); e = r["error"]
                print(f"| {shape} | {noise} | {m} | {var} | {e['rms_vox']:.4f} | {e['p95_vox']:.4f} | {e['max_vox']:.3f} | {e['normal_mean_deg']:.2f} "
                      f"| {e['coverage']:.4f} | {e['false_hit_rate']:.4f} | {r['timings_ms']['extract']:.0f} |")
r = load("demo_pss")
print(f"\nGL renderer: {r['gl_renderer']}")
PY
