#!/usr/bin/env bash
# The installed tree works as shipped. Installs BUILD into a scratch prefix, then checks: every
# program answers --version; the systemd units name the install's own paths and pass
# `systemd-analyze verify` exactly as installed; master and worker started from the units'
# own [Service] lines (tests/deploy/run_unit.py: the environment file, the token as a systemd
# credential, an unprivileged dynamic uid) render a frame through the farm whose pixels equal a
# local render's; the installed programs load the installed image module.
#   install_test.sh BUILD_DIR SOURCE_DIR
# Exit 77 (ctest: skipped) where it cannot run: not root, or a tool missing.
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
uid=61234  # a dynamic user's: no passwd entry, no group
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root (credentials for another uid, setpriv)"; exit 77; }
for tool in systemd-analyze setpriv python3 oiiotool; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool is not installed"; exit 77; }
done
if getent passwd "$uid" >/dev/null; then echo "SKIP: uid $uid exists on this host"; exit 77; fi

tmp=$(mktemp -d)
chmod 755 "$tmp"  # the service's uid must reach the installed programs and the volumes
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for log in "$tmp"/*.log; do
    [ -f "$log" ] && [ "$log" != "$tmp/install.log" ] && { echo "== $log"; tail -n 20 "$log"; }
  done
  exit 1
}

prefix=$tmp/prefix
cmake --install "$build" --prefix "$prefix" > "$tmp/install.log" || fail "cmake --install failed"
unit_dir=$prefix/lib/systemd/system
conf_dir=$prefix/etc/zerocast
for f in bin/zerocast bin/zerocast-master bin/zerocast-worker lib/zerocast/libzc_image_oiio.so \
         lib/systemd/system/zerocast-master.service lib/systemd/system/zerocast-worker.service \
         etc/zerocast/zerocast.conf.example share/doc/zerocast/README.md \
         share/doc/zerocast/docs/deploy.md share/zerocast/slurm/zerocast-farm.sbatch; do
  [ -e "$prefix/$f" ] || fail "the install has no $f"
done
for program in zerocast zerocast-master zerocast-worker zerocast-bench; do
  [ -x "$prefix/bin/$program" ] || { [ "$program" = zerocast-bench ] && continue; }
  version=$("$prefix/bin/$program" --version) || fail "$program --version failed"
  [[ "$version" =~ ^$program\ [0-9]+\.[0-9]+\.[0-9]+$ ]] || fail "$program --version printed '$version'"
done
echo "installed into $prefix; --version: ok"

# The units as installed: their paths exist, and systemd accepts them.
for unit in zerocast-master zerocast-worker; do
  file=$unit_dir/$unit.service
  exec_start=$(sed -n 's/^ExecStart=//p' "$file")
  [ "${exec_start%% *}" = "$prefix/bin/$unit" ] || fail "$unit.service runs '${exec_start%% *}'"
  for doc in $(sed -n 's/^Documentation=//p' "$file"); do
    [ -f "${doc#file://}" ] || fail "$unit.service documents with $doc, which is not installed"
  done
  grep -q "^LoadCredential=token:$conf_dir/token$" "$file" || fail "$unit.service: no token credential"
  grep -q "^EnvironmentFile=-$conf_dir/zerocast.conf$" "$file" || fail "$unit.service: no config"
done
verify=$(systemd-analyze verify "$unit_dir/zerocast-master.service" "$unit_dir/zerocast-worker.service" 2>&1) ||
  fail "systemd-analyze verify failed: $verify"
# Complaints about the host's own units (this host's init is not systemd) are not ours.
if echo "$verify" | grep -E "zerocast-(master|worker)\.service" | grep -q .; then
  fail "systemd-analyze verify complains about the installed units: $verify"
fi
echo "systemd-analyze verify: the installed units pass${verify:+ (host notes: $(echo "$verify" | wc -l) lines)}"

# A lab's configuration: the example copied and edited, a root-only token.
mkdir "$tmp/volumes"
python3 "$src/tests/deploy/make_test_volume.py" "$tmp/ball.raw"
"$prefix/bin/zerocast" compress "$tmp/ball.raw" -o "$tmp/volumes/ball.zcv" > "$tmp/compress.log" ||
  fail "compress failed"
chmod 755 "$tmp/volumes" && chmod 644 "$tmp/volumes/ball.zcv"
head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$conf_dir/token"
chmod 600 "$conf_dir/token"
if setpriv --reuid=$uid --regid=$uid --clear-groups cat "$conf_dir/token" > /dev/null 2>&1; then
  fail "uid $uid can read the token file itself; the test would not show the credential hand-over"
fi
set_conf() { sed -i "s|^$1=.*|$1=$2|" "$conf_dir/zerocast.conf"; grep -q "^$1=$2$" "$conf_dir/zerocast.conf"; }
cp "$conf_dir/zerocast.conf.example" "$conf_dir/zerocast.conf"
set_conf ZEROCAST_LISTEN 127.0.0.1:0
set_conf ZEROCAST_VOLUMES "$tmp/volumes"
set_conf ZEROCAST_WORKER_ARGS "--threads 1 --name unit-worker"

start_unit() {  # UNIT: starts it as systemd would; its pid in $unit_pid
  mkdir "$tmp/run-$1"
  python3 "$src/tests/deploy/run_unit.py" "$unit_dir/$1.service" --uid $uid \
    --runtime "$tmp/run-$1" --cache-root "$tmp/cache" > "$tmp/$1.log" 2>&1 &
  unit_pid=$!
  pids+=("$unit_pid")
}
runs_as_service() {  # PID PROGRAM: the process is PROGRAM of the install, as uid
  [ "$(readlink "/proc/$1/exe")" = "$prefix/bin/$2" ] && [ "$(stat -c %u "/proc/$1")" = $uid ]
}
mkdir "$tmp/cache"
start_unit zerocast-master
master_pid=$unit_pid
address=
for _ in $(seq 100); do
  address=$(sed -n 's/^Listening on //p' "$tmp/zerocast-master.log")
  [ -n "$address" ] && break
  kill -0 "$master_pid" 2>/dev/null || fail "the master exited"
  sleep 0.1
done
[[ "$address" == zc://127.0.0.1:* ]] || fail "the master did not print its address"
runs_as_service "$master_pid" zerocast-master || fail "the master does not run as uid $uid"
set_conf ZEROCAST_MASTER "$address"
start_unit zerocast-worker
worker_pid=$unit_pid

# The client as a user runs it: the master and the token from the environment.
export ZEROCAST_MASTER=$address ZEROCAST_TOKEN_FILE=$conf_dir/token
workers=
for _ in $(seq 150); do
  workers=$("$prefix/bin/zerocast" workers --json 2>/dev/null || true)
  [[ "$workers" == *unit-worker* ]] && break
  kill -0 "$worker_pid" 2>/dev/null || fail "the worker exited"
  sleep 0.2
done
[[ "$workers" == *unit-worker* ]] || fail "the worker did not join the master"
runs_as_service "$worker_pid" zerocast-worker || fail "the worker does not run as uid $uid"
timeout 120 "$prefix/bin/zerocast" render ball -o "$tmp/farm.png" --size 48x40 --azimuth 30 \
  > "$tmp/render.log" 2>&1 || fail "the farm render failed"
env -u ZEROCAST_MASTER "$prefix/bin/zerocast" render "$tmp/volumes/ball.zcv" -o "$tmp/local.png" \
  --size 48x40 --azimuth 30 > "$tmp/local.log" 2>&1 || fail "the local render failed"
[ -n "$(ls "$tmp/cache/zerocast-worker")" ] || fail "the worker cached nothing in its CacheDirectory"
pixels() { oiiotool --dumpdata "$1" | tail -n +2; }
[ "$(pixels "$tmp/farm.png" | md5sum)" = "$(pixels "$tmp/local.png" | md5sum)" ] ||
  fail "the farm frame differs from the local render"
[ "$(pixels "$tmp/farm.png" | wc -l)" -ge $((48 * 40)) ] || fail "no pixels dumped"
echo "master and worker ran from the installed units as uid $uid; farm frame = local render"

# The errors a restart cannot mend end the service for good: their exit statuses are the ones
# the worker unit names in RestartPreventExitStatus= (a refused token, no master configured).
prevent=" $(sed -n 's/^RestartPreventExitStatus=//p' "$unit_dir/zerocast-worker.service") "
echo wrong-secret > "$tmp/wrong-token"
status=0
timeout 60 env -u ZEROCAST_MASTER "$prefix/bin/zerocast-worker" --master "$address" --cache "$tmp/cache2" \
  --token-file "$tmp/wrong-token" --threads 1 > "$tmp/wrong-token.log" 2>&1 || status=$?
[[ "$prevent" == *" $status "* ]] || fail "a worker with a refused token exits $status, not one of$prevent"
status=0
env -u ZEROCAST_MASTER "$prefix/bin/zerocast-worker" --cache "$tmp/cache2" > "$tmp/no-master.log" 2>&1 ||
  status=$?
[[ "$prevent" == *" $status "* ]] || fail "a worker without a master exits $status, not one of$prevent"
echo "permanent errors exit with statuses the unit does not restart on:$prevent"

# Formats other than PNG go through the installed OpenImageIO module.
LD_DEBUG=files env -u ZEROCAST_MASTER "$prefix/bin/zerocast" render "$tmp/volumes/ball.zcv" -o "$tmp/local.exr" \
  --size 16x16 > "$tmp/exr.log" 2>&1 || fail "the EXR render failed"
grep -q "file=$prefix/lib/zerocast/libzc_image_oiio.so \[0\];  generating link map" "$tmp/exr.log" ||
  fail "the installed zerocast did not load the installed image module"
echo "the installed zerocast loads $prefix/lib/zerocast/libzc_image_oiio.so"
