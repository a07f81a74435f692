#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs missing packages, builds in Release and runs every test (ctest).
#   scripts/test.sh [--sanitize] [ctest arguments]
#   --sanitize: builds into build-sanitize/ with AddressSanitizer and UndefinedBehaviorSanitizer
#   (-DHMCL_SANITIZE=ON, RelWithDebInfo, no benchmarks) and runs the tests there; any
#   sanitizer report fails its test. Leak checking is off (MRPT's and libtorch's
#   process-lifetime singletons are reported as leaks).
set -euo pipefail
# One ctest run at a time on this machine: the live tests bind fixed UDP ports.
lock="${TMPDIR:-/tmp}/hmcl-ctest.lock"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/deps.sh"
if [ "${1:-}" = "--sanitize" ]; then
  shift
  gen=(); command -v ninja >/dev/null && gen=(-G Ninja)
  cmake -S "$root" -B "$root/build-sanitize" "${gen[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DHMCL_SANITIZE=ON -DHMCL_BUILD_BENCH=OFF
  cmake --build "$root/build-sanitize" -j "${HMCL_JOBS:-$(nproc)}"
  cd "$root/build-sanitize"
  export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$root/scripts/ubsan.supp"
  flock "$lock" ctest --output-on-failure -j "${HMCL_JOBS:-$(nproc)}" "$@"
  exit
fi
"$root/scripts/build.sh"
cd "$root/build"
flock "$lock" ctest --output-on-failure -j "${HMCL_JOBS:-$(nproc)}" "$@"
