#!/usr/bin/env bash
# A ZeroCast farm inside a Slurm allocation: the master on the first node, one worker per
# node (all cores each), then one render, then everything stops with the job.
#   sbatch --nodes=8 --exclusive deploy/slurm/zerocast-farm.sbatch VOLUME_DIR VOLUME OUT.png [render flags...]
#SBATCH --job-name=zerocast
#SBATCH --time=00:30:00
set -euo pipefail
volumes=$1 volume=$2 out=$3
shift 3
bin=${ZEROCAST_BIN:-$(dirname "$(command -v zerocast)")}
token=$(mktemp -p "${SLURM_SUBMIT_DIR:-$PWD}" .zerocast-token.XXXXXX)
trap 'rm -f "$token"; trap "" TERM; kill 0 2>/dev/null || true' EXIT  # stops the steps, not this script
head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$token"
master_node=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
port=${ZEROCAST_PORT:-7700}
srun --nodes=1 --ntasks=1 -w "$master_node" --overlap \
  "$bin/zerocast-master" --listen "0.0.0.0:$port" --volumes "$volumes" --token-file "$token" &
sleep 2
srun --ntasks-per-node=1 --overlap \
  bash -c "exec '$bin/zerocast-worker' --master '$master_node:$port' --cache \"\${TMPDIR:-/tmp}/zerocast-cache\" --token-file '$token' --name \"\$(hostname)\"" &
sleep 2
"$bin/zerocast" render "$volume" --master "$master_node:$port" --token-file "$token" -o "$out" "$@"
"$bin/zerocast" workers --master "$master_node:$port" --token-file "$token"
