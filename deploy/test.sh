#!/usr/bin/env bash
# Runs every test of the Release build, then the hardening stages (docs/testing.md): the
# sanitizer subset built with ZC_SANITIZE (address + undefined) in BUILD-asan, and a short run
# of every libFuzzer target built with clang and ZC_FUZZ in BUILD-fuzz.
#   deploy/test.sh [BUILD_DIR]
# ZC_FUZZ_SECONDS (default 15) is the time each fuzz target runs.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
cd "$here"
jobs=$(nproc)
stage() { echo "== $1 ($(date -u +%T))" >&2; }

stage "Release tests in $build"
ctest --test-dir "$build" --output-on-failure -j"$jobs" --timeout 900

# The parsers of untrusted bytes and the code that computes with what they accept: the codec
# (.zcv loader, cell decoder, forged mutants) and the volume readers. The net and render suites
# are not in the subset yet: their sanitizer build has not been run to the end on this project's
# 2-core machines (docs/testing.md); the farm's multi-process tests are left to the Release
# stage (they time real processes, which sanitizers slow several-fold for little new coverage).
sanitize_targets=(zc_codec_tests zc_volume_tests)
stage "sanitizer subset (${sanitize_targets[*]}) in $build-asan"
cmake -S . -B "$build-asan" -DCMAKE_BUILD_TYPE=Release -DZC_SANITIZE=ON -DZC_BUILD_BENCH=OFF >&2
cmake --build "$build-asan" -j"$jobs" --target "${sanitize_targets[@]}" >&2
for t in "${sanitize_targets[@]}"; do
  binary=$(find "$build-asan/tests" -name "$t" -type f -executable | head -n 1)
  [ -n "$binary" ] || { echo "test.sh: $t was not built in $build-asan" >&2; exit 1; }
  echo "-- $t" >&2
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
    UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 "$binary" --gtest_brief=1
done

# fuzz_frame is left out: clang 14 cannot assemble the net library's Asio coroutines with these
# flags ("cannot represent a difference across sections", docs/testing.md).
fuzz_targets=(zcv nifti nrrd metaimage raw_sidecar transfer_function)
stage "fuzz smoke (${ZC_FUZZ_SECONDS:-15} s per target) in $build-fuzz"
CC=clang CXX=clang++ cmake -S . -B "$build-fuzz" -DCMAKE_BUILD_TYPE=Release -DZC_FUZZ=ON \
  -DZC_ARCH=x86-64-v3 -DZC_BUILD_TESTS=OFF -DZC_BUILD_BENCH=OFF >&2
cmake --build "$build-fuzz" -j"$jobs" --target "${fuzz_targets[@]/#/fuzz_}" >&2
bench/fuzz.sh -j "$jobs" "$build-fuzz" "${ZC_FUZZ_SECONDS:-15}" "${fuzz_targets[@]}"
stage "all test stages passed"
