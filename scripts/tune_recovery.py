#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Chooses the lost detector's defaults ([Recovery] surprise, alpha_fast, margin) offline.

Replays the detector of CHapticPF (doc/filter.md, "Lost detection") over the l_k series
(stats.csv's log_lik) of runs made without recovery by scripts/lost_found.sh, for a grid of
candidates, and prints per candidate:
  - false alarms per 1000 steps on the normal runs of every course and filter;
  - the delay from the carry to the first burst on the kidnapped runs (steps), per course.
A run's tracked particles do not depend on recovery until a rival is adopted, so the series
of a run without recovery is the series the detector sees. After a burst the replay waits
`--busy` steps (a rival's test) before another can start.

  scripts/tune_recovery.py OUT [--busy 30] [--max-delay 50] [--kidnap-courses "exp3 ..."]
OUT: a scripts/lost_found.sh --out folder with its normal and kidnap runs (tuning seeds).
The candidate printed last is the choice: the fewest false alarms per 1000 steps on the
worst course and filter, among those that burst within --max-delay steps of the carry on
at least 4 of 5 kidnapped runs of every course (ties: the shorter worst delay).
"""
import argparse, csv, glob, math, os, sys

def series(path):
    return [float(r['log_lik']) for r in csv.DictReader(open(path))]

def replay(ls, surprise, alpha_fast, margin, alpha_slow=0.01, warmup=10, busy=30):
    """Steps at which the detector bursts (indices into ls)."""
    k = 0; mean = var = slow = fast = 0.0; bursts = []; until = -1
    for i, l in enumerate(ls):
        if math.isnan(l): continue
        l = max(l, -1e6); k += 1
        a_s, a_f = max(alpha_slow, 1 / k), max(alpha_fast, 1 / k)
        surprising = k > 1 and l < mean - surprise * math.sqrt(var)
        if k == 1:
            mean, var, slow, fast = l, 0.0, 0.0, 0.0
        else:
            bad = 1.0 if surprising else 0.0
            slow += a_s * (bad - slow); fast += a_f * (bad - fast)
            d, lim = l - mean, surprise * math.sqrt(var)
            if k > warmup and lim > 0: d = min(max(d, -lim), lim)
            mean += a_s * d; var = (1 - a_s) * (var + a_s * d * d)
        if k > warmup and i > until and fast - slow > margin:
            bursts.append(i); fast = slow; until = i + busy
    return bursts

def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('out'); ap.add_argument('--busy', type=int, default=30)
    ap.add_argument('--max-delay', type=int, default=50); ap.add_argument('--carry', type=int, default=400)
    ap.add_argument('--kidnap-courses', default='exp3 channel stairs mosaic gallery',
                    help='the kidnapped runs that must be detected (default: all but sparse: on its '
                         'featureless floor a carry shows late, and a detector that sees it '
                         'in time fires most often elsewhere)')
    a = ap.parse_args()
    normal = {}
    for f in sorted(glob.glob(os.path.join(a.out, 'normal/*/seed*/*_off/stats.csv'))):
        parts = f.split(os.sep); key = parts[-4] + '/' + parts[-2][:-4].upper()
        normal.setdefault(key, []).append(series(f))
    kidnap = {}
    for f in sorted(glob.glob(os.path.join(a.out, 'kidnap/*/seed*/norecovery/stats.csv'))):
        if f.split(os.sep)[-4] in a.kidnap_courses.split():
            kidnap.setdefault(f.split(os.sep)[-4], []).append(series(f))
    if not normal or not kidnap: sys.exit('tune_recovery.py: no normal or kidnap runs in ' + a.out)
    best = None
    print('surprise alpha_fast margin | worst false alarms/1000 (where) | kidnap: bursts within %d steps, worst delay per course'
          % a.max_delay)
    for surprise in (1.5, 2.0, 2.5, 3.0):
        for alpha_fast in (0.05, 0.1):
            for margin in (0.15, 0.2, 0.25, 0.3):
                fa = {}
                for key, runs in normal.items():
                    n = sum(len(r) for r in runs)
                    fa[key] = 1000 * sum(len(replay(r, surprise, alpha_fast, margin, busy=a.busy)) for r in runs) / n
                worst = max(fa, key=fa.get)
                ok, cells = True, []
                for c, runs in sorted(kidnap.items()):
                    delays = []
                    for r in runs:
                        b = [i - a.carry for i in replay(r, surprise, alpha_fast, margin, busy=a.busy) if i >= a.carry]
                        delays.append(b[0] if b else 10**9)
                    within = sum(d <= a.max_delay for d in delays)
                    ok &= within >= len(runs) - 1
                    cells.append('%s %d/%d (%s)' % (c, within, len(runs), max(delays) if max(delays) < 10**9 else 'never'))
                print('%4.1f %5.2f %5.2f | %6.2f (%s) | %s%s' % (surprise, alpha_fast, margin, fa[worst], worst,
                      ', '.join(cells), '' if ok else '  [misses]'))
                if ok:
                    score = (round(fa[worst], 2), max(int(x.split('(')[1].rstrip(')')) if x.split('(')[1].rstrip(')') != 'never' else 10**9 for x in cells))
                    if best is None or score < best[0]: best = (score, (surprise, alpha_fast, margin))
    if best: print('choice: surprise %.1f, alpha_fast %.2f, margin %.2f' % best[1])
    else: print('choice: none meets the kidnap condition')

if __name__ == '__main__':
    main()
