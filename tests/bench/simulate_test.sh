#!/usr/bin/env bash
# zerocast-bench simulate on the real Colin27 head (Debian's mricron-data, installed by
# deploy/setup.sh): tile costs saved once replay to the same single-worker frame; a costs file
# of another view is refused with a message; --steal and --timeline run on the replayed costs.
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
build=$1
bench="$build/bench/zerocast-bench"
scratch_head "$build"
view=(--size 128x128 --tiles 8 --measure-threads 1)
"$bench" simulate "$work/head.zcv" "${view[@]}" --workers 1 --json \
  --save-costs "$work/costs.json" > "$work/saved.json" 2> /dev/null
"$bench" simulate "$work/head.zcv" "${view[@]}" --workers 1 --json \
  --load-costs "$work/costs.json" > "$work/loaded.json" 2> /dev/null
# The replay uses the file: tiles twice as slow there give a frame twice as long.
python3 - "$work/costs.json" "$work/slow.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for t in j["tiles"]:
    t["seconds"] = [2 * s for s in t["seconds"]]
json.dump(j, open(sys.argv[2], "w"))
PY
"$bench" simulate "$work/head.zcv" "${view[@]}" --workers 1 --json \
  --load-costs "$work/slow.json" > "$work/slow_out.json" 2> /dev/null
python3 - "$work/saved.json" "$work/loaded.json" "$work/slow_out.json" <<'PY'
import json, sys
def frame(path):
    text = open(path).read()
    return json.loads(text[text.index("["):])[0]["frame_seconds"]
saved, loaded, slow = (frame(p) for p in sys.argv[1:4])
assert saved > 0 and abs(saved - loaded) <= 0.02 * saved, (saved, loaded)
assert abs(slow / loaded - 2) < 0.05, (loaded, slow)
PY
if "$bench" simulate "$work/head.zcv" "${view[@]}" --workers 1 --zoom 2 \
    --load-costs "$work/costs.json" > /dev/null 2> "$work/err.txt"; then
  echo "a costs file of another view was accepted" >&2
  exit 1
fi
grep -q "another view" "$work/err.txt"
"$bench" simulate "$work/head.zcv" "${view[@]}" --workers 1,4 --steal --timeline \
  --load-costs "$work/costs.json" > "$work/steal.txt" 2> "$work/steal.log"
grep -q "workers    4 x 1" "$work/steal.txt"
grep -q "idle % of thread time per 5% of the frame" "$work/steal.log"
echo "simulate: saved and replayed costs agree, another view refused, --steal ran"
