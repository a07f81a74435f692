#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Global localization, kidnapping recovery and the cost of recovery on normal runs, over
# several seeds (doc/results.md, "Lost and found"):
#  global: Experiment 3 trial 1, 60 m, started uniform over the map (config_ini/exp3_global.ini,
#          HL-GC with KLD) and the same with HL-G; the step from which the x-y error stays
#          under 20 cm, and the particle count over time;
#  kidnap: Experiment 3 trial 1 carried at step 400 by (1.0 m, 0.5 m, 30 deg), HL-GC with and
#          without recovery: the step from which the error stays under 20 cm again;
#  normal: Experiments 1 and 3, trial 1, recovery on against off: mean ATE of each.
#   scripts/lost_found.sh [--seeds "1 2 3 4 5"] [--only global|kidnap|normal] [--out DIR] [--jobs N]
#   --tables: print the tables again from the runs already in --out (nothing is run)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seeds="1 2 3 4 5"; out="$root/out/lost_found"; jobs="$(nproc)"; only=""; tables=0
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --tables) tables=1; shift ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "lost_found.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case "$only" in ""|global|kidnap|normal) ;; *) echo "lost_found.sh: --only global|kidnap|normal" >&2; exit 2 ;; esac
bin="$root/build/bin"
model="$root/models/terrain_small/model.pt"
mkdir -p "$out"
t0=$(date +%s)
want() { [ -z "$only" ] || [ "$only" = "$1" ]; }

# sim NAME EXP SEED [haptic-simulate args...]: the run, classified for Experiment 3
sim() {
  local d="$out/$1/seed$3" e="$2" s="$3"; shift 3
  mkdir -p "$d"
  "$bin/haptic-simulate" --config "$root/config_ini/exp${e}_sim.ini" --trial 1 --seed "$s" \
      "$@" --out-dir "$d/sim" > "$d/sim.log" 2>&1 || { cat "$d/sim.log"; exit 1; }
  if [ "$e" = 3 ]; then
    "$bin/terrain-classify" --threads 1 -m "$model" -i "$d/sim/run.rawlog" -o "$d/classified.rawlog" \
        > "$d/classify.log" 2>&1 || { cat "$d/classify.log"; exit 1; }
  fi
}
# loc DIR INI VARIANT [haptic-localize args...]
loc() {
  local d="$1" ini="$2" v="$3"; shift 3
  local r="$d/sim/run.rawlog"; [ -f "$d/classified.rawlog" ] && r="$d/classified.rawlog"
  local x=(); [ -f "$d/classified.rawlog" ] && x=(--set TerrainClassifier.model=none)
  "$bin/haptic-localize" -q --config "$root/config_ini/$ini" --rawlog "$r" "${x[@]}" "$@" \
      --out-dir "$d/$v" > "$d/$v.log" 2>&1 || { cat "$d/$v.log"; exit 1; }
}
export -f sim loc; export out bin root model

# track DIR VARIANT FROM [REFERENCE]: from step FROM on, the x-y error of estimate.tum against
# the ground truth: "under": the first step from which it stays under 0.2 m for 50 steps;
# "stays": the first from which it stays under 0.2 m to the end; "excursions": the steps
# at or over 0.2 m from "under" on, and REFERENCE's (the same run started at the true pose)
# over the same steps; "joins": the first step from which the estimate stays within 0.2 m of
# REFERENCE's to the end (the filter has become the tracker started at the truth), and the
# largest distance between them from there; then the mean error from "under" on, the particle counts at a few steps (from FROM) and
# the number of steps that injected particles ("-": never)
track() {
  python3 - "$1" "$2" "$3" "${4:-}" <<'EOF'
import csv, math, sys
d, v, start, ref = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
def tum(f):
    return [tuple(map(float, l.split()[:3])) for l in open(f) if l.strip() and l[0] != '#']
est, gt = tum(d + '/' + v + '/estimate.tum'), tum(d + '/' + v + '/ground_truth.tum')
err = [math.hypot(e[1] - g[1], e[2] - g[2]) for e, g in zip(est, gt)]
def first(ok, hold):
    for i in range(start, len(err)):
        if all(ok(j) for j in range(i, min(len(err), i + hold))): return i
    return None
under = first(lambda j: err[j] < 0.2, 50)
stays = first(lambda j: err[j] < 0.2, len(err))
exc, joins = 'n/a', ''
if ref:
    r = tum(d + '/' + ref + '/estimate.tum')
    if under is not None:
        eref = [math.hypot(e[1] - g[1], e[2] - g[2]) for e, g in zip(r, gt)]
        exc = '%d/%d' % (sum(e >= 0.2 for e in err[under:]), sum(e >= 0.2 for e in eref[under:]))
    dref = [math.hypot(e[1] - q[1], e[2] - q[2]) for e, q in zip(est, r)]
    j = next((i for i in range(start, len(dref)) if max(dref[i:]) < 0.2), None)
    joins = ' -' if j is None else ' %d(%.2f)' % (j - start, max(dref[j:]))
rows = list(csv.DictReader(open(d + '/' + v + '/stats.csv')))
n = [int(r['particles']) for r in rows]
inj = sum(int(r['injected']) > 0 for r in rows)
at = [start + s for s in (0, 1, 2, 5, 10, 20, 40, 80) if start + s < len(n)]
f = lambda k: '-' if k is None else str(k - start)
after = err[under:] if under is not None else []
print('%s %s %s%s %s %s %s %d' % (f(under), f(stays), exc, joins,
      '%.3f' % (sum(after) / len(after)) if after else '-',
      ','.join(str(n[s]) for s in at), min(n[under:]) if under is not None else '-', inj))
EOF
}

if want global; then
  echo "== global localization: Experiment 3 trial 1, 60 m, uniform start (seeds: $seeds)"
  [ "$tables" = 1 ] || printf '%s\n' $seeds | xargs -P "$jobs" -I{} bash -c 'sim global 3 {} --distance 60'
  [ "$tables" = 1 ] || for s in $seeds; do
    d="$out/global/seed$s"
    loc "$d" exp3_global.ini hlgc
    loc "$d" exp3_global.ini hlg --set MAPS_terrainClassGridMap_00_classLikelihoodOpts.mode=HL-G
    loc "$d" exp3_hlgc.ini known  # the same runs started at the true pose, for reference
    loc "$d" exp3_hlgc.ini known_hlg --set MAPS_terrainClassGridMap_00_classLikelihoodOpts.mode=HL-G
  done
  echo "seed filter under stays excursions/known joins(max_dist) mean_err_after particles@0,1,2,5,10,20,40,80 min_after injecting_steps"
  for s in $seeds; do
    echo "$s hlgc $(track "$out/global/seed$s" hlgc 0 known)"
    echo "$s hlg $(track "$out/global/seed$s" hlg 0 known_hlg)"
  done | tee "$out/global.txt"
fi

if want kidnap; then
  echo "== kidnapping: Experiment 3 trial 1, carried at step 400 by (1.0, 0.5, 30 deg) (seeds: $seeds)"
  [ "$tables" = 1 ] || printf '%s\n' $seeds | xargs -P "$jobs" -I{} bash -c 'sim kidnap 3 {} --kidnap-at 400 --kidnap 1.0,0.5,30'
  [ "$tables" = 1 ] || for s in $seeds; do
    d="$out/kidnap/seed$s"
    loc "$d" exp3_hlgc.ini recovery --set Recovery.enabled=true
    loc "$d" exp3_hlgc.ini norecovery --set Recovery.enabled=false
  done
  echo "seed filter under stays excursions mean_err_after particles@400+0,1,2,5,10,20,40,80 min_after injecting_steps"
  for s in $seeds; do
    for v in recovery norecovery; do echo "$s $v $(track "$out/kidnap/seed$s" $v 400)"; done
  done | tee "$out/kidnap.txt"
  # how often a step fits badly (stats.csv's `surprising`) without recovery, before and after
  # the carry; and the steps after it at which recovery burst
  python3 - "$out" $seeds <<'EOF' | tee -a "$out/kidnap.txt"
import csv, sys
out, seeds = sys.argv[1], sys.argv[2:]
def share(rows): return 100 * sum(int(r['surprising']) for r in rows) / len(rows)
b, a = [], []
for s in seeds:
    rows = list(csv.DictReader(open('%s/kidnap/seed%s/norecovery/stats.csv' % (out, s))))
    b.append(share(rows[30:400])), a.append(share(rows[400:480]))
print('surprising steps without recovery: %.0f-%.0f %% of steps 30-399, %.0f-%.0f %% of the 80 after the carry'
      % (min(b), max(b), min(a), max(a)))
for s in seeds:
    rows = csv.DictReader(open('%s/kidnap/seed%s/recovery/stats.csv' % (out, s)))
    bursts = [int(r['step']) - 400 for r in rows if int(r['step']) >= 400 and int(r['injected']) > 0]
    print('seed %s: bursts with recovery at %s steps after the carry' % (s, ', '.join(map(str, bursts)) or 'no'))
EOF
fi

if want normal; then
  echo "== recovery on normal runs: Experiments 1 and 3, trial 1 (seeds: $seeds)"
  for e in 1 3; do
    [ "$tables" = 1 ] || printf '%s\n' $seeds | xargs -P "$jobs" -I{} bash -c "sim normal$e $e {}"
    ini=exp1_hlg.ini; [ "$e" = 3 ] && ini=exp3_hlgc.ini
    [ "$tables" = 1 ] || for s in $seeds; do
      d="$out/normal$e/seed$s"
      loc "$d" "$ini" on --set Recovery.enabled=true
      loc "$d" "$ini" off --set Recovery.enabled=false
    done
  done
  python3 - "$out" $seeds <<'EOF' | tee "$out/normal.txt"
import csv, json, statistics as st, sys
out, seeds = sys.argv[1], sys.argv[2:]
for e in (1, 3):
    r = {v: [json.load(open('%s/normal%d/seed%s/%s/ate.json' % (out, e, s, v)))['estimate']['ate']
             for s in seeds] for v in ('on', 'off')}
    m = {v: st.mean(x) for v, x in r.items()}
    sd = {v: st.stdev(x) if len(x) > 1 else 0 for v, x in r.items()}
    inj = sum(sum(int(r['injected']) > 0 for r in csv.DictReader(open('%s/normal%d/seed%s/on/stats.csv' % (out, e, s)))) for s in seeds)
    print('Exp %d: ATE recovery on %.4f +- %.4f (worst %.4f), off %.4f +- %.4f (worst %.4f): %+.1f %%; %d injecting steps in %d runs'
          % (e, m['on'], sd['on'], max(r['on']), m['off'], sd['off'], max(r['off']),
             100 * (m['on'] / m['off'] - 1), inj, len(seeds)))
    # recovery off, from step 30: l_k's spread (fit_sd), its deepest step below its mean, and
    # how often a step is surprising
    sds, deep, sur = [], [], []
    for s in seeds:
        rows = list(csv.DictReader(open('%s/normal%d/seed%s/off/stats.csv' % (out, e, s))))[30:]
        sds += [float(x['fit_sd']) for x in rows]
        deep.append(max(float(x['fit_mean']) - float(x['log_lik']) for x in rows))
        sur.append(100 * sum(int(x['surprising']) for x in rows) / len(rows))
    print('  recovery off: l_k spread %.2f nats (median), deepest step %.1f-%.1f nats below its mean, %.0f-%.0f %% of steps surprising'
          % (st.median(sds), min(deep), max(deep), min(sur), max(sur)))
EOF
fi
echo "lost_found.sh: $(( $(date +%s) - t0 )) s; outputs in $out"
