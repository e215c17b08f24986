#!/usr/bin/env bash
# Runs every default test: set-up (packages, venv, build), then ctest (Catch2
# and pytest) without the "long" label. Long statistical checks:
#   scripts/test.sh --long     (adds ctest -L long)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
build="${BEAMSHAFT_BUILD:-$here/build}"
cd "$build"
if [ "${1:-}" = "--long" ]; then
  ctest --output-on-failure -j "$(nproc)" -L long
else
  ctest --output-on-failure -j "$(nproc)" -LE long
fi
