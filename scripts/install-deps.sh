#!/usr/bin/env bash
# Installs the Debian packages stochz builds and tests with, if any is missing.
set -euo pipefail
PKGS=(cmake ninja-build g++ pkg-config libsystemc-dev libglm-dev libgtest-dev libtinygltf-dev
      nlohmann-json3-dev libstb-dev libbenchmark-dev assimp-testmodels
      verilator)  # rtl/: Verilated with --sc (docs/VERIFICATION.md)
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
