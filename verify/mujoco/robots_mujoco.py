"""Every verified robot's flat-ground push in MuJoCo, on its own feet.

    .venv/bin/python verify/mujoco/robots_mujoco.py [--skip-build]

For each robot of ``robots/`` and ``verify/robots/`` (the paper's robot,
ANYmal B, HyQ, Solo12): ``pushrec`` built for that robot
(``target/verify-bin/``, as ``verify/check_kernels.py`` builds it), then its
``scenarios/robots/<name>/flat.toml`` (the `optimal` law, its own gains, its
0.1 s push) run in a MuJoCo scene of that robot through ``pushrec serve``.
The feet are the robot's own: spheres of its ``foot_radius`` with the floor
through the origin for ball feet (HyQ), 0.001 m spheres for point feet.
Reported per robot: the final base errors, the largest tangential move of a
foot (slide; the issue's limit is 5 mm) and whether it recovered (within 1 cm
and 0.02 rad at the end); written to ``target/mujoco/robots_mujoco.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))
import check_kernels  # noqa: E402
import common  # noqa: E402
from robot_toml import default_robot_tomls, load_robot  # noqa: E402
from run_case import run_case  # noqa: E402

SLIDE_LIMIT = 0.005   # m


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--skip-build", action="store_true", help="use the binaries in target/verify-bin/")
    args = ap.parse_args()
    robots = [load_robot(t) for t in default_robot_tomls()]
    paper = [r for r in robots if r.name == "starleth18"]
    robots = [r for r in robots if r.name != "starleth18"] + paper   # the paper's robot built last
    if not args.skip_build:
        for robot in robots:
            error = check_kernels.build_binary(robot)
            if error:
                print(error)
                return 1
    lines = ["| robot | foot radius (m) | final |Δx| (mm) | final |Δz| (mm) | final |Δpitch| (rad) | "
             "max slide (mm) | peak |τ| (N·m) | outcome |", "|---|---|---|---|---|---|---|---|"]
    failed = 0
    for robot in robots:
        common.PUSHREC = check_kernels.binary_path(robot)
        scenario = check_kernels.REPO_DIR / "scenarios" / "robots" / robot.toml_path.parent.name / "flat.toml"
        r = run_case(scenario, controller="serve", robot=robot.toml_path)
        e = r.final_error
        ok = r.recovered and r.max_slide < SLIDE_LIMIT and r.not_ok == 0
        failed += not ok
        outcome = "recovered" if ok else f"FAILED ({r.fell or 'not recovered'})"
        lines.append(f"| {robot.name} | {max(robot.foot_radii):g} | {e[0] * 1e3:.2f} | {e[2] * 1e3:.2f} | "
                     f"{e[4]:.4f} | {r.max_slide * 1e3:.3f} | {r.peak_tau:.2f} | {outcome} |")
        print(lines[-1], flush=True)
    out = check_kernels.REPO_DIR / "target" / "mujoco" / "robots_mujoco.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
