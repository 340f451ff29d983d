#!/usr/bin/env bash
# Plots a `zerocast-bench sweep` CSV in two panels: file size against shaded foreground SSIM
# (one curve per step, points labelled by target), and file size against volume PSNR and the
# worst face ratio (one point per target). Render times stay in the CSV: on a shared machine
# one run's times are too noisy to plot.
#   bench/plot_sweep.sh SWEEP.csv OUT.png [TITLE]      (needs gnuplot: apt-get install gnuplot-nox)
set -euo pipefail
csv=$1
png=$2
title=${3:-"ZeroCast accuracy/speed trade"}
command -v gnuplot >/dev/null || { echo "plot_sweep: gnuplot not installed (apt-get install gnuplot-nox)" >&2; exit 1; }
head -1 "$csv" | grep -q image_ssim_shaded || { echo "plot_sweep: $csv is not a sweep CSV (no image_ssim_shaded column)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Columns: 1 target, 2 step, 3 bytes, 5 volume PSNR, 6-8 face ratios, 14 shaded SSIM. One data file per step; one line per target for the codec panel.
awk -F, -v dir="$tmp" 'NR > 1 { printf "%s %s %s\n", $3 / 1000, $14, $1 * 100 >> (dir "/step_" $2 ".dat")
  if (!seen[$1]++) { f = $6; if ($7 > f) f = $7; if ($8 > f) f = $8; v = ($5 == "inf") ? 99 : $5
    printf "%s %s %s %s\n", $3 / 1000, v, f, $1 * 100 >> (dir "/codec.dat") } }' "$csv"
plots=()
for f in "$tmp"/step_*.dat; do
  step=${f##*/step_}
  step=${step%.dat}
  plots+=("'$f' using 1:2 with linespoints title 'step $step', '$f' using 1:2:(sprintf('%g%%', \$3)) with labels offset 1.2,0.6 font ',7' notitle")
done
gnuplot <<GP
set terminal pngcairo size 1300,560 noenhanced
set output '$png'
set multiplot layout 1,2 title '$title'
set grid
set xlabel 'file size (kB)'
set ylabel 'shaded foreground SSIM vs reference (worst view)'
set logscale x
set key bottom right
plot $(IFS=,; echo "${plots[*]}")
set xlabel 'file size (kB)'
set ylabel 'volume PSNR (dB)'
set y2label 'worst face ratio (1 = no steps on cell faces)'
set y2tics
set ytics nomirror
plot '$tmp/codec.dat' using 1:2 with linespoints title 'volume PSNR', \
     '' using 1:2:(sprintf('%g%%', \$4)) with labels offset 1.2,0.6 font ',7' notitle, \
     '' using 1:3 axes x1y2 with linespoints title 'face ratio'
unset multiplot
GP
echo "plot_sweep: wrote $png"
