#!/usr/bin/env bash
# Regenerates the experiments of docs/experiments.md in one command:
#   bench/experiments.sh [--dry-run] BUILD [OUT_DIR]     (default OUT_DIR: out/experiments)
# --dry-run prints every command it would run (the root-only ones too) and runs none.
# Makes the volumes (the real Colin27 head from Debian's mricron-data, and the CT-like
# 512x512x1440 volume derived from it), then runs: the codec benchmark on both (Fig. 1), the
# loopback farm benchmark in two views, the scheduler simulation (CSV + PNG, 512x1024 and
# 4096x4096), and, as root, the emulated-network and heterogeneous-farm runs and the
# reconstruction-vs-redistribution comparison (Fig. 3) (skipped, saying so, otherwise). Every result goes to OUT_DIR with the command that made it.
set -euo pipefail
dry_run=0
if [ "${1:-}" = --dry-run ]; then dry_run=1; shift; fi
[ $# -ge 1 ] || { echo "usage: experiments.sh [--dry-run] BUILD [OUT_DIR]" >&2; exit 2; }
build=$(readlink -f "$1")
if [ "$dry_run" = 1 ]; then
  out=$(readlink -m "${2:-out/experiments}")
else
  out=$(mkdir -p "${2:-out/experiments}" && readlink -f "${2:-out/experiments}")
fi
here=$(dirname "$(readlink -f "$0")")
bench="$build/bench/zerocast-bench"
zc="$build/client/zerocast"
head_nii=/usr/share/mricron/templates/ch2.nii.gz
[ -f "$head_nii" ] || [ "$dry_run" = 1 ] || { echo "experiments.sh: $head_nii missing (apt-get install mricron-data)" >&2; exit 1; }
log="$out/commands.txt"
[ "$dry_run" = 1 ] && log=/dev/null
: > "$log"
run() {  # output-file command...
  local dest=$1
  shift
  echo "\$ $* > $(basename "$dest")" | tee -a "$log"
  [ "$dry_run" = 1 ] && return 0
  "$@" > "$dest" 2> "${dest%.*}.log"  # results on stdout, progress on stderr
}
echo "machine: $(nproc) CPUs, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); $(date -u)" | tee -a "$log"

# Volumes.
vm_raw="$out/vm.raw" vm="$out/vm7.zcv" head7="$out/ch2_7.zcv"
vm100="$out/vm100.zcv" head100="$out/ch2_100.zcv"  # lossless: what redistribution's parts hold
[ -f "$vm_raw" ] || run "$out/make_ct.txt" "$bench" make-ct "$head_nii" -o "$vm_raw"
[ -f "$vm" ] || run "$out/compress_vm.txt" "$zc" compress "$vm_raw" -o "$vm"
[ -f "$head7" ] || run "$out/compress_head.txt" "$zc" compress "$head_nii" -o "$head7"
[ -f "$vm100" ] || run "$out/compress_vm100.txt" "$zc" compress "$vm_raw" -o "$vm100" --target 100%
[ -f "$head100" ] || run "$out/compress_head100.txt" "$zc" compress "$head_nii" -o "$head100" --target 100%

# Fig. 1: voxel reconstruction vs uncompressed access.
run "$out/codec_head.json" "$bench" codec "$head_nii" --json
run "$out/codec_vm.json" "$bench" codec "$vm_raw" --json

# The loopback farm: overheads, speedup, memory, warm/cold bytes.
run "$out/farm_default.txt" "$here/farm_bench.sh" "$build" "$vm"
run "$out/farm_zoom2.2.txt" "$here/farm_bench.sh" "$build" "$vm" --size 512x1024 --tile 8x8 --zoom 2.2

# Fig. 5/6 on this machine's real farm (2 workers = 2 cores): tile sizes, utilization, angles.
run "$out/sweep_tiles_512x1024.txt" "$here/farm_sweep.sh" "$build" "$vm" tiles --workers 2 \
  --csv "$out/sweep_tiles_512x1024.csv" -- --size 512x1024 --zoom 2.2
run "$out/sweep_tiles_512x512.txt" "$here/farm_sweep.sh" "$build" "$vm" tiles --workers 2 \
  --csv "$out/sweep_tiles_512x512.csv" -- --size 512x512
run "$out/sweep_angles.txt" "$here/farm_sweep.sh" "$build" "$vm" angles --workers 2 \
  --csv "$out/sweep_angles.csv" --png "$out/sweep_angles.png" -- --size 512x1024 --tile 8x8 --zoom 2.2

# Fig. 5/6 by simulation, driving the master's scheduler.
run "$out/sim_512x1024.txt" "$bench" simulate "$vm" --workers 1,2,4,16,96,1000 \
  --tiles 2,4,8,16,32,64 --measure-threads 1 --csv "$out/sim_512x1024_1gbit.csv"
run "$out/sim_512x1024_zoom.txt" "$bench" simulate "$vm" --workers 1,2,4,16,96,1000 \
  --tiles 2,4,8,16,32,64 --zoom 2.2 --measure-threads 1 --csv "$out/sim_512x1024_zoom2.2_1gbit.csv"
run "$out/sim_512x1024_zoom_100m.txt" "$bench" simulate "$vm" --workers 1,16,96,1000 \
  --tiles 4,8,16 --zoom 2.2 --mbit 100 --measure-threads 1 --csv "$out/sim_512x1024_zoom2.2_100mbit.csv"
run "$out/sim_4096.txt" "$bench" simulate "$vm" --size 4096x4096 --workers 1,16,96,1000 \
  --tiles 8,16,32 --measure-threads 2 --csv "$out/sim_4096x4096_1gbit.csv"
# The real master's CPU per message under 96 fake workers (the simulator's --master-syscall-us).
run "$out/master_load.txt" "$here/master_load.sh" "$build" "$vm" -- --zoom 2.2
run "$out/master_load_2threads.txt" "$here/master_load.sh" "$build" "$vm" --io-threads 2 -- --zoom 2.2
# The end of a 96-worker frame: steal vs duplicates and the pool's order, on one set of
# measured costs (saved once, replayed), over the master's cost per message.
run "$out/sim_costs.txt" "$bench" simulate "$vm" --workers 1 --tiles 8 --zoom 2.2 \
  --measure-threads 1 --save-costs "$out/sim_costs_zoom2.2.json"
for m in 2 5 10; do
  for policy in "" --steal "--steal --order costliest" "--steal --order cheap-last" \
    "--master-io-threads 4 --master-serial-us 2.5" "--master-io-threads 4 --master-serial-us 2.5 --steal"; do
    # shellcheck disable=SC2086  # $policy is a list of flags
    run "$out/sim_end_m${m}${policy// /_}.txt" "$bench" simulate "$vm" --workers 1,96 --tiles 8 \
      --zoom 2.2 --load-costs "$out/sim_costs_zoom2.2.json" --master-syscall-us "$m" \
      --timeline $policy
  done
done
# Protocol 6 (8-bit pixels on the wire) and the guided tail, on the same saved costs: the
# pixel format × tail × the master's network threads, 10 us of system cost per message.
for pixels in float byte; do
  for tail in 0 1 2; do
    for master in "--master-io-threads 1" "--master-io-threads 4 --master-serial-us 2.5" \
      "--master-io-threads 4 --master-serial-us 5"; do
      # shellcheck disable=SC2086  # $master is a list of flags
      run "$out/sim_p6_${pixels}_tail${tail}${master// /_}.txt" "$bench" simulate "$vm" \
        --workers 1,96 --tiles 8 --zoom 2.2 --load-costs "$out/sim_costs_zoom2.2.json" \
        --master-syscall-us 10 --pixels "$pixels" --tail "$tail" --timeline $master
    done
  done
done
run "$out/sim_validate.txt" "$bench" simulate "$vm" --workers 1,2 --tiles 8 --zoom 2.2 \
  --latency-us 10 --master-syscall-us 12 --worker-io-us 12 --measure-threads 1
run "$out/sim_cpu_validate.txt" "$here/cpu_validate.sh" "$build" "$vm" --workers 1,2,3,4
[ "$dry_run" = 1 ] || for csv in "$out"/sim_*.csv; do "$here/plot_scaling.sh" "$csv" "${csv%.csv}.png" >> "$log"; done

# Emulated networks and a heterogeneous farm: root only.
if [ "$(id -u)" = 0 ] || [ "$dry_run" = 1 ]; then
  run "$out/netns_cold_100m.txt" "$here/netns_farm.sh" "$build" "$vm" cold --rate 100mbit
  run "$out/netns_cold_100m_5ms.txt" "$here/netns_farm.sh" "$build" "$vm" cold --rate 100mbit --delay-ms 5
  run "$out/netns_cold_1g.txt" "$here/netns_farm.sh" "$build" "$vm" cold --rate 1gbit
  run "$out/netns_frames_100m.txt" "$here/netns_farm.sh" "$build" "$vm" frames --rate 100mbit \
    --delay-ms 1 --workers 1,2 -- --size 512x1024 --tile 8x8 --zoom 2.2
  run "$out/hetero.txt" "$here/hetero_farm.sh" "$build" "$vm" --quota 50
  # Fig. 3: reconstruction vs redistribution of the cells each of n workers needs.
  for rate in 100mbit 1gbit; do
    for set in all visible; do
      run "$out/fig3_head_${rate}_${set}.txt" "$here/netns_farm.sh" "$build" "$head7" cells \
        --full "$head100" --rate "$rate" --workers 2,4,8 --set "$set" --tf mri
      run "$out/fig3_vm_${rate}_${set}.txt" "$here/netns_farm.sh" "$build" "$vm" cells \
        --full "$vm100" --rate "$rate" --workers 2,4,8 --set "$set" --tf mri
    done
    # The same frames through the farm: compressed mode (7%) vs redistribute mode (100%).
    run "$out/redist_frames_head_${rate}_compressed.txt" "$here/netns_farm.sh" "$build" "$head7" \
      frames --rate "$rate" --workers 2 -- --size 512x512 --tile 8x8 --tf mri
    run "$out/redist_frames_head_${rate}_redistribute.txt" "$here/netns_farm.sh" "$build" \
      "$head100" frames --rate "$rate" --workers 2 -- --size 512x512 --tile 8x8 --tf mri --redistribute
  done
else
  echo "experiments.sh: not root: emulated-network and heterogeneous runs skipped" | tee -a "$log"
fi
[ "$dry_run" = 1 ] && { echo "experiments.sh: dry run: nothing was run"; exit 0; }
echo "experiments.sh: results in $out (commands in $(basename "$log"))"
