#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Global localization, kidnapping recovery and the cost of recovery on normal runs, over
# several seeds (doc/results.md, "Lost and found"):
#  global: Experiment 3 trial 1, 60 m, started uniform over the map (config_ini/exp3_global.ini,
#          HL-GC with KLD) and the same with HL-G; the step from which the x-y error stays
#          under 20 cm, and the particle count over time;
#  kidnap: carried at step 400 by (1.0 m, 0.5 m, 30 deg), HL-GC with and without recovery, on
#          Experiment 3 trial 1 and the courses of KIDNAP_COURSES: the step from which the
#          error stays under 20 cm again, and the one from which the estimate stays within
#          20 cm of the reference (the run restarted at the truth after the carry:
#          haptic-localize --restart-at 400);
#  normal: every course of COURSES (Experiments 1 and 3, trial 1; the courses of maps/ walked
#          100 m by the Experiment 3 robot), HL-G and HL-GC (Experiment 1: HL-G), recovery
#          on against off: mean ATE, bursts (false alarms) per 1000 steps, rivals adopted.
#   scripts/lost_found.sh [--seeds "1 2 3 4 5"] [--only global|kidnap|normal] [--out DIR] [--jobs N]
#                         [--courses "exp1 exp3 channel ..."] [--set Section.key=value ...]
#   --tables: print the tables again from the runs already in --out (nothing is run)
#   --set: passed to every haptic-localize run (e.g. candidate [Recovery] values)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seeds="1 2 3 4 5"; out="$root/out/lost_found"; jobs="$(nproc)"; only=""; tables=0
courses="exp1 exp3 channel sparse stairs mosaic gallery"; kidnap_courses="exp3 channel mosaic stairs sparse gallery"; locset=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --out) out="$(realpath -m "$2")"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --tables) tables=1; shift ;;
    --courses) courses="$2"; shift 2 ;;
    --kidnap-courses) kidnap_courses="$2"; shift 2 ;;
    --set) locset+=(--set "$2"); shift 2 ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "lost_found.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case "$only" in ""|global|kidnap|normal) ;; *) echo "lost_found.sh: --only global|kidnap|normal" >&2; exit 2 ;; esac
bin="$root/build/bin"
model="$root/models/terrain_small/model.pt"
mkdir -p "$out"
t0=$(date +%s)
want() { [ -z "$only" ] || [ "$only" = "$1" ]; }

# sim NAME COURSE SEED [haptic-simulate args...]: trial 1 of Experiment 1 or 3 (COURSE exp1,
# exp3), or 100 m of maps/COURSE/course.txt by the Experiment 3 robot; classified where the
# course has classes (all but exp1)
sim() {
  local d="$out/$1/seed$3" c="$2" s="$3"; shift 3
  local a=(--config "$root/config_ini/exp3_sim.ini" --trial 1)
  case "$c" in
    exp1) a=(--config "$root/config_ini/exp1_sim.ini" --trial 1) ;;
    exp3) ;;
    *) a+=(--course "$root/maps/$c/course.txt" --distance 100) ;;
  esac
  mkdir -p "$d"
  "$bin/haptic-simulate" "${a[@]}" --seed "$s" "$@" --out-dir "$d/sim" > "$d/sim.log" 2>&1 \
      || { cat "$d/sim.log"; exit 1; }
  if [ "$c" != exp1 ]; then
    "$bin/terrain-classify" --threads 1 -m "$model" -i "$d/sim/run.rawlog" -o "$d/classified.rawlog" \
        > "$d/classify.log" 2>&1 || { cat "$d/classify.log"; exit 1; }
  fi
}
# loc DIR INI VARIANT [haptic-localize args...]; a course of maps/ is localized in the map its
# simulation surveyed (the shipped ini's likelihood options, its map files swapped)
loc() {
  local d="$1" ini="$2" v="$3"; shift 3
  local r="$d/sim/run.rawlog"; [ -f "$d/classified.rawlog" ] && r="$d/classified.rawlog"
  local x=(); [ -f "$d/classified.rawlog" ] && x=(--set TerrainClassifier.model=none)
  if [ -f "$d/sim/map_class.ini" ] && [ -f "$d/course" ]; then
    local m=MAPS_terrainClassGridMap_00_creationOpts k
    for k in x_min y_min; do
      x+=(--set "$m.$k=$(sed -n "s/^$k *= *\([-0-9.e]*\).*/\1/p" "$d/sim/map_class.ini")")
    done
    x+=(--set "$m.file=$d/sim/map_class.png" --set "$m.class_file=$d/sim/map_class_classes.png")
  fi
  local extra=($HMCL_LOCSET)
  "$bin/haptic-localize" -q --config "$root/config_ini/$ini" --rawlog "$r" "${x[@]}" "${extra[@]}" "$@" \
      --out-dir "$d/$v" > "$d/$v.log" 2>&1 || { cat "$d/$v.log"; exit 1; }
}
# hlg COURSE / hlgc COURSE: the shipped ini of each filter for the course ("" where none)
hlg() { [ "$1" = exp1 ] && echo exp1_hlg.ini || echo exp3_hlg.ini; }
hlgc() { [ "$1" = exp1 ] || echo exp3_hlgc.ini; }
# simall NAME "COURSES" [haptic-simulate args...]: every course's runs over the seeds, in parallel
simall() {
  local name="$1" cs="$2"; shift 2
  for c in $cs; do for s in $seeds; do
    mkdir -p "$out/$name/$c/seed$s"
    case "$c" in exp1|exp3) ;; *) echo "$c" > "$out/$name/$c/seed$s/course" ;; esac
    printf '%s\0' "sim $name/$c $c $s $*"
  done; done | xargs -0 -P "$jobs" -I{} bash -c '{}'
}
# locall FILE: the haptic-localize runs listed in FILE (one "loc ..." line each), in parallel
locall() { tr '\n' '\0' < "$1" | xargs -0 -P "$jobs" -I{} bash -c '{}'; }
export -f sim loc hlg hlgc; export out bin root model
export HMCL_LOCSET="${locset[*]:-}"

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
  [ "$tables" = 1 ] || printf '%s\n' $seeds | xargs -P "$jobs" -I{} bash -c 'sim global exp3 {} --distance 60'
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
  echo "== kidnapping: carried at step 400 by (1.0, 0.5, 30 deg) on $kidnap_courses (seeds: $seeds)"
  if [ "$tables" != 1 ]; then
    simall kidnap "$kidnap_courses" --kidnap-at 400 --kidnap 1.0,0.5,30
    for c in $kidnap_courses; do for s in $seeds; do
      d="$out/kidnap/$c/seed$s"
      echo "loc $d exp3_hlgc.ini recovery --set Recovery.enabled=true"
      echo "loc $d exp3_hlgc.ini norecovery --set Recovery.enabled=false"
      echo "loc $d exp3_hlgc.ini reference --set Recovery.enabled=false --restart-at 400"
    done; done > "$out/kidnap.jobs"
    locall "$out/kidnap.jobs"
  fi
  echo "course seed filter under stays excursions/reference joins(max_dist) mean_err_after particles@400+0,1,2,5,10,20,40,80 min_after injecting_steps"
  for c in $kidnap_courses; do for s in $seeds; do
    for v in recovery norecovery; do echo "$c $s $v $(track "$out/kidnap/$c/seed$s" $v 400 reference)"; done
  done; done | tee "$out/kidnap.txt"
  # per course, with recovery: the seeds found (under 0.2 m of the truth for 50 steps) and
  # joined (within 0.2 m of the reference restarted at the truth after the carry, to the
  # end) within 100 steps of the carry
  awk -v n="$(echo $seeds | wc -w)" '$3 == "recovery" {
      c[$1]; j = $7; sub(/\(.*/, "", j)
      if ($4 != "-" && $4 + 0 <= 100) u[$1]++
      if (j != "-" && j + 0 <= 100) jn[$1]++
      us[$1] = us[$1] " " $4; js[$1] = js[$1] " " j }
    END { for (k in c) printf "%s: found within 100 steps on %d of %d seeds (%s ), joined the reference on %d (%s )\n",
          k, u[k], n, us[k], jn[k], js[k] }' "$out/kidnap.txt" | sort | tee -a "$out/kidnap.txt"
  # how often a step fits badly (stats.csv's `surprising`) without recovery, before and after
  # the carry; and, with recovery, the steps after it at which a rival was drawn and adopted
  python3 - "$out" "$kidnap_courses" $seeds <<'EOF' | tee -a "$out/kidnap.txt"
import csv, sys
out, courses, seeds = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
def share(rows): return 100 * sum(int(r['surprising']) for r in rows) / len(rows)
for c in courses:
    b, a = [], []
    for s in seeds:
        rows = list(csv.DictReader(open('%s/kidnap/%s/seed%s/norecovery/stats.csv' % (out, c, s))))
        b.append(share(rows[30:400])), a.append(share(rows[400:480]))
    print('%s: surprising steps without recovery: %.0f-%.0f %% of steps 30-399, %.0f-%.0f %% of the 80 after the carry'
          % (c, min(b), max(b), min(a), max(a)))
    for s in seeds:
        rows = list(csv.DictReader(open('%s/kidnap/%s/seed%s/recovery/stats.csv' % (out, c, s))))
        rel = lambda cond: ', '.join(str(int(r['step']) - 400) for r in rows if int(r['step']) >= 400 and cond(r)) or 'none'
        print('  seed %s: after the carry, rivals drawn at %s; adopted at %s' %
              (s, rel(lambda r: int(r['injected']) > 0), rel(lambda r: r['verdict'] == '1')))
EOF
fi

if want normal; then
  echo "== recovery on normal runs: $courses (seeds: $seeds)"
  if [ "$tables" != 1 ]; then
    simall normal "$courses"
    for c in $courses; do for s in $seeds; do
      d="$out/normal/$c/seed$s"
      for f in hlg hlgc; do
        ini=$($f "$c"); [ -n "$ini" ] || continue
        echo "loc $d $ini ${f}_on --set Recovery.enabled=true"
        echo "loc $d $ini ${f}_off --set Recovery.enabled=false"
      done
    done; done > "$out/normal.jobs"
    locall "$out/normal.jobs"
  fi
  python3 - "$out" "$courses" $seeds <<'EOF' | tee "$out/normal.txt"
import csv, json, os, statistics as st, sys
out, courses, seeds = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
print('%-8s %-5s %-28s %-28s %7s %7s %6s %7s %7s %s' % ('course', 'mode', 'ATE on: mean +- std (worst)',
      'ATE off: mean +- std (worst)', 'change', 'steps', 'bursts', '/1000', 'adopted', 'differing'))
def ms(x): return '%.4f +- %.4f (%.4f)' % (st.mean(x), st.stdev(x) if len(x) > 1 else 0, max(x))
notes = []
for c in courses:
    for f in ('hlg', 'hlgc'):
        d = lambda s: '%s/normal/%s/seed%s' % (out, c, s)
        if not os.path.exists(d(seeds[0]) + '/%s_on/ate.json' % f): continue
        ate = {v: [json.load(open(d(s) + '/%s_%s/ate.json' % (f, v)))['estimate']['ate'] for s in seeds]
               for v in ('on', 'off')}
        steps = bursts = adopted = differ = 0
        for s in seeds:
            rows = list(csv.DictReader(open(d(s) + '/%s_on/stats.csv' % f)))
            steps += len(rows)
            bursts += sum(int(r['injected']) > 0 for r in rows)
            adopted += sum(r['verdict'] == '1' for r in rows)
            differ += open(d(s) + '/%s_on/estimate.tum' % f).read() != open(d(s) + '/%s_off/estimate.tum' % f).read()
        m_on, m_off = st.mean(ate['on']), st.mean(ate['off'])
        print('%-8s %-5s %-28s %-28s %+6.1f%% %7d %6d %7.2f %7d %9d' % (c, {'hlg': 'HL-G', 'hlgc': 'HL-GC'}[f],
              ms(ate['on']), ms(ate['off']), 100 * (m_on / m_off - 1), steps, bursts, 1000 * bursts / steps, adopted, differ))
        # recovery off, from step 30: l_k's spread (fit_sd), its deepest step below its mean,
        # and how often a step is surprising
        sds, deep, sur = [], [], []
        for s in seeds:
            rows = list(csv.DictReader(open(d(s) + '/%s_off/stats.csv' % f)))[30:]
            sds += [float(x['fit_sd']) for x in rows]
            deep.append(max(float(x['fit_mean']) - float(x['log_lik']) for x in rows))
            sur.append(100 * sum(int(x['surprising']) for x in rows) / len(rows))
        notes.append('%s %s, recovery off: l_k spread %.2f nats (median), deepest step %.1f-%.1f nats below its mean, %.1f-%.1f %% of steps surprising'
                     % (c, {'hlg': 'HL-G', 'hlgc': 'HL-GC'}[f], st.median(sds), min(deep), max(deep), min(sur), max(sur)))
print('\n'.join(notes))
EOF
fi
echo "lost_found.sh: $(( $(date +%s) - t0 )) s; outputs in $out"
