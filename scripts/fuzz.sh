#!/usr/bin/env bash
# libFuzzer runs (clang + ASan/UBSan) of the scene parser and the OBJ and EXR
# readers, each for BS_FUZZ_SECONDS (default 20) from tests/fuzz/corpus/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
# clang and its sanitizer/libFuzzer runtime: only fuzzing needs them, so they
# are installed here (as root, or with sudo), and only when missing.
fuzz_pkgs=(clang libclang-rt-14-dev)
missing=()
for p in "${fuzz_pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "fuzz: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
build="$here/build-fuzz"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DBEAMSHAFT_FUZZ=ON \
  -DBS_FUZZ_SECONDS="${BS_FUZZ_SECONDS:-20}" >/dev/null
cmake --build "$build" -j "$(nproc)" --target fuzz_scene fuzz_obj fuzz_exr
cd "$build" && ctest --output-on-failure -L fuzz
