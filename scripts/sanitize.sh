#!/usr/bin/env bash
# ASan + UBSan build of the whole tree (warnings as errors, see the top-level
# CMakeLists.txt: BEAMSHAFT_SANITIZE) and the default test run in it:
#   ctest -LE "long|fuzz"  (everything but the long statistical checks and fuzzing).
# Usage: scripts/sanitize.sh [build-dir] [extra ctest args...]
#   env JOBS (default 2), BUILD_TYPE (default RelWithDebInfo: -O2 -g keeps the
#   suite fast enough and the stacks readable).
# Any sanitizer report aborts the test that triggered it (halt_on_error), so a
# clean exit of this script means no finding in the default suite.
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$src/build-asan}"
shift || true
jobs="${JOBS:-2}"
start=$(date +%s)
"$src/scripts/setup.sh" --deps  # packages and the venv (the pytest tests run under it)

cmake -S "$src" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-RelWithDebInfo}" \
  -DBEAMSHAFT_SANITIZE=ON -DBEAMSHAFT_NATIVE=OFF \
  -DCMAKE_CXX_FLAGS="-Wno-error=maybe-uninitialized" >/dev/null  # GCC 12 false positive in std::regex (Catch2) under ASan -O2
ninja -C "$build" -j"$jobs"
built=$(date +%s)

# detect_leaks needs ptrace-free LSan, which works in ordinary containers;
# set ASAN_OPTIONS yourself to override. Python tools run the instrumented
# binaries through BS_BUILD_DIR (tests/python/CMakeLists.txt).
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
status=0
ctest --test-dir "$build" -LE "long|fuzz" -j"$jobs" --output-on-failure "$@" || status=$?
end=$(date +%s)
echo "sanitize: build $((built - start)) s, tests $((end - built)) s, total $((end - start)) s, ctest status $status"
exit $status
