#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian packages dualmotor needs, only those missing. Idempotent; takes well under
# a second when everything is present. Uses sudo when not root.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev catch2 libbenchmark-dev libcli11-dev nlohmann-json3-dev
  python3-dev python3-venv python3-pip python3-setuptools python3-wheel
  python3-pybind11 pybind11-dev python3-numpy python3-pytest python3-matplotlib
  doxygen graphviz clang-format clang-tidy valgrind
  # Cortex-M4F firmware and its processor-in-the-loop test in QEMU (run by make test)
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
  # line and branch coverage (make coverage)
  gcovr
  # the Monte-Carlo fall-safety campaign on Dask (python3 -m dualmotor.campaign)
  python3-distributed
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
