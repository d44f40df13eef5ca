"""What the robot's torques, friction and reach allow against a push, computed
apart from the controller: why stepping raises the envelope where it does.

For a push in direction u the base must be slowed against u. At a base
position (the feet where they stand, the legs solved for it), a linear
programme over the stance feet's forces finds the largest deceleration
a (m/s²) of the base along −u with the base neither pitching, rolling nor
sinking (its other five accelerations zero, q̇ = 0, the stance feet held: q̈ =
S β̈), subject to the full dynamics ``M q̈ + G = [0; τ] + Jᵀ f``, the joint
torque limits of the URDF, the normal forces ≥ 0 (no tipping) and the
friction pyramid that circumscribes the cone (|f_t| ≤ μ f_n per axis, so an
upper bound on what the cone allows). Pinocchio gives M, G and J
(``model_pin.py``), CasADi's HiGHS solves the LP: neither is the controller.

It is computed on four feet and on each three-foot set (the leg of a step
lifted), at the nominal stance and with the base moved along u, and it says
which limits bind. The legs' reach gives the base's travel over planted feet
(until a stance leg is ``--reach-margin`` short of full extension, hip-pitch
joint to foot). The impulse bound on four feet: the base, pushed for 0.1 s by
a force F, slowed from the push's start at the LP's deceleration a(s) where
it is (s its travel along u, a from a 1 cm grid), must stop within that
travel; the largest such F·0.1 s. It bounds what any controller that keeps
the base level could do on these four footholds. Steps lift it only if
every leg that ends its travel first can be re-placed before a push just
above the bound brings the base there: the table gives both times (swings
of at least 0.2 s, Froude-scaled for the other robots). The measured
standing and stepping limits come from ``docs/stepping_<robot>.csv``.

    .venv/bin/python verify/stepping_budget.py [--robots starleth18 ...] [--md docs/stepping_budget.md]
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

from model_pin import PinModel, stance_map
from robot_toml import LEG_NAMES, default_robot_tomls, load_robot

REPO = Path(__file__).resolve().parents[1]
PUSH_DURATION = 0.1
DIRECTIONS = [22.5 * k for k in range(8)]  # 0–157.5°; the robots are symmetric left–right and fore–aft
SHIFTS = (0.0, 0.05, 0.10)
GRID = 0.01  # m, the travel grid of the impulse bound
MIN_SWING = 0.2  # s, the shortest swing the stepping issue allows the paper's robot (0.2–0.35 s)
PAPER_BASE_HEIGHT = 0.3735  # m; other robots' times scale by √(h / this), as sweeps/stepping/*.toml's


@dataclasses.dataclass(frozen=True)
class Support:
    """A configuration on the ground: q (18, the project's order), each foot's
    contact point (4×3, world, m) and which feet stand on it."""
    q: np.ndarray
    feet: np.ndarray
    stance: tuple[bool, ...]


class Budget:
    """One robot at its nominal stance, feet on flat ground (z = 0)."""

    def __init__(self, toml: Path, mu: float):
        self.robot = load_robot(toml)
        self.pm = PinModel(self.robot)
        self.mu = mu
        q = np.zeros(18)
        for i, leg in enumerate(self.robot.legs):
            q[6 + 3 * i:9 + 3 * i] = leg.stance
        q[2] = -self.pm.kernels(q, np.zeros(18))["feet"].reshape(4, 3)[:, 2].mean()
        standing = self.pm.kernels(q, np.zeros(18))
        self.q0 = q
        self.feet = standing["feet"].reshape(4, 3)
        self.nominal = Support(q, self.feet, (True,) * 4)
        self.mass = standing["M"][0, 0]
        self.tau_max = self.pm.model.effortLimit[self.pm.perm][6:]
        self.reach = self._full_reach()

    def _hips(self, q: np.ndarray) -> np.ndarray:
        model, data = self.pm.model, self.pm.data
        pin.forwardKinematics(model, data, self.pm.to_pin(q))
        return np.array([data.oMi[model.getJointId(leg.joints[1])].translation for leg in self.robot.legs])

    def _full_reach(self) -> np.ndarray:
        """Hip-pitch joint to foot contact point with the knee straight, per leg, m."""
        q = self.q0.copy()
        q[8::3] = 0.0
        hips = self._hips(q)  # also places the frames
        pin.updateFramePlacements(self.pm.model, self.pm.data)
        feet = np.array([self.pm.data.oMf[f].translation for f in self.pm.foot_frames])
        feet[:, 2] -= self.pm.radii  # the ball's lowest point on flat ground
        return np.linalg.norm(feet - hips, axis=1)

    def solved(self, q: np.ndarray, feet: np.ndarray, stance: tuple[bool, ...]) -> np.ndarray:
        """``q`` with each stance leg solved (Newton) to put its foot at ``feet`` (world, m)."""
        q = q.copy()
        for _ in range(30):
            k = self.pm.kernels(q, np.zeros(18))
            error = (feet - k["feet"].reshape(4, 3)).ravel()
            if max(np.abs(error[3 * l:3 * l + 3]).max() for l in range(4) if stance[l]) < 1e-10:
                return q
            for leg in (l for l in range(4) if stance[l]):
                rows, cols = slice(3 * leg, 3 * leg + 3), slice(6 + 3 * leg, 9 + 3 * leg)
                q[cols] += np.linalg.solve(k["J"][rows, cols], error[rows])
        raise RuntimeError(f"{self.robot.name}: no leg solution for the base at {q[:6]}")

    def shifted(self, support: "Support", shift: np.ndarray) -> np.ndarray:
        """The support's q with the base moved by ``shift`` (x, y) over its planted feet."""
        q = support.q.copy()
        q[:2] += shift
        return self.solved(q, support.feet, support.stance)

    def leg_travels(self, support: "Support", u: np.ndarray, margin: float) -> np.ndarray:
        """How far (m, to 1 mm) the base moves along u over each stance leg's planted foot before that leg
        is `margin` short of full reach (inf for a leg in the air)."""
        hips, travels = self._hips(support.q), np.full(4, np.inf)
        for l in (l for l in range(4) if support.stance[l]):
            s = 0.0
            while np.linalg.norm(support.feet[l] - (hips[l] + s * u)) < self.reach[l] - margin:
                s += 0.001
            travels[l] = s
        return travels

    def travel(self, support: "Support", u: np.ndarray, margin: float) -> float:
        """How far (m) the base moves along u over the planted feet before a stance leg is `margin` short of full reach."""
        return float(self.leg_travels(support, u, margin).min())

    def impulse(self, support: "Support", u: np.ndarray, margin: float) -> tuple[float, float]:
        """The support's travel along u (m) and its impulse bound (N·s)."""
        travel, bound, _ = self.impulse_profile(support, u, margin)
        return travel, bound

    def impulse_profile(self, support: "Support", u: np.ndarray, margin: float) -> tuple[float, float, np.ndarray]:
        """The support's travel along u (m), its impulse bound (N·s) and the deceleration every `GRID` m of travel."""
        travel = self.travel(support, u, margin)
        grid = np.arange(0.0, travel + 1e-9, GRID)
        decel = np.array([self.deceleration(self.shifted(support, s * u[:2]), u, support.stance)[0] for s in grid])
        return travel, impulse_bound(self.mass, decel, GRID), decel

    def solve(self, q: np.ndarray, u: np.ndarray, stance: tuple[bool, ...]):
        """The LP at q: the largest deceleration a along −u (m/s², ≥ 0), the
        stance feet's forces (world, N, leg order) and the constraint values
        (base rows, 12 torques, then 5 rows per stance foot); None if even
        a = 0 is infeasible (the stance cannot carry the robot)."""
        k = self.pm.kernels(q, np.zeros(18))
        M, G, J = k["M"], k["G"], k["J"]
        S, _ = stance_map(J.reshape(4, 3, 18), k["Jdot_qd"].reshape(4, 3))
        rows = np.hstack([[3 * l, 3 * l + 1, 3 * l + 2] for l in range(4) if stance[l]]).astype(int)
        beta = np.zeros(6)
        beta[:3] = -u
        qdd = S @ beta  # per unit of a; every other base acceleration zero
        x = ca.SX.sym("x", len(rows) + 1)
        f, a = x[:-1], x[-1]
        residual = ca.DM(M @ qdd) * a + ca.DM(G) - ca.mtimes(ca.DM(J[rows].T), f)
        g, lbg, ubg = [residual[:6], residual[6:]], [0.0] * 6 + list(-self.tau_max), [0.0] * 6 + list(self.tau_max)
        for i in range(len(rows) // 3):
            ft1, ft2, fn = f[3 * i], f[3 * i + 1], f[3 * i + 2]
            g += [fn, ft1 + self.mu * fn, self.mu * fn - ft1, ft2 + self.mu * fn, self.mu * fn - ft2]
            lbg += [0.0] * 5
            ubg += [ca.inf] * 5
        solver = ca.qpsol("lp", "highs", {"x": x, "f": -a, "g": ca.vertcat(*g)},
                          {"error_on_fail": False, "highs": {"output_flag": False}})
        r = solver(lbg=ca.DM(lbg), ubg=ca.DM(ubg), lbx=ca.DM([-ca.inf] * len(rows) + [-50.0]),
                   ubx=ca.DM([ca.inf] * len(rows) + [50.0]))
        if solver.stats()["return_status"] != "Optimal":
            return None
        sol = np.array(r["x"]).ravel()
        forces = np.zeros(12)
        forces[rows] = sol[:-1]
        gv = np.array(ca.evalf(ca.substitute(ca.vertcat(*g), x, r["x"]))).ravel()
        return max(sol[-1], 0.0) + 0.0, forces, gv

    def deceleration(self, q: np.ndarray, u: np.ndarray, stance: tuple[bool, ...]) -> tuple[float, list[str]]:
        """The LP's largest deceleration along −u (m/s², nan if the stance cannot stand) and the limits that bind."""
        solved = self.solve(q, u, stance)
        if solved is None:
            return float("nan"), ["cannot stand"]
        a, _, gv = solved
        return a, self._binding(gv, stance)

    def _binding(self, gv: np.ndarray, stance: tuple[bool, ...]) -> list[str]:
        joints = self.robot.joint_names
        tau = gv[6:18]
        out = [f"{joints[j]} {tau[j]:+.0f} N·m" for j in range(12) if abs(abs(tau[j]) - self.tau_max[j]) < 1e-6]
        legs = [LEG_NAMES[l] for l in range(4) if stance[l]]
        for i, leg in enumerate(legs):
            fn, *fric = gv[18 + 5 * i:23 + 5 * i]
            if fn < 1e-6:
                out.append(f"{leg} unloaded")
            elif min(fric) < 1e-6:
                out.append(f"{leg} friction")
        return out


def pushed_run(mass: float, decel: np.ndarray, grid: float, force: float) -> tuple[bool, float]:
    """A base of `mass` kg pushed by `force` (N) for 0.1 s and slowed from the
    push's start at `decel` (m/s², every `grid` m of travel): whether it stops
    within the travel, and when (s from the push's start) it stops or
    reaches the travel's end."""
    s, v, t, dt = 0.0, 0.0, 0.0, 1e-4
    while True:
        k = int(s / grid)
        if k >= len(decel) - 1:
            return False, t
        a = decel[k] + (decel[k + 1] - decel[k]) * (s / grid - k)
        v += ((force / mass if t < PUSH_DURATION else 0.0) - a) * dt
        s, t = s + max(v, 0.0) * dt, t + dt
        if t > PUSH_DURATION and v <= 0.0:
            return True, t


def impulse_bound(mass: float, decel: np.ndarray, grid: float) -> float:
    """The largest 0.1 s push impulse (N·s) a base of `mass` kg stops within the
    travel of `decel` (the deceleration, m/s², every `grid` m of travel),
    slowed at that deceleration from the push's start."""
    lo, hi = 0.0, 50.0 * mass
    while hi - lo > 0.05:
        force = 0.5 * (lo + hi)
        lo, hi = (force, hi) if pushed_run(mass, decel, grid, force)[0] else (lo, force)
    return lo * PUSH_DURATION


def end_of_travel_time(mass: float, decel: np.ndarray, grid: float, impulse: float) -> float:
    """When (s from the push's start) a base pushed with `impulse` (N·s) over
    0.1 s, slowed at `decel`, reaches the end of its travel (inf if it stops first)."""
    stopped, t = pushed_run(mass, decel, grid, impulse / PUSH_DURATION)
    return math.inf if stopped else t


def measured(robot: str) -> dict[tuple[float, str], float]:
    """(direction, variant) → the sweep's survived impulse, N·s, from docs/stepping_<robot>.csv."""
    path = REPO / "docs" / f"stepping_{robot}.csv"
    if not path.exists():
        return {}
    with open(path, newline="") as f:
        return {(float(r["direction_deg"]), r["variant"]): float(r["impulse_Ns"]) for r in csv.DictReader(f)}


def robot_section(budget: Budget, margin: float) -> list[str]:
    name, legs = budget.robot.name, LEG_NAMES
    limits = measured(name)
    lines = [f"### {name}", "",
             f"Mass {budget.mass:.2f} kg, the URDF's torque limits {', '.join(f'{t:g}' for t in sorted(set(budget.tau_max)))} N·m, "
             f"μ {budget.mu}, full reach (hip pitch to foot) {budget.reach.min():.3f} m, "
             f"nominal {np.linalg.norm(budget.feet - budget._hips(budget.q0), axis=1).min():.3f} m.", "",
             "| push (°) | a, 4 feet (m/s²) | binding | a with one leg lifted: " + ", ".join(legs)
             + " | a, 4 feet, base moved 5 / 10 cm along the push | travel (m) | legs within 1 cm of it "
             "| impulse bound, 4 feet (N·s) | the base at the travel's end, pushed at the bound (s) "
             "| re-placing those legs one / two at a time (s) | measured standing / stepping (N·s) |",
             "|---:|---:|---|---|---|---:|---:|---:|---:|---|---|"]
    swing = MIN_SWING * math.sqrt(budget.q0[2] / PAPER_BASE_HEIGHT)
    for deg in DIRECTIONS:
        u = np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg)), 0.0])
        a4, binding = budget.deceleration(budget.q0, u, (True,) * 4)
        three = [budget.deceleration(budget.q0, u, tuple(l != k for l in range(4)))[0] for k in range(4)]
        moved = [budget.deceleration(budget.shifted(budget.nominal, s * u[:2]), u, (True,) * 4)[0]
                 for s in SHIFTS[1:]]
        travel, bound, decel = budget.impulse_profile(budget.nominal, u, margin)
        binding_legs = int((budget.leg_travels(budget.nominal, u, margin) < travel + GRID).sum())
        arrival = end_of_travel_time(budget.mass, decel, GRID, 1.001 * bound)
        stand, step = limits.get((deg, "standing")), limits.get((deg, "stepping"))
        meas = f"{stand:.1f} / {step:.1f}" if stand is not None and step is not None else "–"
        lines.append(f"| {deg:g} | {a4:.2f} | {'; '.join(binding) or '–'} | "
                     + ", ".join("cannot stand" if math.isnan(a) else f"{a:.2f}" for a in three) + " | " + " / ".join(f"{a:.2f}" for a in moved)
                     + f" | {travel:.3f} | {binding_legs} | {bound:.1f} | {arrival:.3f} "
                     f"| {binding_legs * swing:.2f} / {math.ceil(binding_legs / 2) * swing:.2f} | {meas} |")
    return lines + [""]


def steps_cannot_lift_the_bound_note() -> str:
    """Why the four-foot bound also bounds stepping, under its assumptions."""
    return ("Beyond the bound the base reaches the end of its travel still moving, no later than the column "
            "*the base at the travel's end* (a larger push gets there sooner, and fewer feet decelerate it no more "
            "than four: the three-foot LP is the four-foot one with a foot's force held at zero). The base can "
            "go on only once every leg that ends its travel there has a new foothold, and with swings of at "
            f"least {MIN_SWING:g} s (the issue's 0.2–0.35 s for the paper's robot; the other robots' Froude-scaled by "
            f"√(h / {PAPER_BASE_HEIGHT} m), as `sweeps/stepping/` scales the supervisor's times), the first lifted at the push's start, that takes "
            "the column *re-placing those legs*. Where that is later, no such stepping pattern that keeps the "
            "base level and the legs short of full reach stops a push above the bound: one leg at a time, as "
            "the step supervisor swings, or two.")


WALK_PHASES = [4.0 + 0.25 * k for k in range(8)]  # verify/pushed_walk.py's push starts
WALK_DIRECTIONS = (0.0, 90.0, 180.0, 270.0)


def walk_supports(budget: Budget, log: Path) -> list[tuple[float, Support]]:
    """The supports of an unpushed walk at the pushed walk's push starts: the
    base pose and stance set from its log, each foot at its last planned
    foothold (z = 0; the nominal place before its first step), legs solved."""
    with open(log, newline="") as f:
        rows = list(csv.DictReader(f))
    feet, out, phases = budget.feet.copy(), [], list(WALK_PHASES)
    for row in rows:
        t = float(row["t"])
        for l, leg in enumerate(LEG_NAMES):
            if row[f"swing_{leg}"] == "1":
                feet[l] = [float(row[f"foothold_{leg}_x"]), float(row[f"foothold_{leg}_y"]), 0.0]
        if phases and t >= phases[0] - 1e-9:
            stance = tuple(str(l + 1) in row["stance"] for l in range(4))
            q = budget.q0.copy()
            q[:6] = [float(row[k]) for k in ("x", "y", "z", "roll", "pitch", "yaw")]
            out.append((phases.pop(0), Support(budget.solved(q, feet, stance), feet.copy(), stance)))
    return out


def walk_section(budget: Budget, binary: Path, margin: float) -> list[str]:
    """The impulse bound of the walk's support at each push start of verify/pushed_walk.py against its push."""
    limits = measured(budget.robot.name)
    scenario = (REPO / "scenarios" / "walk_forward.toml").read_text().replace("duration = 20.0", "duration = 6.5")
    scenario = "\n".join("snapshots = []" if l.startswith("snapshots") else l for l in scenario.splitlines())
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "walk.toml").write_text(scenario)
        subprocess.run([str(binary), "simulate", str(Path(tmp) / "walk.toml"), "--out", str(Path(tmp) / "out")],
                       check=True, capture_output=True)
        supports = walk_supports(budget, Path(tmp) / "out" / "log.csv")
    head = " | ".join(f"{d:g}° ({limits.get((d, 'standing'), float('nan')):.1f})" for d in WALK_DIRECTIONS)
    lines = [f"### {budget.robot.name} walking (`walk_forward`)", "",
             "The impulse bound (N·s) of the support at each push start of `verify/pushed_walk.py` (the stance feet "
             "where they stand, the base where the unpushed walk has it), against the push there: the standing limit "
             "in brackets.", "", f"| push start | stance | {head} |", "|---|---|" + "---:|" * len(WALK_DIRECTIONS)]
    for t, support in supports:
        cells = []
        for deg in WALK_DIRECTIONS:
            u = np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg)), 0.0])
            cells.append(f"{budget.impulse(support, u, margin)[1]:.1f}")
        stance = "".join(LEG_NAMES[l] + " " for l in range(4) if support.stance[l]).strip()
        lines.append(f"| {t:.2f} s | {stance} | " + " | ".join(cells) + " |")
    return lines + [""]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="*", default=None, help="robot names (default: the four verified)")
    parser.add_argument("--mu", type=float, default=0.5)
    parser.add_argument("--reach-margin", type=float, default=0.02, help="m short of full reach (the supervisor's)")
    parser.add_argument("--md", type=Path, default=None, help="write the tables here")
    parser.add_argument("--walk", type=Path, default=None, metavar="BINARY",
                        help="also the paper robot's walk: run walk_forward with this pushrec binary")
    args = parser.parse_args(argv)
    tomls = [t for t in default_robot_tomls() if args.robots is None or t.parent.name in args.robots]
    if args.robots and len(tomls) != len(args.robots):
        parser.error(f"unknown robot among {args.robots}")
    lines = ["# What torque, friction and reach allow against a push", "",
             "Written by `verify/stepping_budget.py` (see its docstring): the largest deceleration of the base "
             "against the push (m/s²) that the joint torque limits, the friction pyramid around the cone and "
             "non-negative normal forces allow, with the base not pitching, rolling or sinking (Pinocchio's M, G "
             "and J; an LP solved by HiGHS), on four feet and with each leg lifted, at the nominal stance and "
             "with the base moved along the push over the planted feet; the base's travel before a leg is "
             f"{args.reach_margin * 100:g} cm short of full reach; the impulse that four feet could stop within "
             "that travel at that deceleration; and the sweeps' measured limits. The robots are symmetric, so "
             "0–157.5° stand for all 16 directions.", "", steps_cannot_lift_the_bound_note(), ""]
    for toml in tomls:
        print(f"{toml.parent.name} ...", file=sys.stderr, flush=True)
        budget = Budget(toml, args.mu)
        lines += robot_section(budget, args.reach_margin)
        if args.walk and toml.parent.name == "starleth18":
            lines += walk_section(budget, args.walk, args.reach_margin)
    text = "\n".join(lines)
    if args.md:
        args.md.write_text(text)
        print(f"wrote {args.md}", file=sys.stderr)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
