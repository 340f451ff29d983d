#!/usr/bin/env bash
# bench/startup_bench.sh on a tiny input: this build against itself, the real Colin27 head at
# 7%, 8x8 PNGs, one timed run each. It starts its loopback farm and prints both cases' ratios
# and the libraries a local render loads.
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
src=$1 build=$2
command -v hyperfine > /dev/null || { echo "hyperfine is not installed (deploy/setup.sh)"; exit 77; }
scratch_head "$build"
"$src/bench/startup_bench.sh" "$build" "$build" "$work/head.zcv" 1 8x8 \
  > "$work/out.txt" 2> "$work/err.txt" || { cat "$work/out.txt" "$work/err.txt" >&2; exit 1; }
cat "$work/out.txt"
grep -Eq '^  local  wall: baseline [0-9.]+ s   new [0-9.]+ s   new/baseline [0-9.]+' "$work/out.txt"
grep -Eq '^  farm   wall: baseline [0-9.]+ s   new [0-9.]+ s   new/baseline [0-9.]+' "$work/out.txt"
grep -Eq '^  shared objects a local render loads: baseline [1-9][0-9]*, new [1-9][0-9]*$' "$work/out.txt"
