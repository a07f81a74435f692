#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Maps from a simulated site survey against the simulator's own: haptic-simulate writes the
# course as a laser scanner sees it (--survey-ply), haptic-mapgen turns it into the maps
# (Experiment 3: with the course's material polygons for the class layer), and each run is
# localized against both map sets; prints the ATE of each and their difference.
#   scripts/survey_maps.sh [--seeds "1 2 3 4 5 6 7 8"] [--out DIR] [--jobs N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/lib.sh"
seeds="1 2 3 4 5 6 7 8"; out="$root/out/survey_maps"; jobs="$(nproc)"
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "survey_maps.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
bin="$root/build/bin"
model="$root/models/terrain_small/model.pt"
rm -rf "$out"; mkdir -p "$out"
t0=$(date +%s)
# the survey does not depend on the run's seed: one scan and one mapgen per experiment
for e in 1 3; do
  mkdir -p "$out/exp$e"
  "$bin/haptic-simulate" --config "$root/config_ini/exp${e}_sim.ini" --trial 1 --distance 1 \
      --survey-ply --out-dir "$out/exp$e/survey" > "$out/exp$e/survey.log" 2>&1 \
    || { cat "$out/exp$e/survey.log"; exit 1; }
  cls=(); [ "$e" = 3 ] && cls=(--classes "$root/maps/exp3/course.txt")
  # the grid of the simulator's survey, so both maps cover the same cells
  b=$(awk '$1=="bounds"{print $2","$3","$4","$5}' "$root/maps/exp$e/course.txt")
  "$bin/haptic-mapgen" --cloud "$out/exp$e/survey/survey.ply" --resolution 0.02 --bounds "$b" \
      "${cls[@]}" --out-dir "$out/exp$e/mapgen" 2>/dev/null | tee "$out/exp$e/mapgen.log" | grep -E "points from|^Grid"
  # the same maps in the binary tiled format
  "$bin/haptic-mapgen" --cloud "$out/exp$e/survey/survey.ply" --resolution 0.02 --bounds "$b" \
      "${cls[@]}" --format hmap --out-dir "$out/exp$e/hmap" > "$out/exp$e/hmap.log" 2>&1
done
echo "survey and maps: $(( $(date +%s) - t0 )) s"

run() {  # run EXP SEED: simulate trial 1, localize against both map sets
  local e="$1" s="$2" d="$out/exp$1/seed$2" ms ini v
  "$bin/haptic-simulate" --config "$root/config_ini/exp${e}_sim.ini" --trial 1 --seed "$s" \
      --out-dir "$d/sim" > "$d.sim.log" 2>&1
  local rawlog="$d/sim/run.rawlog" variants=(hlg)
  if [ "$e" = 3 ]; then
    "$bin/terrain-classify" --threads 1 -m "$model" -i "$rawlog" -o "$d/classified.rawlog" > /dev/null 2>&1
    rawlog="$d/classified.rawlog"; variants=(hlg hlgc)
  fi
  for v in "${variants[@]}"; do
    ini="$root/config_ini/exp${e}_$v.ini"
    local x=(); [ "$v" = hlgc ] && x=(--set TerrainClassifier.model=none)
    for m in sim mapgen hmap; do
      local mi="$d/sim/map_class.ini"; [ "$e" = 1 ] && mi="$d/sim/map_elevation.ini"
      [ "$m" != sim ] && mi="$out/exp$e/$m/maps.ini"
      if [ "$m" = hmap ]; then
        # a .hmap holds its grid: the maps ini with the localizer's likelihood sections
        awk 'FNR == 1 { f++; keep = 0 } /^\[/ { keep = (f == 1) ? ($0 !~ /ikelihoodOpts\]/) : ($0 ~ /^\[MAPS_.*ikelihoodOpts\]/) }
             keep' "$mi" "$ini" | sed "s|^file *= *|file = $out/exp$e/hmap/|" > "$d/$v.hmap.ini"
        ms=(--maps-ini "$d/$v.hmap.ini")
      else
        mapfile -t ms < <(map_sets "$mi")
      fi
      "$bin/haptic-localize" -q --threads 1 --seed "$s" --config "$ini" --rawlog "$rawlog" \
          "${ms[@]}" "${x[@]}" --out-dir "$d/$v.$m" > "$d/$v.$m.log" 2>&1
      echo "$e $v $s $m $(json_get "$d/$v.$m/ate.json" estimate ate)" >> "$d/result"
    done
  done
  echo "done: Experiment $e, seed $s"
}
export -f run json_get map_sets; export out bin model root
for e in 1 3; do for s in $seeds; do mkdir -p "$out/exp$e/seed$s"; echo "$e $s"; done; done |
  xargs -P "$jobs" -n 2 bash -c 'set -euo pipefail; run "$@"' _
echo
echo "Trial 1, ATE [m] against the simulator's survey maps and against haptic-mapgen's from survey.ply"
echo "(PNG maps; and the same as .hmap, tiled):"
printf "%-12s %-6s %-8s %-10s %-10s %-24s %-10s\n" Experiment filter seed "sim maps" "mapgen" "" "hmap"
cat "$out"/exp*/seed*/result | sort -k1,1n -k2,2 -k3,3n | awk '
  { k = $1 " " $2 " " $3; a[k, $4] = $5; if (!(k in seen)) { seen[k] = 1; keys[++n] = k } }
  END { for (i = 1; i <= n; i++) { split(keys[i], f, " "); s = a[keys[i], "sim"]; m = a[keys[i], "mapgen"]; h = a[keys[i], "hmap"]
          printf "%-12s %-6s %-8s %-10.3f %-10.3f (%+.1f %%, %+.1f cm)   %-10.3f\n", f[1], f[2], f[3], s, m, 100 * (m / s - 1), 100 * (m - s), h
          d[f[1] " " f[2]] += m - s; r[f[1] " " f[2]] += m / s - 1; c[f[1] " " f[2]]++; hd[f[1] " " f[2]] += h - m }
        for (g in c) printf "mean %-8s: %+.1f %% (%+.2f cm); hmap - mapgen %+.2f cm\n", g, 100 * r[g] / c[g], 100 * d[g] / c[g], 100 * hd[g] / c[g] }'
echo "Finished in $(( $(date +%s) - t0 )) s."
