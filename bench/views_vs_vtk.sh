#!/usr/bin/env bash
# Shaded and unshaded ZeroCast frames against VTK's vtkFixedPointVolumeRayCastMapper on the
# same views (issue 21's table): per round, VTK's median over the views, then zerocast-bench
# views' medians, one right after the other, and the ratios of that pair. A shared machine's
# speed drifts within minutes: compare pairs, never a time with another round's.
#   bench/views_vs_vtk.sh BUILD VOLUME TF.json [ROUNDS] [-- extra zerocast-bench views flags]
# Defaults as in the issue: 512x512, perspective 30, zoom 1.3, step 1, 2 threads, eight
# azimuths, 5 renders per view. Needs python3-vtk9 and xvfb (apt-get install). VTK reads
# NIfTI or raw: for another VOLUME set VTK_INPUT, e.g. for make-ct's volume behind a NRRD
# header VTK_INPUT="vm.raw --raw-dims 512,512,1440 --raw-type u16".
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 BUILD VOLUME TF.json [ROUNDS] [-- zerocast-bench views flags]" >&2
  exit 2
fi
build=$1 volume=$2 tf=$3
rounds=${4:-3}
shift $(($# < 4 ? $# : 4))
[ "${1:-}" = "--" ] && shift
here=$(cd "$(dirname "$0")" && pwd)
bench=$build/bench/zerocast-bench
[ -x "$bench" ] || { echo "$0: no $bench" >&2; exit 1; }
[ -f "$volume" ] || { echo "$0: no volume $volume" >&2; exit 1; }
[ -f "$tf" ] || { echo "$0: no transfer function $tf" >&2; exit 1; }
azimuths=0,45,90,135,180,225,270,315
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '%-6s %-10s %-10s %-10s %-12s %-12s %-12s\n' round vtk_s shaded_s unshaded_s \
  shaded/vtk unshaded/vtk shaded/unsh
for r in $(seq 1 "$rounds"); do
  # shellcheck disable=SC2086  # VTK_INPUT is the volume and its raw flags, split on purpose
  xvfb-run -a python3 "$here/vtk_compare.py" ${VTK_INPUT:-"$volume"} --tf "$tf" --size 512x512 --step 1 \
    --perspective 30 --zoom 1.3 --azimuths "$azimuths" --threads 2 --repeats 5 --shade \
    --json > "$tmp/vtk.json"
  "$bench" views "$volume" --tf "$tf" --size 512x512 --step 1 --perspective 30 --zoom 1.3 \
    --azimuths "$azimuths" --threads 2 --repeats 5 --json "$@" > "$tmp/zc.json" 2> /dev/null
  python3 - "$r" "$tmp/vtk.json" "$tmp/zc.json" <<'EOF'
import json, sys
r, vtk, zc = sys.argv[1], json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
v, s, u = vtk["vtk_seconds_median"], zc["shaded_seconds_median"], zc["unshaded_seconds_median"]
print(f"{r:<6} {v:<10.4f} {s:<10.4f} {u:<10.4f} {s / v:<12.3f} {u / v:<12.3f} "
      f"{zc['shaded_vs_unshaded_median']:<12.3f}")
EOF
done
