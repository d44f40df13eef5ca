"""The Python call overhead of the `pushrec` package (a benchmark, not a test).

Times, side by side in one process and interleaved over 5 rounds:
* `pushrec.kernels(q, qd)` per call from Python, against `Generated::all` on
  the same states timed in Rust (`pushrec._rust_ns_per_call("kernels", ...)`);
* `Controller.tick(q, qd)` per call from Python, against `Controller::tick`
  on the same states in Rust (case A, a recorded pushed run);
* `pushrec.kernels_batch` per state on all cores, against the same parallel
  loop in Rust without Python.
Each figure is the fastest of many short interleaved rounds (the least
disturbed one on a shared machine), next to the median. Writes bench/python.md (or --out).

    .venv/bin/python verify/python/bench_overhead.py [--states 256] [--out bench/python.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import pushrec

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from helpers import REPO, SCENARIOS, random_states  # noqa: E402


def per_call_ns(call, states, repeats):
    q, qd = states
    start = time.perf_counter_ns()
    for _ in range(repeats):
        for i in range(len(q)):
            call(q[i], qd[i])
    return (time.perf_counter_ns() - start) / (repeats * len(q))


def machine():
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, NumPy {np.__version__}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=256)
    ap.add_argument("--batch", type=int, default=4000)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "python.md")
    args = ap.parse_args()

    robot = pushrec.robot()
    states = [np.ascontiguousarray(a) for a in random_states(robot, args.states, seed=7)]
    batch = random_states(robot, args.batch, seed=8)
    case_a = SCENARIOS / "case_a.toml"
    short = dict(__import__("tomllib").loads(case_a.read_text()), duration=1.2, snapshots=[])
    run = pushrec.simulate(short)
    ticks = (np.ascontiguousarray(run["log"]["q"]), np.ascontiguousarray(run["log"]["qd"]))

    rows = {k: [] for k in ("kernels_py", "kernels_rs", "tick_py", "tick_rs", "batch_py", "batch_rs")}
    for r in range(args.rounds):
        print(f"round {r + 1}/{args.rounds}", file=sys.stderr)
        rows["kernels_py"].append(per_call_ns(pushrec.kernels, states, 4))
        rows["kernels_rs"].append(pushrec._rust_ns_per_call("kernels", *states, repeats=4))
        controller = pushrec.Controller(case_a)
        rows["tick_py"].append(per_call_ns(controller.tick, ticks, 1))
        rows["tick_rs"].append(pushrec._rust_ns_per_call("tick", *ticks, scenario=case_a))
        start = time.perf_counter_ns()
        pushrec.kernels_batch(*batch)
        rows["batch_py"].append((time.perf_counter_ns() - start) / args.batch)
        rows["batch_rs"].append(pushrec._rust_ns_per_call("kernels_batch", *batch))
    med = {k: min(v) for k, v in rows.items()}
    mid = {k: statistics.median(v) for k, v in rows.items()}

    text = f"""# Python call overhead of the `pushrec` package

`.venv/bin/python verify/python/bench_overhead.py` on {machine()}
(machine shared with other jobs, load average {os.getloadavg()[0]:.1f} at the end; fastest of
{args.rounds} interleaved rounds, median in brackets).

| call | from Python (ns) | same call in Rust (ns) | overhead (ns) | goal |
|---|---|---|---|---|
| `kernels(q, qd)` ({args.states} random states) | {med['kernels_py']:.0f} [{mid['kernels_py']:.0f}] | {med['kernels_rs']:.0f} [{mid['kernels_rs']:.0f}] | {med['kernels_py'] - med['kernels_rs']:.0f} | ≤ 3000 |
| `Controller.tick(q, qd)` (case A, {len(ticks[0])} ticks of a pushed run) | {med['tick_py']:.0f} [{mid['tick_py']:.0f}] | {med['tick_rs']:.0f} [{mid['tick_rs']:.0f}] | {med['tick_py'] - med['tick_rs']:.0f} | ≤ 3000 |

| batched kernels, per state, all {os.cpu_count()} cores ({args.batch} states) | from Python (ns) | Rust loop (ns) | ratio | goal |
|---|---|---|---|---|
| `kernels_batch(q, qd)` | {med['batch_py']:.0f} [{mid['batch_py']:.0f}] | {med['batch_rs']:.0f} [{mid['batch_rs']:.0f}] | {med['batch_py'] / med['batch_rs']:.2f}× | ≤ 1.5× |

The Rust figures time the same code inside the extension without Python in
between (`pushrec._rust_ns_per_call`): `Generated::all` one state after
another, `Controller::tick` over the same ticks, and the same rayon loop
into preallocated buffers. The Python single-state `kernels` call checks both
arrays and returns a dict of 9 new arrays; most of its overhead is the
creation of those arrays.
"""
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
