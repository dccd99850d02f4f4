#!/usr/bin/env bash
# The Paper IV tables of docs/RESULTS.md (HiZ family), as Markdown on stdout: a
# thin caller of scripts/results.py, which runs the sweeps docs/sweeps/paper4_*.yaml
# with `stochz sweep`. Usage: scripts/results-hiz.sh [--workers N] [--out DIR]
set -euo pipefail
exec python3 "$(dirname "$0")/results.py" --only paper4 "$@"
