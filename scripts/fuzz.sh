#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang++, ASan + UBSan) in build-fuzz and runs each for a
# bounded time, printing executions and crashes per target.
#   scripts/fuzz.sh [SECONDS_PER_TARGET]      (default 60)
#   FUZZ_RUNS=N scripts/fuzz.sh               (N executions per target instead of a time)
#   FUZZ_TARGETS="fits_image settings" ...    (a subset)
# Corpora grow in build-fuzz/corpus/<target> (seeded from fuzz/corpus/<target>); crashes are
# written to build-fuzz/crashes/<target>/; logs to ${FUZZ_LOG_DIR:-build-fuzz/logs}.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
targets="${FUZZ_TARGETS:-fits_image fits_header settings estimator_config}"
build=build-fuzz
logs="${FUZZ_LOG_DIR:-$build/logs}"
jobs="${FUZZ_BUILD_JOBS:-2}"

# Debian's clang 14 with its runtime (libFuzzer, ASan, UBSan); installed when missing.
if ! command -v clang++ >/dev/null || ! ls /usr/lib/llvm-14/lib/clang/14*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  SUDO=""; [[ $(id -u) -eq 0 ]] || SUDO="sudo"
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev
fi
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DANACAL_FUZZ=ON -DANACAL_BUILD_TESTS=OFF \
  -DANACAL_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  $(command -v ccache >/dev/null && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache) >/dev/null
cmake --build "$build" -j"$jobs" --target $(for t in $targets; do printf 'fuzz_%s ' "$t"; done)

mkdir -p "$logs"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
printf '%-18s %12s %8s %8s %8s\n' target executions seconds crashes corpus
for t in $targets; do
  corpus="$build/corpus/$t" crashes="$build/crashes/$t"
  mkdir -p "$corpus" "$crashes"
  limit=(-max_total_time="$seconds")
  [[ -n "${FUZZ_RUNS:-}" ]] && limit=(-runs="$FUZZ_RUNS")
  start=$(date +%s)
  # -timeout: one input running > 10 s is a hang; -rss_limit_mb: > 2 GB is a failure.
  set +e
  "$build/fuzz/fuzz_$t" "${limit[@]}" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$crashes/" "$corpus" "fuzz/corpus/$t" >"$logs/$t.log" 2>&1
  rc=$?
  set -e
  elapsed=$(( $(date +%s) - start ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$logs/$t.log" | grep -o '[0-9]*$' | tail -1)
  found=$(find "$crashes" -type f | wc -l)
  printf '%-18s %12s %8s %8s %8s\n' "$t" "${execs:-?}" "$elapsed" "$found" "$(find "$corpus" -type f | wc -l)"
  [[ $rc -ne 0 || $found -ne 0 ]] && status=1
done
exit $status
