"""Walking in MuJoCo (issue 25): the crawl gait of `[walking]` on the robot's own
feet, the loop closed through `pushrec.Controller` (or `pushrec serve --stdio`)
with MuJoCo's contacts.

    .venv/bin/python verify/mujoco/walking.py [walk_forward turn_in_place ...] [--duration S]
        [--controller package|serve] [--binary PATH] [--robot TOML] [--jobs 2] [--ours]
        [--out target/mujoco/walking] [--doc docs/walking_mujoco_starleth18.md]
    .venv/bin/python verify/mujoco/walking.py --robot-name anymal_b [--ours] [--doc ...]

`--robot-name NAME` (another verified robot: anymal_b, hyq, solo12) walks
`scenarios/robots/NAME/walk.toml` in a MuJoCo scene of that robot on its own
feet through `pushrec serve --stdio` of `target/robot-bins/pushrec-NAME`
($PUSHREC_ROBOT_BINS overrides the folder, `--binary` the file; the Python
extension is the paper's robot's), out to
target/mujoco/walking_NAME.  Opt-in: not in the test command.

Each run is a scenario of `scenarios/` (default: `walk_forward`, `turn_in_place`,
`walk_incline_up`, `walk_incline_down`, `walk_incline_across`; a path works too),
its `[[command]]` schedule walked by the gait inside the controller.  Each tick
the controller gets `t`, `q`, `qd` and `contact` (the feet with a positive
MuJoCo normal force, as stepping.py and lift_leg.py send it) and its torques
are applied for the tick (1 ms, two 0.5 ms MuJoCo steps).  The scene is
`scene.py`'s: the paper's robot is a point-foot robot, so its feet are 1 mm
spheres centred at the foot points and the floor is offset by 1 mm ("ball
feet"); a ball-foot robot (HyQ) gets its own radius.  `walk_soft` is not run:
the soft-ground pads of `scene.py` are fixed boxes (0.2 m square) under the
feet of the initial stance, and a 2 m walk leaves them.

Measured per run:

* **distance** of the base origin from its start in the ground's x-y (as
  runtime/src/reproduce_walking.rs), the time it first reaches 2 m and the
  mean speed 2 m / (that time - the first command's time), the yaw at the end;
* **steps** completed (the supervisor's count) and the order of the lift-offs;
* **slide**: a foot is a stance foot from the first tick it is in the
  controller's stance phase *and* in MuJoCo contact after a swing (its
  touch-down; at t = 0 for the initial stance) to the tick its phase turns
  to swing (its next lift-off).  Its slide is the largest displacement of the
  foot point (the sphere's centre; with r = 1 mm its rolling is < 0.05 mm per
  0.05 rad of shank rotation, see scene.py) in the ground plane from where it
  touched down.  Reported: the largest over the run, and per step (a step runs
  from one lift-off to the next) the largest slide reached by a foot that is
  in stance during it (its slide since *its own* touch-down, so a foot that
  creeps over three steps counts the sum); and, to tell a touch-down skid from
  creep, the same measured from `SETTLE` (50 ms) after each touch-down;
* **slip**: the in-plane velocity of the foot's *material* point at the
  contact (p - r n, fixed to the shank; MuJoCo's `mj_jac`) integrated from
  touch-down to lift-off: a ball foot that rolls moves its centre (the slide
  above counts r dθ) but does not slip.  For 1 mm spheres the two agree;
  for HyQ's ball feet the slip is the sliding measure;
* **lift-off**: ticks where a stance foot (after its touch-down) has no MuJoCo
  contact, and the longest run of such ticks of one foot;
* **body contact**: MuJoCo contacts of any geom that is not a foot sphere
  (the scene has no other collision geometry, so this count is 0 by
  construction and the kinematic check below is the one that can fail) and
  the least height above the ground of the base origin, hips and knees (the
  bodies other than the base: thigh and shank frames), failure below
  `BODY_CLEARANCE` (2 cm, as stepping.py);
* **least edge moment**: the smallest `min_edge_moment` of the answers (the
  controller's edge moments of the current support, from its model at
  MuJoCo's state), beside the scenario's m_min;
* **step-error**: the answer's `step_error` (the gait refused, e.g. a
  scheduled command beyond its limit: `pushrec simulate` stops with it, serve
  and the Controller answer it on every line and stand);
* **fall**: the base origin 0.15 m lower than at the start along the ground
  normal (on the incline, world z changes with the walk) or tilted 0.6 rad in
  roll or pitch from its start (as stepping.py / run.rs otherwise).

A run stops at its first step error, fall or body contact.  `--ours` runs our simulator
(`pushrec simulate` through ours.py, the paper's robot only) on the same scenarios for the
table.  Writes OUT/<scenario>.csv, OUT/<scenario>.replay.html (stepping.py's
`write_run`), OUT/walking.json, OUT/walking.md and, with `--doc`, the same
markdown there (keeping the doc's own section from `## Notes by hand` on).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import multiprocessing
import os
import sys
import time
import tomllib
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import common  # noqa: E402
from run_case import LEGS  # noqa: E402
from scene import ROBOT_TOML, build_scene, initial_state, load_robot, terrain_of  # noqa: E402
sys.path.insert(0, str(HERE.parent))
from robot_toml import default_robot_tomls  # noqa: E402
from state import foot_positions, to_q  # noqa: E402
from stepping import BODY_CLEARANCE, FALL_HEIGHT, FALL_TILT, ask_controller, load_text, write_run  # noqa: E402

WALKS = ["walk_forward", "turn_in_place", "walk_incline_up", "walk_incline_down", "walk_incline_across"]
WALK_DISTANCE = 2.0      # m, as runtime/src/reproduce_walking.rs
HAND_NOTES = "## Notes by hand"   # --doc keeps the doc's text from this heading on
DEFAULT_OUT = common.REPO / "target" / "mujoco" / "walking"
# The per-robot serve binaries (pushrec-<robot>), built with walking.
ROBOT_BINS = Path(os.environ.get("PUSHREC_ROBOT_BINS", common.REPO / "target" / "robot-bins"))
SLIDE_LIMIT = 0.005      # m per step, the issue's
SETTLE = 0.05            # s after touch-down: the anchor of the "settled" slide (touch-down skid left out)


def scenario_path(name: str) -> Path:
    p = Path(name)
    if p.suffix == ".toml" and p.is_file():
        return p.resolve()
    return common.SCENARIOS / f"{name}.toml"


@dataclasses.dataclass
class WalkRun:
    scenario: dict
    failure: str | None          # step-error / fall / body, or None
    why: str
    t_end: float
    first_command: float
    reached: float | None        # s, base first WALK_DISTANCE from its start
    travelled: float             # m, at the end
    final: np.ndarray            # base pose at the end (6)
    steps: int
    lift_offs: list              # (t, leg) of every swing start
    touch_downs: list            # (t, leg) of every stance start after a swing
    step_slides: list            # per step: (t_lift_off, swinging leg, largest stance slide, its leg, largest slip)
    max_slide: float
    settled_slide: float         # m, the same from SETTLE after each touch-down (the skid left out)
    max_slip: float              # m, the material contact point's integrated in-plane velocity (rolling left out)
    max_slide_leg: str
    max_slide_t: float
    unplanned_lift_off: int      # ticks
    longest_gap: int             # ticks, the longest run of them for one foot
    body_contacts: int           # MuJoCo contacts of non-foot geoms
    min_clearance: float
    not_ok: int                  # ticks the controller answered ok = false
    least_edge_moment: float     # N·m, the answers' min_edge_moment (current support), over every tick
    ticks: int
    wall: float
    stepping: bool = True        # for stepping.write_run's label
    log: dict | None = None

    @property
    def mean_speed(self) -> float | None:
        return None if self.reached is None else WALK_DISTANCE / (self.reached - self.first_command)

    @property
    def max_step_slide(self) -> float:
        return max((s[2] for s in self.step_slides), default=0.0)

    def summary(self) -> str:
        sp = "–" if self.mean_speed is None else f"{self.mean_speed:.4f} m/s"
        return (f"{self.scenario['name']}: {'ok' if self.failure is None else 'FAILED by ' + self.failure}"
                f"{'' if self.failure is None else ' (' + self.why + ')'}; {self.t_end:.2f} s, "
                f"travelled {self.travelled:.3f} m (2 m at {'–' if self.reached is None else f'{self.reached:.2f} s'}"
                f", mean {sp}), yaw {self.final[5]:+.3f} rad, {self.steps} steps, largest stance slide "
                f"{self.max_slide * 1e3:.2f} mm ({self.max_slide_leg} at {self.max_slide_t:.2f} s; "
                f"{self.settled_slide * 1e3:.2f} mm from {SETTLE * 1e3:.0f} ms after touch-down; slip "
                f"{self.max_slip * 1e3:.2f} mm), "
                f"{self.unplanned_lift_off} lift-off ticks (longest {self.longest_gap}), clearance "
                f"{self.min_clearance * 1e3:.0f} mm, "
                f"{self.body_contacts} body contacts, {self.not_ok} not-ok ticks, least edge moment "
                f"{self.least_edge_moment:.2f} N·m; {self.ticks} ticks, "
                f"{self.wall:.1f} s wall")


def walk(scenario: dict, duration: float | None = None, controller: str = "package", binary: Path | None = None,
         robot: Path = ROBOT_TOML, settings=None, record: bool = False, progress: bool = False,
         stop_on_failure: bool = True, mujoco_mu: float | None = None) -> WalkRun:
    """One walk in MuJoCo, measured as the module docs say; `mujoco_mu` replaces the friction of MuJoCo's
    ground only (the controller keeps the scenario's), to see the checks fail."""
    terrain = terrain_of(scenario)
    if mujoco_mu is not None:
        terrain = dataclasses.replace(terrain, mu=float(mujoco_mu))
    scene = build_scene(terrain, load_robot(robot), settings)
    m = scene.model
    d = mujoco.MjData(m)
    q0, d.qpos[:], d.qvel[:] = initial_state(scene)
    mujoco.mj_forward(m, d)
    dt = 1.0 / float(scenario.get("control", {}).get("rate_hz", 1000.0))
    sub = max(1, round(dt / m.opt.timestep))
    duration = float(duration if duration is not None else scenario["duration"])
    ticks = round(duration / dt)
    commands = scenario.get("command", [])
    first_command = min((float(c["t"]) for c in commands), default=0.0)
    push = common.BasePush(scenario.get("push"))   # verify/pushed_walk.py's grid pushes
    nrm = terrain.normal
    base_id = scene.base_body
    limbs = [b for b in range(1, m.nbody) if b != base_id and not m.body(b).name.endswith("_pad")]
    foot_geoms = set(int(g) for g in scene.foot_geoms)
    if controller == "serve":
        ctrl = common.ScenarioServe(scenario, binary=binary)
    else:
        ctrl = common.ScenarioPackage(scenario)
    # Stance bookkeeping: anchor = the foot point at touch-down (None: not a stance foot yet).
    mujoco.mj_kinematics(m, d)
    anchor: list[np.ndarray | None] = list(foot_positions(m, d, scene.foot_sites).reshape(4, 3).copy())
    settled: list[np.ndarray | None] = list(a.copy() for a in anchor)
    touched = [0.0] * 4
    settled_max = 0.0
    # Slip: the in-plane velocity of the foot's material point at the contact (p - r n, fixed to the
    # shank), integrated over the stance; a ball foot that rolls moves its centre but does not slip.
    radii = [float(m.geom_size[g, 0]) for g in scene.foot_geoms]
    shanks = [int(m.geom_bodyid[g]) for g in scene.foot_geoms]
    jacp = np.zeros((3, m.nv))
    slip = np.zeros((4, 3))
    slip_max = 0.0
    swinging = [False] * 4
    slide_now = np.zeros(4)
    lift_offs, touch_downs, step_slides = [], [], []
    cur_step = None                           # [t, leg, largest slide, its leg]
    max_slide, max_leg, max_t = 0.0, "–", 0.0
    lifted = body_contacts = not_ok = longest_gap = 0
    gap = [0] * 4
    min_clear = least_moment = math.inf
    failure, why = None, ""
    steps = 0
    start_xy = q0[:2].copy()
    reached = None
    target = q0[:6].copy()
    rows = [] if record else None
    t0 = time.time()
    last_print = t0
    k = 0
    t = 0.0
    try:
        ask_controller(scene, d, ctrl, 0.0)      # priming tick, as run_case.py / stepping.py
        for k in range(ticks):
            t = k * dt
            ans, q, qd, contact, forces = ask_controller(scene, d, ctrl, t)
            d.ctrl[:] = np.array(ans["tau"], float)
            not_ok += not ans.get("ok", True)
            if ans.get("min_edge_moment") is not None:
                least_moment = min(least_moment, float(ans["min_edge_moment"]))
            if ans.get("base_desired") is not None:
                target = np.array(ans["base_desired"], float)
            phase = ans.get("phase") or ["stance"] * 4
            steps = int(ans.get("steps") or 0)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            feet = foot_positions(m, d, scene.foot_sites).reshape(4, 3)
            for leg in range(4):
                up = phase[leg] == "swing"
                if up and not swinging[leg]:            # lift-off: this foot's stance ends, a step begins
                    lift_offs.append((t, leg))
                    if cur_step is not None:
                        step_slides.append(tuple(cur_step))
                    cur_step = [t, leg, 0.0, "–", 0.0]
                    anchor[leg] = None
                elif not up and swinging[leg]:
                    anchor[leg] = None                  # swing over: touch-down when MuJoCo has it
                swinging[leg] = up
                if up:
                    slide_now[leg] = 0.0
                    continue
                if anchor[leg] is None:
                    if not contact[leg]:
                        slide_now[leg] = 0.0
                        continue
                    anchor[leg] = feet[leg].copy()
                    settled[leg], touched[leg] = None, t
                    slip[leg] = 0.0
                    touch_downs.append((t, leg))
                elif not contact[leg]:
                    lifted += 1
                    gap[leg] += 1
                    longest_gap = max(longest_gap, gap[leg])
                if contact[leg]:
                    gap[leg] = 0
                disp = feet[leg] - anchor[leg]
                slide_now[leg] = float(np.linalg.norm(disp - (disp @ nrm) * nrm))
                mujoco.mj_jac(m, d, jacp, None, feet[leg] - radii[leg] * nrm, shanks[leg])
                v = jacp @ d.qvel
                slip[leg] += (v - (v @ nrm) * nrm) * dt
                slip_max = max(slip_max, float(np.linalg.norm(slip[leg])))
                if cur_step is not None:
                    cur_step[4] = max(cur_step[4], float(np.linalg.norm(slip[leg])))
                if settled[leg] is None and t >= touched[leg] + SETTLE - 1e-9:
                    settled[leg] = feet[leg].copy()
                if settled[leg] is not None:
                    disp = feet[leg] - settled[leg]
                    settled_max = max(settled_max, float(np.linalg.norm(disp - (disp @ nrm) * nrm)))
                if slide_now[leg] > max_slide:
                    max_slide, max_leg, max_t = slide_now[leg], LEGS[leg], t
                if cur_step is not None and slide_now[leg] > cur_step[2]:
                    cur_step[2], cur_step[3] = slide_now[leg], LEGS[leg]
            for i in range(d.ncon):
                c = d.contact[i]
                if int(c.geom1) not in foot_geoms and int(c.geom2) not in foot_geoms:
                    body_contacts += 1
            clear = min(float(d.xpos[b] @ nrm) for b in [base_id] + limbs)
            min_clear = min(min_clear, clear)
            if reached is None and np.hypot(*(q[:2] - start_xy)) >= WALK_DISTANCE:
                reached = t
            if record:
                rows.append({"t": t, "q": q.copy(), "qd": qd.copy(), "force_true": forces.copy(),
                             "force_predicted": np.array(ans.get("forces_predicted") or [np.nan] * 12).reshape(4, 3),
                             "edge_moments": np.array((list(ans.get("edge_moments") or []) + [np.nan] * 4)[:4],
                                                      float),
                             "push": push.force_at(t),
                             "base_desired": target.copy(), "contact": list(contact),
                             "stance": str(ans.get("stance", "")), "phase": list(phase), "steps": steps,
                             "capture_point": ans.get("capture_point"),
                             "swing_target": np.array([x if x is not None else [0.0] * 3
                                                       for x in (ans.get("swing_target") or [None] * 4)], float),
                             "slide": slide_now.copy(), "ok": bool(ans.get("ok"))})
            broken = None
            # Height along the ground normal: a walk down the incline lowers z by the slope.
            low = float(nrm @ (q0[:3] - q[:3]))
            if ans.get("step_error"):
                # The gait refused (e.g. a scheduled command beyond its limit): serve and the Controller
                # answer with the error on every line and the robot stands; a walk that does not walk.
                broken = ("step-error", f"t = {t:.3f} s: {ans['step_error']}")
            elif low > FALL_HEIGHT or max(abs(q[3] - q0[3]), abs(q[4] - q0[4])) > FALL_TILT \
                    or not np.all(np.isfinite(d.qpos)):
                broken = ("fall", f"t = {t:.3f} s: base {low:.3f} m low, roll {q[3]:.2f}, pitch {q[4]:.2f}")
            elif clear < BODY_CLEARANCE or body_contacts:
                body = min([base_id] + limbs, key=lambda b: d.xpos[b] @ nrm)
                broken = ("body", f"t = {t:.3f} s: {m.body(body).name} {clear * 1e3:.1f} mm above the ground, "
                                  f"{body_contacts} non-foot contacts")
            if broken and failure is None:
                failure, why = broken
                if stop_on_failure:
                    break
            if progress and time.time() - last_print > 5.0:
                last_print = time.time()
                print(f"  {scenario['name']}: t = {t:.1f} / {duration:g} s, x-y {np.hypot(*(q[:2] - start_xy)):.3f} m, "
                      f"yaw {q[5]:+.3f}, {steps} steps, slide so far {max_slide * 1e3:.2f} mm, "
                      f"{time.time() - t0:.0f} s wall", file=sys.stderr, flush=True)
            for s in range(sub):
                push.apply(scene, d, t + s * m.opt.timestep)
                mujoco.mj_step(m, d)
    finally:
        ctrl.close()
    if cur_step is not None:
        step_slides.append(tuple(cur_step))
    qend, _ = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
    log = None
    if record and rows:
        log = {key: np.array([r[key] for r in rows], dtype=object if key == "capture_point" else None)
               for key in rows[0]}
        log["joint_names"] = scene.robot.joint_names
    return WalkRun(scenario, failure, why, t, first_command, reached, float(np.hypot(*(qend[:2] - start_xy))),
                   qend[:6], steps, lift_offs, touch_downs, step_slides, max_slide, settled_max, slip_max, max_leg,
                   max_t, lifted,
                   longest_gap, body_contacts, min_clear, not_ok, least_moment, k + 1, time.time() - t0, True, log)


# ----------------------------------------------------------------------------- runs and the report

def _one(args) -> dict:
    name, duration, controller, binary, robot, out, record = args
    path = scenario_path(name)
    sc = tomllib.loads(path.read_text())
    print(f"[{sc['name']}] MuJoCo, {duration or sc['duration']:g} s ...", file=sys.stderr, flush=True)
    r = walk(sc, duration, controller, binary, robot, record=record, progress=True)
    print(r.summary(), file=sys.stderr, flush=True)
    files = {}
    if record and r.log:
        csv_path, page = write_run(r, out, label="MuJoCo, walking")
        files = {"csv": str(csv_path), "replay": str(page) if page else None}
    return {"name": sc["name"], "path": str(path), "description": sc.get("description", ""),
            "command": [c["v"] for c in sc.get("command", [])],
            "m_min": float(sc.get("control", {}).get("min_edge_moment", 0.0)), "failure": r.failure, "why": r.why,
            "t_end": r.t_end, "first_command": r.first_command, "reached": r.reached, "mean_speed": r.mean_speed,
            "travelled": r.travelled, "final": r.final.tolist(), "steps": r.steps,
            "order": "".join(LEGS[leg][0] + LEGS[leg][1] + " " for _, leg in r.lift_offs[:8]).strip(),
            "max_slide": r.max_slide, "max_slide_leg": r.max_slide_leg, "max_slide_t": r.max_slide_t,
            "max_step_slide": r.max_step_slide, "settled_slide": r.settled_slide, "max_slip": r.max_slip,
            "steps_over_limit": sum(s[2] >= SLIDE_LIMIT for s in r.step_slides),
            "steps_over_limit_slip": sum(s[4] >= SLIDE_LIMIT for s in r.step_slides),
            "step_slides": [[s[0], LEGS[s[1]], s[2], s[3], s[4]] for s in r.step_slides],
            "unplanned_lift_off": r.unplanned_lift_off, "longest_gap": r.longest_gap, "body_contacts": r.body_contacts,
            "min_clearance": r.min_clearance, "not_ok": r.not_ok, "least_edge_moment": r.least_edge_moment,
            "ticks": r.ticks, "wall": r.wall, **files}


def ours(name: str, out: Path) -> dict:
    """Our simulator's run of the scenario (`pushrec simulate` through ours.py, the paper's robot), measured
    the same way where its log allows (distance, time to 2 m, yaw, steps; cone violations from summary.json)."""
    from ours import simulate
    path = scenario_path(name)
    sc = tomllib.loads(path.read_text())
    t0 = time.time()
    run = simulate(path, out / f"ours_{sc['name']}")
    data, s = run["data"], run["summary"]
    t, x, y = data["t"], data["x"], data["y"]
    dist = np.hypot(x - x[0], y - y[0])
    hit = np.nonzero(dist >= WALK_DISTANCE)[0]
    first = min((float(c["t"]) for c in sc.get("command", [])), default=0.0)
    reached = float(t[hit[0]]) if hit.size else None
    cone = sum(c.get("violations", 0) for c in s.get("metrics", {}).get("cone_true", []))
    steps = int(data["steps"][-1]) if "steps" in data else None
    return {"name": sc["name"], "reached": reached, "mean_speed": None if reached is None else WALK_DISTANCE /
            (reached - first), "travelled": float(dist[-1]), "yaw": float(data["yaw"][-1]), "steps": steps,
            "cone_violations": cone, "ended_early": s.get("ended_early"), "wall": time.time() - t0}


def fmt(v, spec=".3f", none="–"):
    return none if v is None else format(v, spec)


def report(rows: list[dict], ours_rows: dict, args, wall: float, load0: str) -> str:
    robot = Path(args.robot).parent.name
    out_name = args.out.relative_to(common.REPO) if args.out.is_relative_to(common.REPO) else args.out
    radius = max(load_robot(args.robot).foot_radii)
    feet = (f"ball feet of r = {radius:g} m, the floor through the origin" if radius > 0 else
            "point feet as 1 mm spheres, floor offset 1 mm")
    lines = [f"# Walking in MuJoCo: {robot} on its own feet", "",
             f"`verify/mujoco/walking.py` ({args.controller} controller): each scenario's `[[command]]` schedule "
             f"walked by the crawl gait inside the controller, fed MuJoCo's contacts every 1 ms tick. Scene: "
             f"scene.py's ({feet}; rigid ground, μ of the scenario). "
             f"Slide: largest move of a stance foot in the ground plane between its touch-down and its next "
             f"lift-off (the issue's limit: 5 mm per step). Body contact: any non-foot MuJoCo contact (none "
             f"possible: the feet are the only collision geometry) or the base origin / a hip / a knee closer "
             f"than {BODY_CLEARANCE * 1e3:.0f} mm to the ground. Fall: base 0.15 m lower along the ground normal or "
             f"0.6 rad of roll/pitch from the start. Stance-foot lift-off ticks: ticks a stance foot, after its "
             f"touch-down, has no MuJoCo contact force (with the longest run of them for one foot). Incline: "
             f"scene.py's plane rotated about y (it rises along +x), the base starting pitched with it. Replay "
             f"pages and CSVs: `{out_name}"
             f"/<scenario>.replay.html`, `.csv`.",
             "", "| scenario | command | sim (s) | outcome | distance (m) | time to 2 m (s) | mean speed (m/s) | "
             "yaw at end (rad) | steps | first lift-offs | largest stance slide (mm) | the same from 50 ms after "
             "touch-down (mm) | largest slip (mm) | steps ≥ 5 mm (slide; slip) | "
             "stance-foot lift-off ticks | least body clearance (mm) | least edge moment (N·m; m_min) | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cmd = "; ".join("(" + ", ".join(f"{x:g}" for x in c) + ")" for c in r["command"])
        lines.append(f"| {r['name']} | {cmd} | {r['t_end']:.1f} | {r['failure'] or 'walked'} | "
                     f"{r['travelled']:.3f} | {fmt(r['reached'], '.2f')} | {fmt(r['mean_speed'], '.4f')} | "
                     f"{r['final'][5]:+.3f} | {r['steps']} | {r['order']} | {r['max_slide'] * 1e3:.2f} "
                     f"({r['max_slide_leg']}) | {r['settled_slide'] * 1e3:.2f} | "
                     f"{r['max_slip'] * 1e3:.2f} | {r['steps_over_limit']}; {r['steps_over_limit_slip']} of "
                     f"{len(r['step_slides'])} | "
                     f"{r['unplanned_lift_off']} (longest {r['longest_gap']}) | {r['min_clearance'] * 1e3:.0f} | "
                     f"{r['least_edge_moment']:.3f} ({r['m_min']:g}) | {r['wall']:.0f} |")
    if ours_rows:
        lines += ["", "Our simulator (`pushrec simulate`, the same scenarios, the same measures from its log; "
                  "cone violations from its summary.json):", "",
                  "| scenario | outcome | distance (m) | time to 2 m (s) | mean speed (m/s) | yaw at end (rad) | "
                  "steps | true-force cone violations | wall (s) |", "|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            o = ours_rows.get(r["name"])
            if o is None:
                continue
            lines.append(f"| {o['name']} | {o['ended_early'] or 'walked'} | {o['travelled']:.3f} | "
                         f"{fmt(o['reached'], '.2f')} | {fmt(o['mean_speed'], '.4f')} | {o['yaw']:+.3f} | "
                         f"{fmt(o['steps'], 'd')} | {o['cone_violations']} | {o['wall']:.1f} |")
    lines += ["", "Largest stance slide per step (a step = from one lift-off to the next; the largest slide, since "
              "its own touch-down, of a foot in stance during it):", ""]
    for r in rows:
        s = [x[2] * 1e3 for x in r["step_slides"]]
        if s:
            lines.append(f"- {r['name']}: {len(s)} steps, per-step largest slide min {min(s):.2f} / median "
                         f"{float(np.median(s)):.2f} / max {max(s):.2f} mm")
    for r in rows:
        if r["failure"]:
            lines.append(f"- {r['name']}: {r['failure']} ({r['why']})")
    lines += ["", "Soft ground (`walk_soft`) is not run: scene.py's soft-ground pads are fixed 0.2 m boxes under "
              "the initial footholds, and a walk leaves them.", "",
              f"Wall {wall:.0f} s on {args.jobs} processes; load average (1, 5, 15 min) {load0} at the start, "
              f"{load_text()} at the end. Command: `{' '.join(sys.argv)}`.", ""]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenarios", nargs="*", default=WALKS, help="scenario names of scenarios/ or paths")
    ap.add_argument("--duration", type=float, help="s of each run (default: the scenario's)")
    ap.add_argument("--controller", choices=["package", "serve"], default="package")
    ap.add_argument("--binary", type=Path, help="pushrec binary for --controller serve (default PUSHREC_BIN)")
    ap.add_argument("--robot", type=Path, default=ROBOT_TOML, help="robot.toml of the MuJoCo scene")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--ours", action="store_true", help="also run our simulator (pushrec simulate) for the table")
    ap.add_argument("--no-record", action="store_true", help="no CSV / replay page")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--doc", type=Path, help="write the markdown report here too")
    ap.add_argument("--robot-name", help="another verified robot: its walk.toml, scene and serve binary")
    args = ap.parse_args()
    if args.robot_name:
        name = args.robot_name
        toml = next((t for t in default_robot_tomls() if t.parent.name == name), None)
        if toml is None:
            ap.error(f"no robot {name!r} in robots/ or verify/robots/")
        args.robot = toml
        if args.scenarios == WALKS:
            args.scenarios = [str(common.SCENARIOS / "robots" / name / "walk.toml")]
        args.controller = "serve"
        args.binary = args.binary or ROBOT_BINS / f"pushrec-{name}"
        if args.out == DEFAULT_OUT:
            args.out = common.REPO / "target" / "mujoco" / f"walking_{name}"
    if args.controller == "serve" and args.binary is not None:
        if not (args.binary.is_file() and os.access(args.binary, os.X_OK)):
            ap.error(f"{args.binary} is missing (the per-robot binaries are built into target/robot-bins/)")
        common.PUSHREC = args.binary      # also for --ours (ours.py runs common.PUSHREC)
    args.out.mkdir(parents=True, exist_ok=True)
    tasks = [(n, args.duration, args.controller, args.binary, args.robot, args.out, not args.no_record)
             for n in args.scenarios]
    load0, start = load_text(), time.time()
    if args.jobs > 1 and len(tasks) > 1:
        with multiprocessing.get_context("spawn").Pool(min(args.jobs, len(tasks))) as pool:
            rows = pool.map(_one, tasks, chunksize=1)
    else:
        rows = [_one(t) for t in tasks]
    wall = time.time() - start
    ours_rows = {}
    if args.ours:
        for n in args.scenarios:
            print(f"[{n}] our simulator ...", file=sys.stderr, flush=True)
            o = ours(n, args.out)
            ours_rows[o["name"]] = o
    (args.out / "walking.json").write_text(json.dumps({"mujoco": rows, "ours": ours_rows, "wall_s": wall},
                                                      indent=1, default=str) + "\n")
    text = report(rows, ours_rows, args, wall, load0)
    (args.out / "walking.md").write_text(text)
    if args.doc:
        args.doc.parent.mkdir(parents=True, exist_ok=True)
        keep = ""
        if args.doc.is_file() and HAND_NOTES in args.doc.read_text():
            old = args.doc.read_text()
            keep = "\n" + old[old.index(HAND_NOTES):]
        args.doc.write_text(text + keep)
    print(text)
    return 0 if all(r["failure"] is None for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
