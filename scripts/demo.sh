#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The main job: installs missing packages, builds, simulates the paper's Experiment 1
# (five trials of Table 1), localizes each with HL-G, prints the Table 1 layout with the
# paper's numbers beside ours, and writes the plots; then Experiment 2 (3D probing) over
# 10 seeds with particle snapshots; then Experiment 3 (terrain classes, Table 2) with
# HL-G, HL-GC (argmax and soft) and HL-C, classifying every touchdown with the network.
#   scripts/demo.sh [--seed S] [--out DIR] [--particles N] [--set Section.key=value ...]
#                   [--sim-set Section.key=value ...] [--retrain] [--only 1|2|3]
#   (--set goes to haptic-localize, e.g. --set MotionModel.vertical=sampled;
#    --sim-set to haptic-simulate, e.g. --sim-set Robot.kin_noise=0.01;
#    --retrain trains the terrain classifier again (~25 min) instead of models/;
#    --only N runs one experiment)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seed=1; out="$root/out"; particles=0; sets=(); simsets=(); retrain=0; only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --seed) seed="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --particles) particles="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --sim-set) simsets+=(--set "$2"); shift 2 ;;
    --retrain) retrain=1; shift ;;
    --only) only="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "demo.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
"$root/scripts/deps.sh"
"$root/scripts/build.sh"
bin="$root/build/bin"
t0=$(date +%s)

# Paper, Table 1: distance [m], time [s], TSIF ATE [m], HL-G ATE [m]
paper=( "" "66.42 525 0.63 0.13" "145.31 1097 2.57 0.40" "55.67 557 0.52 0.19" "68.71 604 0.65 0.32" "172.65 1606 2.00 0.61" )

json_get() {  # json_get FILE KEY FIELD  (flat files written by haptic-mcl)
  local line
  line=$(grep "\"$2\"" "$1" | head -n1)
  if [ -n "$3" ]; then echo "$line" | sed -E "s/.*\"$3\": ([-0-9.e]+).*/\1/"; else echo "$line"; fi
}

pargs=()
[ "$particles" -gt 0 ] && pargs=(--particles "$particles")
if [ "$only" = 0 ] || [ "$only" = 1 ]; then
for t in 1 2 3 4 5; do
  d="$out/exp1/trial$t"
  echo "=== Experiment 1, trial $t (seed $seed) ==="
  mkdir -p "$d"
  "$bin/haptic-simulate" --config "$root/config_ini/exp1_sim.ini" --trial "$t" --seed "$seed" \
      --out-dir "$d/sim" "${simsets[@]}" > "$d.sim.log" 2>&1 || { cat "$d.sim.log"; exit 1; }
  grep "^Simulated" "$d.sim.log"
  "$bin/haptic-localize" --config "$root/config_ini/exp1_hlg.ini" --rawlog "$d/sim/run.rawlog" \
      --maps-ini "$d/sim/map_elevation.ini" --seed "$seed" --out-dir "$d/hlg" "${pargs[@]}" "${sets[@]}" \
      > "$d.loc.log" || { cat "$d.loc.log"; exit 1; }
  grep -E "^Done|  (estimate|odometry) " "$d.loc.log"
  "$bin/haptic-eval" --gt "$d/sim/ground_truth.tum" --est "$d/hlg/odometry.tum" \
      --est "$d/hlg/estimate.tum" --label TSIF-like --label HL-G --region -0.2,4.4,-0.9,0.9 \
      --plot-prefix "$d/plot" --title "Experiment 1, trial $t" > "$d.eval.log"
done

echo
echo "Experiment 1 (paper Table 1): mean ATE [m], ours (paper). Seed $seed. ${sets[*]} ${simsets[*]}"
printf "%-5s %-17s %-15s %-15s %-15s %-12s\n" "Trial" "Dist. [m]" "Time [s]" "Odometry" "HL-G" "HL-G course"
for t in 1 2 3 4 5; do
  d="$out/exp1/trial$t"
  read -r pd pt po ph <<< "${paper[$t]}"
  dist=$(json_get "$d/sim/sim_summary.json" distance distance)
  dur=$(json_get "$d/sim/sim_summary.json" duration duration)
  odo=$(json_get "$d/hlg/ate.json" odometry ate)
  est=$(json_get "$d/hlg/ate.json" estimate ate)
  crs=$(json_get "$d/hlg/ate.json" "estimate@course" ate)
  printf "%-5s %-17s %-15s %-15s %-15s %-12s\n" "$t" \
    "$(printf '%.2f (%s)' "$dist" "$pd")" "$(printf '%.0f (%s)' "$dur" "$pt")" \
    "$(printf '%.2f (%s)' "$odo" "$po")" "$(printf '%.2f (%s)' "$est" "$ph")" \
    "$(printf '%.3f' "$crs")"
done
echo "Improvement of HL-G over odometry, per trial: paper 50-85 %."
for t in 1 2 3 4 5; do
  d="$out/exp1/trial$t"
  odo=$(json_get "$d/hlg/ate.json" odometry ate); est=$(json_get "$d/hlg/ate.json" estimate ate)
  awk -v t="$t" -v o="$odo" -v e="$est" 'BEGIN{printf "  trial %d: %.0f %%\n", t, 100*(1-e/o)}'
done

echo "Plots (x, y, z, yaw vs time; top view; error vs time): $out/exp1/trial*/plot_*.png"
echo "Per-step filter statistics: $out/exp1/trial*/hlg/stats.csv"
fi

# ---------------------------------------------------------------------------------------
# Experiment 2 (paper Sec. 6.3, Fig. 7): 3D probing, 10 seeds.
if [ "$only" = 0 ] || [ "$only" = 2 ]; then
echo
echo "=== Experiment 2: 3D haptic probing, seeds $seed..$((seed + 9)) ==="
printf "%-5s %-30s %-10s %-10s %-18s\n" "Seed" "Final error x, y, z [cm]" "norm [cm]" "press [cm]" "std y first/last probe [cm]"
n_ok=0; sum_norm=0
for s in $(seq "$seed" $((seed + 9))); do
  d="$out/exp2/seed$s"
  mkdir -p "$d"
  "$bin/haptic-simulate" --config "$root/config_ini/exp2_sim.ini" --seed "$s" --out-dir "$d/sim" \
      "${simsets[@]}" > "$d.sim.log" 2>&1 || { cat "$d.sim.log"; exit 1; }
  snaps=""; [ "$s" = "$seed" ] && snaps="--snapshots 0,5,29,-1"
  "$bin/haptic-localize" --config "$root/config_ini/exp2_probing3d.ini" --rawlog "$d/sim/run.rawlog" \
      --maps-ini "$d/sim/maps.ini" --seed "$s" --out-dir "$d/loc" -q $snaps "${sets[@]}" \
      > "$d.loc.log" 2>&1 || { cat "$d.loc.log"; exit 1; }
  fx=$(json_get "$d/loc/ate.json" final_error x); fy=$(json_get "$d/loc/ate.json" final_error y)
  fz=$(json_get "$d/loc/ate.json" final_error z); fn=$(json_get "$d/loc/ate.json" final_error norm)
  pe=$(grep '"target_error"' "$d/loc/ate.json" | sed -E 's/.*: ([-0-9.e]+).*/\1/')
  sy0=$(awk -F, 'NR==2{print $5}' "$d/loc/probes.csv"); sy1=$(awk -F, 'END{print $5}' "$d/loc/probes.csv")
  awk -v s="$s" -v x="$fx" -v y="$fy" -v z="$fz" -v n="$fn" -v p="$pe" -v a="$sy0" -v b="$sy1" \
    'BEGIN{printf "%-5s %-30s %-10.1f %-10.1f %.1f / %.1f\n", s, sprintf("%.1f, %.1f, %.1f", 100*x, 100*y, 100*z), 100*n, 100*p, 100*a, 100*b}'
  n_ok=$(awk -v p="$pe" -v k="$n_ok" 'BEGIN{print k + (p <= 0.05)}')
  sum_norm=$(awk -v a="$sum_norm" -v n="$fn" 'BEGIN{print a + n}')
done
awk -v s="$sum_norm" -v k="$n_ok" 'BEGIN{printf "Mean final error %.1f cm (paper: 8.5 cm, [7.7, -3.7, -0.2]); press within 5 cm on %d of 10 seeds.\n", 10*s, k}'
echo "Particle snapshots (paper Fig. 7, bottom row): $out/exp2/seed$seed/loc/snapshot_*.png"
echo "Spread after each probe: $out/exp2/seed*/loc/probes.csv"
fi

# ---------------------------------------------------------------------------------------
# Experiment 3 (paper Sec. 6.4, Table 2, Figs. 12-14): terrain classes, three trials.
if [ "$only" = 0 ] || [ "$only" = 3 ]; then
model="$root/models/terrain_small/model.pt"
if [ "$retrain" = 1 ]; then
  echo; echo "=== Terrain classifier: dataset (seed 1, no step from the runs) and 5-fold training ==="
  "$bin/haptic-simulate" --dataset 8773 --seed 1 --out-dir "$out/terrain/dataset" \
      --materials "$root/config_ini/materials.ini"
  "$bin/terrain-train" --config "$root/config_ini/terrain_small.ini" --dataset "$out/terrain/dataset" \
      --out-dir "$out/terrain/train" --seed 1 | grep -v "^fold .* started"
  model="$out/terrain/train/model.pt"
fi
cargs=(--set "TerrainClassifier.model=$model")
# Paper, Table 2: distance [m], time [s], HL-G ATE [m], HL-GC ATE [m]
paper3=( "" "191 1114 0.23 0.14" "331 1850 0.25 0.11" "193 1090 0.21 0.18" )
variants=( "hlg:exp3_hlg.ini:" "hlgc:exp3_hlgc.ini:" \
           "hlgc_argmax:exp3_hlgc.ini:MAPS_terrainClassGridMap_00_classLikelihoodOpts.variant=argmax" \
           "hlc:exp3_hlc.ini:" )
for t in 1 2 3; do
  d="$out/exp3/trial$t"
  echo; echo "=== Experiment 3, trial $t (seed $seed) ==="
  mkdir -p "$d"
  "$bin/haptic-simulate" --config "$root/config_ini/exp3_sim.ini" --trial "$t" --seed "$seed" \
      --out-dir "$d/sim" "${simsets[@]}" > "$d.sim.log" 2>&1 || { cat "$d.sim.log"; exit 1; }
  grep "^Simulated" "$d.sim.log"
  for v in "${variants[@]}"; do
    IFS=: read -r name ini extra <<< "$v"
    xs=(); [ -n "$extra" ] && xs=(--set "$extra")
    [ "$name" != hlg ] && xs+=("${cargs[@]}")  # HL-G runs no classifier
    "$bin/haptic-localize" --config "$root/config_ini/$ini" --rawlog "$d/sim/run.rawlog" \
        --seed "$seed" --out-dir "$d/$name" -q "${pargs[@]}" "${xs[@]}" "${sets[@]}" \
        > "$d.$name.log" 2>&1 || { cat "$d.$name.log"; exit 1; }
    echo "  $name: $(grep -E '^  estimate ' "$d.$name.log" | head -n1 | sed -E 's/ +/ /g')"
  done
  grep -E "^Terrain class estimates" "$d.hlgc.log" | sed 's/^/  /'
  # Fig. 12: top view over the class map; Fig. 13: per axis; Fig. 14: HL-C / HL-G / HL-GC
  "$bin/haptic-eval" --gt "$d/sim/ground_truth.tum" --est "$d/hlgc/odometry.tum" \
      --est "$d/hlgc/estimate.tum" --label TSIF-like --label HL-GC --class-map "$d/sim/map_class.ini" \
      --plot-prefix "$d/fig12_13" --title "Experiment 3, trial $t" > "$d.eval.log"
  "$bin/haptic-eval" --gt "$d/sim/ground_truth.tum" --est "$d/hlc/estimate.tum" \
      --est "$d/hlg/estimate.tum" --est "$d/hlgc/estimate.tum" --label HL-C --label HL-G \
      --label HL-GC --plot-prefix "$d/fig14" --title "Experiment 3, trial $t: HL-C / HL-G / HL-GC" \
      >> "$d.eval.log"
done

echo
echo "Experiment 3 (paper Table 2): mean ATE [m], ours (paper). Seed $seed. ${sets[*]} ${simsets[*]}"
printf "%-5s %-12s %-13s %-10s %-13s %-13s %-12s %-10s %-10s\n" "Trial" "Dist. [m]" "Time [s]" \
  "Odometry" "HL-G" "HL-GC" "HL-GC argmax" "HL-C" "HL-C xy"
for t in 1 2 3; do
  d="$out/exp3/trial$t"
  read -r pd pt pg pgc <<< "${paper3[$t]}"
  dist=$(json_get "$d/sim/sim_summary.json" distance distance)
  dur=$(json_get "$d/sim/sim_summary.json" duration duration)
  odo=$(json_get "$d/hlg/ate.json" odometry ate)
  g=$(json_get "$d/hlg/ate.json" estimate ate); gc=$(json_get "$d/hlgc/ate.json" estimate ate)
  gs=$(json_get "$d/hlgc_argmax/ate.json" estimate ate); c=$(json_get "$d/hlc/ate.json" estimate ate)
  cxy=$(json_get "$d/hlc/ate.json" estimate ate_xy)
  printf "%-5s %-12s %-13s %-10s %-13s %-13s %-12s %-10s %-10s\n" "$t" \
    "$(printf '%.0f (%s)' "$dist" "$pd")" "$(printf '%.0f (%s)' "$dur" "$pt")" \
    "$(printf '%.2f' "$odo")" "$(printf '%.2f (%s)' "$g" "$pg")" "$(printf '%.2f (%s)' "$gc" "$pgc")" \
    "$(printf '%.2f' "$gs")" "$(printf '%.2f' "$c")" "$(printf '%.2f' "$cxy")"
done
echo "HL-GC below HL-G, per trial (paper 14-56 %, argmax); HL-C: paper 0.63 m on trial 1 (x-y bounded, z drifts)."
for t in 1 2 3; do
  d="$out/exp3/trial$t"
  g=$(json_get "$d/hlg/ate.json" estimate ate); gc=$(json_get "$d/hlgc/ate.json" estimate ate)
  gs=$(json_get "$d/hlgc_argmax/ate.json" estimate ate)
  awk -v t="$t" -v g="$g" -v c="$gc" -v s="$gs" 'BEGIN{printf "  trial %d: soft (default) %.0f %%, argmax %.0f %%\n", t, 100*(1-c/g), 100*(1-s/g)}'
done
echo "Plots: $out/exp3/trial*/fig12_13_top.png (Fig. 12), fig12_13_xyz_yaw.png (Fig. 13), fig14_xyz_yaw.png + fig14_error.png (Fig. 14)"
fi

echo
echo "Demo finished in $(( $(date +%s) - t0 )) s (after the build)."
