#!/usr/bin/env bash
# The main job: compress the real Colin27 head (Debian's mricron-data) and describe the result.
#   deploy/demo.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
out=${2:-out}
head=/usr/share/mricron/templates/ch2.nii.gz
cd "$here"
mkdir -p "$out"
"$build/client/zerocast" compress "$head" -o "$out/ch2.zcv" --target 7%
"$build/client/zerocast" inspect "$out/ch2.zcv" --against "$head"
