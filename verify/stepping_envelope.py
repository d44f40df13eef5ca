"""The stepping envelope of each robot beside its standing one, from the
stepping sweeps' results (`pushrec sweep sweeps/stepping/<robot>.toml`):
the table of the limit per direction standing and stepping and their ratio,
the mean and the weakest direction, and the steps the robot takes at its
stepping limit in each direction (one `pushrec simulate` of the survived push
per direction, with the robot's binary, the sweep's base scenario and its
`[stepping]` table).

    .venv/bin/python verify/stepping_envelope.py --robot starleth18 OUT_DIR BINARY \\
        [--robot anymal_b OUT_DIR BINARY ...] [--md docs/stepping_envelope.md] [--figures docs]

OUT_DIR is the sweep's `--out` folder (its `results.csv` and polar plot).
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def limits(out: Path) -> dict[float, dict[str, tuple[float, float, str]]]:
    """direction → variant → (force N, impulse N·s, failed first)."""
    table: dict[float, dict[str, tuple[float, float, str]]] = {}
    with open(out / "results.csv", newline="") as f:
        for row in csv.DictReader(f):
            table.setdefault(float(row["direction_deg"]), {})[row["variant"]] = (
                float(row["max_force_N"]), float(row["impulse_Ns"]), row["failed_first"])
    return table


def scenario_text(robot: str, direction: float, force: float) -> str:
    """The sweep's base scenario pushed at `force` N towards `direction`°, with the sweep's `[stepping]`."""
    spec = (REPO / "sweeps" / "stepping" / f"{robot}.toml").read_text()
    spec_toml = tomllib.loads(spec)
    base = (REPO / "sweeps" / "stepping" / spec_toml["base"]).resolve().read_text()
    horizon = spec_toml["bisection"]["horizon"]
    a = math.radians(direction)
    base = re.sub(r"(?m)^force = .*$", f"force = {force}", base)
    base = re.sub(r"(?m)^direction = .*$", f"direction = [{math.cos(a):.9f}, {math.sin(a):.9f}, 0.0]", base)
    base = re.sub(r"(?m)^duration = .*$", f"duration = {0.5 + 0.1 + horizon}", base, count=1)
    base = re.sub(r"(?m)^snapshots = .*$", "snapshots = []", base)
    stepping = spec[spec.index("[stepping]"):] if "[stepping]" in spec else "[stepping]\n"
    return base + "\n" + stepping


def steps_at(robot: str, binary: Path, direction: float, force: float) -> int:
    """Steps completed in the stepping run at `force` N towards `direction`°."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.toml"
        path.write_text(scenario_text(robot, direction, force))
        proc = subprocess.run([str(binary), "simulate", str(path), "--out", str(Path(tmp) / "o")],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"{binary} simulate failed: {proc.stderr[-1500:]}")
        with open(Path(tmp) / "o" / "log.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        return int(rows[-1]["steps"])


def robot_section(robot: str, out: Path, binary: Path, figures: Path | None) -> tuple[str, dict]:
    table = limits(out)
    directions = sorted(table)
    with ThreadPoolExecutor(2) as pool:
        steps = list(pool.map(lambda d: steps_at(robot, binary, d, table[d]["stepping"][0]), directions))
    standing = [table[d]["standing"][1] for d in directions]
    stepping = [table[d]["stepping"][1] for d in directions]
    ratios = [b / a for a, b in zip(standing, stepping)]
    lines = [f"### {robot}\n", "| direction (°) | standing (N·s) | stepping (N·s) | ratio | steps at the stepping limit | failed first above it (standing / stepping) |",
             "|---:|---:|---:|---:|---:|---|"]
    for d, a, b, r, n in zip(directions, standing, stepping, ratios, steps):
        lines.append(f"| {d:g} | {a:.2f} | {b:.2f} | {r:.2f} | {n} | {table[d]['standing'][2]} / {table[d]['stepping'][2]} |")
    summary = {"robot": robot, "standing_mean": statistics.mean(standing), "stepping_mean": statistics.mean(stepping),
               "mean_ratio": statistics.mean(stepping) / statistics.mean(standing), "least_ratio": min(ratios),
               "steps": steps}
    lines.append(f"\nMean {summary['standing_mean']:.2f} → {summary['stepping_mean']:.2f} N·s "
                 f"({summary['mean_ratio']:.2f}×); least ratio {summary['least_ratio']:.2f}; "
                 f"steps at the stepping limit: {min(steps)}–{max(steps)} (median {statistics.median(steps):g}).\n")
    if figures is not None:
        target = figures / f"stepping_envelope_{robot}.png"
        shutil.copyfile(out / "polar_flat_0.100s.png", target)
        lines.append(f"![{robot}: standing against stepping]({target.relative_to(REPO).as_posix() if target.is_relative_to(REPO) else target})\n")
    return "\n".join(lines), summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robot", nargs=3, action="append", metavar=("NAME", "OUT_DIR", "BINARY"), required=True)
    parser.add_argument("--md", type=Path, default=REPO / "docs" / "stepping_envelope.md")
    parser.add_argument("--figures", type=Path, default=REPO / "docs")
    args = parser.parse_args()
    sections, summaries = [], []
    for name, out, binary in args.robot:
        print(f"[stepping envelope] {name}: {out}", flush=True)
        text, summary = robot_section(name, Path(out), Path(binary), args.figures)
        sections.append(text)
        summaries.append(summary)
    head = ["# The push-recovery envelope standing and stepping\n",
            "From `pushrec sweep sweeps/stepping/<robot>.toml` (flat, μ 0.5, 16 directions, 0.1 s pushes through the base origin, the `optimal` law, a 5 s horizon; survived = no fall, no true-force cone violation of a stance foot, no knee through straight, and for the last 0.5 s four feet down, the base slower than 1 cm/s and within 1 cm / 0.01 rad of its target). Steps at the limit: one simulation of the survived push per direction. Written by `verify/stepping_envelope.py`.\n",
            "| robot | standing mean (N·s) | stepping mean (N·s) | ratio of the means | least ratio of a direction | steps at the limit |",
            "|---|---:|---:|---:|---:|---|"]
    for s in summaries:
        head.append(f"| {s['robot']} | {s['standing_mean']:.2f} | {s['stepping_mean']:.2f} | {s['mean_ratio']:.2f} | {s['least_ratio']:.2f} | {min(s['steps'])}–{max(s['steps'])} |")
    args.md.write_text("\n".join(head) + "\n\n" + "\n\n".join(sections) + "\n")
    print(f"wrote {args.md}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
