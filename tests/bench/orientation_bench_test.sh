#!/usr/bin/env bash
# bench/orientation_bench.sh on a tiny input: the real Colin27 head, one run of 24x24 frames,
# no old build. It builds its oblique copy of the head and prints both ratios.
set -euo pipefail
src=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$src/bench/orientation_bench.sh" "$build" --runs 1 --size 24x24 --threads 1 \
  > "$work/out.txt" 2> "$work/err.txt" || { cat "$work/out.txt" "$work/err.txt" >&2; exit 1; }
cat "$work/out.txt"
grep -Eq '^oblique 20 deg / axis-aligned, anterior: median [0-9.e-]+ s / [0-9.e-]+ s = [0-9.]+' "$work/out.txt"
grep -Eq '^oblique 20 deg / axis-aligned, azimuth 30, elevation 10: median .* = [0-9.]+, best' "$work/out.txt"
