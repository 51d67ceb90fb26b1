#!/usr/bin/env bash
# Configure and build anacald (Release) into ${ANACAL_BUILD_DIR:-build}. Extra arguments are
# passed to `cmake --build` (e.g. --target anacal-cli).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${ANACAL_BUILD_DIR:-$root/build}
jobs=${ANACAL_JOBS:-$(nproc)}
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j"$jobs" "$@"
