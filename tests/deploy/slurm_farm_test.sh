#!/usr/bin/env bash
# deploy/slurm/zerocast-farm.sbatch on a tiny input, without Slurm: shims for `scontrol` (the
# allocation is this host) and `srun` (runs the step here) on PATH, the real programs, the real
# Colin27 head at 7%. The script starts a master and a worker, renders a 32x32 frame, lists
# the workers and stops them on exit. It runs in a session of its own: its exit trap signals
# its whole process group.
set -euo pipefail
. "$(dirname "$(readlink -f "$0")")/../support/head_volume.sh"
src=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/bin" "$work/vols" "$work/shims"
for p in client/zerocast master/zerocast-master worker/zerocast-worker; do
  ln -s "$build/$p" "$work/bin/"
done
compress_head "$build" "$work/vols/head.zcv"
cat > "$work/shims/scontrol" <<'SH'
#!/usr/bin/env bash
[ "$1 $2" = "show hostnames" ] && echo 127.0.0.1
SH
cat > "$work/shims/srun" <<'SH'
#!/usr/bin/env bash
while [ $# -gt 0 ]; do  # drop srun's options, run the step here
  case $1 in -w) shift 2 ;; -*) shift ;; *) break ;; esac
done
exec "$@"
SH
chmod +x "$work/shims/scontrol" "$work/shims/srun"
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
status=0
(cd "$work" && PATH="$work/shims:$PATH" ZEROCAST_BIN="$work/bin" ZEROCAST_PORT=$port \
  SLURM_JOB_NODELIST=node1 SLURM_SUBMIT_DIR="$work" TMPDIR="$work" \
  setsid bash "$src/deploy/slurm/zerocast-farm.sbatch" "$work/vols" head "$work/out.png" \
  --size 32x32 > "$work/out.txt" 2> "$work/err.txt") || status=$?
cat "$work/out.txt"
[ "$status" = 0 ] || { cat "$work/err.txt" >&2; exit 1; }
[ -s "$work/out.png" ]
grep -q "$(hostname)" "$work/out.txt"  # the worker, named after its host, in the listing
if ls "$work"/.zerocast-token.* > /dev/null 2>&1; then echo "the job's token was left" >&2; exit 1; fi
sleep 0.5
if pgrep -f "zerocast-master --listen 0.0.0.0:$port" > /dev/null; then
  echo "the master outlived the job" >&2
  exit 1
fi
