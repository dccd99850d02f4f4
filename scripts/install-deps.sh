#!/usr/bin/env bash
# Installs the Debian packages stochz builds and tests with, if any is missing.
set -euo pipefail
PKGS=(cmake ninja-build g++ pkg-config libsystemc-dev libglm-dev libgtest-dev libtinygltf-dev
      nlohmann-json3-dev libstb-dev libbenchmark-dev assimp-testmodels
      verilator python3-venv)  # rtl/: Verilated with --sc (docs/VERIFICATION.md)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# `stochz sweep` (docs/SWEEPS.md): Dask and friends from PyPI, pinned in
# python/requirements.txt, in a virtual environment made with Debian's python3.
# It lives in ~/.cache/stochz/venv-<hash of requirements.txt>, so clones and
# worktrees on one machine share it and a changed requirements.txt makes a new
# one; .venv in the source tree links to it (tlm/sweep_launcher.cpp looks there).
ROOT=$(cd "$(dirname "$0")/.." && pwd)
want=$(sha256sum "$ROOT/python/requirements.txt" | cut -d' ' -f1)
CACHE="${XDG_CACHE_HOME:-$HOME/.cache}/stochz"
VENV="$CACHE/venv-${want:0:16}"
mkdir -p "$CACHE"
(
  flock 9
  if [ ! -f "$VENV/.installed" ]; then
    echo "setting up $VENV (python/requirements.txt)"
    rm -rf "$VENV"
    /usr/bin/python3 -m venv "$VENV"
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check --no-input -r "$ROOT/python/requirements.txt"
    touch "$VENV/.installed"
  fi
) 9>"$CACHE/venv.lock"
if [ "$(readlink "$ROOT/.venv" 2>/dev/null)" != "$VENV" ]; then
  rm -rf "$ROOT/.venv"
  ln -s "$VENV" "$ROOT/.venv"
fi
