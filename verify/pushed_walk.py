"""Pushed while walking (issue 25): the paper's robot walking ``walk_forward``
is pushed for 0.1 s at each of 8 phases of a gait cycle (every 0.25 s from
4 s, the cycle being four 0.5 s beats) and in 4 directions (+x, +y, −x, −y),
with a force of ``--fraction`` times the standing envelope's limit in that
direction (``docs/stepping_starleth18.csv``'s standing rows); 9 s per run.
A run keeps walking if it does not fall and still walks over its last 2 s
(at least 3 steps and half the commanded 0.11 m/s forward); it is clean if no
stance foot also left the true-force cone. Writes a table to stdout (and ``--out``/table.md).

Opt-in (not in the test command): ``.venv/bin/python verify/pushed_walk.py
[--fraction 1.0] [--bin target/release/pushrec]``; 32 runs, about a minute on
two cores.
"""

from __future__ import annotations

import argparse
import concurrent.futures as futures
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DIRECTIONS = (0, 90, 180, 270)
PHASES = 8
COMMAND_SPEED = 0.11  # m/s, walk_forward's command along x
TAIL = 2.0  # s, the end of the run over which the gait must still walk


def standing_limits() -> dict[int, float]:
    """The standing envelope's largest survived force per direction, N."""
    with open(REPO / "docs" / "stepping_starleth18.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["variant"] == "standing"]
    return {round(float(r["direction_deg"])): float(r["max_force_N"]) for r in rows}


def scenario(phase: int, direction: int, force: float) -> str:
    text = (REPO / "scenarios" / "walk_forward.toml").read_text()
    text = text.replace("duration = 20.0", "duration = 9.0")
    text = "\n".join("snapshots = []" if l.startswith("snapshots") else l for l in text.splitlines())
    a = math.radians(direction)
    return text + (f"\n[push]\nforce = {force}\ndirection = [{math.cos(a):.6f}, {math.sin(a):.6f}, 0.0]\n"
                   f"point = [0.0, 0.0, 0.0]\nstart = {4.0 + 0.25 * phase}\nduration = 0.1\n")


def run_one(binary: Path, out: Path, phase: int, direction: int, force: float) -> dict:
    path = out / f"push_{phase}_{direction}.toml"
    path.write_text(scenario(phase, direction, force))
    folder = out / f"push_{phase}_{direction}"
    proc = subprocess.run([str(binary), "simulate", str(path), "--out", str(folder)], capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-500:])
    summary = json.loads((folder / "summary.json").read_text())
    violations = sum(c["violations"] for c in summary["metrics"]["cone_true"])
    fell = summary["ended_early"]
    return {"phase": phase, "direction": direction, "fell": fell, "violations": violations,
            "stalled": not fell and not walking_at_the_end(folder / "log.csv")}


def walking_at_the_end(log: Path) -> bool:
    """Whether the gait walks on over the run's last `TAIL` s: at least 3 steps
    and half the commanded forward distance (a robot that stands still after
    the push does not keep walking)."""
    with open(log, newline="") as f:
        rows = list(csv.DictReader(f))
    end = float(rows[-1]["t"])
    first = next(r for r in rows if float(r["t"]) >= end - TAIL)
    steps = int(rows[-1]["steps"]) - int(first["steps"])
    advance = float(rows[-1]["x"]) - float(first["x"])
    return steps >= 3 and advance >= 0.5 * COMMAND_SPEED * TAIL


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fraction", type=float, default=1.0, help="push force over the standing limit")
    parser.add_argument("--bin", type=Path, default=REPO / "target" / "release" / "pushrec")
    parser.add_argument("--out", type=Path, default=REPO / "out" / "pushed_walk")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    limits = standing_limits()
    jobs = [(p, d, args.fraction * limits[d]) for p in range(PHASES) for d in DIRECTIONS]
    with futures.ThreadPoolExecutor(2) as pool:
        results = list(pool.map(lambda j: run_one(args.bin, args.out, *j), jobs))
    lines = [f"Pushed while walking, {args.fraction:g}x the standing limit (0.1 s, through the base origin).",
             "", "| phase (push start) | " + " | ".join(f"{d}°" for d in DIRECTIONS) + " |",
             "|---|" + "---|" * len(DIRECTIONS)]
    for p in range(PHASES):
        cells = []
        for d in DIRECTIONS:
            r = next(r for r in results if (r["phase"], r["direction"]) == (p, d))
            if r["fell"]:
                cells.append("falls")
            elif r["stalled"]:
                cells.append("stops walking")
            else:
                cells.append("walks on" if r["violations"] == 0 else f"walks on, {r['violations']} slips")
        lines.append(f"| {4.0 + 0.25 * p:.2f} s | " + " | ".join(cells) + " |")
    walks = sum(not r["fell"] and not r["stalled"] for r in results)
    clean = sum(not r["fell"] and not r["stalled"] and r["violations"] == 0 for r in results)
    stalled = sum(r["stalled"] for r in results)
    lines += ["", f"Walks on in {walks} of {len(results)}; without a slip in {clean}; "
              f"standing still at the end without a fall in {stalled}."]
    text = "\n".join(lines) + "\n"
    (args.out / "table.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
