"""The paper's robot on ball feet in MuJoCo: rolling model against point feet.

    .venv/bin/python verify/mujoco/ball_feet.py [--radius 0.01] [--law optimal] [--duration 8]

Two runs of a scenario (default case A) in the same MuJoCo scene, whose feet
are spheres of ``--radius`` centred at the foot frames:

* **rolling model**: ``pushrec`` built for a copy of the paper's robot.toml with
  ``foot_radius = radius`` (``target/verify/robots/starleth18_r<mm>mm/``), so the
  controller's kernels place the contact points at ``p - r n`` and use the
  rolling contact Jacobian; the floor passes through the origin;
* **point feet**: the paper's robot as it is (r = 0 in the model) in the same
  spheres, the floor offset by r so the model's foot points lie on the plane
  (the controller does not know that the balls roll).

Both run through ``pushrec serve --stdio``.  Reported per run: the largest base
errors |x|, |z|, |pitch| over the last 0.5 s, the largest tangential
displacement of a foot centre (rolling included: a ball rolling by dtheta moves
its centre by r dtheta) and the outcome; written to
``target/mujoco/ball_feet.md``.  Builds two binaries and then rebuilds the
paper's robot, so ``target/release/pushrec`` is left as it was.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))
import check_kernels  # noqa: E402
import common  # noqa: E402
from robot_toml import load_robot  # noqa: E402
from run_case import run_case  # noqa: E402
from scene import SceneSettings  # noqa: E402

LAST = 0.5    # s, the window of the final errors


def final_errors(csv_path: Path, duration: float) -> dict[str, float]:
    """Largest |x − x0|, |z − z0|, |pitch − pitch0| and slide over the last LAST s."""
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    start = rows[0]
    late = [r for r in rows if float(r["t"]) >= duration - LAST - 1e-9]
    err = lambda key: max(abs(float(r[key]) - float(start[key])) for r in late)
    slide = max(float(r[f"{leg}_slide"]) for r in rows for leg in ("LF", "LH", "RH", "RF"))
    return {"x": err("x"), "z": err("z"), "pitch": err("pitch"), "slide": slide,
            "t_end": float(rows[-1]["t"])}


def run(binary: Path, robot_toml: Path, radius: float, scenario: Path, law: str, duration: float,
        out: Path) -> dict[str, float]:
    common.PUSHREC = binary
    started = time.time()
    result = run_case(scenario, law=law, duration=duration, settings=SceneSettings(foot_radius=radius),
                      controller="serve", robot=robot_toml, verbose=False)
    result.write_csv(out)
    figures = final_errors(out, duration)
    figures["fell"] = result.fell
    figures["seconds"] = time.time() - started
    return figures


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--radius", type=float, default=0.01)
    ap.add_argument("--law", default="optimal", choices=["paper", "consistent", "optimal"])
    ap.add_argument("--duration", type=float, default=8.0)
    ap.add_argument("--scenario", type=Path, default=common.SCENARIOS / "case_a.toml")
    ap.add_argument("--skip-build", action="store_true", help="use the binaries in target/verify-bin/")
    args = ap.parse_args()
    paper = load_robot(check_kernels.REPO_DIR / "robots" / "starleth18" / "robot.toml")
    balls = check_kernels.ball_variant(paper, args.radius)
    if not args.skip_build:
        for robot in (balls, paper):      # the paper's robot last: target/release/pushrec stays its own
            error = check_kernels.build_binary(robot)
            if error:
                print(error)
                return 1
    outdir = check_kernels.REPO_DIR / "target" / "mujoco"
    outdir.mkdir(parents=True, exist_ok=True)
    name = args.scenario.stem
    runs = {
        "rolling model": run(check_kernels.binary_path(balls), balls.toml_path, args.radius, args.scenario,
                             args.law, args.duration, outdir / f"{name}_{args.law}_balls.csv"),
        "point feet": run(check_kernels.binary_path(paper), paper.toml_path, args.radius, args.scenario,
                          args.law, args.duration, outdir / f"{name}_{args.law}_points.csv"),
    }
    lines = [f"# {name}, `{args.law}` law, MuJoCo feet r = {args.radius} m, {args.duration} s",
             "", f"Largest errors over the last {LAST} s; slide = largest tangential move of a foot centre.",
             "", "| controller model | x (mm) | z (mm) | pitch (rad) | slide (mm) | outcome | wall (s) |",
             "|---|---|---|---|---|---|---|"]
    for label, r in runs.items():
        outcome = f"stopped, {r['fell']}" if r["fell"] else "completed"
        lines.append(f"| {label} | {r['x'] * 1e3:.2f} | {r['z'] * 1e3:.2f} | {r['pitch']:.4f} | "
                     f"{r['slide'] * 1e3:.2f} | {outcome} | {r['seconds']:.0f} |")
    text = "\n".join(lines) + "\n"
    (outdir / "ball_feet.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
