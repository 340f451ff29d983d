#!/usr/bin/env bash
# bench/farm_sweep.sh for real, small: a loopback farm of two workers renders the real Colin27
# head (Debian's mricron-data) over two tile sizes and three angles; every row has a frame
# time, the tiles split between both workers, and a time split that adds up to 100%.
set -euo pipefail
root=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/client/zerocast" compress /usr/share/mricron/templates/ch2.nii.gz -o "$work/head.zcv" > /dev/null 2>&1
REPEATS=1 "$root/bench/farm_sweep.sh" "$build" "$work/head.zcv" tiles --tiles 4,16 \
  --csv "$work/tiles.csv" -- --size 96x96 > /dev/null
REPEATS=1 "$root/bench/farm_sweep.sh" "$build" "$work/head.zcv" angles --angles 3 \
  --csv "$work/angles.csv" --png "$work/angles.png" -- --size 96x96 --tile 8x8 > /dev/null
python3 - "$work/tiles.csv" 2 "$work/angles.csv" 3 <<'PY'
import csv, sys
for path, rows_expected in zip(sys.argv[1::2], sys.argv[2::2]):
    rows = list(csv.DictReader(open(path)))
    assert len(rows) == int(rows_expected), (path, rows)
    for r in rows:
        assert float(r["frame_seconds"]) > 0, r
        split = float(r["computing"]) + float(r["communicating"]) + float(r["idle"])
        assert abs(split - 100) < 0.5, r
        tiles = [int(t) for t in r["per_worker_tiles"].split("/")]
        assert sum(tiles) == int(r["tiles_to_workers"]) > 0, r
print("ok")
PY
[ "$(head -c 4 "$work/angles.png" | od -An -tx1 | tr -d ' ')" = "89504e47" ] || { echo "no PNG" >&2; exit 1; }
