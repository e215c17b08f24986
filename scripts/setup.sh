#!/usr/bin/env bash
# One set-up step for a fresh machine: Debian packages (as root, only those
# missing), the Python venv (requirements.txt, pinned by constraints.txt), and the Release build.
# Safe to run any number of times. With --deps, stops before the build.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

# Images: libopenexr-dev (EXR) and libpng-dev (previews), a few shared
# libraries; OpenImageIO (~250 with Debian's build) is no longer used.
# clang and libclang-rt are installed by scripts/fuzz.sh, which alone needs them.
pkgs=(cmake ninja-build g++ git pkg-config
      libembree-dev libopenexr-dev libpng-dev
      catch2 libtbb-dev nlohmann-json3-dev libcli11-dev libfmt-dev
      libtinyobjloader-dev)
# shellcheck source=packages.sh
source "$here/scripts/packages.sh"
install_missing setup "${pkgs[@]}"

venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  echo "setup: creating Python venv in .venv"
  python3 -m venv "$venv"
fi
stamp="$venv/.requirements.sha"
# Ranges in requirements.txt, the exact versions from constraints.txt.
want="$(cat requirements.txt constraints.txt | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  "$venv/bin/pip" install -q --disable-pip-version-check -r requirements.txt -c constraints.txt
  echo "$want" > "$stamp"
fi

[ "${1:-}" = "--deps" ] && exit 0

build="${BEAMSHAFT_BUILD:-$here/build}"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release ${BEAMSHAFT_CMAKE_ARGS:-} >/dev/null
cmake --build "$build" -j "$(nproc)"
