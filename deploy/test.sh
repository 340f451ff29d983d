#!/usr/bin/env bash
# Builds ZeroCast (Release) and runs every test.
#   deploy/test.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
cd "$here"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" --timeout 900
