#!/usr/bin/env bash
# The library as a user gets it (docs/LIBRARY.md): installs BUILD_DIR into a
# fresh prefix, copies examples/ out of the source tree, configures each
# example with only -DCMAKE_PREFIX_PATH=<prefix>, builds and runs it, and
# checks example 1 against the installed CLI (same depth-buffer hash and
# simulated frame time, LT and AT) and one build through pkg-config.
# Examples 2 and 3 assert their own claims (exit 1 otherwise).
#   scripts/test-examples.sh [BUILD_DIR]      (ctest runs it as Library.InstalledExamples)
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$src/build}" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/stochz-examples.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
t0=$(date +%s)
export CMAKE_GENERATOR=${CMAKE_GENERATOR:-Ninja}  # (make need not be installed)
export SC_COPYRIGHT_MESSAGE=DISABLE

cmake --install "$build" --prefix "$prefix" >"$work/install.log"
cp -r "$src/examples" "$work/examples"
# No installed text file (headers, CMake package, stochz.pc) may point back into
# the source or build tree. (The CLI binary holds the source path `stochz sweep`
# runs its Python from, STOCHZ_SWEEP_ROOT: not used by the library.)
if grep -rIl -e "$src" -e "$build" "$prefix" >"$work/leaks" 2>/dev/null; then
  echo "installed files name the source or build tree:"; cat "$work/leaks"; exit 1
fi

for ex in minimal_gltf own_memory shared_memory; do
  cmake -S "$work/examples/$ex" -B "$work/build-$ex" -DCMAKE_PREFIX_PATH="$prefix" >"$work/$ex.configure.log" \
    || { cat "$work/$ex.configure.log"; exit 1; }
  cmake --build "$work/build-$ex" -j2 >"$work/$ex.build.log" || { cat "$work/$ex.build.log"; exit 1; }
  if grep -rIl -e "$src" -e "$build" "$work/build-$ex" --include=CMakeCache.txt --include='*.make' \
       --include='*.ninja' --include='*.cmake' >/dev/null; then
    echo "$ex: its build refers to the source or build tree"; exit 1
  fi
done

# A real glTF that is not in the source tree (Debian's assimp-testmodels).
gltf=/usr/share/assimp/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb
[ -f "$gltf" ] || { echo "missing $gltf (scripts/install-deps.sh installs assimp-testmodels)"; exit 1; }
size=(--set scene.width=400 --set scene.height=300)

field() { sed -n "s/^$1 //p" "$2"; }
json_field() { grep -o "\"$1\": [^,}]*" "$2" | head -1 | sed 's/^[^:]*: //; s/"//g'; }
for mode in lt at; do
  "$work/build-minimal_gltf/minimal_gltf" "$gltf" "${size[@]}" --set timing.mode=$mode >"$work/ex1_$mode.txt"
  "$prefix/bin/stochz" run --quiet --scene "$gltf" "${size[@]}" --set timing.mode=$mode --out "$work/cli_$mode"
  h_ex=$(field depth_buffer.hash "$work/ex1_$mode.txt"); h_cli=$(json_field hash "$work/cli_$mode/stats.json")
  t_ex=$(field frame.simulated_ns "$work/ex1_$mode.txt"); t_cli=$(json_field simulated_ns "$work/cli_$mode/stats.json")
  if [ -z "$h_ex" ] || [ "$h_ex" != "$h_cli" ] || [ "$t_ex" != "$t_cli" ]; then
    echo "minimal_gltf ($mode): hash $h_ex / frame $t_ex ns, the installed CLI: hash $h_cli / frame $t_cli ns"; exit 1
  fi
  echo "minimal_gltf ($mode): $h_ex, $t_ex ns, as the installed CLI"
done
"$work/build-own_memory/own_memory"
"$work/build-own_memory/own_memory" --set timing.mode=at
# Two frames of similar cost (the default scene from two sides), so each
# one's traffic overlaps the other's whole frame; and on a DRAM preset.
"$work/build-shared_memory/shared_memory"
"$work/build-shared_memory/shared_memory" --set timing.mode=at
"$work/build-shared_memory/shared_memory" --set memory.model=ddr4_2400

# pkg-config: the same example 1 built by hand.
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" g++ -O1 "$work/examples/minimal_gltf/main.cpp" -o "$work/minimal_pc" \
  $(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs stochz)
"$work/minimal_pc" "$gltf" "${size[@]}" >"$work/ex1_pc.txt"
[ "$(field depth_buffer.hash "$work/ex1_pc.txt")" = "$(field depth_buffer.hash "$work/ex1_lt.txt")" ] \
  || { echo "pkg-config build: another hash"; exit 1; }
echo "pkg-config build: the same frame"
echo "installed examples: ok in $(( $(date +%s) - t0 )) s"
