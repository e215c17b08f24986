#!/usr/bin/env bash
# The main job: set-up, then the default sweep and its report.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
build="${BEAMSHAFT_BUILD:-$here/build}"
out="${BEAMSHAFT_OUT:-$here/out}"
mkdir -p "$out"
"$build/narrowbeam/narrowbeam" render "$here/scenes/paper_like.json" --method proposed --out "$out/paper_like_proposed.exr"
echo "main job: wrote $out/paper_like_proposed.exr"
