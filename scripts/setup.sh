#!/usr/bin/env bash
# Sets up mapalign on Debian 12: installs the Debian packages it needs, builds Release into
# build/ (executables in build/bin/), then runs the demo alignment on samples/.
#
#   scripts/setup.sh              # as root, or as a user with sudo
#   SKIP_APT=1 scripts/setup.sh   # packages already installed: build and demo only
set -euo pipefail
cd "$(dirname "$0")/.."

# Every Debian package the build, the tests and the shipped tools need (clang and its
# runtime libraries: the libFuzzer targets, fuzz/run.sh).
PACKAGES=(
  build-essential cmake
  cyclonedds-dev cyclonedds-tools
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libopencv-dev libpng-dev libjpeg-dev libeigen3-dev
  libprotobuf-dev protobuf-compiler
  libgtest-dev libcli11-dev libyaml-cpp-dev libpugixml-dev
  libsqlite3-dev
  python3-numpy python3-opencv
  libfastrtps-dev libfastcdr-dev
  iproute2 openssl
  clang libclang-rt-14-dev
)

if [[ "${SKIP_APT:-0}" != 1 ]]; then
  if [[ "$(id -u)" -eq 0 ]]; then
    SUDO=()
  elif command -v sudo > /dev/null; then
    SUDO=(sudo)
  else
    echo "setup.sh: not root and no sudo: install as root: apt-get install ${PACKAGES[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${SUDO[@]}" apt-get update
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y "${PACKAGES[@]}"
fi

JOBS="${JOBS:-$(nproc)}"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"${JOBS}"

# The demo: a partial, rotated, scaled, noisy scan of an office aligned to its floor plan
# (samples/truth.json holds the transform that made it).
echo
echo "demo: build/bin/mapalign align samples/office_scan.png samples/office_layout.png --overlay build/demo_overlay.png"
build/bin/mapalign align samples/office_scan.png samples/office_layout.png \
  --overlay build/demo_overlay.png
echo "demo: expected matrix (samples/truth.json):"
cat samples/truth.json
echo "demo: overlay written to build/demo_overlay.png"
