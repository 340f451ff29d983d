#!/usr/bin/env bash
# bench/hetero_farm.sh: its arguments (a dry run, bad ones refused) everywhere; then, as root
# with a cgroup v1 cpu controller, a real run on a tiny input (the real Colin27 head at 7%,
# 32x32 frames, the slow worker at 50%): every frame line names who rendered what. Elsewhere
# the run is skipped, saying so (exit 77).
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
src=$1 build=$2
script="$src/bench/hetero_farm.sh"
scratch_head "$build"
"$script" "$build" "$work/head.zcv" --quota 30 --dry-run -- --size 32x32 > "$work/plan.txt"
grep -q "held to 30% of one CPU (cfs quota 30000 of 100000 us)" "$work/plan.txt"
grep -q "render flags: --size 32x32" "$work/plan.txt"
refused() {  # expected message, arguments...
  local message=$1
  shift
  if "$script" "$@" > /dev/null 2> "$work/err.txt"; then echo "accepted: $*" >&2; exit 1; fi
  grep -q -- "$message" "$work/err.txt" || { cat "$work/err.txt" >&2; exit 1; }
}
refused "unknown option --quota=5" "$build" "$work/head.zcv" --quota=5 --dry-run
refused "is not a percentage" "$build" "$work/head.zcv" --quota 150 --dry-run
refused "no volume" "$build" "$work/missing.zcv" --dry-run
refused "usage:" "$build"
if [ "$(id -u)" != 0 ] || [ ! -d /sys/fs/cgroup/cpu ]; then
  echo "hetero_farm.sh: arguments checked; the quota run needs root and cgroup v1: skipped"
  exit 77
fi
"$script" "$build" "$work/head.zcv" --quota 50 -- --size 32x32 --tile 8x8 > "$work/out.txt"
cat "$work/out.txt"
[ "$(grep -c '^fast alone: frame [0-9.]* s at the master; fast [0-9]* tiles' "$work/out.txt")" = 3 ]
[ "$(grep -c '^fast + slow: frame [0-9.]* s at the master; ' "$work/out.txt")" = 3 ]
