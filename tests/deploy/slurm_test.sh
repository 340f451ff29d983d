#!/usr/bin/env bash
# The Slurm script, run for real: installs BUILD into a scratch prefix, starts munged,
# slurmctld and slurmd on this host (a one-node cluster of 2 CPUs on loopback, every path and
# port its own), submits the installed deploy/slurm/zerocast-farm.sbatch with sbatch to render
# the Colin27 head on two tasks, waits for the job, and compares the frame's pixels with a local
# `zerocast render` of the same view byte for byte. The daemons are stopped by their pid files,
# also on failure.
#   slurm_test.sh BUILD_DIR SOURCE_DIR
# Exit 77 (ctest: skipped) where it cannot run: not root, Slurm, munge or the head missing.
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
head=/usr/share/mricron/templates/ch2.nii.gz
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root (munged and slurmd)"; exit 77; }
for tool in munged slurmctld slurmd sbatch scontrol sinfo squeue scancel setpriv python3 oiiotool; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool is not installed (deploy/setup.sh installs slurm-wlm and munge)"; exit 77; }
done
getent passwd munge >/dev/null || { echo "SKIP: no munge user"; exit 77; }
[ -f "$head" ] || { echo "SKIP: $head is missing (Debian's mricron-data)"; exit 77; }

tmp=$(mktemp -d)
chmod 755 "$tmp"
export SLURM_CONF=$tmp/slurm/slurm.conf
stop_daemon() {  # PID_FILE: TERM, then wait for the process to go (10 s at most)
  [ -f "$1" ] || return 0
  local pid
  pid=$(cat "$1" 2>/dev/null) || return 0
  [ -n "$pid" ] || return 0
  kill "$pid" 2>/dev/null || return 0
  for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
  kill -9 "$pid" 2>/dev/null || true
}
cleanup() {
  if [ -f "$tmp/slurm/slurmctld.pid" ]; then
    scancel --quiet --full $(squeue -h -o %i 2>/dev/null) 2>/dev/null || true
    for _ in $(seq 50); do [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  stop_daemon "$tmp/slurm/slurmd.pid"
  stop_daemon "$tmp/slurm/slurmctld.pid"
  stop_daemon "$tmp/munge/munged.pid"
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for log in "$tmp"/job.out "$tmp"/slurm/*.log "$tmp"/munge/munged.log; do
    [ -f "$log" ] && { echo "== $log"; tail -n 30 "$log"; }
  done
  exit 1
}

prefix=$tmp/prefix
cmake --install "$build" --prefix "$prefix" > "$tmp/install.log" || fail "cmake --install failed"
script=$prefix/share/zerocast/slurm/zerocast-farm.sbatch
cmp -s "$script" "$src/deploy/slurm/zerocast-farm.sbatch" || fail "the installed script is not deploy/slurm's"

# munge: its own key, socket, pid and log here; run as the munge user.
mkdir "$tmp/munge"
head -c 128 /dev/urandom > "$tmp/munge/munge.key"
chown -R munge:munge "$tmp/munge"
chmod 711 "$tmp/munge" && chmod 400 "$tmp/munge/munge.key"
setpriv --reuid=munge --regid=munge --init-groups munged --key-file="$tmp/munge/munge.key" \
  --socket="$tmp/munge/munge.sock" --pid-file="$tmp/munge/munged.pid" \
  --log-file="$tmp/munge/munged.log" --seed-file="$tmp/munge/munged.seed" || fail "munged did not start"

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
node=$(hostname -s)
mkdir -p "$tmp/slurm/state" "$tmp/slurm/spool"
cat > "$SLURM_CONF" <<EOF
ClusterName=zerocast-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
SlurmUser=root
SlurmdUser=root
SlurmdParameters=config_overrides
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
StateSaveLocation=$tmp/slurm/state
SlurmdSpoolDir=$tmp/slurm/spool
SlurmctldPidFile=$tmp/slurm/slurmctld.pid
SlurmdPidFile=$tmp/slurm/slurmd.pid
SlurmctldLogFile=$tmp/slurm/slurmctld.log
SlurmdLogFile=$tmp/slurm/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=zerocast Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
state=
for _ in $(seq 150); do
  state=$(sinfo -h -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.2
done
[ "$state" = idle ] || fail "the node is '$state', not idle"
echo "slurm: one node ($node, 2 CPUs) up"

mkdir "$tmp/volumes" "$tmp/jobtmp" "$tmp/out"
"$prefix/bin/zerocast" compress "$head" -o "$tmp/volumes/ch2.zcv" > "$tmp/compress.log" 2>&1 ||
  fail "compress failed"
# Without the programs the job fails at once, saying what is missing.
if (cd "$tmp/out" && env -u ZEROCAST_BIN PATH=/usr/sbin:/usr/bin:/sbin:/bin timeout 120 sbatch --wait \
    --ntasks=1 --output="$tmp/nobin.out" "$script" "$tmp/volumes" ch2 x.png > /dev/null); then
  fail "a job without the programs succeeded"
fi
grep -q "zerocast is not on PATH" "$tmp/nobin.out" || fail "no clear error without the programs: $(cat "$tmp/nobin.out")"
echo "slurm: without the programs on PATH the job fails with: $(head -n 1 "$tmp/nobin.out")"

view=(--size 160x128 --azimuth 200 --elevation 10 --shade --tile 16x16)
# What a user does: the install's bin/ on PATH, then sbatch. The job inherits this environment.
submitted=$(cd "$tmp/out" && PATH="$prefix/bin:$PATH" TMPDIR="$tmp/jobtmp" ZEROCAST_CACHE="$tmp/cache" \
  timeout 300 sbatch --wait --parsable --ntasks=2 --cpus-per-task=1 --output="$tmp/job.out" \
  "$script" "$tmp/volumes" ch2 head.png "${view[@]}") || fail "the job failed (sbatch --wait: $?)"
job=${submitted%%;*}
[ -f "$tmp/job.out" ] || fail "no job output"
grep -q "2 workers joined" "$tmp/job.out" || fail "the job did not run two workers"
[ -f "$tmp/out/head.png" ] || fail "the job wrote no image"
[ -z "$(find "$tmp/out" -name '.zerocast-token.*')" ] || fail "the job left its token behind"
echo "slurm: job $job rendered the head on two tasks; its output:"
sed 's/^/  | /' "$tmp/job.out"

env -u ZEROCAST_MASTER "$prefix/bin/zerocast" render "$tmp/volumes/ch2.zcv" -o "$tmp/local.png" "${view[@]}" \
  > "$tmp/local.log" 2>&1 || fail "the local render failed"
pixels() { oiiotool --dumpdata "$1" | tail -n +2; }
[ "$(pixels "$tmp/out/head.png" | wc -l)" -ge $((160 * 128)) ] || fail "no pixels dumped"
[ "$(pixels "$tmp/out/head.png" | md5sum)" = "$(pixels "$tmp/local.png" | md5sum)" ] ||
  fail "the Slurm frame differs from the local render"
echo "slurm: the frame equals the local render, byte for byte"
