#!/usr/bin/env bash
# What --record costs on the large static frame (docs/PERFORMANCE.md, "--record"):
# a baseline binary without the recorder, this build without --record and
# this build with --record, interleaved N times (default 5), each the whole
# process on one core. Prints frame.wall_s, user+system CPU seconds and peak
# RSS per run, then the medians and their ratios to the baseline.
#   scripts/perf-record.sh BASELINE_STOCHZ [N] [SCENE]
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:?usage: perf-record.sh BASELINE_STOCHZ [N] [SCENE]}
n=${2:-5}
scene=${3:-scenes/large_terrain.json}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for i in $(seq "$n"); do
  for v in base off on; do
    bin=build/stochz; extra=""
    [ "$v" = base ] && bin=$base
    [ "$v" = on ] && extra=--record
    /usr/bin/time -f "%U %S %M" -o "$out/time" taskset -c 1 "$bin" run --quiet --scene "$scene" --out "$out/$v" $extra
    python3 - "$out/$v/stats.json" "$out/time" "$v" >>"$out/rows" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); u, k, m = open(sys.argv[2]).read().split()[-3:]
print(sys.argv[3], s["frame"]["wall_s"], float(u) + float(k), int(m), s["frame"]["simulated_ns"], s["depth_buffer"]["hash"])
PY
    tail -1 "$out/rows"
  done
done
python3 - "$out/rows" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
med = {}
for v in ("base", "off", "on"):
    r = [x for x in rows if x[0] == v]
    med[v] = (statistics.median(float(x[1]) for x in r), statistics.median(float(x[2]) for x in r), max(int(x[3]) for x in r))
    assert len({(x[4], x[5]) for x in r}) == 1, "simulated time or hash varies"
assert len({(x[4], x[5]) for x in rows}) == 1, "recording changed the simulated frame or the depth buffer"
for v in ("base", "off", "on"):
    w, c, m = med[v]
    print(f"{v:5s} median frame.wall_s {w:6.3f} s ({w / med['base'][0]:.3f}x)  cpu {c:6.2f} s ({c / med['base'][1]:.3f}x)  peak RSS {m / 1024:.0f} MB")
PY
