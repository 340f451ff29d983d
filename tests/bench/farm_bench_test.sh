#!/usr/bin/env bash
# bench/farm_bench.sh on a tiny input: the real Colin27 head (Debian's mricron-data) at 7%,
# 48x40 frames, one round. It runs its two farms to the end and prints what it measures: the
# speedup, each farm's communication + idle share, the workers' RSS and the volume bytes (the
# warm frames add none).
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
src=$1 build=$2
scratch_head "$build"
REPEATS=1 "$src/bench/farm_bench.sh" "$build" "$work/head.zcv" --size 48x40 --tile 8x8 \
  > "$work/out.txt" 2> "$work/err.txt" || { cat "$work/out.txt" "$work/err.txt" >&2; exit 1; }
cat "$work/out.txt"
grep -q '^speedup: [0-9.]*' "$work/out.txt"
grep -q '^two workers (median frame): rendering .*communication + idle [0-9.-]*%' "$work/out.txt"
grep -q '^worker peak RSS: solo [0-9]* KB' "$work/out.txt"
grep -Eq '^volume bytes: the cold worker received [1-9][0-9]*; the 2 warm frames added 0$' "$work/out.txt"
