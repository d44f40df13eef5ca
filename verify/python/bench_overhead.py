"""The Python call overhead of the `pushrec` package (a benchmark, not a test).

Times, side by side in one process, in interleaved rounds:
* `pushrec.kernels(q, qd)` (and with `out=`, into reused arrays) from Python
  against `Generated::all` on the same states timed in Rust
  (`pushrec._rust_ns_each("kernels", ...)`);
* `Controller.tick(q, qd)` (and with `out=`, the torques written into a
  reused array) from Python against `Controller::tick` on the same states in
  Rust (case A, a recorded pushed run, a fresh controller per round);
* `pushrec.kernels_batch` per state on all cores against the same parallel
  loop in Rust without Python (new arrays, and with `out=` into reused ones),
  and `Generated::all` one state after another on one core for scale.

Every single call is timed on its own (two clock reads around it, their own
cost measured and subtracted), on both sides. A round replays the same states
(a fresh controller each round, so tick k does the same work every round); the
figure of a call is its fastest over the rounds, the least disturbed one on a
shared machine, and a row is the mean of those over its calls, with the mean
of the medians in brackets. Writes bench/python.md (or --out).

    .venv/bin/python verify/python/bench_overhead.py [--states 256] [--rounds 25] [--out bench/python.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

import pushrec

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from helpers import REPO, SCENARIOS, random_states  # noqa: E402


def each_ns(call, qs, qds) -> np.ndarray:
    """Wall time (ns) of call(qs[k], qds[k]) for each k, timed one by one, less the clock's own cost."""
    clock = time.perf_counter_ns
    out = np.empty(len(qs))
    for k in range(len(qs)):
        a, b = qs[k], qds[k]
        start = clock()
        call(a, b)
        out[k] = clock() - start
    return out


def clock_cost_ns(n: int = 20000) -> float:
    """The fastest reading of two back-to-back clock reads in the loop of `each_ns`."""
    clock = time.perf_counter_ns
    best = float("inf")
    for _ in range(n):
        start = clock()
        best = min(best, clock() - start)
    return best


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, NumPy {np.__version__}"


def summary(samples: list[np.ndarray], clock: float) -> tuple[float, float]:
    """(mean over calls of each call's fastest round, mean over calls of its median round), clock cost removed."""
    a = np.stack(samples) - clock
    return float(a.min(axis=0).mean()), float(np.median(a, axis=0).mean())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=256)
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--batch-rounds", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=25)
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "python.md")
    args = ap.parse_args()

    robot = pushrec.robot()
    q, qd = random_states(robot, args.states, seed=7)
    states = ([np.ascontiguousarray(r) for r in q], [np.ascontiguousarray(r) for r in qd])
    batch = random_states(robot, args.batch, seed=8)
    case_a = SCENARIOS / "case_a.toml"
    short = dict(tomllib.loads(case_a.read_text()), duration=1.2, snapshots=[])
    run = pushrec.simulate(short)
    Q, QD = np.ascontiguousarray(run["log"]["q"]), np.ascontiguousarray(run["log"]["qd"])
    ticks = ([r for r in Q], [r for r in QD])
    py_clock = clock_cost_ns()
    rs_clock = float(pushrec._rust_ns_each("empty", Q, QD).min())

    samples = {k: [] for k in ("kernels_py", "kernels_out_py", "kernels_rs", "tick_py", "tick_out_py", "tick_rs")}
    kernel_out = {k: np.empty_like(v) for k, v in pushrec.kernels(states[0][0], states[1][0]).items()}
    batch_py, batch_out_py, batch_rs, batch_one = [], [], [], []
    out_arrays = {k: np.empty_like(v) for k, v in pushrec.kernels_batch(*batch).items()}
    try:
        pushrec.kernels_batch(*batch, out=out_arrays)
    except TypeError:   # an older build without out=
        out_arrays = None
    tau = np.empty(12)
    try:
        pushrec.Controller(case_a).tick(Q[0], QD[0], out=tau)
        has_out = True
    except TypeError:   # an older build without out=
        has_out = False
    for r in range(args.rounds):
        print(f"round {r + 1}/{args.rounds}", file=sys.stderr)
        samples["kernels_py"].append(each_ns(pushrec.kernels, *states))
        if has_out:
            samples["kernels_out_py"].append(each_ns(lambda a, b: pushrec.kernels(a, b, out=kernel_out), *states))
        samples["kernels_rs"].append(pushrec._rust_ns_each("kernels", q, qd))
        samples["tick_py"].append(each_ns(pushrec.Controller(case_a).tick, *ticks))
        if has_out:
            controller = pushrec.Controller(case_a)
            samples["tick_out_py"].append(each_ns(lambda a, b: controller.tick(a, b, out=tau), *ticks))
        samples["tick_rs"].append(pushrec._rust_ns_each("tick", Q, QD, scenario=case_a))
    # The batch: short calls, many rounds, so that some find both cores free on a shared machine.
    for r in range(args.batch_rounds):
        if r % 50 == 0:
            print(f"batch round {r + 1}/{args.batch_rounds}", file=sys.stderr)
        start = time.perf_counter_ns()
        pushrec.kernels_batch(*batch)
        batch_py.append((time.perf_counter_ns() - start) / args.batch)
        if out_arrays is not None:
            start = time.perf_counter_ns()
            pushrec.kernels_batch(*batch, out=out_arrays)
            batch_out_py.append((time.perf_counter_ns() - start) / args.batch)
        batch_rs.append(pushrec._rust_ns_per_call("kernels_batch", *batch))
        batch_one.append(pushrec._rust_ns_per_call("kernels", *batch))

    # The lambda around tick(out=) costs a Python call of its own; time it alone and take it off.
    lam = [each_ns(lambda a, b: None, *ticks) for _ in range(args.rounds)]
    lam_cost = summary(lam, py_clock)[0]
    fast, mid = {}, {}
    for k, v in samples.items():
        if v:
            fast[k], mid[k] = summary(v, rs_clock if k.endswith("_rs") else py_clock)
    if has_out:
        for k in ("kernels_out_py", "tick_out_py"):
            fast[k] -= lam_cost
            mid[k] -= lam_cost

    def row(label, py, rs):
        return (f"| {label} | {fast[py]:.0f} [{mid[py]:.0f}] | {fast[rs]:.0f} [{mid[rs]:.0f}] | "
                f"{fast[py] - fast[rs]:.0f} [{mid[py] - mid[rs]:.0f}] | ≤ 3000 |")

    b_py, b_rs, b_one = min(batch_py), min(batch_rs), min(batch_one)
    out_row = ""
    if batch_out_py:
        b_out = min(batch_out_py)
        out_row = (f"| `kernels_batch(q, qd, out=arrays)` (reused arrays) | {b_out:.0f} [{np.median(batch_out_py):.0f}] | "
                   f"{b_rs:.0f} [{np.median(batch_rs):.0f}] | {b_out / b_rs:.2f}× | ≤ 1.5× |\n")
    text = f"""# Python call overhead of the `pushrec` package

`.venv/bin/python verify/python/bench_overhead.py` on {machine()},
shared with other jobs (load average {os.getloadavg()[0]:.1f} at the end). Python and Rust
timed side by side in one process, {args.rounds} interleaved rounds; each call timed on its
own, its fastest round taken (the mean over rounds of its median in brackets);
clock cost taken off ({py_clock:.0f} ns in Python, {rs_clock:.0f} ns in Rust).

| call, ns per call | from Python | same call in Rust | overhead | goal |
|---|---|---|---|---|
{row(f"`kernels(q, qd)` ({args.states} random states)", "kernels_py", "kernels_rs")}
{row("`kernels(q, qd, out=arrays)` (into reused arrays)", "kernels_out_py", "kernels_rs") if has_out else ""}
{row(f"`Controller.tick(q, qd)` (case A, {len(Q)} ticks of a pushed run)", "tick_py", "tick_rs")}
{row("`Controller.tick(q, qd, out=tau)` (torques into a reused array)", "tick_out_py", "tick_rs") if has_out else ""}

| batched kernels, {args.batch} states, ns per state, fastest of {args.batch_rounds} rounds [median] | from Python | Rust, same loop, all {os.cpu_count()} cores | ratio | goal |
|---|---|---|---|---|
| `kernels_batch(q, qd)` (new arrays) | {b_py:.0f} [{np.median(batch_py):.0f}] | {b_rs:.0f} [{np.median(batch_rs):.0f}] | {b_py / b_rs:.2f}× | ≤ 1.5× |
{out_row}| `Generated::all` one state after another on one core, Rust | | {b_one:.0f} [{np.median(batch_one):.0f}] | | |

The Rust figures time the same code inside the extension without Python in
between (`pushrec._rust_ns_each`, `pushrec._rust_ns_per_call`):
`Generated::all` one state after another, `Controller::tick` over the same
ticks on a fresh controller, and the same rayon loop into buffers written
once before the timing (so their pages are mapped; new arrays pay for that
on their first write).
The single-state `kernels` call returns a dict of {len(pushrec.KERNEL_KEYS)} new arrays; most of its
overhead is creating them, which `out=` avoids. `tick` reads q and qd in place (checked, not
copied into a new array) and returns the torques and a `Diagnostics` object whose
fields are converted only when read; with `out=` the torques go into the
caller's array and no array is created.
"""
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
