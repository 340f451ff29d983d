#!/usr/bin/env bash
# bench/plot_scaling.sh turns a simulate CSV into a PNG (gnuplot, installed by deploy/setup.sh).
set -euo pipefail
root=$1
png=$(mktemp --suffix=.png)
trap 'rm -f "$png"' EXIT
"$root/bench/plot_scaling.sh" "$root/docs/data/sim_512x1024_1gbit.csv" "$png" > /dev/null
[ "$(head -c 4 "$png" | od -An -tx1 | tr -d ' ')" = "89504e47" ] || { echo "not a PNG: $png" >&2; exit 1; }
[ "$(stat -c %s "$png")" -gt 10000 ] || { echo "PNG too small to hold a plot" >&2; exit 1; }
