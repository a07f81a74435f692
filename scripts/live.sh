#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The live path end to end on this machine: robot-emulator streams a simulated Experiment 3
# run over UDP into haptic-localize --listen (HL-GC, initialized from MOCAP), fault-free and
# with network faults; the same run offline from haptic-simulate's rawlog; a replay of the
# live run's received.rawlog. Prints the comparisons (doc/live.md, "Checks").
#   scripts/live.sh [--trial N] [--seed S] [--rate-factor K] [--out DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
trial=9 seed=5 rate=10 out="$root/out/live" port=${HMCL_LIVE_PORT:-47311}
while [ $# -gt 0 ]; do
  case "$1" in
    --trial) trial="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --rate-factor) rate="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    *) echo "usage: $0 [--trial N] [--seed S] [--rate-factor K] [--out DIR]" >&2; exit 2 ;;
  esac
done
bin="$root/build/bin"
[ -x "$bin/robot-emulator" ] || "$root/scripts/build.sh"
rm -rf "$out" && mkdir -p "$out"
cfg_sim="$root/config_ini/exp3_sim.ini" cfg_loc="$root/config_ini/exp3_hlgc.ini"

live_run() {  # name, emulator fault flags...
  local name="$1"; shift
  "$bin/haptic-localize" --config "$cfg_loc" --listen "127.0.0.1:$port" \
    --out-dir "$out/$name/OUT" --idle-exit 3 -q > "$out/$name.localize.log" 2>&1 &
  local pid=$!
  sleep 2
  "$bin/robot-emulator" --config "$cfg_sim" --trial "$trial" --seed "$seed" \
    --rate-factor "$rate" --to "127.0.0.1:$port" --out-dir "$out/$name/EMU" -q "$@" \
    > "$out/$name.emulator.log" 2>&1
  wait "$pid"
  port=$((port + 1))
}

echo "[live] fault-free run (trial $trial, seed $seed, ${rate}x real time)"
live_run clean
echo "[live] run with faults"
live_run faults --loss 0.05 --reorder 0.02 --duplicate 0.01 --garbage 0.01 --truncate 0.01 \
  --restart-at 30
echo "[live] offline: haptic-simulate + haptic-localize on its rawlog"
"$bin/haptic-simulate" --config "$cfg_sim" --trial "$trial" --seed "$seed" \
  --out-dir "$out/sim" > "$out/sim.log" 2>&1
"$bin/haptic-localize" --config "$cfg_loc" --rawlog "$out/sim/run.rawlog" \
  --out-dir "$out/offline" -q > "$out/offline.log" 2>&1
echo "[live] replay of the live run's received.rawlog"
"$bin/haptic-localize" --config "$cfg_loc" --rawlog "$out/clean/OUT/received.rawlog" \
  --out-dir "$out/replay" -q > "$out/replay.log" 2>&1

python3 - "$out" <<'PY'
import json, math, struct, sys, zlib
out = sys.argv[1]
J = lambda p: json.load(open(p))
off = J(f"{out}/offline/ate.json")["estimate"]["ate"]
clean = J(f"{out}/clean/OUT/ate.json")["estimate"]["ate"]
faulty = J(f"{out}/faults/OUT/ate.json")["estimate"]["ate"]
sim_steps = J(f"{out}/sim/sim_summary.json")["steps"]
ok = True
def check(name, cond, text):
    global ok
    ok &= cond
    print(f"  {'ok  ' if cond else 'FAIL'} {name}: {text}")
print("Results")
for run in ("clean", "faults"):
    st = J(f"{out}/{run}/OUT/live_stats.json")
    print(f"  {run}: {st['steps']} steps, latency p50 {st['latency_ms']['p50']:.2f} ms, "
          f"p99 {st['latency_ms']['p99']:.2f} ms")
st = J(f"{out}/clean/OUT/live_stats.json")
check("steps", abs(st["steps"] - sim_steps) <= 0.01 * sim_steps,
      f"live {st['steps']}, haptic-simulate {sim_steps}")
# odometry increments of the received steps against the simulator's, step by step
def tum(p):
    rows = [l.split() for l in open(p) if l.strip() and not l.startswith("#")]
    return [[float(v) for v in r] for r in rows]
def yaw(q):
    qx, qy, qz, qw = q
    return math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
def inc(a, b):  # planar increment a^-1 b (x, y, yaw) in a's frame, and dz
    ya, yb = yaw(a[4:8]), yaw(b[4:8])
    dx, dy = b[1] - a[1], b[2] - a[2]
    c, s = math.cos(ya), math.sin(ya)
    return (c * dx + s * dy, -s * dx + c * dy, b[3] - a[3], math.atan2(math.sin(yb - ya), math.cos(yb - ya)))
lo, so = tum(f"{out}/clean/OUT/odometry.tum"), tum(f"{out}/sim/odometry.tum")
n = min(len(lo), len(so))
dt = dr = 0.0
for k in range(1, n):
    a, b = inc(lo[k - 1], lo[k]), inc(so[k - 1], so[k])
    dt = max(dt, math.dist(a[:3], b[:3]))
    dr = max(dr, abs(math.degrees(a[3] - b[3])))
check("odometry increments", dt <= 1e-3 and dr <= 0.1, f"largest difference {dt * 1e3:.4f} mm, {dr:.5f} deg over {n - 1} steps")
check("live ATE vs offline", abs(clean - off) <= max(0.1 * off, 0.01),
      f"live {clean:.4f} m, offline {off:.4f} m ({100 * (clean - off) / off:+.1f} %)")
same = open(f"{out}/clean/OUT/estimate.tum", "rb").read() == open(f"{out}/replay/estimate.tum", "rb").read()
check("replay", same, "haptic-localize on received.rawlog reproduces estimate.tum " + ("byte for byte" if same else "NOT identically"))
fs = J(f"{out}/faults/OUT/live_stats.json")["stream"]
em = J(f"{out}/faults/EMU/emulator_stats.json")
f = em["faults"]
m = fs["malformed_by_reason"]
check("garbage", m["bad_magic"] == f["garbage"], f"received bad_magic {m['bad_magic']}, injected {f['garbage']}")
check("truncated", m["truncated"] == f["truncated"], f"received {m['truncated']}, injected {f['truncated']}")
check("duplicated", fs["duplicated"] == f["duplicated"], f"received {fs['duplicated']}, injected {f['duplicated']}")
check("reordered", fs["reordered"] == f["reordered"], f"received {fs['reordered']}, injected {f['reordered']}")
check("lost", fs["lost"] <= f["dropped"] + f["truncated"] and fs["lost"] >= f["dropped"] + f["truncated"] - 2,
      f"sequence gaps {fs['lost']}, dropped {f['dropped']} + truncated {f['truncated']} (a trailing drop leaves no gap)")
check("restarts", fs["restarts"] == em["restarts"], f"received {fs['restarts']}, injected {em['restarts']}")
check("ATE with faults", abs(faulty - clean) <= max(0.3 * clean, 0.02),
      f"{faulty:.4f} m against {clean:.4f} m fault-free ({100 * (faulty - clean) / clean:+.1f} %)")
import re
for run, log in (("offline", "offline.log"), ("live", "clean.localize.log"),
                 ("live with faults", "faults.localize.log")):
    m = re.search(r"agreeing with the map under the true foot: (\d+) of (\d+) \(([0-9.]+) %\)",
                  open(f"{out}/{log}").read())
    print(f"  class estimates agreeing with the map, {run}: " + (f"{m[3]} % ({m[1]} of {m[2]})" if m else "n/a"))
print("all checks passed" if ok else "SOME CHECKS FAILED")
sys.exit(0 if ok else 1)
PY
