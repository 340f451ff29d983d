#!/usr/bin/env bash
# How long a small `zerocast render` takes from the user's prompt, against a baseline build
# measured in the same run: a WxH PNG rendered locally and through a warm loopback farm (the
# NEW build's master and one 1-thread worker, bench/loopback_farm.sh, the volume already
# cached), each the median of RUNS (hyperfine, after warm-up runs), and the ratio new/baseline.
#   bench/startup_bench.sh NEW_BUILD BASELINE_BUILD FILE.zcv [RUNS] [WxH]
# BUILD directories as CMake leaves them (client/zerocast, master/, worker/, and the image
# module where the build put it); BASELINE_BUILD is e.g. a build of the commit to compare with.
# Prints per case the wall-clock medians and the client's CPU time (user+system, mean; less
# sensitive to a busy machine), and the shared objects each client's local render loads
# (LD_DEBUG=files).
set -euo pipefail
new=$(cd "$1" && pwd) old=$(cd "$2" && pwd) volume=$(cd "$(dirname "$3")" && pwd)/$(basename "$3")
runs=${4:-10}
size=${5:-64x64}
command -v hyperfine >/dev/null || { echo "startup_bench: hyperfine is not installed" >&2; exit 1; }
build=$new
# shellcheck source=bench/loopback_farm.sh
source "$(dirname "$0")/loopback_farm.sh"  # the NEW master serving $volume as "vol": $work, $address
start_worker 1
wait_workers 1
"$new/client/zerocast" render vol --master "$address" -o "$work/warm.png" --size "$size" 2>/dev/null

local_cmd() { echo "env -u ZEROCAST_MASTER $1/client/zerocast render $volume -o $work/local.png --size $size"; }
farm_cmd() { echo "$1/client/zerocast render vol --master $address -o $work/farm.png --size $size"; }
hyperfine --style none --warmup 2 --runs "$runs" --export-json "$work/times.json" \
  -n "local baseline" "$(local_cmd "$old")" -n "local new" "$(local_cmd "$new")" \
  -n "farm baseline" "$(farm_cmd "$old")" -n "farm new" "$(farm_cmd "$new")" > "$work/hyperfine.txt"
libraries() {  # the shared objects one local render loads
  LD_DEBUG=files $(local_cmd "$1") 2>&1 | grep -c "generating link map"
}
python3 - "$work/times.json" "$size" "$runs" "$(libraries "$old")" "$(libraries "$new")" <<'EOF'
import json, sys
results = {r["command"]: r for r in json.load(open(sys.argv[1]))["results"]}
size, runs, libs_old, libs_new = sys.argv[2:6]
print(f"zerocast render {size} PNG, median of {runs} (hyperfine), this run")
for case in ("local", "farm"):
    old = results[f"{case} baseline"]["median"]
    new = results[f"{case} new"]["median"]
    cpu = {side: results[f"{case} {side}"]["user"] + results[f"{case} {side}"]["system"]
           for side in ("baseline", "new")}
    print(f"  {case:5s}  wall: baseline {old:.3f} s   new {new:.3f} s   new/baseline {new / old:.2f}"
          f"   client CPU (user+sys, mean): baseline {cpu['baseline']:.3f} s   new {cpu['new']:.3f} s")
print(f"  shared objects a local render loads: baseline {libs_old}, new {libs_new}")
EOF
