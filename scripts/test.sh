#!/usr/bin/env bash
# Set up a Debian 12 machine, build everything and run the whole test suite (GoogleTest, CLI and
# Python tests) with CTest. This is the README's test command and what CI runs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup-debian.sh"
"$root/scripts/build.sh"
build=${ANACAL_BUILD_DIR:-$root/build}
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" --timeout 300
