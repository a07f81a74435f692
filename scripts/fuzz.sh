#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Builds the libFuzzer targets of fuzz/ with clang into build-fuzz/ and runs each for a while
# (doc/fuzzing.md).
#   scripts/fuzz.sh [--seconds S] [--jobs N] [TARGET...]
#   --seconds S: fuzzing time per target (default 60); --jobs N: build jobs (default
#   HMCL_JOBS or nproc); TARGET: some of the targets (default all, build-fuzz/fuzz/targets.txt).
# Each target starts from its seeds (the repository's own files, written by the target) and
# fuzz/regressions/<target>/, and grows its corpus in build-fuzz/corpus/<target>/. A crash,
# sanitizer report, leak, timeout (a hang) or out-of-memory stops that target, leaves the input
# in build-fuzz/artifacts/<target>/ and its log in build-fuzz/logs/<target>.log, and makes the
# script exit 1 after the others ran.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds=60
jobs="${HMCL_JOBS:-$(nproc)}"
only=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    -h|--help) sed -n '3,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) only+=("$1"); shift ;;
  esac
done

"$root/scripts/deps.sh"
out="$root/build-fuzz"
gen=(); command -v ninja >/dev/null && gen=(-G Ninja)
# -O1 -g without NDEBUG: assertions stay on
cmake -S "$root" -B "$out" "${gen[@]}" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DHMCL_FUZZ=ON -DHMCL_BUILD_TESTS=OFF -DHMCL_BUILD_BENCH=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" >/dev/null
cmake --build "$out" --target hmcl_fuzz -j "$jobs"

# The targets run with the sanitizer runtime loaded first (fuzz/alloc_limit.cpp passes
# allocations on to it).
preload="$(cat "$out/fuzz/preload.txt")"
# Leak checking stays on; the suppressions name what the dependencies keep for the process.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export LSAN_OPTIONS="suppressions=$root/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

targets=()
while read -r name maxlen; do
  case "$name" in ''|\#*) continue ;; esac
  if [ ${#only[@]} -eq 0 ] || printf '%s\n' "${only[@]}" | grep -qx "$name"; then
    targets+=("$name:$maxlen")
  fi
done < "$out/fuzz/targets.txt"
[ ${#targets[@]} -gt 0 ] || { echo "fuzz.sh: no such target: ${only[*]}" >&2; exit 2; }

mkdir -p "$out/logs"
failed=0
summary=()
for t in "${targets[@]}"; do
  name="${t%%:*}" maxlen="${t##*:}"
  bin="$out/fuzz/fuzz_$name"
  rm -rf "$out/seeds/$name"
  HMCL_FUZZ_WRITE_SEEDS="$out/seeds/$name" LD_PRELOAD="$preload" "$bin" >/dev/null
  mkdir -p "$out/corpus/$name" "$out/artifacts/$name"
  dirs=("$out/corpus/$name" "$out/seeds/$name")
  [ -d "$root/fuzz/regressions/$name" ] && dirs+=("$root/fuzz/regressions/$name")
  log="$out/logs/$name.log"
  echo "[fuzz] $name: ${seconds} s, max_len $maxlen"
  rc=0
  LD_PRELOAD="$preload" "$bin" -max_total_time="$seconds" -max_len="$maxlen" -timeout=10 -rss_limit_mb=4096 \
    -print_final_stats=1 -artifact_prefix="$out/artifacts/$name/" "${dirs[@]}" >"$log" 2>&1 || rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  if [ "$rc" -eq 0 ]; then
    result="ok"
  else
    failed=1
    what=$(grep -m1 -oE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)[^(]*|runtime error:.*|hmcl-fuzz finding:.*|out-of-memory[^)]*\)?|timeout after [0-9]+ seconds' "$log" || true)
    result="FAILED (${what:-exit $rc}); input in build-fuzz/artifacts/$name/, log $log"
  fi
  line=$(printf '%-9s %10s execs  cov %-6s %s' "$name" "${execs:-?}" "${cov:-?}" "$result")
  echo "[fuzz] $line"
  summary+=("$line")
done
echo "[fuzz] summary (${seconds} s per target):"
printf '  %s\n' "${summary[@]}"
exit "$failed"
