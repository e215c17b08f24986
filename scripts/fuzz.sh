#!/usr/bin/env bash
# libFuzzer runs (clang + ASan/UBSan) of the scene parser and the OBJ and EXR
# readers, each for BS_FUZZ_SECONDS (default 20) from tests/fuzz/corpus/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh" --deps  # packages only: the fuzz build is its own (build-fuzz)
# clang and its sanitizer/libFuzzer runtime: only fuzzing needs them, so they
# are installed here (as root, or with sudo), and only when missing.
fuzz_pkgs=(clang libclang-rt-14-dev)
# shellcheck source=packages.sh
source "$here/scripts/packages.sh"
install_missing fuzz "${fuzz_pkgs[@]}"
build="$here/build-fuzz"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DBEAMSHAFT_FUZZ=ON \
  -DBS_FUZZ_SECONDS="${BS_FUZZ_SECONDS:-20}" >/dev/null
cmake --build "$build" -j "$(nproc)" --target fuzz_scene fuzz_obj fuzz_exr
cd "$build" && ctest --output-on-failure -L fuzz
