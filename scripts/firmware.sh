#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `make firmware`: installs the Arm toolchain and QEMU when missing (Debian apt), builds the
# Cortex-M4F images in build/firmware, checks their symbols, prints flash/RAM use and runs the
# bench image in QEMU (CTest). The processor-in-the-loop tests run from the main build
# (`make test`, label firmware; firmware/tests.cmake), which builds the images itself.
#   FIRMWARE_CHECK_STRICT=0  only report forbidden symbols (default: fail on them)
#   FIRMWARE_RUN=0           build and check only, do not run QEMU
#   JOBS=n                   parallel build jobs (default 2)
#   FIRMWARE_BUILD_DIR=dir   build directory (default build/firmware)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${FIRMWARE_BUILD_DIR:-build/firmware}
pkgs=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)

missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "firmware: installing ${missing[*]}"
  sudo=()
  if [[ $(id -u) -ne 0 ]]; then sudo=(sudo); fi
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends \
    "${missing[@]}"
fi

cmake -S firmware -B "$build" -DCMAKE_TOOLCHAIN_FILE="$PWD/firmware/cmake/arm-none-eabi.cmake" \
  >/dev/null
cmake --build "$build" -j "${JOBS:-2}"

check=(scripts/firmware_check.sh)
if [[ "${FIRMWARE_CHECK_STRICT:-1}" != 1 ]]; then
  check+=(--report-only)
  echo "firmware: symbol check is REPORT-ONLY (FIRMWARE_CHECK_STRICT=0)"
fi
"${check[@]}" "$build"/bench.elf "$build"/pil.elf "$build"/stm32f4.elf "$build"/wdt.elf

if [[ "${FIRMWARE_RUN:-1}" == 1 ]]; then
  ctest --test-dir "$build" --output-on-failure -V -L firmware | grep -vE '^(UpdateCTest|Test project|Constructing|Checking test|Parse|Add test|test [0-9])' || true
  ctest --test-dir "$build" -L firmware --output-on-failure >/dev/null
fi
