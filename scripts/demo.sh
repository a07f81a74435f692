#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The main job: installs missing packages, builds, and runs the paper's three experiments
# over several seeds for each simulation preset (realistic, the default robot, and ideal),
# then prints one table per experiment and preset: mean ± std over the seeds and the worst
# seed, with the paper's numbers and its claims checked.
#   Experiment 1 (Table 1): five trials, HL-G.
#   Experiment 2 (Fig. 7): 3D probing, 10 seeds.
#   Experiment 3 (Table 2): three trials; HL-G, HL-GC (soft and argmax), HL-C; every touchdown
#   classified once by the network (terrain-classify), the same classes for every variant.
#   scripts/demo.sh [--seeds "1 2 3 4 5"] [--quick] [--presets "realistic ideal"] [--jobs N]
#                   [--out DIR] [--particles N] [--set Section.key=value ...]
#                   [--sim-set Section.key=value ...] [--retrain] [--only 1|2|3]
#   --quick: seed 1 only (Experiment 2 too); --jobs: runs at a time (default: cores);
#   --set goes to haptic-localize, e.g. --set MotionModel.vertical=sampled;
#   --sim-set to haptic-simulate, e.g. --sim-set Robot.kin_jitter=0.01;
#   --retrain trains the terrain classifier again (~25 min) instead of using models/;
#   --reuse localizes again the runs already simulated (and classified) in OUT, e.g. to
#   compare a filter setting (--set) on the same runs, without simulating them again.
#   The tables are also written as Markdown to OUT/results_<preset>.md.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seeds="1 2 3 4 5"; presets="realistic ideal"; jobs="$(nproc)"; out="$root/out"; particles=0
sets=(); simsets=(); retrain=0; only=0; quick=0; reuse=0; job=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --quick) quick=1; seeds="1"; shift ;;
    --presets) presets="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --particles) particles="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --sim-set) simsets+=(--set "$2"); shift 2 ;;
    --retrain) retrain=1; shift ;;
    --reuse) reuse=1; shift ;;
    --only) only="$2"; shift 2 ;;
    --model) model="$2"; shift 2 ;;                          # internal (the jobs)
    --job) job=("$2" "$3" "$4" "$5"); shift 5 ;;           # internal: EXP PRESET TRIAL SEED
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "demo.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
bin="$root/build/bin"
first_seed="${seeds%% *}"

source "$root/scripts/lib.sh"  # json_get, map_sets

# The relative cost of a run, for the time left: the trial's distance (from the sim ini), the
# classifier making an Experiment 3 metre about 7 times an Experiment 1 one.
job_weight() {  # job_weight EXP TRIAL
  [ "$1" = 2 ] && { echo 5; return; }
  awk -v sec="[Trial$2]" -v f="$([ "$1" = 3 ] && echo 7 || echo 1)" '
    /^\[/ { in_s = ($1 == sec); next }
    in_s && $1 == "distance" { print $3 * f; exit }' "$root/config_ini/exp$1_sim.ini"
}

# One run: simulate, localize, write DIR/result (key value lines). Plots for the first seed.
run_job() {
  local exp="$1" preset="$2" t="$3" s="$4" w; w=$(job_weight "$1" "$3")
  local d="$out/$preset/exp$exp/trial$t/seed$s" t0; t0=$(date +%s)
  local fresh=1
  [ "$reuse" = 1 ] && [ -f "$d/sim/run.rawlog" ] && { [ "$exp" != 3 ] || [ -f "$d/classified.rawlog" ]; } && fresh=0
  if [ "$fresh" = 1 ]; then rm -rf "$d"; mkdir -p "$d"
  else  # keep the simulation and the classes; new files for the rest (a hard-linked copy stays)
    find "$d" -mindepth 1 -maxdepth 1 ! -name sim ! -name sim.log ! -name classified.rawlog \
      ! -name classify.log -exec rm -rf {} +
  fi
  local loc=("$bin/haptic-localize" -q --seed "$s" --threads 1 "${sets[@]}")
  [ "$particles" -gt 0 ] && loc+=(--particles "$particles")
  local trialarg=(--trial "$t"); [ "$exp" = 2 ] && trialarg=()
  if [ "$fresh" = 1 ]; then
    "$bin/haptic-simulate" --config "$root/config_ini/exp${exp}_sim.ini" --preset "$preset" \
        "${trialarg[@]}" --seed "$s" --out-dir "$d/sim" "${simsets[@]}" > "$d/sim.log" 2>&1 \
      || { cat "$d/sim.log" >&2; return 1; }
  fi
  local r="$d/result" ms=()
  case "$exp" in
  1)
    mapfile -t ms < <(map_sets "$d/sim/map_elevation.ini")
    "${loc[@]}" --config "$root/config_ini/exp1_hlg.ini" --rawlog "$d/sim/run.rawlog" \
        "${ms[@]}" --out-dir "$d/hlg" > "$d/hlg.log" 2>&1 || { cat "$d/hlg.log" >&2; return 1; }
    { echo "dist $(json_get "$d/sim/sim_summary.json" distance distance)"
      echo "odo $(json_get "$d/hlg/ate.json" odometry ate)"
      echo "hlg $(json_get "$d/hlg/ate.json" estimate ate)"
      echo "course $(json_get "$d/hlg/ate.json" estimate@course ate)"; } > "$r"
    if [ "$s" = "$first_seed" ]; then
      "$bin/haptic-eval" --gt "$d/sim/ground_truth.tum" --est "$d/hlg/odometry.tum" \
          --est "$d/hlg/estimate.tum" --label TSIF-like --label HL-G --region -0.2,4.4,-0.9,0.9 \
          --plot-prefix "$d/plot" --title "Experiment 1, trial $t, seed $s ($preset)" > "$d/eval.log"
    fi ;;
  2)
    mapfile -t ms < <(map_sets "$d/sim/maps.ini")
    local snaps=(); [ "$s" = "$first_seed" ] && snaps=(--snapshots 0,5,29,-1)
    "${loc[@]}" --config "$root/config_ini/exp2_probing3d.ini" --rawlog "$d/sim/run.rawlog" \
        "${ms[@]}" "${snaps[@]}" --out-dir "$d/loc" > "$d/loc.log" 2>&1 \
      || { cat "$d/loc.log" >&2; return 1; }
    { for a in x y z norm; do echo "final_$a $(json_get "$d/loc/ate.json" final_error "$a")"; done
      echo "press $(grep '"target_error"' "$d/loc/ate.json" | sed -E 's/.*: ([-0-9.e]+).*/\1/')"
      echo "stdy_first $(awk -F, 'NR==2{print $5}' "$d/loc/probes.csv")"
      echo "stdy_last $(awk -F, 'END{print $5}' "$d/loc/probes.csv")"; } > "$r" ;;
  3)
    if [ "$fresh" = 1 ]; then
      "$bin/terrain-classify" --threads 1 -m "$model" -i "$d/sim/run.rawlog" \
          -o "$d/classified.rawlog" > "$d/classify.log" 2>&1 || { cat "$d/classify.log" >&2; return 1; }
    fi
    mapfile -t ms < <(map_sets "$d/sim/map_class.ini")
    local v name ini extra
    for v in "hlg:exp3_hlg.ini:" "hlgc:exp3_hlgc.ini:" \
             "hlgc_argmax:exp3_hlgc.ini:MAPS_terrainClassGridMap_00_classLikelihoodOpts.variant=argmax" \
             "hlc:exp3_hlc.ini:"; do
      IFS=: read -r name ini extra <<< "$v"
      local xs=(); [ -n "$extra" ] && xs=(--set "$extra")
      [ "$name" != hlg ] && xs+=(--set TerrainClassifier.model=none)
      "${loc[@]}" --config "$root/config_ini/$ini" --rawlog "$d/classified.rawlog" "${ms[@]}" \
          "${xs[@]}" --out-dir "$d/$name" > "$d/$name.log" 2>&1 || { cat "$d/$name.log" >&2; return 1; }
    done
    { echo "dist $(json_get "$d/sim/sim_summary.json" distance distance)"
      echo "odo $(json_get "$d/hlg/ate.json" odometry ate)"
      echo "hlg $(json_get "$d/hlg/ate.json" estimate ate)"
      echo "hlgc $(json_get "$d/hlgc/ate.json" estimate ate)"
      echo "argmax $(json_get "$d/hlgc_argmax/ate.json" estimate ate)"
      echo "hlc $(json_get "$d/hlc/ate.json" estimate ate)"
      echo "hlc_xy $(json_get "$d/hlc/ate.json" estimate ate_xy)"
      echo "agree $(grep '"class_agreement"' "$d/hlgc/ate.json" | sed -E 's/.*: ([-0-9.e]+).*/\1/')"
    } > "$r"
    if [ "$s" = "$first_seed" ]; then
      "$bin/haptic-eval" --gt "$d/sim/ground_truth.tum" --est "$d/hlgc/odometry.tum" \
          --est "$d/hlgc/estimate.tum" --label TSIF-like --label HL-GC \
          --class-map "$d/sim/map_class.ini" --plot-prefix "$d/fig12_13" \
          --title "Experiment 3, trial $t, seed $s ($preset)" > "$d/eval.log"
      "$bin/haptic-eval" --gt "$d/sim/ground_truth.tum" --est "$d/hlc/estimate.tum" \
          --est "$d/hlg/estimate.tum" --est "$d/hlgc/estimate.tum" --label HL-C --label HL-G \
          --label HL-GC --plot-prefix "$d/fig14" \
          --title "Experiment 3, trial $t, seed $s ($preset): HL-C / HL-G / HL-GC" >> "$d/eval.log"
    fi ;;
  esac
  # progress: runs done of the total, elapsed, time left at the rate so far (by cost weight)
  mkdir -p "$out/.done"; echo "$w" > "$out/.done/$exp.$preset.$t.$s"
  local n total el wd; n=$(find "$out/.done" -type f | wc -l); total=$(wc -l < "$out/.jobs")
  wd=$(cat "$out/.done"/* | awk '{s += $1} END{print s}'); el=$(( $(date +%s) - $(cat "$out/.t0") ))
  printf "[%d/%d] Experiment %s, %s, trial %s, seed %s: %d s; elapsed %d s, about %.0f s left\n" \
    "$n" "$total" "$exp" "$preset" "$t" "$s" $(( $(date +%s) - t0 )) "$el" \
    "$(awk -v e="$el" -v d="$wd" -v t="$(cat "$out/.weight")" 'BEGIN{print e * (t - d) / d}')"
}

if [ ${#job[@]} -gt 0 ]; then run_job "${job[@]}"; exit; fi

"$root/scripts/deps.sh"
"$root/scripts/build.sh"
t_start=$(date +%s)
model="${model:-$root/models/terrain_small/model.pt}"
if [ "$retrain" = 1 ] && { [ "$only" = 0 ] || [ "$only" = 3 ]; }; then
  echo "=== Terrain classifier: dataset (seed 1, no step from the runs) and 5-fold training ==="
  "$bin/haptic-simulate" --dataset 8773 --seed 1 --out-dir "$out/terrain/dataset" \
      --materials "$root/config_ini/materials.ini"
  "$bin/terrain-train" --config "$root/config_ini/terrain_small.ini" --dataset "$out/terrain/dataset" \
      --out-dir "$out/terrain/train" --seed 1 --jobs "$jobs" | grep -v "^fold .* started"
  model="$out/terrain/train/model.pt"
fi

exp2_seeds="$seeds"
[ "$quick" = 0 ] && exp2_seeds="$(seq -s ' ' "$first_seed" $((first_seed + 9)))"
mkdir -p "$out"; rm -rf "$out/.done"
joblist="$out/.jobs"; : > "$joblist"; : > "$out/.weights"
reuse_arg=(); [ "$reuse" = 1 ] && reuse_arg=(--reuse)
add() { printf '%q ' "$0" --job "$@" --out "$out" --particles "$particles" --model "$model" \
          "${reuse_arg[@]}" "${sets[@]}" "${simsets[@]/#--set/--sim-set}" >> "$joblist"; echo >> "$joblist"
        job_weight "$1" "$3" >> "$out/.weights"; }
# longest runs first, so the last ones to finish are short
for p in $presets; do
  if [ "$only" = 0 ] || [ "$only" = 3 ]; then for t in 2 1 3; do for s in $seeds; do add 3 "$p" "$t" "$s"; done; done; fi
  if [ "$only" = 0 ] || [ "$only" = 1 ]; then for t in 5 2 4 1 3; do for s in $seeds; do add 1 "$p" "$t" "$s"; done; done; fi
  if [ "$only" = 0 ] || [ "$only" = 2 ]; then for s in $exp2_seeds; do add 2 "$p" 1 "$s"; done; fi
done
awk '{s += $1} END{print s}' "$out/.weights" > "$out/.weight"; date +%s > "$out/.t0"
echo "=== $(wc -l < "$joblist") runs, $jobs at a time: presets $presets; seeds $seeds (Experiment 2: $exp2_seeds) ==="
xargs -P "$jobs" -d '\n' -n 1 bash -c < "$joblist"

# ---------------------------------------------------------------------------------------
# Tables. stat PRESET EXP TRIAL KEY [SCALE] [FORMAT]: "mean ± std (worst, seed)" over the
# seeds' result files;
# worst = largest (errors) or, with KEY prefixed by '-', smallest (improvements).
stat() {  # stat PRESET EXP TRIAL KEY [SCALE] [FORMAT]
  local dirs=("$out/$1/exp$2/trial$3"/seed*) key="$4" scale="${5:-1}" fmt="${6:-%.3f}"
  local lo=0; [ "${key#-}" != "$key" ] && { lo=1; key="${key#-}"; }
  for dd in "${dirs[@]}"; do echo "${dd##*seed} $(awk -v k="$key" '$1==k{print $2}' "$dd/result")"; done |
    awk -v lo="$lo" -v sc="$scale" -v f="$fmt" '
      { n++; v = $2 * sc; s += v; q += v * v; if (n == 1 || (lo ? v < w : v > w)) { w = v; ws = $1 } }
      END { m = s / n; sd = n > 1 ? sqrt((q - n * m * m) / (n - 1)) : 0; if (sd != sd) sd = 0
            printf f " ± " f " (" f ", s%s)", m, sd, w, ws }'
}
# improvement 100 (1 - a/b) per seed, written into each result file as key "imp_<a>_<b>"
improvements() {  # improvements PRESET EXP TRIAL A B
  local dd
  for dd in "$out/$1/exp$2/trial$3"/seed*; do
    awk -v a="$4" -v b="$5" -v key="imp_$4_$5" '$1==a{x=$2} $1==b{y=$2} $1!=key{print}
      END{printf "%s %.4f\n", key, 100*(1-x/y)}' "$dd/result" > "$dd/result.tmp"
    mv "$dd/result.tmp" "$dd/result"
  done
}
# claim LABEL PRESET EXP "TRIALS" KEY OP LIMIT: does KEY OP LIMIT (OP: le or ge) hold on
# each trial's mean over the seeds, and on how many single runs?
claim() {
  local label="$1" p="$2" e="$3" trials="$4" key="$5" op="$6" lim="$7" t dd
  for t in $trials; do for dd in "$out/$p/exp$e/trial$t"/seed*; do
    awk -v t="$t" -v k="$key" '$1==k{print t, $2}' "$dd/result"; done; done |
  awk -v label="$label" -v op="$op" -v lim="$lim" '
    function ok(v) { return op == "le" ? v <= lim : v >= lim }
    { n++; good += ok($2); s[$1] += $2; c[$1]++ }
    END {
      nt = 0; gt = 0; bad = ""
      for (t in s) { nt++; m = s[t] / c[t]; if (ok(m)) gt++; else bad = bad sprintf(" trial %s: %.3g;", t, m) }
      verdict = (gt == nt && good == n) ? "holds" : "**FAILS**"
      printf "- %s: %s (trial means: %d of %d hold;%s single runs: %d of %d)\n", label, verdict, gt, nt, bad, good, n
    }'
}

paper1=( "" "66.42 0.63 0.13" "145.31 2.57 0.40" "55.67 0.52 0.19" "68.71 0.65 0.32" "172.65 2.00 0.61" )
paper3=( "" "191 0.23 0.14" "331 0.25 0.11" "193 0.21 0.18" )
for p in $presets; do
  md="$out/results_$p.md"
  {
  if [ "$only" = 0 ] || [ "$only" = 1 ]; then
    echo; echo "### Experiment 1 (Table 1), preset $p: ATE [m], mean ± std (worst, seed) over seeds $seeds"
    echo
    echo "| Trial | Dist. [m] | Odometry (paper) | HL-G (paper) | HL-G on the course | HL-G better than odometry [%] |"
    echo "|---|---|---|---|---|---|"
    for t in 1 2 3 4 5; do
      read -r pd po ph <<< "${paper1[$t]}"
      improvements "$p" 1 "$t" hlg odo
      echo "| $t | $(stat "$p" 1 "$t" dist 1 %.1f | sed 's/ ±.*//') ($pd) | $(stat "$p" 1 "$t" odo) ($po) | $(stat "$p" 1 "$t" hlg) ($ph) | $(stat "$p" 1 "$t" course) | $(stat "$p" 1 "$t" -imp_hlg_odo 1 %.0f) |"
    done
    echo
    claim "paper: HL-G at least 50 % better than odometry" "$p" 1 "1 2 3 4 5" imp_hlg_odo ge 50
    claim "paper: HL-G within 8 cm over the course" "$p" 1 "1 2 3 4 5" course le 0.08
  fi
  if [ "$only" = 0 ] || [ "$only" = 2 ]; then
    echo; echo "### Experiment 2 (Fig. 7), preset $p: mean ± std (worst, seed) over seeds $exp2_seeds"
    echo
    echo "| final error x [cm] | y [cm] | z [cm] | norm [cm] (paper 8.5) | press error [cm] | std y after the first / last probe [cm] |"
    echo "|---|---|---|---|---|---|"
    echo "| $(stat "$p" 2 1 final_x 100 %.1f | sed 's/ (.*//') | $(stat "$p" 2 1 final_y 100 %.1f | sed 's/ (.*//') | $(stat "$p" 2 1 final_z 100 %.1f | sed 's/ (.*//') | $(stat "$p" 2 1 final_norm 100 %.1f) | $(stat "$p" 2 1 press 100 %.1f) | $(stat "$p" 2 1 stdy_first 100 %.1f | sed 's/ (.*//') / $(stat "$p" 2 1 stdy_last 100 %.1f | sed 's/ (.*//') |"
    echo
    claim "paper: final error within 5 cm" "$p" 2 1 final_norm le 0.05
    claim "the press lands within 5 cm of the button" "$p" 2 1 press le 0.05
  fi
  if [ "$only" = 0 ] || [ "$only" = 3 ]; then
    echo; echo "### Experiment 3 (Table 2), preset $p: ATE [m], mean ± std (worst, seed) over seeds $seeds"
    echo
    echo "| Trial | Odometry | HL-G (paper) | HL-GC soft (paper) | HL-GC argmax | HL-C | HL-C x-y | HL-GC soft / argmax better than HL-G [%] | classes agreeing with the map [%] |"
    echo "|---|---|---|---|---|---|---|---|---|"
    for t in 1 2 3; do
      read -r pd pg pgc <<< "${paper3[$t]}"
      improvements "$p" 3 "$t" hlgc hlg; improvements "$p" 3 "$t" argmax hlg
      echo "| $t | $(stat "$p" 3 "$t" odo) | $(stat "$p" 3 "$t" hlg) ($pg) | $(stat "$p" 3 "$t" hlgc) ($pgc) | $(stat "$p" 3 "$t" argmax) | $(stat "$p" 3 "$t" hlc) | $(stat "$p" 3 "$t" hlc_xy) | $(stat "$p" 3 "$t" -imp_hlgc_hlg 1 %.0f) / $(stat "$p" 3 "$t" -imp_argmax_hlg 1 %.0f) | $(stat "$p" 3 "$t" -agree 100 %.1f | sed 's/ (.*//') |"
    done
    echo
    claim "paper: HL-GC within 0.10 m" "$p" 3 "1 2 3" hlgc le 0.10
    claim "paper: HL-GC at least 14 % better than HL-G" "$p" 3 "1 2 3" imp_hlgc_hlg ge 14
  fi
  } > "$md"
  cat "$md"
done
echo
echo "Per-run outputs: $out/<preset>/exp<N>/trial<T>/seed<S>/ (result, logs, ate.json, stats.csv);"
echo "plots of the first seed: exp1/trial*/seed$first_seed/plot_*.png, exp2/trial1/seed$first_seed/loc/snapshot_*.png,"
echo "exp3/trial*/seed$first_seed/fig12_13_*.png and fig14_*.png; the tables: $out/results_<preset>.md"
echo "Demo finished in $(( $(date +%s) - t_start )) s (after the build)."
