#!/usr/bin/env bash
# A frame sequence as one `zerocast render --orbit N` against N separate `zerocast render`
# calls of the same frames, on a loopback farm of two 1-thread workers, alternating in the same
# run (issue 25's target: the sequence ≤ 0.8× the separate calls; workers' time not rendering
# ≤ 3%). Every frame of the sequence must equal the separate call's file byte for byte.
#
#   bench/sequence_bench.sh BUILD VOLUME.zcv [FRAMES] [SIZE] [ROUNDS] [-- RENDER FLAGS]
#   bench/sequence_bench.sh build head.zcv 36 512x512 3 -- --shade
#
# Prints one line per round and the medians: seconds of each side, their ratio, and the share
# of the two workers' wall time (first submit to last frame) not spent rendering. SEQ_JSON=FILE
# keeps the last sequence's --json (per frame and worker: busy, idle, send and set-up seconds).
set -euo pipefail
build=$1 volume=$(realpath "$2")
frames=${3:-36} size=${4:-512x512} rounds=${5:-1}
shift $(( $# < 5 ? $# : 5 ))
[ "${1:-}" = "--" ] && shift
extra=("$@")
source "$(dirname "$0")/loopback_farm.sh"
start_worker 0
start_worker 1
wait_workers 2
render=("$zc" render vol --master "$address" --size "$size" ${extra[@]+"${extra[@]}"})
"${render[@]}" -o "$work/warm.png" > /dev/null 2>&1  # the workers fetch and map the volume

now() { date +%s.%N; }
seq_s=() sep_s=() idle=()
for round in $(seq "$rounds"); do
  rm -f "$work"/seq_* "$work"/one_*
  t0=$(now)
  "${render[@]}" -o "$work/seq_%04d.png" --orbit "$frames" --json > "$work/seq.json"
  t1=$(now)
  [ -n "${SEQ_JSON:-}" ] && cp "$work/seq.json" "$SEQ_JSON"  # the frames' --json, to look into
  for i in $(seq 0 $((frames - 1))); do
    azimuth=$(awk -v i="$i" -v n="$frames" 'BEGIN { printf "%.17g", 360 * i / n }')
    "${render[@]}" -o "$(printf "$work/one_%04d.png" "$i")" --azimuth "$azimuth" 2> /dev/null
  done
  t2=$(now)
  for i in $(seq 0 $((frames - 1))); do
    f=$(printf "%04d" "$i")
    cmp -s "$work/seq_$f.png" "$work/one_$f.png" || { echo "frame $i differs" >&2; exit 1; }
  done
  read -r s1 s2 share < <(/usr/bin/python3 - "$work/seq.json" "$t0" "$t1" "$t2" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
t0, t1, t2 = map(float, sys.argv[2:5])
busy = sum(w["busy_seconds"] for f in j["frames"] for w in f["workers"])
print(f"{t1 - t0:.3f} {t2 - t1:.3f} {max(0.0, 1 - busy / (2 * j['seconds'])):.4f}")
PY
)
  /usr/bin/python3 -c "import sys; a, b, c = map(float, sys.argv[3:6]); print(f'round {sys.argv[1]}: \
sequence {a:.3f} s, {sys.argv[2]} separate calls {b:.3f} s, ratio {a / b:.3f}, workers not \
rendering {100 * c:.1f}%')" "$round" "$frames" "$s1" "$s2" "$share"
  seq_s+=("$s1") sep_s+=("$s2") idle+=("$share")
done
/usr/bin/python3 - "${seq_s[*]}" "${sep_s[*]}" "${idle[*]}" <<'PY'
import statistics, sys
a, b, c = ([float(x) for x in s.split()] for s in sys.argv[1:4])
ratios = [x / y for x, y in zip(a, b)]
print(f"median: sequence {statistics.median(a):.3f} s, separate {statistics.median(b):.3f} s, "
      f"ratio {statistics.median(ratios):.3f} (target <= 0.8), workers not rendering "
      f"{100 * statistics.median(c):.1f}% (target <= 3%)")
PY
