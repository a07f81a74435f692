#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The main job: installs missing packages, builds, simulates the paper's Experiment 1
# (five trials of Table 1), localizes each with HL-G, prints the Table 1 layout with the
# paper's numbers beside ours, and writes the plots; then Experiment 2 (3D probing) over
# 10 seeds with particle snapshots.
#   scripts/demo.sh [--seed S] [--out DIR] [--particles N] [--set Section.key=value ...]
#                   [--sim-set Section.key=value ...]
#   (--set goes to haptic-localize, e.g. --set MotionModel.vertical=sampled;
#    --sim-set to haptic-simulate, e.g. --sim-set Robot.kin_noise=0.01)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seed=1; out="$root/out"; particles=0; sets=(); simsets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seed) seed="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --particles) particles="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --sim-set) simsets+=(--set "$2"); shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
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

# ---------------------------------------------------------------------------------------
# Experiment 2 (paper Sec. 6.3, Fig. 7): 3D probing, 10 seeds.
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

echo
echo "Plots (x, y, z, yaw vs time; top view; error vs time): $out/exp1/trial*/plot_*.png"
echo "Per-step filter statistics: $out/exp1/trial*/hlg/stats.csv"
echo "Demo finished in $(( $(date +%s) - t0 )) s (after the build)."
