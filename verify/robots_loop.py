"""Every verified robot in the closed loop: build, run its scenarios, report.

``scripts/robots`` calls :func:`main`: for the paper's robot and each robot of
``verify/robots/`` it builds ``pushrec`` (``PUSHREC_ROBOT=… cargo build
--release -p pushrec`` with ``CARGO_TARGET_DIR=target/robots/<name>``, so
switching robots rebuilds nothing), runs ``pushrec simulate`` on each scenario
of ``scenarios/robots/<name>/`` (flat, 10° slope, soft ground, and the crawl
gait's walk) and writes
``out/robots/report.md``: a table per robot and its figures.

``verify/test_robots_loop.py`` runs a short flat episode per robot with the
binaries ``verify/check_kernels.py`` already built.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from robot_toml import REPO_DIR, Robot  # noqa: E402
import check_kernels  # noqa: E402

SCENARIO_DIR = REPO_DIR / "scenarios" / "robots"
SWEEP_DIR = REPO_DIR / "sweeps" / "robots"
SCENARIOS = ("flat", "slope", "soft")
G = 9.81


def scenario_path(robot: Robot, scenario: str) -> Path:
    """``scenarios/robots/<name>/<scenario>.toml``; the paper robot walks ``scenarios/walk_forward.toml``."""
    path = SCENARIO_DIR / robot.name / f"{scenario}.toml"
    if scenario == "walk" and not path.exists():
        return REPO_DIR / "scenarios" / "walk_forward.toml"
    return path


def build(robot: Robot, skip: bool = False) -> Path:
    """Build pushrec for robot in its own target dir (unless ``skip``); the binary's path."""
    target = REPO_DIR / "target" / "robots" / robot.name
    if skip:
        return target / "release" / "pushrec"
    env = dict(os.environ, PUSHREC_ROBOT=str(robot.toml_path), CARGO_TARGET_DIR=str(target))
    print(f"[build] {robot.name}: PUSHREC_ROBOT={robot.toml_path} CARGO_TARGET_DIR={target}", flush=True)
    subprocess.run(["cargo", "build", "--release", "-p", "pushrec"], cwd=REPO_DIR, env=env, check=True)
    return target / "release" / "pushrec"


def simulate(binary: Path, scenario: Path, out: Path) -> dict:
    """``pushrec simulate scenario --out out``; its summary.json."""
    proc = subprocess.run([str(binary), "simulate", str(scenario), "--out", str(out)],
                          cwd=REPO_DIR, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{binary} simulate {scenario} failed:\n{proc.stderr[-2000:]}")
    return json.loads((out / "summary.json").read_text())


def envelope(binary: Path, robot: Robot, out: Path) -> Path:
    """The 16-direction flat envelope sweep of ``sweeps/robots/<name>.toml``; its folder."""
    folder = out / "envelope" / robot.name
    subprocess.run([str(binary), "sweep", str(SWEEP_DIR / f"{robot.name}.toml"), "--out", str(folder)],
                   cwd=REPO_DIR, check=True)
    return folder


def envelope_section(names: list[str]) -> str:
    """The robots' polar plots side by side."""
    cells = " | ".join(f"![{n}: envelope](envelope/{n}/polar_flat_0.100s.png)" for n in names)
    links = " | ".join(f"[{n}](envelope/{n}/sweep.md)" for n in names)
    return ("## Envelope, flat ground, 0.1 s push (optimal law)\n\n"
            f"| {links} |\n|{'---|' * len(names)}\n| {cells} |\n")


def cone_ticks(summary: dict) -> int:
    """Ticks with a true-force cone violation, summed over the feet."""
    return sum(c["violations"] for c in summary["metrics"]["cone_true"])


def row(scenario: str, s: dict) -> str:
    m = s["metrics"]
    outcome = s["ended_early"] or "completed"
    recovery = m["recovery_time"]
    rec = f"{recovery:.2f}" if recovery is not None else "–"
    peak_ratio = max(c["peak_ratio"] for c in m["cone_true"])
    return (f"| {scenario} | {m['x']['rms']:.4f} / {m['x']['max']:.4f} | {m['z']['max']:.4f} | "
            f"{m['pitch']['max']:.4f} | {rec} | {cone_ticks(s)} ({peak_ratio:.3f}) | "
            f"{m['torque']['ratio']:.2f} ({m['torque']['joint']}) | {m['stability']['min']:.2f} | "
            f"{m['qp']['fallback_ticks']} | {outcome} |")


HEADER = ("| scenario | x RMS / max (m) | z max (m) | pitch max (rad) | recovery (s) | "
          "true-cone violations (ticks, peak \\|f_t\\|/f_n) | peak \\|τ\\|/τ_max (joint) | "
          "min edge moment (N·m) | QP fallback ticks | outcome |\n"
          "|---|---|---|---|---|---|---|---|---|---|")


def scenario_lines(path: Path) -> list[str]:
    """The leading comment of a scenario file (how its numbers were chosen)."""
    lines = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("# "))
    return lines


def budget(robot: Robot, out: Path) -> str:
    """Torque and friction budget of a robot: its limits, the share of them it
    needs to stand, and the friction the slope needs against the pyramid's."""
    with open(out / robot.name / "flat" / "log.csv", newline="") as f:
        first = next(csv.DictReader(f))
    joints = [k[len("tau_limit_"):] for k in first if k.startswith("tau_limit_")]
    limits = sorted({float(first[f"tau_limit_{j}"]) for j in joints})
    standing = max(abs(float(first[f"tau_{j}"])) / float(first[f"tau_limit_{j}"]) for j in joints)
    mu = 0.5
    return (f"Budget: torque limits {', '.join(f'{v:g}' for v in limits)} N·m (URDF `<limit effort>`); "
            f"standing needs {standing:.2f} of them at worst. On the 10° slope the feet need "
            f"|f_t|/f_n ≥ tan 10° = {math.tan(math.radians(10)):.3f}; the pyramid allows μ/√2 = "
            f"{mu / math.sqrt(2):.3f}.\n")


WALK_HEADER = ("| walk | command (m/s) | time to 2 m (s) | mean speed (m/s) | steps | true-cone violations | "
               "min edge moment (N·m; m_min) | least knee bend (rad) | largest reach | outcome |\n"
               "|---|---|---|---|---|---|---|---|---|---|")


def walk_row(robot: Robot, summary: dict, folder: Path) -> str:
    """The walking row of a robot: how far and fast ``scenarios/robots/<name>/walk.toml`` went."""
    scenario = tomllib.loads(scenario_path(robot, "walk").read_text())
    start = scenario["command"][0]["t"]
    with open(folder / "log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    x0, y0 = float(rows[0]["x"]), float(rows[0]["y"])
    reached = next((float(r["t"]) for r in rows if math.hypot(float(r["x"]) - x0, float(r["y"]) - y0) >= 2.0), None)
    m = summary["metrics"]
    knee = min(k["least_bend"] for k in m["knees"])
    reach = max(k["max_reach"] for k in m["knees"])
    speed = f"{2.0 / (reached - start):.4f}" if reached is not None else "–"
    return (f"| walk | {scenario['command'][0]['v'][0]} | {reached if reached is not None else '–'} | {speed} | "
            f"{rows[-1]['steps']} | {cone_ticks(summary)} | {m['stability']['min']:.2f}; "
            f"{scenario['control'].get('min_edge_moment', 0.0)} | {knee:.3f} | {reach:.3f} | "
            f"{summary['ended_early'] or 'completed'} |")


def robot_section(robot: Robot, results: dict[str, dict], out: Path) -> str:
    md = [f"## {robot.name}\n", f"`{robot.toml_path.relative_to(REPO_DIR)}`. "
          + " ".join(scenario_lines(scenario_path(robot, "flat"))) + "\n", budget(robot, out), HEADER]
    md += [row(name, s) for name, s in results.items() if name != "walk"]
    md.append("")
    if "walk" in results:
        md += [" ".join(scenario_lines(scenario_path(robot, "walk"))) + "\n", WALK_HEADER,
               walk_row(robot, results["walk"], out / robot.name / "walk"), "",
               f"![{robot.name} walk: top view]({robot.name}/walk/fig_steps_top.png)\n"]
    for name in (n for n in results if n != "walk"):
        rel = f"{robot.name}/{name}"
        md.append(f"![{robot.name} {name}: base]({rel}/fig_base.png) "
                  f"![{robot.name} {name}: tangential forces]({rel}/fig_tangential.png) "
                  f"![{robot.name} {name}: torques]({rel}/fig_torques.png)\n")
    return "\n".join(md) + "\n"


def run(names: list[str] | None, out: Path, skip_build: bool = False, with_envelope: bool = False) -> Path:
    robots = check_kernels.select_robots(names)
    out.mkdir(parents=True, exist_ok=True)
    md = ["# pushrec: every verified robot in the loop\n",
          "Each robot's own generated kernels in the controller and the simulator (feet held, "
          "1 kHz control, optimal torque law). A push of 0.4·m·g along +x through the base origin "
          "for 0.1 s from 0.5 s; 4 s per run. Recovery: back within 1 cm and 0.01 rad. "
          "True-cone violations are judged against the circular cone of μ = 0.5.\n"]
    for robot in robots:
        binary = build(robot, skip_build)
        results = {}
        walks = ("walk",) if scenario_path(robot, "walk").exists() else ()
        for name in SCENARIOS + walks:
            started = time.monotonic()
            results[name] = simulate(binary, scenario_path(robot, name), out / robot.name / name)
            print(f"[run] {robot.name} {name}: {results[name]['ended_early'] or 'completed'} "
                  f"({time.monotonic() - started:.1f} s)", flush=True)
        md.append(robot_section(robot, results, out))
        if with_envelope:
            envelope(binary, robot, out)
    if with_envelope:
        md.append(envelope_section([r.name for r in robots]))
    path = out / "report.md"
    path.write_text("\n".join(md))
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robots", nargs="*", help="robot names (default: all)")
    parser.add_argument("--out", type=Path, default=REPO_DIR / "out" / "robots")
    parser.add_argument("--no-build", action="store_true",
                        help="use the binaries already in target/robots/<name>/release")
    parser.add_argument("--envelope", action="store_true",
                        help="also run each robot's 16-direction flat envelope sweep (sweeps/robots/)")
    parser.add_argument("--init", action="store_true",
                        help="each robot from its URDF alone: `pushrec robot init`, then stand, push and "
                             "kernels against Pinocchio (robots: names, unshipped go1, or URDF paths)")
    args = parser.parse_args(argv)
    if args.init:
        import init_robots
        names = args.robots or [r.name for r in check_kernels.select_robots(None)] + list(init_robots.UNSHIPPED)
        print(f"wrote {init_robots.report(names, args.out / 'init', args.no_build)}")
        return 0
    print(f"wrote {run(args.robots or None, args.out, args.no_build, args.envelope)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
