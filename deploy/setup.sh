#!/usr/bin/env bash
# Installs every Debian package ZeroCast's build, tests, benchmarks and demo need, then builds
# it in Release. Run as root (or with sudo available) on Debian 12. Idempotent.
#   deploy/setup.sh [BUILD_DIR]      (default: build)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}

packages=(
  cmake g++ make pkg-config
  clang libclang-rt-14-dev libomp-14-dev
  libboost-dev libboost-system-dev libprotobuf-dev protobuf-compiler
  libopenimageio-dev openimageio-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  zlib1g-dev libgdcm-dev libzstd-dev libcli11-dev nlohmann-json3-dev libssl-dev
  libzfp-dev libnifti2-dev libhwy-dev
  libpng-dev libspdlog-dev
  mricron-data python3-pydicom python3-skimage python3-pil gnuplot-nox
  slurm-wlm munge hyperfine
  chromium  # the web interface's page in the tests (headless, over the DevTools protocol)
  prometheus  # promtool checks /metrics in the tests (the package also ships a Prometheus service)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  echo "setup: installing ${missing[*]}" >&2
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

cd "$here"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >&2
cmake --build "$build" -j"$(nproc)" >&2
