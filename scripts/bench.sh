#!/usr/bin/env bash
# The timing-mode table of docs/PERFORMANCE.md: `stochz bench` on three scenes
# (static, motion, defocus) with hiz.algorithm=feedback, then peak RSS and
# samples per second of large_terrain at 1080p and 4K, 4 and 16 spp (LT).
# One core (taskset -c 0); outputs under ${OUT:-out/bench-all}.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${OUT:-out/bench-all}
mkdir -p "$out"
for s in large_terrain chess_motion chess_defocus; do
  taskset -c 0 build/stochz bench --quiet --scene scenes/$s.json --quanta 10,100,1000,10000 --out "$out/$s"
done
for res in "1920 1080" "3840 2160"; do
  set -- $res
  for spp in 4 16; do
    for mode in functional lt at; do
      d="$out/rss_${1}x${2}_${spp}spp_$mode"
      /usr/bin/time -f "%M" -o "$d.rss" taskset -c 0 build/stochz run --quiet --scene scenes/large_terrain.json \
        --set scene.width=$1 --set scene.height=$2 --set scene.spp=$spp --set timing.mode=$mode --out "$d"
      python3 - "$d/stats.json" "$d.rss" "$mode" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); rss = int(open(sys.argv[2]).read().split()[-1])
f = d["frame"]; z = d["ztest"]["samples_tested"]
print(f'{d["scene"]["width"]}x{d["scene"]["height"]} {d["scene"]["spp"]:2d} spp {sys.argv[3]:10s} wall {f["wall_s"]:7.2f} s  '
      f'{z / f["wall_s"] / 1e6:6.1f} M samples tested/s  frame.peak_rss_kb {f["peak_rss_kb"]}  /usr/bin/time {rss} kB')
PY
    done
  done
done
