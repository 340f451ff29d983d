#!/usr/bin/env bash
# bench/netns_farm.sh needs root, network namespaces and tc, and owns fixed namespace names
# (zc-hub, zc-m, zc-w*), so the tests cannot run it beside other runs on a shared machine.
# What they can check is its argument handling: dry runs of each experiment print the plan
# they would carry out, and bad arguments are refused (exit 2) before anything is touched.
set -euo pipefail
src=$1
script="$src/bench/netns_farm.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
: > "$work/v.zcv"
: > "$work/full.zcv"
"$script" build "$work/v.zcv" cold --rate 1gbit --delay-ms 5 --dry-run > "$work/cold.txt"
grep -q "links: 1gbit each way per node (tbf); one-way delay 5 ms" "$work/cold.txt"
grep -q "namespaces: zc-hub zc-m zc-w1 zc-w2" "$work/cold.txt"
"$script" build "$work/v.zcv" frames --workers 1,3 --dry-run -- --size 64x64 > "$work/frames.txt"
grep -q "namespaces: zc-hub zc-m zc-w1 zc-w2 zc-w3" "$work/frames.txt"
grep -q "render flags: --size 64x64" "$work/frames.txt"
"$script" build "$work/v.zcv" cells --full "$work/full.zcv" --set visible --batch 16 --dry-run \
  > "$work/cells.txt"
grep -q "cells: set visible, --tf auto, 16 cells per request" "$work/cells.txt"
refused() {  # expected message, arguments...
  local message=$1
  shift
  local status=0
  "$script" "$@" > /dev/null 2> "$work/err.txt" || status=$?
  [ "$status" = 2 ] || { echo "exit $status for: $*" >&2; cat "$work/err.txt" >&2; exit 1; }
  grep -q -- "$message" "$work/err.txt" || { cat "$work/err.txt" >&2; exit 1; }
}
refused "experiment is cold, frames or cells" build "$work/v.zcv" warm --dry-run
refused "cells needs --full" build "$work/v.zcv" cells --dry-run
refused "is not a tc rate" build "$work/v.zcv" cold --rate fast --dry-run
refused "is not a list of counts" build "$work/v.zcv" frames --workers 0,2 --dry-run
refused "--set is all or visible" build "$work/v.zcv" cells --full "$work/full.zcv" --set some --dry-run
refused "unknown option --frobnicate" build "$work/v.zcv" cold --frobnicate
refused "no volume" build "$work/missing.zcv" cold --dry-run
refused "usage:" build
echo "netns_farm.sh: dry runs and refusals as expected"
