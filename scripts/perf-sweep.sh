#!/usr/bin/env bash
# The sweep engine's figures for docs/PERFORMANCE.md: a 40-point spec (the
# default scene at 1280x720, 5 depth-cache sizes x 4 codecs x 2 seeds) with
# 2 workers against --workers 1, and the engine's cost per point against the same
# 40 `stochz run` commands run one after another by hand. Wall and CPU time
# (user + sys of every process, /usr/bin/time) of each; REPS rounds, each round
# all four in turn. The engine's per-point figure is the difference between the
# 40-point and a 20-point sweep (seed 1 only) over 20: the fixed cost
# (validation, cluster start and stop) cancels.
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
sed -e "s/^seeds: \[1, 2\]/seeds: [1]/" "$tmp/spec.yaml" > "$tmp/spec20.yaml"
timed() { local f=$1; shift; /usr/bin/time -f "%e %U %S" -o "$f" "$@" >/dev/null 2>&1; }
for r in $(seq "$REPS"); do
  echo "round $r: $(uptime)"
  timed "$tmp/t.w1" build/stochz sweep "$tmp/spec.yaml" --out "$tmp/w1.$r" --workers 1
  timed "$tmp/t.w2" build/stochz sweep "$tmp/spec.yaml" --out "$tmp/w2.$r" --workers 2
  python3 - "$tmp/w1.$r" > "$tmp/bare.sh" <<'PY'
import glob, json, sys
for f in sorted(glob.glob(sys.argv[1] + "/runs/*/result.json")):
    print(json.load(open(f))["command"].replace(" OUT", " \"$OUT\""))
PY
  OUT="$tmp/bare" timed "$tmp/t.bare" bash "$tmp/bare.sh"
  timed "$tmp/t.w20" build/stochz sweep "$tmp/spec20.yaml" --out "$tmp/w20.$r" --workers 1
  python3 - "$tmp" "$r" <<'PY'
import csv, sys
tmp, r = sys.argv[1], sys.argv[2]
t = {}
for k in ("w1", "w2", "bare", "w20"):
    e, u, s = map(float, open(f"{tmp}/t.{k}").read().split()[-3:])
    t[k] = (e, u + s)
rows = list(csv.DictReader(open(f"{tmp}/w1.{r}/results.csv")))
assert len(rows) == 40 and all(x["status"] == "ok" for x in rows)
(w1, c1), (w2, _), (b, cb), (w20, c20) = t["w1"], t["w2"], t["bare"], t["w20"]
print(f"  wall: --workers 1 {w1:6.1f} s, --workers 2 {w2:6.1f} s: ratio {w2 / w1:.2f}; "
      f"bare loop {b:6.1f} s, --workers 1 / bare {w1 / b:.3f}")
pw, pc = (w1 - w20) / 20, (c1 - c20) / 20
print(f"  per point: wall bare {b / 40:.3f} s, engine {pw:.3f} s ({100 * (pw / (b / 40) - 1):+.1f}%); "
      f"CPU bare {cb / 40:.3f} s, engine {pc:.3f} s ({100 * (pc / (cb / 40) - 1):+.1f}%); "
      f"fixed cost: wall {w1 - 40 * pw:.1f} s, CPU {c1 - 40 * pc:.1f} s")
print(f"  CPU of all processes: --workers 1 {c1:.1f} s, bare loop {cb:.1f} s: +{c1 - cb:.1f} s "
      f"({100 * (c1 / cb - 1):+.1f}%, {(c1 - cb) / 40:.3f} s a point with the fixed cost spread over the 40)")
PY
done
