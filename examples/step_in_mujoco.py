"""Push the paper's robot in MuJoCo beyond what it can stand, and let it step.

    .venv/bin/python examples/step_in_mujoco.py [--direction 45] [--force 333] [--controller package|serve]

Run it after `scripts/test`'s set-up (`.venv` with the `pushrec` package and
MuJoCo; `--controller serve` also needs `target/release/pushrec`). It builds
the MuJoCo scene of the paper's robot (StarlETH-like, 50 kg) from its URDF
(`verify/mujoco/scene.py`), pushes it for 0.1 s through the base origin,
diagonally by default at 333 N: 1.5× the 222 N it survives standing in our
simulator. It runs the push twice with `scenarios/robots/starleth18/flat.toml`:
once standing (no `[stepping]`) and once with the step supervisor
(`[stepping]` with its defaults), which lifts the foot the controller
unloads and steps it towards the capture point. It prints what happened:
each step's leg, time and foothold, the number of steps, and the final state,
and writes the stepping run's CSV and 3D replay page to
`target/mujoco/step_in_mujoco/`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "verify" / "mujoco"))
import stepping  # noqa: E402  (verify/mujoco/stepping.py: the scene, the loop and the survival rules)

LEGS = ("LF", "LH", "RH", "RF")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--direction", type=float, default=45.0, help="push direction in degrees (0 = +x, 90 = +y)")
    ap.add_argument("--force", type=float, default=333.0, help="push force, N, for 0.1 s")
    ap.add_argument("--controller", choices=["package", "serve"], default="package")
    ap.add_argument("--out", type=Path, default=REPO / "target" / "mujoco" / "step_in_mujoco")
    args = ap.parse_args()

    print(f"Pushing with {args.force:g} N for 0.1 s at {args.direction:g} degrees, then 5 s to recover.\n")
    standing = stepping.run_push(stepping.push_scenario(args.direction, args.force, stepping=False),
                                 controller=args.controller)
    print("standing:", "survived" if standing.survived else f"failed by {standing.failure}: {standing.why}")

    r = stepping.run_push(stepping.push_scenario(args.direction, args.force, stepping=True),
                          controller=args.controller, record=True, stop_on_failure=False)
    print("stepping:", "survived" if r.survived else f"failed by {r.failure}: {r.why}")
    for t, leg, at in r.footholds:
        print(f"  t = {t:.3f} s  {LEGS[leg]} lifts, aiming for ({at[0]:+.3f}, {at[1]:+.3f}) m")
    x, y, z, roll, pitch, yaw = r.final
    print(f"  {r.steps} steps completed; at the end the base is at ({x:+.3f}, {y:+.3f}) m, {z:.3f} m high, "
          f"roll {roll:+.4f}, pitch {pitch:+.4f}, yaw {yaw:+.4f} rad")
    print(f"  largest slide of a foot on the ground {r.max_slide * 1e3:.1f} mm; "
          f"the base, hips and knees stayed {r.min_clearance * 1e3:.0f} mm or more above the ground")
    csv_path, page = stepping.write_run(r, args.out)
    print(f"\nlog: {csv_path}")
    if page:
        print(f"replay (open in a browser): {page}")
    return 0 if r.survived else 1


if __name__ == "__main__":
    sys.exit(main())
