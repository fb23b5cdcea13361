#!/usr/bin/env python3
"""Summaries of `isopoint bench` for the README: python3 share/bench_summary.py DIR/bench.csv

Prints (1) the ratios of the default PSS to the two ray casters (error and extract time), and
(2) the most accurate variant of each input with its error and time, next to the default's."""
import csv
import sys
from collections import defaultdict

rows = list(csv.DictReader(open(sys.argv[1])))
by = defaultdict(dict)
for r in rows:
    by[r["input"]][r["variant"]] = r


def num(r, key):
    return float(r[key]) if r.get(key) not in (None, "", "nan") else float("nan")


print("| shape | noise | pss / raycast (rms) | pss / raycast --smooth (rms) | pss time / raycast time | pss time / raycast --smooth time |")
print("|---|---|--:|--:|--:|--:|")
for shape in ("sphere", "torus"):
    for noise in ("0", "0.05", "0.1"):
        v = by.get(f"synthetic:{shape},noise={noise}")
        if not v or "pss" not in v:
            continue
        p, rc, rs = v["pss"], v["raycast"], v["raycast-smooth"]
        print(f"| {shape} | {noise} | {num(p, 'rms_vox') / num(rc, 'rms_vox'):.2f} | {num(p, 'rms_vox') / num(rs, 'rms_vox'):.2f} | "
              f"{num(p, 'extract_ms') / num(rc, 'extract_ms'):.2f}× | {num(p, 'extract_ms') / num(rs, 'extract_ms'):.2f}× |")
print()
print("| input | most accurate | rms (vox) | extract (ms) | default pss rms | default pss extract (ms) |")
print("|---|---|--:|--:|--:|--:|")
for inp, v in by.items():
    scored = [(num(r, "rms_vox"), name, r) for name, r in v.items() if num(r, "rms_vox") == num(r, "rms_vox")]
    if not scored:
        continue
    rms, name, r = min(scored, key=lambda t: t[0])
    p = v.get("pss")
    if p is None:  # point clouds: no PSS record to compare with
        continue
    print(f"| {inp} | {name} | {rms:.4f} | {num(r, 'extract_ms'):.0f} | {num(p, 'rms_vox'):.4f} | {num(p, 'extract_ms'):.0f} |")
