#!/usr/bin/env bash
# The main job: compress the real Colin27 head MRI (Debian's mricron-data), describe the .zcv
# measured against the original, and ray-cast it straight from the compressed form to a PNG.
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
"$build/client/zerocast" render "$out/ch2.zcv" -o "$out/ch2.png" --size 512x512 \
  --azimuth 200 --elevation 10 --shade --stats
echo "demo: wrote $out/ch2.png"
