#!/usr/bin/env bash
# bench/master_load.sh on a tiny input: the real Colin27 head at 7%, 4 fake workers, two tile
# sizes of a 64x64 frame, 2 frames each: a row per tile size and the fitted cost per message.
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
src=$1 build=$2
scratch_head "$build"
"$src/bench/master_load.sh" "$build" "$work/head.zcv" --workers 4 --tiles 8,16 --frames 2 \
  -- --size 64x64 > "$work/out.txt" 2> "$work/err.txt" || { cat "$work/out.txt" "$work/err.txt" >&2; exit 1; }
cat "$work/out.txt"
grep -Eq '^ +8 +[0-9]+ +[0-9]+ ' "$work/out.txt"
grep -Eq '^ +16 +[0-9]+ +[0-9]+ ' "$work/out.txt"
grep -q '^fit: master CPU per frame = .* us x messages' "$work/out.txt"
if "$src/bench/master_load.sh" "$build" "$work/head.zcv" --frame 2 2> "$work/err.txt"; then
  echo "an unknown option was accepted" >&2
  exit 1
fi
grep -q "unknown option --frame" "$work/err.txt"
