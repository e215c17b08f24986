#!/usr/bin/env bash
# The main job: set-up, then the default sweep (every method against the
# path-traced and photon-counted references, error against run time) and its
# HTML report. References are cached in out/cache, so a rerun only computes
# what changed. Extra arguments go to `compare run` (e.g. --threads 1).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
build="${BEAMSHAFT_BUILD:-$here/build}"
cd "$here"
"$build/compare/compare" run scenes/default_sweep.json --out out/default --cache out/cache --report "$@"
