#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Formats (or with --check, verifies) every C++ source with the repo's .clang-format.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
files=$(git ls-files '*.cpp' '*.h')
if [ "${1:-}" = "--check" ]; then
  clang-format --dry-run --Werror $files
else
  clang-format -i $files
fi
