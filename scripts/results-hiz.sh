#!/usr/bin/env bash
# Regenerates the Paper IV tables of docs/RESULTS.md (HiZ family): prints
# Markdown to stdout. Usage: scripts/results-hiz.sh [build dir]   (needs jq)
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
BIN="$B/stochz"
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT

# run NAME SCENE SETS...  -> $OUT/NAME/stats.json
run() {
  local name=$1 scene=$2; shift 2
  local args=()
  for s in "$@"; do args+=(--set "$s"); done
  "$BIN" run --quiet --scene "scenes/$scene.json" --out "$OUT/$name" "${args[@]}" >/dev/null
}
get() { jq -r "$2" "$OUT/$1/stats.json"; }
mb() { awk -v b="$1" 'BEGIN { printf "%.2f", b / 1e6 }'; }
pct() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f%%", 100 * a / b }'; }
dh() { echo $(( $(get "$1" .memory.bytes.depth_read) + $(get "$1" .memory.bytes.depth_write) + $(get "$1" .memory.bytes.hiz_read) + $(get "$1" .memory.bytes.hiz_write) )); }
row() {  # name label oracle forward
  local n=$1 label=$2 o=$3 f=$4
  local d=$(( $(get "$n" .memory.bytes.depth_read) + $(get "$n" .memory.bytes.depth_write) ))
  local h=$(( $(get "$n" .memory.bytes.hiz_read) + $(get "$n" .memory.bytes.hiz_write) ))
  echo "| $label | $(get "$n" .hiz.culled_16) | $(pct "$(get "$n" .hiz.culled_16)" "$(get "$o" .hiz.culled_16)") | $(mb $d) | $(mb $h) | $(pct "$(dh "$n")" "$(dh "$f")") | $(mb "$(get "$n" .memory.bytes.total)") |"
}
header() {
  echo "| configuration | culled (16-sample tiles) | of ORACLE | depth MB | HiZ MB | depth+HiZ vs FORWARD | total MB |"
  echo "|---|---:|---:|---:|---:|---:|---:|"
}

echo "### large_terrain (1920x1080, 4 spp, 8x8-pixel depth tiles, 32 kB depth / 16 kB HiZ cache)"
echo
run lt_oracle large_terrain hiz.algorithm=oracle
run lt_forward large_terrain hiz.algorithm=forward
run lt_if large_terrain hiz.algorithm=instant_feedback
run lt_z2 large_terrain hiz.algorithm=zmask
run lt_z3 large_terrain hiz.algorithm=zmask hiz.zmask_layers=3
run lt_z4 large_terrain hiz.algorithm=zmask hiz.zmask_layers=4
run lt_z128 large_terrain hiz.algorithm=zmask hiz.zmask_samples=128
run lt_packed large_terrain hiz.algorithm=packed_zmask
run lt_tz large_terrain hiz.algorithm=tzslice
header
row lt_oracle "\`oracle\`" lt_oracle lt_forward
row lt_forward "\`forward\`" lt_oracle lt_forward
row lt_if "\`instant_feedback\`" lt_oracle lt_forward
row lt_z2 "\`zmask\` (2 layers, 32-sample tiles)" lt_oracle lt_forward
row lt_z3 "\`zmask\` (3 layers)" lt_oracle lt_forward
row lt_z4 "\`zmask\` (4 layers)" lt_oracle lt_forward
row lt_z128 "\`zmask\` (2 layers, 128-sample tiles, unpacked)" lt_oracle lt_forward
row lt_packed "\`packed_zmask\`" lt_oracle lt_forward
row lt_tz "\`tzslice\`" lt_oracle lt_forward
echo
echo "PACKED ZMASK: $(get lt_packed .hiz.packed_line_decodes) line decodes (HiZ cache misses), $(get lt_packed .hiz.packed_writes_mask_forced) packed writes with forced mask blocks ($(get lt_packed .hiz.packed_blocks_forced) blocks); HiZ cache $(get lt_packed .config.cache.hiz.size_kb) kB configured -> $(get lt_packed '.cache.hiz.hits') hits / $(get lt_packed '.cache.hiz.misses') misses."
echo

for sc in chess_motion spheres_motion; do
  echo "### $sc (960x540, 4 spp, motion blur; culled counted in 4x4x1 = 16-sample tiles)"
  echo
  run ${sc}_oracle $sc hiz.algorithm=oracle
  run ${sc}_forward $sc hiz.algorithm=forward
  run ${sc}_z64 $sc hiz.algorithm=zmask hiz.zmask_samples=64
  run ${sc}_z32 $sc hiz.algorithm=zmask
  run ${sc}_packed $sc hiz.algorithm=packed_zmask
  run ${sc}_tz $sc hiz.algorithm=tzslice
  header
  row ${sc}_oracle "\`oracle\`" ${sc}_oracle ${sc}_forward
  row ${sc}_forward "\`forward\`" ${sc}_oracle ${sc}_forward
  row ${sc}_tz "\`tzslice\` (zmax per 4x4x1 slice)" ${sc}_oracle ${sc}_forward
  row ${sc}_z64 "\`zmask\` (2 layers, 64-sample tiles: Paper IV's motion setup)" ${sc}_oracle ${sc}_forward
  row ${sc}_z32 "\`zmask\` (2 layers, 32-sample tiles)" ${sc}_oracle ${sc}_forward
  row ${sc}_packed "\`packed_zmask\`" ${sc}_oracle ${sc}_forward
  echo
  echo "ZMASK (64) / TZSLICE culled: $(pct "$(get ${sc}_z64 .hiz.culled_16)" "$(get ${sc}_tz .hiz.culled_16)")"
  echo
done

echo "### render_states (256x160, 4 spp; draws with less_equal, greater, greater_equal, always, equal, not_equal, never)"
echo
for a in oracle forward instant_feedback zmask packed_zmask tzslice; do run rs_$a render_states hiz.algorithm=$a; done
header
for a in oracle forward instant_feedback zmask packed_zmask tzslice; do row rs_$a "\`$a\`" rs_oracle rs_forward; done
echo
echo "Entries converted between the less and greater representations: ZMASK $(get rs_zmask .hiz.direction_switches), PACKED ZMASK $(get rs_packed_zmask .hiz.direction_switches), TZSLICE $(get rs_tzslice .hiz.direction_switches); feedback messages dropped after a raising write (instant feedback): $(get rs_instant_feedback .hiz.feedback_stale)."
echo

echo "### Feedback delay on large_terrain (Paper IV Fig. 7 style)"
echo
echo "Delay in tiles: hiz.feedback_delay_tiles with hiz.feedback_latency_ns=0 (the pipeline's own latency remains);"
echo "delay in time: hiz.feedback_latency_ns with no tile delay. ZMASK for reference."
echo
echo "| feedback delay | culled (16-sample tiles) | of ORACLE | depth MB | HiZ MB | depth+HiZ vs FORWARD | total MB |"
echo "|---|---:|---:|---:|---:|---:|---:|"
for d in 0 10 100 1000 10000 100000; do
  run lt_fd$d large_terrain hiz.algorithm=feedback hiz.feedback_latency_ns=0 hiz.feedback_delay_tiles=$d
  row lt_fd$d "$d tiles" lt_oracle lt_forward
done
for ns in 1000 10000 100000 1000000; do
  run lt_fl$ns large_terrain hiz.algorithm=feedback hiz.feedback_latency_ns=$ns
  row lt_fl$ns "$ns ns" lt_oracle lt_forward
done
row lt_forward "FORWARD (infinite delay)" lt_oracle lt_forward
row lt_z2 "ZMASK" lt_oracle lt_forward

echo
echo "### Feedback delay from the pipeline itself (hiz.algorithm=feedback, no added delay)"
echo
echo "No FIFO or latency added (hiz.feedback_latency_ns=0): the delay is what the timed pipeline makes of"
echo "memory latency, depth-cache size, tiles in flight and (foliage) late-Z shading cost. Measured per"
echo "message from the tile's HiZ test to its feedback being applied (hiz.feedback_observed.*)."
echo
echo "| scene | pipeline | observed delay, tiles (mean / p99) | ns (mean) | culled of ORACLE | depth+HiZ vs FORWARD |"
echo "|---|---|---:|---:|---:|---:|"
prow() {  # name scene-label label oracle forward
  echo "| $2 | $3 | $(get "$1" .hiz.feedback_observed.delay_tiles_mean | xargs printf '%.1f') / $(get "$1" .hiz.feedback_observed.delay_tiles_p99) | $(get "$1" .hiz.feedback_observed.delay_ns_mean | xargs printf '%.0f') | $(pct "$(get "$1" .hiz.culled_16)" "$(get "$4" .hiz.culled_16)") | $(pct "$(dh "$1")" "$(dh "$5")") |"
}
for lat in 50 400 2000 8000; do
  run lt_pl$lat large_terrain hiz.algorithm=feedback hiz.feedback_latency_ns=0 memory.latency_ns=$lat
  prow lt_pl$lat large_terrain "memory.latency_ns=$lat" lt_oracle lt_forward
done
for kb in 2 8 128; do
  run lt_pc$kb large_terrain hiz.algorithm=feedback hiz.feedback_latency_ns=0 cache.depth.size_kb=$kb
  run lt_pc${kb}_o large_terrain hiz.algorithm=oracle cache.depth.size_kb=$kb
  run lt_pc${kb}_f large_terrain hiz.algorithm=forward cache.depth.size_kb=$kb
  prow lt_pc$kb large_terrain "cache.depth.size_kb=$kb" lt_pc${kb}_o lt_pc${kb}_f
done
for tif in 1 32; do
  run lt_pt$tif large_terrain hiz.algorithm=feedback hiz.feedback_latency_ns=0 ztest.tiles_in_flight=$tif
  prow lt_pt$tif large_terrain "ztest.tiles_in_flight=$tif" lt_oracle lt_forward
done
for fd in 64 512 4096; do  # a deep queue between HiZ and the depth unit, filled by slow memory
  run lt_pf$fd large_terrain hiz.algorithm=feedback hiz.feedback_latency_ns=0 memory.latency_ns=2000 ztest.fifo_depth=$fd
  prow lt_pf$fd large_terrain "memory.latency_ns=2000, ztest.fifo_depth=$fd" lt_oracle lt_forward
done
run fol_o foliage hiz.algorithm=oracle
run fol_f foliage hiz.algorithm=forward
for spc in 32 4 1; do
  run fol_s$spc foliage hiz.algorithm=feedback hiz.feedback_latency_ns=0 shader.samples_per_cycle=$spc
  prow fol_s$spc foliage "shader.samples_per_cycle=$spc (late-Z leaves)" fol_o fol_f
done
for kb in 32 2; do  # hiz.feedback_trigger: a message per tile update vs per depth-cache eviction of the tile
  for trig in update eviction; do
    run lt_tr$trig$kb large_terrain hiz.algorithm=feedback hiz.feedback_latency_ns=0 hiz.feedback_trigger=$trig cache.depth.size_kb=$kb
    f=lt_forward; [ "$kb" = 32 ] || f=lt_pc${kb}_f  # FORWARD with the same depth cache
    prow lt_tr$trig$kb large_terrain "hiz.feedback_trigger=$trig, cache.depth.size_kb=$kb ($(get lt_tr$trig$kb .hiz.feedback_messages) messages)" lt_oracle $f
  done
done
