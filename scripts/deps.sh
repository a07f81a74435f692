#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs the Debian 12 packages haptic-mcl needs, only those missing (idempotent).
# When not root and something is missing, prints the exact apt-get line and fails.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libmrpt-dev mrpt-apps libeigen3-dev libopencv-dev
  liboctomap-dev libdynamicedt3d-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox python3 zlib1g-dev
  libtorch-dev libopenblas0-openmp
  clang libfuzzer-14-dev
  xvfb xauth x11-apps netpbm xdotool
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "[deps] all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi

line="apt-get install -y --no-install-recommends ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "[deps] missing packages: ${missing[*]}" >&2
  echo "[deps] run as root:  apt-get update && $line" >&2
  exit 1
fi
echo "[deps] installing: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "[deps] done"
