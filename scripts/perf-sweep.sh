#!/usr/bin/env bash
# The sweep engine's figures for docs/PERFORMANCE.md: a 40-point spec (the
# default scene at 1280x720, 5 depth-cache sizes x 4 codecs x 2 seeds) with
# 2 workers against --workers 1, and the engine's overhead against the same 40
# `stochz run` commands run one after another by hand. Interleaved, REPS times.
# Usage: scripts/perf-sweep.sh [REPS]   (uptime is printed: the machine is shared)
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${1:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/spec.yaml" <<'YAML'
description: 40 points for the engine's figures (scripts/perf-sweep.sh)
set: {scene.width: 1280, scene.height: 720}
grid:
  cache.depth.size_kb: [4, 8, 16, 32, 64]
  codec.name: [raw, depth_offset, plane, combined]
seeds: [1, 2]
YAML
# The 20 points of seed 1 alone: the difference to the 40 is 20 points' worth
# of engine time, without the fixed cost (validation, cluster start and stop).
sed -e "s/^seeds: \[1, 2\]/seeds: [1]/" "$tmp/spec.yaml" > "$tmp/spec20.yaml"
now() { date +%s.%N; }
for r in $(seq "$REPS"); do
  echo "rep $r: $(uptime)"
  t0=$(now); build/stochz sweep "$tmp/spec.yaml" --out "$tmp/w1.$r" --workers 1 >/dev/null 2>&1; t1=$(now)
  build/stochz sweep "$tmp/spec.yaml" --out "$tmp/w2.$r" --workers 2 >/dev/null 2>&1; t2=$(now)
  # The same 40 points as bare runs, one after another (commands from the run folders).
  python3 - "$tmp/w1.$r" > "$tmp/bare.sh" <<'PY'
import glob, json, sys
for f in sorted(glob.glob(sys.argv[1] + "/runs/*/result.json")):
    print(json.load(open(f))["command"].replace(" OUT", " \"$OUT\""))
PY
  t3=$(now); OUT="$tmp/bare" bash "$tmp/bare.sh" >/dev/null; t4=$(now)
  build/stochz sweep "$tmp/spec20.yaml" --out "$tmp/w20.$r" --workers 1 >/dev/null 2>&1; t5=$(now)
  python3 - "$tmp/w1.$r" "$tmp/w2.$r" "$t0" "$t1" "$t2" "$t3" "$t4" "$t5" <<'PY'
import csv, sys
w1, w2 = sys.argv[1], sys.argv[2]
t0, t1, t2, t3, t4, t5 = map(float, sys.argv[3:])
T1, T2, TB, T20 = t1 - t0, t2 - t1, t4 - t3, t5 - t4
rows = list(csv.DictReader(open(w1 + "/results.csv")))
assert len(rows) == 40 and all(r["status"] == "ok" for r in rows)
inside = sum(float(r["wall_s"]) for r in rows)  # each point's stochz process, as timed in the worker
print(f"  --workers 1 {T1:6.1f} s   --workers 2 {T2:6.1f} s   ratio {T2 / T1:.2f}")
print(f"  bare loop   {TB:6.1f} s   --workers 1 / bare {T1 / TB:.3f}  (overhead {100 * (T1 / TB - 1):+.1f}%)")
per = (T1 - T20) / 20  # the engine's time per point, fixed cost removed
print(f"  per point: bare {TB / 40:.3f} s, engine {per:.3f} s (overhead {100 * (per / (TB / 40) - 1):+.1f}%), "
      f"the run itself as timed in the worker {inside / 40:.3f} s; fixed cost {T1 - 40 * per:.1f} s")
PY
done
