#!/usr/bin/env bash
# bench/soak.py for real, short: 40 seconds of a three-worker loopback farm rendering the real
# Colin27 head (Debian's mricron-data) while workers are killed and restarted, jobs cancelled
# and hostile connections opened; every completed frame equals its local render, every failure
# is reported, no daemon dies (the script's exit status says so).
set -euo pipefail
root=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/client/zerocast" compress /usr/share/mricron/templates/ch2.nii.gz -o "$work/head.zcv" > /dev/null 2>&1
"$root/bench/soak.py" "$build" "$work/head.zcv" --minutes 0.67 --size 48x40 --rss-csv "$work/rss.csv" --json > "$work/out.json"
cat "$work/out.json"
/usr/bin/python3 - "$work/out.json" "$work/rss.csv" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["frames_ok"] > 0 and s["kills"] > 0, s
assert len(open(sys.argv[2]).read().splitlines()) >= 2
print("ok")
PY
