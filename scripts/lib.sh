# SPDX-License-Identifier: BSD-3-Clause
# Shell helpers shared by scripts/demo.sh and scripts/survey_maps.sh (sourced).

json_get() {  # json_get FILE KEY FIELD  (flat files written by haptic-mcl)
  grep "\"$2\"" "$1" | head -n1 | sed -E "s/.*\"$3\": ([-0-9.e]+).*/\1/"
}

# --set arguments that point a localizer ini's map creation options at the maps of another
# ini (one written by haptic-simulate or haptic-mapgen): every key of its
# [MAPS_*_creationOpts], file names made absolute.
map_sets() {  # map_sets MAPS_INI
  local dir; dir="$(cd "$(dirname "$1")" && pwd)"
  awk -v dir="$dir" '
    /^\[/ { sec = ($0 ~ /^\[MAPS_.*_creationOpts\]/) ? substr($0, 2, length($0) - 2) : ""; next }
    sec != "" && /=/ {
      k = $0; sub(/=.*/, "", k); gsub(/[ \t]/, "", k)
      v = $0; sub(/^[^=]*=/, "", v); sub(/\/\/.*/, "", v); gsub(/^[ \t]+|[ \t]+$/, "", v)
      if (k == "file" || k == "class_file") v = dir "/" v
      print "--set"; print sec "." k "=" v
    }' "$1"
}
