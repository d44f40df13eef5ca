"""ns per state of the batched optimal-control forms against a Python loop of
the single calls, on the same states (printed; no assertion):

    .venv/bin/python verify/python/bench_optimal_batch.py [--n 4000] [--rounds 5]

Each figure is the best of `--rounds` rounds, the forms interleaved within
a round (a shared machine's load moves all of them alike)."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

import pushrec

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_gil_release import inputs  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=4000)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    q, qd, tau, f = inputs(args.n)
    betadd = np.ascontiguousarray(tau[:, :6])
    forms = {
        "forward_dynamics_batch": lambda: pushrec.forward_dynamics_batch(q, qd, tau, f),
        "forward_dynamics loop": lambda: [pushrec.forward_dynamics(*x) for x in zip(q, qd, tau, f)],
        "forward_dynamics_derivatives_batch": lambda: pushrec.forward_dynamics_derivatives_batch(q, qd, tau, f),
        "forward_dynamics_derivatives loop":
            lambda: [pushrec.forward_dynamics_derivatives(*x) for x in zip(q, qd, tau, f)],
        "stance_map_derivatives_batch": lambda: pushrec.stance_map_derivatives_batch(q, qd, betadd),
        "stance_map_derivatives loop":
            lambda: [pushrec.stance_map_derivatives(a, b, c) for a, b, c in zip(q, qd, betadd)],
    }
    best = {k: float("inf") for k in forms}
    for _ in range(args.rounds):
        for name, run in forms.items():
            t = time.perf_counter_ns()
            run()
            best[name] = min(best[name], (time.perf_counter_ns() - t) / args.n)
    print(f"{args.n} states, best of {args.rounds} rounds, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}")
    for name, ns in best.items():
        print(f"  {name:36s} {ns:9.0f} ns per state")


if __name__ == "__main__":
    main()
