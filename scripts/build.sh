#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Configures and builds haptic-mcl in Release into build/ (programs in build/bin/).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${HMCL_JOBS:-$(nproc)}"
gen=()
command -v ninja >/dev/null && gen=(-G Ninja)
if [ ! -f "$root/build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$root/build" "${gen[@]}" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$root/build" -j "$jobs"
