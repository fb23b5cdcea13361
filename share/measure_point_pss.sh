#!/usr/bin/env bash
# Produces the README's point-PSS table (issue 15): the PSS of point clouds ray traced on the GL
# backend (3 frames, the median of the last two) and by the CPU reference, at 1-3 projections per
# ray: the noisy synthetic sphere against its truth, the bunny's zipper vertices at 512^2 (paper
# 001's Table 2 input), the paper's multi-pass version at 1-3, SLIM and splats on the same clouds,
# and the tooth CT through `extract`.
# Usage: share/measure_point_pss.sh [build/isopoint] [out/point_pss] [../shared/data]
set -euo pipefail
exe=${1:-build/isopoint}
out=${2:-out/point_pss}
data=${3:-../shared/data}
mkdir -p "$out"

inputs=("sphere|synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0.1")
[ -f "$data/points/bunny/bun_zipper.ply" ] && inputs+=("bunny|$data/points/bunny/bun_zipper.ply")
if [ -f "$data/volumes/tooth/tooth.nhdr" ]; then
  "$exe" extract "$data/volumes/tooth/tooth.nhdr" -o "$out/tooth.ply" > /dev/null
  inputs+=("tooth-points|$out/tooth.ply")
fi
for r in "${inputs[@]}"; do
  IFS='|' read -r key input <<< "$r"
  for it in 1 2 3; do
    "$exe" render --view orbit --camera distance=3 "$input" --method pss --point-iterations $it --size 512x512 --frames 3 --report "$out/$key.gpu.$it.json" > /dev/null 2>&1
    "$exe" render --view orbit --camera distance=3 "$input" --method pss --point-iterations $it --size 512x512 --backend cpu --report "$out/$key.cpu.$it.json" > /dev/null 2>&1
  done
  for it in 1 2 3; do
    "$exe" render --view orbit --camera distance=3 "$input" --method pss --point-pss passes --point-iterations $it --size 512x512 --frames 3 --report "$out/$key.passes.$it.json" > /dev/null 2>&1
  done
  for sec in plain shadows reflect shadows-reflect; do  # secondary rays at 2 projections
    opts=(); [[ $sec == *shadows* ]] && opts+=(--shadows); [[ $sec == *reflect* ]] && opts+=(--reflect)
    "$exe" render --view orbit --camera distance=3 "$input" --method pss "${opts[@]}" --size 512x512 --frames 3 --report "$out/$key.secondary.$sec.json" > /dev/null 2>&1
  done
  for m in slim points; do
    "$exe" render --view orbit --camera distance=3 "$input" --method $m --size 512x512 --frames 3 --report "$out/$key.$m.json" > /dev/null 2>&1
  done
done

python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
def load(name):
    p = os.path.join(out, name)
    return json.load(open(p)) if os.path.exists(p) else None
print("| input | method | iterations | build (ms) | frame (ms) | fps | hit pixels | rms (vox) | coverage | converged / unsettled / initial (CPU rays) | model bytes per point |")
print("|---|---|--:|--:|--:|--:|--:|--:|--:|---|--:|")
def row(key, label, it, r, rays=""):
    e = r.get("error") or {}
    ms = r["timings_ms"]["extract"]
    per_point = r["memory"]["point_model_bytes_per_point"]
    print(f"| {key} | {label} | {it} | {r['timings_ms'].get('build', 0):.0f} | {ms:.0f} | {1000/ms:.1f} | {r['hit_pixels']} | "
          f"{e.get('rms_vox', float('nan')):.4f} | {e.get('coverage', float('nan')):.4f} | {rays} | {f'{per_point:.0f}' if per_point else ''} |")
for key in ["sphere", "bunny", "tooth-points"]:
    for it in (1, 2, 3):
        g, c = load(f"{key}.gpu.{it}.json"), load(f"{key}.cpu.{it}.json")
        if not g: continue
        f = c["fragments"]
        row(key, "point PSS GL", it, g)
        row(key, "point PSS CPU", it, c, f"{f['rays_converged']} / {f['rays_unsettled']} / {f['rays_initial']}")
    for it in (1, 2, 3):
        r = load(f"{key}.passes.{it}.json")
        if r: row(key, "point PSS GL multi-pass", it, r)
    for m in ("slim", "points"):
        r = load(f"{key}.{m}.json")
        if r: row(key, f"{m} GL", "", r)
print()
print("| input | secondary rays (GL, 2 projections) | frame (ms) | fps | against none |")
print("|---|---|--:|--:|--:|")
for key in ["sphere", "bunny", "tooth-points"]:
    base = load(f"{key}.secondary.plain.json")
    if not base: continue
    for sec in ("plain", "shadows", "reflect", "shadows-reflect"):
        r = load(f"{key}.secondary.{sec}.json")
        ms = r["timings_ms"]["extract"]
        label = {"plain": "none", "shadows": "--shadows", "reflect": "--reflect", "shadows-reflect": "--shadows --reflect"}[sec]
        print(f"| {key} | {label} | {ms:.0f} | {1000/ms:.1f} | {ms / base['timings_ms']['extract']:.2f}x |")
PY
