#!/usr/bin/env bash
# Plots a `zerocast-bench sweep` CSV: render time vs image PSNR, one curve per step.
#   bench/plot_sweep.sh SWEEP.csv OUT.png [TITLE]      (needs gnuplot: apt-get install gnuplot-nox)
set -euo pipefail
csv=$1
png=$2
title=${3:-"ZeroCast accuracy/speed trade"}
command -v gnuplot >/dev/null || { echo "plot_sweep: gnuplot not installed (apt-get install gnuplot-nox)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# One data file per step; lossless points (inf dB) are plotted at the top of the axis.
awk -F, -v dir="$tmp" 'NR > 1 { v = ($7 == "inf") ? 99 : $7; printf "%s %s %s\n", $5, v, $1 * 100 >> (dir "/step_" $2 ".dat") }' "$csv"
plots=()
for f in "$tmp"/step_*.dat; do
  step=${f##*/step_}
  step=${step%.dat}
  plots+=("'$f' using 1:2 with linespoints title 'step $step', '$f' using 1:2:(sprintf('%g%%', \$3)) with labels offset 1.2,0.6 font ',7' notitle")
done
gnuplot <<GP
set terminal pngcairo size 900,600 noenhanced
set output '$png'
set title '$title'
set xlabel 'render time (s)'
set ylabel 'image PSNR vs reference (dB)'
set grid
set key bottom right
plot $(IFS=,; echo "${plots[*]}")
GP
echo "plot_sweep: wrote $png"
