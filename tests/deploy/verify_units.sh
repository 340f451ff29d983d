#!/usr/bin/env bash
# Checks the systemd units with `systemd-analyze verify`, pointing them at the built binaries.
# Exit 77 (ctest: skipped) when systemd-analyze is not installed.
set -euo pipefail
src=$1 bindir=$2
command -v systemd-analyze >/dev/null || { echo "SKIP: systemd-analyze not installed"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for unit in "$src"/deploy/systemd/*.service; do
  sed -e "s|/usr/local/bin/zerocast-master|$bindir/master/zerocast-master|" \
      -e "s|/usr/local/bin/zerocast-worker|$bindir/worker/zerocast-worker|" "$unit" > "$tmp/$(basename "$unit")"
done
out=$(systemd-analyze verify "$tmp"/*.service 2>&1 || true)
echo "$out"
# Only complaints about our units count (the host's own units may have their own warnings).
if echo "$out" | grep -E "zerocast-(master|worker)\.service" | grep -viE "documentation|Failed to (create|connect)|not found on this system" | grep -q .; then
  echo "FAIL: systemd-analyze found problems in the units"
  exit 1
fi
echo "units verified"
