#!/usr/bin/env bash
# libFuzzer runs (clang + ASan/UBSan) of the scene parser and the OBJ and EXR
# readers, each for BS_FUZZ_SECONDS (default 20) from tests/fuzz/corpus/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
build="$here/build-fuzz"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DBEAMSHAFT_FUZZ=ON \
  -DBS_FUZZ_SECONDS="${BS_FUZZ_SECONDS:-20}" >/dev/null
cmake --build "$build" -j "$(nproc)" --target fuzz_scene fuzz_obj fuzz_exr
cd "$build" && ctest --output-on-failure -L fuzz
