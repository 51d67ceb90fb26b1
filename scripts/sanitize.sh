#!/usr/bin/env bash
# Builds the suite with sanitizers in build-asan and runs ctest there.
#   scripts/sanitize.sh                      (address,undefined; the whole suite)
#   SANITIZE=thread scripts/sanitize.sh      (another -fsanitize= list)
#   scripts/sanitize.sh -R 'Compressed|Corrupt' --target test_io
#       arguments before --target go to ctest, the ones after it to cmake --build
# The whole build is about as long as a normal one plus 2-3x compile time; the tests run
# ~2-5x slower. Leak checking is on; CFITSIO's own one-time allocations are not leaks we own.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-asan
ctest_args=() build_args=()
while [[ $# -gt 0 ]]; do
  if [[ $1 == --target ]]; then shift; build_args=(--target "$@"); break; fi
  ctest_args+=("$1"); shift
done
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DANACAL_SANITIZE="${SANITIZE:-address,undefined}" \
  -DANACAL_BUILD_BENCH=OFF $(command -v ccache >/dev/null && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache) >/dev/null
cmake --build "$build" -j"${BUILD_JOBS:-2}" "${build_args[@]}"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --test-dir "$build" --output-on-failure -j"${TEST_JOBS:-2}" --timeout 900 "${ctest_args[@]}"
