#!/usr/bin/env bash
# The 5D frames of docs/PERFORMANCE.md ("Stochastic traversal"): the four
# motion/defocus scenes at 1920x1080, 16 spp, LT, on one core, with this
# tree's binary and with the binary of a reference commit (default 541c38f,
# the last one with only the brute traversal), built in a git worktree and
# run side by side, interleaved, RUNS times each. Prints per scene the wall
# time of both (frame.wall_s and the process's user time), their ratio, the
# coverage tests per covered sample, and checks that both give the same
# depth buffer hash.
#   scripts/perf-5d.sh [build dir]      env: REF=<commit> RUNS=<n> SCENES="a b" CORE=<cpu>
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
REF=${REF:-541c38f}
RUNS=${RUNS:-3}
CORE=${CORE:-0}
SCENES=${SCENES:-"chess_motion chess_defocus chess_motion_defocus skinned_motion"}
refdir=${REFDIR:-/tmp/stochz-ref-$REF}
if [ ! -x "$refdir/build/stochz" ]; then
  [ -d "$refdir" ] || git worktree add --detach "$refdir" "$REF" >/dev/null
  cmake -S "$refdir" -B "$refdir/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTOCHZ_BUILD_TESTS=OFF >/dev/null
  cmake --build "$refdir/build" --target stochz >/dev/null
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for s in $SCENES; do
  for i in $(seq "$RUNS"); do
    for which in ref new; do
      bin=$([ $which = ref ] && echo "$refdir/build/stochz" || echo "$B/stochz")
      /usr/bin/time -f "%U" -o "$out/user" taskset -c "$CORE" "$bin" run --quiet --scene "scenes/$s.json" \
        --set scene.width=1920 --set scene.height=1080 --set scene.spp=16 --out "$out/$which" >/dev/null
      python3 - "$out/$which/stats.json" "$out/user" "$s" "$which" >>"$out/rows" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); r = d["raster"]
print(sys.argv[3], sys.argv[4], d["frame"]["wall_s"], open(sys.argv[2]).read().split()[-1],
      r["coverage_tests"], r["samples_covered"], d["depth_buffer"]["hash"])
PY
    done
  done
done
python3 - "$out/rows" <<'PY'
import sys, statistics as st
rows = [l.split() for l in open(sys.argv[1])]
print(f"{'scene':22s} {'ref wall':>9s} {'new wall':>9s} {'ratio':>6s} {'ref user':>9s} {'new user':>9s} {'ratio':>6s}"
      f" {'tests/cov ref':>13s} {'tests/cov new':>13s}  hash")
for s in dict.fromkeys(r[0] for r in rows):
    g = {w: [r for r in rows if r[0] == s and r[1] == w] for w in ("ref", "new")}
    med = lambda w, i: st.median(float(r[i]) for r in g[w])
    tc = lambda w: float(g[w][0][4]) / float(g[w][0][5])
    same = len({r[6] for r in g["ref"] + g["new"]}) == 1
    print(f"{s:22s} {med('ref', 2):9.2f} {med('new', 2):9.2f} {med('ref', 2) / med('new', 2):6.2f}"
          f" {med('ref', 3):9.2f} {med('new', 3):9.2f} {med('ref', 3) / med('new', 3):6.2f}"
          f" {tc('ref'):13.2f} {tc('new'):13.2f}  {'same' if same else 'DIFFERENT'}")
PY
