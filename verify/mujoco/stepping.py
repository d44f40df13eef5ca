"""Stepping in MuJoCo: the paper's robot pushed beyond its standing limit, with
the step supervisor (`[stepping]`) running inside the controller.

    .venv/bin/python verify/mujoco/stepping.py ratio [--ratio 1.5] [--jobs 2] [--out target/mujoco/stepping]
    .venv/bin/python verify/mujoco/stepping.py envelope [--jobs 2] [--upper 1200] [--tolerance 20]
        [--horizon 5] [--ours DIR] [--out target/mujoco/stepping]
    .venv/bin/python verify/mujoco/stepping.py one --direction 45 --force 333 [--standing]
        [--controller serve] [--out target/mujoco/stepping]

The scenario is `scenarios/robots/starleth18/flat.toml` (50 kg, flat, μ 0.5,
optimal law, Kp 20 / Kv 15), its push replaced by one of `--push-duration`
(0.1 s) through the base origin from 0.5 s in the direction asked, and
`[stepping]` (the supervisor's defaults) added for the stepping runs.  The
controller is `pushrec.Controller` (default) or `pushrec serve --stdio`
(`--controller serve`); each tick it gets `t`, `q`, `qd` and `contact`
(MuJoCo's feet with a positive normal force, as `lift_leg.py` sends it).

The scene is `scene.py`'s: the paper's robot is a point-foot robot, so its
feet are 1 mm spheres centred at the foot points, the floor offset by 1 mm
(the "ball feet" of the other MuJoCo checks).  The only collision geometry is
those spheres, so MuJoCo cannot report another body touching the ground;
"body contact" is judged from the kinematics: the base origin, a hip or a
knee (the origins of the bodies other than the base: thigh and shank frames)
closer than `BODY_CLEARANCE` to the ground plane.

Survival (each rule checked every tick, the first broken one names the failure):

* **fall**: the base 0.15 m below its start or tilted 0.6 rad (as run.rs);
* **body**: the body contact above;
* **slide**: a stance foot (one in the answer's stance set) moving more than
  1 cm in the ground plane from where its stance began;
* **not-still**: over the last 0.5 s of the run not every tick has four feet
  in the answer's stance set and in MuJoCo contact, the base slower than
  1 cm/s and within 1 cm / 0.01 rad of the base target the controller holds
  (the supervisor's final target with stepping, the start pose without).

`ratio` runs 8 directions at `--ratio` times our simulator's standing limit
(the table `OUR_STANDING` below, from our sweep) standing and stepping and
writes OUT/ratio.md and OUT/ratio.csv.  `envelope` bisects the largest
surviving force per direction, standing and stepping (bisection as
envelope.py: the lower bound first, then halving [lower, upper] to
`--tolerance`), and writes OUT/envelope.md and OUT/envelope.csv beside our
simulator's envelope (`pushrec sweep` of an 8-direction copy of
`sweeps/stepping/starleth18.toml` with the same horizon; `--ours DIR` reads
one already run).  `one` runs a single push and writes its CSV and replay
page (`pushrec.write_replay`).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import common  # noqa: E402
from lift_leg import feet_in_contact  # noqa: E402
from run_case import LEGS  # noqa: E402
from scene import build_scene, initial_state, terrain_of  # noqa: E402
from state import foot_positions, to_q  # noqa: E402

FLAT = common.SCENARIOS / "robots" / "starleth18" / "flat.toml"
DIRECTIONS = [45.0 * k for k in range(8)]
# Our simulator's standing limits (N, 0.1 s push through the base origin), from
# `pushrec sweep sweeps/stepping/starleth18.toml` (the `standing` variant).
OUR_STANDING = {0.0: 467.0, 45.0: 222.0, 90.0: 421.0, 135.0: 222.0, 180.0: 467.0, 225.0: 222.0,
                270.0: 421.0, 315.0: 222.0}
FALL_HEIGHT, FALL_TILT = 0.15, 0.6
SLIDE_LIMIT = 0.01
BODY_CLEARANCE = 0.02
STILL_WINDOW, STILL_SPEED, STILL_POSITION, STILL_ANGLE = 0.5, 0.01, 0.01, 0.01


def push_scenario(direction_deg: float, force: float, stepping: bool, horizon: float = 5.0,
                  push_start: float = 0.5, push_duration: float = 0.1, settings: dict | None = None) -> dict:
    """flat.toml with one push and, for stepping, a `[stepping]` table."""
    s = tomllib.loads(FLAT.read_text())
    a = math.radians(direction_deg)
    s["name"] = f"starleth18_{'stepping' if stepping else 'standing'}_{direction_deg:g}deg_{force:g}N"
    s["description"] = f"{force:g} N for {push_duration:g} s at {direction_deg:g}° through the base origin"
    s["push"] = {"force": float(force), "direction": [math.cos(a), math.sin(a), 0.0], "point": [0.0, 0.0, 0.0],
                 "start": push_start, "duration": push_duration}
    s["duration"] = push_start + push_duration + horizon
    s["snapshots"] = []
    s.pop("paper", None)
    if stepping:
        s["stepping"] = dict(settings or {})
    return s


@dataclasses.dataclass
class StepRun:
    scenario: dict
    stepping: bool
    failure: str | None          # fall / body / slide / not-still, or None: survived
    why: str
    steps: int
    footholds: list              # (t, leg, [x, y, z]) at each swing start
    final: np.ndarray            # base pose at the end (6)
    target: np.ndarray           # base target at the end (6)
    max_slide: float             # m
    min_clearance: float         # m, base / hip / knee above the ground
    wall: float
    ticks: int
    log: dict | None = None      # with record=True: arrays for the CSV and the replay page

    @property
    def survived(self) -> bool:
        return self.failure is None

    def summary(self) -> str:
        e = np.abs(self.final - self.target)
        return (f"{self.scenario['name']}: {'survived' if self.survived else 'FAILED by ' + self.failure}"
                f"{'' if self.survived else ' (' + self.why + ')'}; {self.steps} steps; base at end "
                f"({self.final[0]:+.3f}, {self.final[1]:+.3f}, {self.final[2]:.3f}) m, "
                f"{e[:3].max() * 1e3:.1f} mm / {e[3:].max():.4f} rad from its target; largest stance slide "
                f"{self.max_slide * 1e3:.2f} mm; {self.ticks} ticks, {self.wall:.1f} s wall")


def ask_controller(scene, d, ctrl, t: float):
    """One control tick's question: the measured state and feet contacts of
    MuJoCo's data ``d`` sent to ``ctrl`` at time ``t``. Returns the answer
    and what was measured: (answer, q, qd, contact, contact forces)."""
    q, qd = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
    contact, forces = feet_in_contact(scene, d)
    return ctrl.ask(t, q, qd, contact), q, qd, contact, forces


def run_push(scenario: dict, controller: str = "package", record: bool = False,
             stop_on_failure: bool = True) -> StepRun:
    """One push in MuJoCo, judged by the survival rules of the module docs."""
    stepping = "stepping" in scenario
    terrain = terrain_of(scenario)
    scene = build_scene(terrain)
    m = scene.model
    d = mujoco.MjData(m)
    q0, d.qpos[:], d.qvel[:] = initial_state(scene)
    mujoco.mj_forward(m, d)
    dt = 1.0 / float(scenario["control"].get("rate_hz", 1000.0))
    sub = max(1, round(dt / m.opt.timestep))
    ticks = round(float(scenario["duration"]) / dt)
    push = common.BasePush(scenario["push"])
    nrm = terrain.normal
    base_id = scene.base_body
    limbs = [b for b in range(1, m.nbody) if b != base_id and not m.body(b).name.endswith("_pad")]
    window_start = float(scenario["duration"]) - STILL_WINDOW
    ctrl = {"package": common.ScenarioPackage, "serve": common.ScenarioServe}[controller](scenario)
    anchor: list[np.ndarray | None] = [None] * 4
    failure, why = None, ""
    max_slide, min_clear = 0.0, math.inf
    footholds, steps, swinging = [], 0, [False] * 4
    target = q0[:6].copy()
    still_bad = None
    rows = [] if record else None
    t0 = time.time()
    k = 0
    try:
        ask_controller(scene, d, ctrl, 0.0)      # priming tick, as run_case.py / run.rs
        for k in range(ticks):
            t = k * dt
            ans, q, qd, contact, forces = ask_controller(scene, d, ctrl, t)
            d.ctrl[:] = np.array(ans["tau"], float)
            stance = str(ans.get("stance", ""))
            if ans.get("base_desired") is not None:
                target = np.array(ans["base_desired"], float)
            phase = ans.get("phase") or ["stance"] * 4
            for leg in range(4):
                up = phase[leg] == "swing"
                if up and not swinging[leg]:
                    footholds.append((t, leg, list(ans["foothold"][leg])))
                swinging[leg] = up
            steps = int(ans.get("steps") or 0)
            mujoco.mj_kinematics(m, d)
            feet = foot_positions(m, d, scene.foot_sites).reshape(4, 3)
            slide = np.zeros(4)
            for leg in range(4):
                if str(leg + 1) not in stance:
                    anchor[leg] = None
                    continue
                if anchor[leg] is None:
                    anchor[leg] = feet[leg].copy()
                disp = feet[leg] - anchor[leg]
                slide[leg] = np.linalg.norm(disp - (disp @ nrm) * nrm)
            max_slide = max(max_slide, float(slide.max()))
            clear = min(float(d.xpos[b] @ nrm) for b in [base_id] + limbs)
            min_clear = min(min_clear, clear)
            if record:
                rows.append({"t": t, "q": q.copy(), "qd": qd.copy(), "force_true": forces.copy(),
                             "force_predicted": np.array(ans.get("forces_predicted") or [np.nan] * 12).reshape(4, 3),
                             "edge_moments": np.array(ans.get("edge_moments") or [np.nan] * 4, float),
                             "push": push.force_at(t),
                             "base_desired": target.copy(), "contact": list(contact), "stance": stance,
                             "phase": list(phase), "steps": steps, "capture_point": ans.get("capture_point"),
                             "swing_target": np.array([x if x is not None else [0.0] * 3
                                                       for x in (ans.get("swing_target") or [None] * 4)], float),
                             "slide": slide.copy(), "ok": bool(ans.get("ok"))})
            # The rules (the first broken one names the failure).
            broken = None
            if q0[2] - q[2] > FALL_HEIGHT or max(abs(q[3] - q0[3]), abs(q[4] - q0[4])) > FALL_TILT \
                    or not np.all(np.isfinite(d.qpos)):
                broken = ("fall", f"t = {t:.3f} s: base {q0[2] - q[2]:.3f} m low, roll {q[3]:.2f}, pitch {q[4]:.2f}")
            elif clear < BODY_CLEARANCE:
                body = min([base_id] + limbs, key=lambda b: d.xpos[b] @ nrm)
                broken = ("body", f"t = {t:.3f} s: {m.body(body).name} {clear * 1e3:.1f} mm above the ground")
            elif slide.max() > SLIDE_LIMIT:
                broken = ("slide", f"t = {t:.3f} s: {LEGS[int(slide.argmax())]} slid {slide.max() * 1e3:.1f} mm")
            if broken and failure is None:
                failure, why = broken
                if stop_on_failure:
                    break
            if t >= window_start - 1e-9 and still_bad is None:
                err = np.abs(q[:6] - target)
                speed = float(np.linalg.norm(qd[:3]))
                if stance != "1234" or not all(contact):
                    still_bad = f"t = {t:.3f} s: stance {stance}, contact {contact}"
                elif speed > STILL_SPEED:
                    still_bad = f"t = {t:.3f} s: base speed {speed * 1e3:.1f} mm/s"
                elif err[:3].max() > STILL_POSITION or err[3:].max() > STILL_ANGLE:
                    still_bad = f"t = {t:.3f} s: {err[:3].max() * 1e3:.1f} mm / {err[3:].max():.4f} rad from the target"
            for s in range(sub):
                push.apply(scene, d, t + s * m.opt.timestep)
                mujoco.mj_step(m, d)
    finally:
        ctrl.close()
    if failure is None and still_bad is not None:
        failure, why = "not-still", still_bad
    qend, _ = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
    log = None
    if record:
        log = {key: np.array([r[key] for r in rows]) for key in rows[0]} if rows else {}
        log["joint_names"] = scene.robot.joint_names
    return StepRun(scenario, stepping, failure, why, steps, footholds, qend[:6], target, max_slide, min_clear,
                   time.time() - t0, k + 1, log)


# ----------------------------------------------------------------------------- CSV and the replay page

def write_run(r, out: Path, label: str | None = None) -> tuple[Path, Path | None]:
    """The recorded run's CSV and replay page under `out` (stem = scenario name); `r` is a
    StepRun or anything with its `scenario`, `stepping` and `log` (walking.py's WalkRun)."""
    out.mkdir(parents=True, exist_ok=True)
    log = r.log
    stem = r.scenario["name"]
    csv_path = out / f"{stem}.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "x", "y", "z", "roll", "pitch", "yaw", "x_d", "y_d", "stance", "steps", "xi_x", "xi_y"]
                   + [f"{l}_contact" for l in LEGS] + [f"{l}_slide" for l in LEGS]
                   + [f"{l}_f{a}" for l in LEGS for a in "xyz"] + [f"q_{j}" for j in log["joint_names"]])
        for i in range(len(log["t"])):
            xi = log["capture_point"][i] if log["capture_point"][i] is not None else [math.nan, math.nan]
            w.writerow([f"{log['t'][i]:.4f}", *(f"{v:.9g}" for v in log["q"][i][:6]),
                        f"{log['base_desired'][i][0]:.9g}", f"{log['base_desired'][i][1]:.9g}", log["stance"][i],
                        int(log["steps"][i]), f"{xi[0]:.6g}", f"{xi[1]:.6g}",
                        *(int(c) for c in log["contact"][i]), *(f"{v:.6g}" for v in log["slide"][i]),
                        *(f"{v:.6g}" for v in log["force_true"][i].reshape(12)),
                        *(f"{v:.9g}" for v in log["q"][i][6:])])
    page = None
    try:
        import pushrec
        run = {"label": label or f"MuJoCo, {'stepping' if r.stepping else 'standing'}",
               "t": np.ascontiguousarray(log["t"], float), "q": np.ascontiguousarray(log["q"], float),
               "force_true": np.ascontiguousarray(log["force_true"], float),
               "push": np.ascontiguousarray(log["push"], float),
               "base_desired": np.ascontiguousarray(log["base_desired"], float),
               # The stance set of each tick, so the page draws the swing foot in the air.
               "stance": np.ascontiguousarray([[1.0 if p == "stance" else 0.0 for p in ph] for ph in log["phase"]]),
               "swing_target": np.ascontiguousarray(log["swing_target"], float)}
        for key in ("force_predicted", "edge_moments"):
            if np.isfinite(log[key]).all():
                run[key] = np.ascontiguousarray(log[key], float)
        page = out / f"{stem}.replay.html"
        pushrec.write_replay(page, r.scenario, [run], title=f"{stem} in MuJoCo")
    except Exception as e:   # the page is a convenience; the CSV is the record
        print(f"no replay page: {e}", file=sys.stderr)
        page = None
    return csv_path, page


# ----------------------------------------------------------------------------- pools, ratio, envelope

def _attempt(args) -> dict:
    direction, force, stepping, horizon, controller = args
    r = run_push(push_scenario(direction, force, stepping, horizon), controller=controller)
    return {"direction_deg": direction, "force_N": force, "stepping": stepping, "failure": r.failure or "",
            "why": r.why, "steps": r.steps, "max_slide_mm": r.max_slide * 1e3, "wall_s": r.wall}


def _bisect(args) -> dict:
    direction, stepping, lower, upper, tol, horizon, controller = args
    runs = 0

    def fails(force):
        nonlocal runs
        runs += 1
        return _attempt((direction, force, stepping, horizon, controller))["failure"] or None

    start = time.time()
    max_force, fail_force, failure = common.largest_survived(fails, lower, upper, tol)
    return {"direction_deg": direction, "variant": "stepping" if stepping else "standing",
            "max_force_N": max_force, "fail_force_N": fail_force, "failed_by": failure, "runs": runs,
            "wall_s": time.time() - start}


def load_text() -> str:
    """The load averages over 1, 5 and 15 minutes (`uptime`'s)."""
    try:
        return " / ".join(open("/proc/loadavg").read().split()[:3])
    except OSError:
        return "?"


def ratio(args) -> int:
    tasks = [(d, args.ratio * OUR_STANDING[d], s, args.horizon, args.controller)
             for d in DIRECTIONS for s in (False, True)]
    load0, start = load_text(), time.time()
    rows = common.pool_map(_attempt, tasks, args.jobs, "runs")
    wall = time.time() - start
    rows.sort(key=lambda r: (r["direction_deg"], r["stepping"]))
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    keys = ["direction_deg", "force_N", "stepping", "failure", "why", "steps", "max_slide_mm", "wall_s"]
    with open(out / "ratio.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = [f"# Stepping in MuJoCo: {args.ratio:g}× our standing limit, 8 directions", "",
             f"flat.toml (starleth18, μ 0.5, optimal, Kp 20 / Kv 15), a 0.1 s push through the base origin at "
             f"{args.ratio:g}× our simulator's standing limit for its direction, {args.horizon:g} s after the push. "
             f"Survival: no fall, no base/hip/knee within {BODY_CLEARANCE * 1e3:.0f} mm of the ground, no stance foot "
             f"sliding {SLIDE_LIMIT * 1e2:.0f} cm, and for the last {STILL_WINDOW} s four feet down and in contact, "
             f"the base under {STILL_SPEED * 1e2:.0f} cm/s and within {STILL_POSITION * 1e2:.0f} cm / "
             f"{STILL_ANGLE} rad of its target (`verify/mujoco/stepping.py ratio`).", "",
             "| direction (°) | force (N) | standing | stepping | steps | stepping's largest slide (mm) | "
             "standing fails and stepping survives |", "|---|---|---|---|---|---|---|"]
    for d in DIRECTIONS:
        st = next(r for r in rows if r["direction_deg"] == d and not r["stepping"])
        sp = next(r for r in rows if r["direction_deg"] == d and r["stepping"])
        verdict = "yes" if st["failure"] and not sp["failure"] else "no"
        lines.append(f"| {d:g} | {st['force_N']:.0f} | {st['failure'] or 'survived'} | "
                     f"{sp['failure'] or 'survived'} | {sp['steps']} | {sp['max_slide_mm']:.2f} | {verdict} |")
    lines += ["", f"Wall {wall:.0f} s on {args.jobs} processes; load average (1, 5, 15 min) {load0} at the start, "
              f"{load_text()} at the end.", ""]
    for r in rows:
        if r["failure"]:
            lines.append(f"- {r['direction_deg']:g}° {'stepping' if r['stepping'] else 'standing'}: "
                         f"{r['failure']} ({r['why']})")
    (out / "ratio.md").write_text("\n".join(lines) + "\n")
    print((out / "ratio.md").read_text())
    return 0


def our_envelope(horizon: float, out: Path, ours: Path | None) -> dict:
    """Our simulator's standing and stepping envelope in the 8 directions (`pushrec sweep`)."""
    if ours is None:
        ours = out / "ours"
        if not (ours / "results.csv").exists():
            spec = tomllib.loads((common.REPO / "sweeps" / "stepping" / "starleth18.toml").read_text())
            text = (common.REPO / "sweeps" / "stepping" / "starleth18.toml").read_text()
            text = text.replace("directions = 16", "directions_deg = "
                                + "[" + ", ".join(f"{d:g}" for d in DIRECTIONS) + "]")
            text = text.replace(f"horizon = {spec['bisection']['horizon']}", f"horizon = {horizon}")
            text = text.replace('base = "../../scenarios', f'base = "{common.REPO}/scenarios')
            ours.mkdir(parents=True, exist_ok=True)
            path = ours / "spec.toml"
            path.write_text(text)
            print(f"running `pushrec sweep {path} --out {ours}`", file=sys.stderr)
            subprocess.run([str(common.PUSHREC), "sweep", str(path), "--out", str(ours)], check=True,
                           stdout=subprocess.DEVNULL)
    with open(ours / "results.csv") as f:
        return {(r["variant"], round(float(r["direction_deg"]), 6)): r for r in csv.DictReader(f)}


def envelope(args) -> int:
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    t_ours = time.time()
    ours = our_envelope(args.horizon, out, args.ours)
    t_ours = time.time() - t_ours
    tasks = [(d, s, 0.0, args.upper, args.tolerance, args.horizon, args.controller)
             for s in (False, True) for d in DIRECTIONS]
    load0, start = load_text(), time.time()
    rows = common.pool_map(_bisect, tasks, args.jobs, "bisections")
    wall = time.time() - start
    rows.sort(key=lambda r: (r["variant"], r["direction_deg"]))
    for r in rows:
        o = ours.get((r["variant"], round(r["direction_deg"], 6)), {})
        r["ours_max_force_N"] = float(o.get("max_force_N", "nan"))
        r["ours_failed_first"] = o.get("failed_first", "")
    keys = ["variant", "direction_deg", "max_force_N", "fail_force_N", "failed_by", "runs", "wall_s",
            "ours_max_force_N", "ours_failed_first"]
    with open(out / "envelope.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows({k: r[k] for k in keys} for r in rows)
    (out / "envelope.json").write_text(json.dumps({"wall_s": wall, "jobs": args.jobs, "load_start": load0,
                                                   "load_end": load_text(), "ours_wall_s": t_ours}) + "\n")
    lines = ["# Stepping envelope in MuJoCo, 8 directions, standing and stepping", "",
             f"Largest surviving force (N) of a 0.1 s push through the base origin, flat.toml (starleth18, μ 0.5, "
             f"optimal, Kp 20 / Kv 15), {args.horizon:g} s after the push; bisected in [0, {args.upper:g}] N to "
             f"{args.tolerance:g} N. MuJoCo survival as in `verify/mujoco/stepping.py` (no fall, no body within "
             f"{BODY_CLEARANCE * 1e3:.0f} mm of the ground, stance slide < 1 cm, standing still on four feet over "
             f"the last {STILL_WINDOW} s); ours: `pushrec sweep` of sweeps/stepping/starleth18.toml at 8 "
             f"directions and the same horizon (its own criterion).", "",
             "| direction (°) | standing: ours / MuJoCo (N) | fails by (ours / MuJoCo) | stepping: ours / MuJoCo (N) "
             "| fails by (ours / MuJoCo) | MuJoCo stepping / standing |", "|---|---|---|---|---|---|"]
    for d in DIRECTIONS:
        st = next(r for r in rows if r["variant"] == "standing" and r["direction_deg"] == d)
        sp = next(r for r in rows if r["variant"] == "stepping" and r["direction_deg"] == d)
        gain = sp["max_force_N"] / st["max_force_N"] if st["max_force_N"] > 0 else math.nan
        lines.append(f"| {d:g} | {st['ours_max_force_N']:g} / {st['max_force_N']:g} | "
                     f"{st['ours_failed_first'] or '–'} / {st['failed_by'] or '–'} | "
                     f"{sp['ours_max_force_N']:g} / {sp['max_force_N']:g} | "
                     f"{sp['ours_failed_first'] or '–'} / {sp['failed_by'] or '–'} | {gain:.2f}× |")
    lines += ["", f"{len(rows)} bisections, {sum(r['runs'] for r in rows)} MuJoCo runs, {wall:.0f} s wall on "
              f"{args.jobs} processes (ours: {t_ours:.0f} s); load average {load0} at the start, {load_text()} at "
              f"the end.", ""]
    (out / "envelope.md").write_text("\n".join(lines) + "\n")
    print((out / "envelope.md").read_text())
    return 0


def one(args) -> int:
    force = args.force if args.force is not None else args.ratio * OUR_STANDING.get(args.direction, 222.0)
    sc = push_scenario(args.direction, force, not args.standing, args.horizon)
    r = run_push(sc, controller=args.controller, record=True, stop_on_failure=False)
    print(r.summary())
    for t, leg, at in r.footholds:
        print(f"  t = {t:.3f} s: {LEGS[leg]} swings to ({at[0]:+.3f}, {at[1]:+.3f}, {at[2]:+.3f}) m")
    csv_path, page = write_run(r, args.out)
    print("csv:", csv_path)
    print("replay:", page)
    return 0 if r.survived else 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["ratio", "envelope", "one"])
    ap.add_argument("--ratio", type=float, default=1.5, help="force / our standing limit (ratio, one)")
    ap.add_argument("--direction", type=float, default=45.0, help="push direction, degrees (one)")
    ap.add_argument("--force", type=float, help="push force, N (one; default ratio × our standing limit)")
    ap.add_argument("--standing", action="store_true", help="without [stepping] (one)")
    ap.add_argument("--horizon", type=float, default=5.0, help="s after the push")
    ap.add_argument("--upper", type=float, default=1200.0, help="bisection upper bound, N (envelope)")
    ap.add_argument("--tolerance", type=float, default=20.0, help="bisection tolerance, N (envelope)")
    ap.add_argument("--ours", type=Path, help="folder of our `pushrec sweep` of the 8 directions (envelope)")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--controller", choices=["package", "serve"], default="package")
    ap.add_argument("--out", type=Path, default=common.REPO / "target" / "mujoco" / "stepping")
    args = ap.parse_args()
    return {"ratio": ratio, "envelope": envelope, "one": one}[args.what](args)


if __name__ == "__main__":
    sys.exit(main())
