#!/usr/bin/env bash
# Plots a `zerocast-bench simulate` CSV: parallel efficiency vs workers, one curve per tile size
# (the paper's Fig. 5/6 shape).
#   bench/plot_scaling.sh SIM.csv OUT.png [TITLE]      (needs gnuplot: apt-get install gnuplot-nox)
set -euo pipefail
csv=$1
png=$2
title=${3:-"ZeroCast farm scaling (simulated, real scheduler)"}
command -v gnuplot >/dev/null || { echo "plot_scaling: gnuplot not installed (apt-get install gnuplot-nox)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Columns: width,height,tile,tiles,workers,threads,frame_seconds,speedup,efficiency,...
awk -F, -v dir="$tmp" 'NR > 1 { printf "%s %s\n", $5, $9 * 100 >> (dir "/tile_" $3 ".dat") }' "$csv"
plots=()
for f in $(ls "$tmp"/tile_*.dat | sort -t_ -k2 -n); do
  tile=${f##*/tile_}
  tile=${tile%.dat}
  plots+=("'$f' using 1:2 with linespoints title '${tile}x${tile} tiles'")
done
gnuplot <<GP
set terminal pngcairo size 900,600 noenhanced
set output '$png'
set title '$title'
set xlabel 'workers (1 thread each)'
set ylabel 'parallel efficiency (%)'
set logscale x
set yrange [0:105]
set grid
set key bottom left
plot $(IFS=,; echo "${plots[*]}")
GP
echo "plot_scaling: wrote $png"
