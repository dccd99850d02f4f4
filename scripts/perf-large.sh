#!/usr/bin/env bash
# Wall time and samples tested per second of the large static frame
# (262k triangles, 1920x1080, 4 spp) on one core, LT, functional and AT modes,
# three runs each; then the core benchmarks. Figures go to docs/PERFORMANCE.md.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
for mode in lt functional at; do
  for i in 1 2 3; do
    taskset -c 0 build/stochz run --quiet --scene scenes/large_terrain.json --out "$out" --set timing.mode=$mode
    python3 - "$out/stats.json" "$mode" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); w = d["frame"]["wall_s"]; z = d["ztest"]["samples_tested"]
print(f'{sys.argv[2]:10s} wall {w:6.3f} s  samples tested {z}  {z / w / 1e6:5.1f} M samples/s  '
      f'triangles {d["raster"]["triangles_in"]}  simulated {d["frame"]["simulated_ns"] / 1e6:.3f} ms')
PY
  done
done
/usr/bin/time -f "peak RSS %M kB" taskset -c 0 build/stochz run --quiet --scene scenes/large_terrain.json --out "$out"
rm -rf "$out"
[ -x build/testbench/stochz_bench ] && taskset -c 0 build/testbench/stochz_bench --benchmark_min_time=0.5
