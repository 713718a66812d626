#!/usr/bin/env bash
# Installs the Debian 12 packages cubexr needs to build, test and cross-compile its firmware.
# Idempotent: prints nothing and changes nothing when everything is already installed.
# Usage: installer/deps-debian.sh [--list]   (--list prints the package set and exits)
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  ccache                              # compiler cache: a rebuild or a fresh clone compiles only what changed
  clang libclang-rt-14-dev            # libFuzzer and sanitizers for the fuzz target
  gcc-xtensa-lx106 picolibc-xtensa-lx106-elf   # the ESP8266 firmware cross-build
  # libraries (the project's chosen dependencies)
  libeigen3-dev                        # math
  libopencv-dev libopencv-contrib-dev  # vision, aruco
  libapriltag-dev                      # AprilTag 36h11
  libjsoncpp-dev                       # configuration and data files
  libopenxr-dev libopenxr-loader1 openxr-layer-corevalidation  # OpenXR SDK 1.0.20
  libgtest-dev libgmock-dev googletest # tests
  libbenchmark-dev                     # benchmarks
  libcli11-dev                         # command line
  libspdlog-dev                        # logging
  shellcheck                           # lint of installer/install.sh (a test)
  xvfb imagemagick xdotool             # the window tests: a virtual display, screenshots, window search
)

if [[ "${1:-}" == "--list" ]]; then
  printf '%s\n' "${packages[@]}"
  exit 0
fi

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

if [[ $(id -u) -ne 0 ]]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO=sudo
  else
    echo "deps-debian.sh: these packages are missing and installing them needs root: ${missing[*]}" >&2
    exit 1
  fi
else
  SUDO=
fi

echo "Installing ${#missing[@]} Debian packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "Done."
