"""Pushed while walking, in MuJoCo (issue 25): the grid of ``verify/pushed_walk.py``
(``walk_forward`` pushed for 0.1 s at 8 phases of a gait cycle and 4 directions,
at ``--fraction`` of the standing limit) run by ``walking.py`` in MuJoCo on the
paper robot's ball feet, the loop closed through ``pushrec.Controller``. A run
walks on if it neither falls nor touches the ground with its body and still
steps over its last 2 s (at least 3 lift-offs).

Opt-in: ``.venv/bin/python verify/mujoco/pushed_walk_mujoco.py [--fraction 1.0]``
(32 runs of 9 s, about a minute on two processes).
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent)]
import pushed_walk  # noqa: E402
import walking  # noqa: E402


def one(job: tuple[int, int, float]) -> tuple[int, int, str, float]:
    phase, direction, force = job
    run = walking.walk(tomllib.loads(pushed_walk.scenario(phase, direction, force)))
    late = sum(1 for t, _ in run.lift_offs if t >= run.t_end - pushed_walk.TAIL)
    outcome = run.failure or ("walks on" if late >= 3 else "stops walking")
    return phase, direction, outcome, run.max_slide


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fraction", type=float, default=1.0, help="push force over the standing limit")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    limits = pushed_walk.standing_limits()
    jobs = [(p, d, args.fraction * limits[d]) for p in range(pushed_walk.PHASES) for d in pushed_walk.DIRECTIONS]
    with multiprocessing.Pool(args.jobs) as pool:
        results = pool.map(one, jobs)
    print(f"Pushed while walking in MuJoCo, {args.fraction:g}x the standing limit (0.1 s).\n")
    print("| phase (push start) | " + " | ".join(f"{d}°" for d in pushed_walk.DIRECTIONS) + " |")
    print("|---|" + "---|" * len(pushed_walk.DIRECTIONS))
    for p in range(pushed_walk.PHASES):
        cells = [f"{r[2]} ({r[3] * 1e3:.1f} mm)" for r in results if r[0] == p]
        print(f"| {4.0 + 0.25 * p:.2f} s | " + " | ".join(cells) + " |")
    walks = sum(r[2] == "walks on" for r in results)
    print(f"\nWalks on in {walks} of {len(results)} (largest stance slide in brackets).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
