#!/usr/bin/env bash
# bench/cpu_validate.sh on a small input: the real Colin27 head at 7%, farms of 1 and 2
# workers, one 128x128 frame each (large enough for a few clock ticks of worker CPU time)
# against the simulator: a row per worker count with the simulated frame time and its errors.
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
src=$1 build=$2
scratch_head "$build"
"$src/bench/cpu_validate.sh" "$build" "$work/head.zcv" --workers 1,2 --repeats 1 \
  -- --size 128x128 --tile 8x8 --zoom 2 > "$work/out.txt" 2> "$work/err.txt" || { cat "$work/out.txt" "$work/err.txt" >&2; exit 1; }
cat "$work/out.txt"
grep -q '^workers  wall_span_s  cpu_accounted_s' "$work/out.txt"
for n in 1 2; do
  grep -Eq "^ +$n +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[-+][0-9.]+%" "$work/out.txt"
done
if "$src/bench/cpu_validate.sh" "$build" "$work/head.zcv" --worker 2 2> "$work/err.txt"; then
  echo "an unknown option was accepted" >&2
  exit 1
fi
grep -q "unknown option --worker" "$work/err.txt"
