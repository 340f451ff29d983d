#!/usr/bin/env bash
# A ZeroCast farm inside one Slurm job: a master on the job's first node, one worker per task
# (the task's CPUs are its render threads), one render written by the batch step, and
# everything stops when the render ends or the job is cancelled.
#
#   sbatch [--nodes=N] --ntasks=T [--cpus-per-task=C] zerocast-farm.sbatch \
#     VOLUME_DIR VOLUME OUT.(png|exr|tif) [zerocast render flags...]
#
# VOLUME_DIR holds .zcv files on a file system the first node reads; VOLUME names one of them
# (file name, stem or SHA-256); OUT is written relative to the directory sbatch was run in.
# Exit status: the render's (0 done, 1 failed, 2 bad usage).
#
# Adapting it to a site: the #SBATCH lines below (or sbatch's flags) set the job name, time,
# partition and account. ZeroCast must be installed at the same path on every node
# (`cmake --install`, docs/deploy.md). These environment variables, all optional, reach the job
# from the submitting shell (sbatch exports it by default):
#   ZEROCAST_BIN         the directory of zerocast, zerocast-master and zerocast-worker
#                        (default: found on PATH, e.g. after `module load zerocast`; the job
#                        fails with a message naming what is missing)
#   ZEROCAST_CACHE       the volume cache root on each node (default
#                        ${TMPDIR:-/tmp}/zerocast-cache-$USER); task i of a node uses
#                        CACHE/task-i, kept between jobs so a volume crosses the network once
#   ZEROCAST_MASTER_HOST the address the workers reach the master at (default: the first
#                        node's NodeAddr, the address Slurm itself reaches it at)
#   ZEROCAST_TOKEN_DIR   where the job's one-time secret is written, mode 0600 (default: the
#                        submit directory); every node must read it, as the job's user
#   ZEROCAST_WAIT        seconds to wait for the master and every worker (default 120)
# The master listens on a port the kernel picks; workers and the render find it from the
# master's own "Listening on zc://HOST:PORT" line.
#SBATCH --job-name=zerocast
#SBATCH --time=00:30:00
set -euo pipefail

die() {
  echo "zerocast-farm: $*" >&2
  exit 1
}
if [ $# -lt 3 ]; then
  echo "usage: sbatch [--nodes=N] --ntasks=T [--cpus-per-task=C] zerocast-farm.sbatch" \
    "VOLUME_DIR VOLUME OUT [zerocast render flags...]" >&2
  exit 2
fi
volumes=$1 volume=$2 out=$3
shift 3
[ -n "${SLURM_JOB_ID:-}" ] || { echo "zerocast-farm: submit it with sbatch (no SLURM_JOB_ID)" >&2; exit 2; }
[ -d "$volumes" ] || die "VOLUME_DIR '$volumes' is not a directory"

find_program() {
  if [ -n "${ZEROCAST_BIN:-}" ]; then
    [ -x "$ZEROCAST_BIN/$1" ] || die "ZEROCAST_BIN=$ZEROCAST_BIN has no executable $1"
    echo "$ZEROCAST_BIN/$1"
  else
    command -v "$1" ||
      die "$1 is not on PATH ($PATH): put the bin/ of a ZeroCast install there or set ZEROCAST_BIN"
  fi
}
zerocast=$(find_program zerocast)
master_program=$(find_program zerocast-master)
worker_program=$(find_program zerocast-worker)

wait_seconds=${ZEROCAST_WAIT:-120}
run=$(mktemp -d "${TMPDIR:-/tmp}/zerocast-job-$SLURM_JOB_ID.XXXXXX")
token=$(mktemp -p "${ZEROCAST_TOKEN_DIR:-${SLURM_SUBMIT_DIR:-$PWD}}" .zerocast-token.XXXXXX)
steps=()
cleanup() {
  # srun hands SIGTERM to its tasks; the daemons stop cleanly on it.
  for p in "${steps[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${steps[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -f "$token"
  rm -rf "$run"
}
trap cleanup EXIT
head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$token"
step_failed() {  # NAME LOG: a step ended before it should have
  echo "zerocast-farm: the $1 ended early; its output:" >&2
  cat "$2" >&2
  exit 1
}

master_node=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
master_host=${ZEROCAST_MASTER_HOST:-$(scontrol show node "$master_node" |
  sed -n 's/.*NodeAddr=\([^ ]*\).*/\1/p')}
srun --overlap --nodes=1 --ntasks=1 --nodelist="$master_node" \
  "$master_program" --listen "${master_host:-$master_node}:0" --volumes "$volumes" \
  --token-file "$token" > "$run/master.log" 2>&1 &
master_step=$!
steps+=("$master_step")

# Wait for the master by asking it: its printed address, then an answer to `volumes`.
address=
deadline=$((SECONDS + wait_seconds))
until [ -n "$address" ] && "$zerocast" volumes --master "$address" --token-file "$token" \
  > "$run/volumes.txt" 2> "$run/volumes.err"; do
  kill -0 "$master_step" 2>/dev/null || step_failed master "$run/master.log"
  [ "$SECONDS" -lt "$deadline" ] || die "the master did not answer within ${wait_seconds}s: $(cat "$run/master.log" "$run/volumes.err" 2>/dev/null)"
  sleep 0.2
  address=$(sed -n 's/^Listening on //p' "$run/master.log")
done
echo "zerocast-farm: master at $address on $master_node"

threads=${SLURM_CPUS_PER_TASK:-1}
cache=${ZEROCAST_CACHE:-${TMPDIR:-/tmp}/zerocast-cache-$(id -un)}
srun --overlap --kill-on-bad-exit=0 bash -c \
  'exec "$0" --master "$1" --token-file "$2" --threads "$3" --cache "$4/task-$SLURM_LOCALID" --name "$(hostname -s)-task$SLURM_PROCID"' \
  "$worker_program" "$address" "$token" "$threads" "$cache" > "$run/workers.log" 2>&1 &
workers_step=$!
steps+=("$workers_step")

tasks=${SLURM_NTASKS:-$SLURM_JOB_NUM_NODES}
joined=0
deadline=$((SECONDS + wait_seconds))
while true; do
  joined=$("$zerocast" workers --master "$address" --token-file "$token" --json | grep -c '"name":' || true)
  [ "$joined" -ge "$tasks" ] && break
  kill -0 "$workers_step" 2>/dev/null || step_failed workers "$run/workers.log"
  [ "$SECONDS" -lt "$deadline" ] || die "$joined of $tasks workers joined within ${wait_seconds}s: $(cat "$run/workers.log")"
  sleep 0.2
done
echo "zerocast-farm: $joined workers joined"

status=0
"$zerocast" render "$volume" --master "$address" --token-file "$token" -o "$out" "$@" || status=$?
"$zerocast" workers --master "$address" --token-file "$token" || true
exit "$status"
