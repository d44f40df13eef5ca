"""Largest push (N, along case A's direction, case A's duration) the robot survives.

MuJoCo survival: no fall (run_case fall detection) and no foot sliding more
than 2 cm.  Our simulator: `pushrec simulate` on a temp scenario with the
force changed; survival per ours.survived without the recovery requirement
(no early end, no true contact force outside its cone).  Both bisections use a shortened horizon
(`--horizon`, default 3 s: a fall or a slide shows up within ~1 s of the push).

    .venv/bin/python verify/mujoco/bisect_push.py [--law paper] [--hi 2000] [--tol 5]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import common
from run_case import modified_scenario, run_case

CASE_A = common.SCENARIOS / "case_a.toml"


def bisect(survives, lo: float, hi: float, tol: float, log=print) -> tuple[float, float]:
    """(largest surviving, smallest failing) force; assumes survives(lo)."""
    if survives(hi):
        return hi, float("inf")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if survives(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi


def mujoco_survives(law: str | None, horizon: float, scenario: Path = CASE_A, log=print):
    def f(force: float) -> bool:
        r = run_case(scenario, law=law, force=force, duration=horizon)
        ok = r.fell is None and r.max_slide <= 0.02
        log(f"  mujoco {force:8.2f} N: {'survives' if ok else 'fails'} ({r.fell or 'no fall'}, "
            f"max slide {r.max_slide * 1e3:.2f} mm)")
        return ok
    return f


def ours_survives(law: str | None, horizon: float, scenario: Path = CASE_A, log=print):
    from ours import simulate, survived
    tmp = Path(tempfile.mkdtemp(prefix="pushrec_bisect_"))

    def f(force: float) -> bool:
        _, path = modified_scenario(scenario, law=law, force=force, duration=horizon, tmpdir=tmp)
        run = simulate(path, tmp / f"out_{force:.3f}")
        ok, why = survived(run, require_recovery=False)
        log(f"  ours   {force:8.2f} N: {'survives' if ok else 'fails'} ({why})")
        return ok
    return f


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--law", default=None, help="torque law (default: the scenario's)")
    ap.add_argument("--lo", type=float, default=0.0)
    ap.add_argument("--hi", type=float, default=2000.0)
    ap.add_argument("--tol", type=float, default=5.0)
    ap.add_argument("--horizon", type=float, default=3.0)
    ap.add_argument("--which", choices=["both", "mujoco", "ours"], default="both")
    a = ap.parse_args()
    if a.which in ("both", "mujoco"):
        print("MuJoCo:", bisect(mujoco_survives(a.law, a.horizon), a.lo, a.hi, a.tol))
    if a.which in ("both", "ours"):
        print("ours:", bisect(ours_survives(a.law, a.horizon), a.lo, a.hi, a.tol))


if __name__ == "__main__":
    main()
