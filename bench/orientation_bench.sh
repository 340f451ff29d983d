#!/usr/bin/env bash
# Frame time in patient space, as ratios measured in one run (docs/orientation.md):
#   oblique / axis-aligned  the Colin27 head with its affine rotated 20° about z, against the
#                           same voxels with the identity (RAS) affine, same view and image:
#                           the anterior view (axis-aligned rays for the RAS head, rays 20°
#                           off the grid for the oblique one) and azimuth 30, elevation 10;
#   new / old               with OLD_BUILD (a build of the commit before patient space): the
#                           identity head's anterior view against the old build's azimuth 180,
#                           the same rays.
# Renders alternate (A, B, A, B, ...) so that load on the shared machine hits both alike; each
# ratio is printed of the medians and of the best of `render --json` seconds.
#   bench/orientation_bench.sh BUILD [OLD_BUILD] [--runs 7] [--size 512x512] [--threads N]
set -euo pipefail
build=$1
shift
old=""
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then
  old=$1
  shift
fi
runs=7
size=512x512
threads=0
while [ $# -gt 0 ]; do
  case $1 in
    --runs) runs=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    *) echo "usage: $0 BUILD [OLD_BUILD] [--runs N] [--size WxH] [--threads N]" >&2; exit 2 ;;
  esac
done
head=/usr/share/mricron/templates/ch2.nii.gz
[ -f "$head" ] || { echo "$head missing: apt-get install mricron-data" >&2; exit 1; }
zc=$build/client/zerocast
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$zc" compress "$head" -o "$work/aligned.zcv" --quiet 2>/dev/null
"$zc" decompress "$work/aligned.zcv" -o "$work/head.raw"
/usr/bin/python3 - "$work/head.raw.json" <<'PY'
import json, math, sys
path = sys.argv[1]
side = json.load(open(path))
m = side["orientation"]
t = math.radians(20)
rot = [[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1]]
out = list(m)
for r in range(3):
    for c in range(4):
        out[r * 4 + c] = sum(rot[r][k] * m[k * 4 + c] for k in range(3))
side["orientation"] = out
json.dump(side, open(path, "w"))
PY
"$zc" compress "$work/head.raw" -o "$work/oblique.zcv" --target 7% --quiet 2>/dev/null

seconds() { "$@" --threads "$threads" --json 2>/dev/null | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["seconds"])'; }
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
best() { sort -g | head -1; }
ratio() { /usr/bin/python3 -c "print(round($1 / $2, 3))"; }

: > "$work/a"; : > "$work/b"; : > "$work/c"; : > "$work/d"
for i in $(seq "$runs"); do
  seconds "$zc" render "$work/aligned.zcv" -o "$work/a.png" --size "$size" --view anterior >> "$work/a"
  seconds "$zc" render "$work/oblique.zcv" -o "$work/b.png" --size "$size" --view anterior >> "$work/b"
  seconds "$zc" render "$work/aligned.zcv" -o "$work/c.png" --size "$size" --azimuth 30 --elevation 10 >> "$work/c"
  seconds "$zc" render "$work/oblique.zcv" -o "$work/d.png" --size "$size" --azimuth 30 --elevation 10 >> "$work/d"
done
for pair in "a b anterior" "c d azimuth 30, elevation 10"; do
  set -- $pair
  x=$1 y=$2
  shift 2
  a=$(median < "$work/$x"); b=$(median < "$work/$y")
  echo "oblique 20 deg / axis-aligned, $*: median $b s / $a s = $(ratio "$b" "$a"), best $(best < "$work/$y") s / $(best < "$work/$x") s = $(ratio "$(best < "$work/$y")" "$(best < "$work/$x")") ($runs runs, $size)"
done

if [ -n "$old" ]; then
  ozc=$old/client/zerocast
  "$ozc" compress "$head" -o "$work/old.zcv" --quiet 2>/dev/null
  : > "$work/n"; : > "$work/o"
  for i in $(seq "$runs"); do
    seconds "$zc" render "$work/aligned.zcv" -o "$work/n.png" --size "$size" --view anterior >> "$work/n"
    seconds "$ozc" render "$work/old.zcv" -o "$work/o.png" --size "$size" --azimuth 180 >> "$work/o"
  done
  n=$(median < "$work/n"); o=$(median < "$work/o")
  echo "identity head, new anterior / old azimuth 180: median $n s / $o s = $(ratio "$n" "$o"), best $(best < "$work/n") s / $(best < "$work/o") s = $(ratio "$(best < "$work/n")" "$(best < "$work/o")") ($runs runs, $size)"
  /usr/bin/python3 -c "import sys, skimage.io as io; same = (io.imread(sys.argv[1]) == io.imread(sys.argv[2])).all(); print('the two images have', 'the same pixels' if same else 'different pixels')" "$work/n.png" "$work/o.png"
fi
