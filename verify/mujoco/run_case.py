"""Runs one pushrec scenario in MuJoCo with the controller in the loop.

    .venv/bin/python verify/mujoco/run_case.py scenarios/case_a.toml [--law optimal]
        [--force 250] [--duration 3] [--out target/mujoco/case_a.csv]

The controller is `pushrec.Controller` of the Python package (default,
`--controller package`) or `pushrec serve --stdio --scenario FILE` (a
subprocess with line-buffered pipes, `--controller serve`); both give the same
answers (verify/python/test_package.py). It is ticked at the scenario's control rate and its
torques are held for the MuJoCo substeps in between (0.5 ms steps, 2 per tick
at 1 kHz).  As in `pushrec simulate` (runtime/src/run.rs), the controller is
primed with one tick at the initial state before the loop, the base pose of
the initial state is the target, and the push is known only to the simulator.

The push (scenario `[push]`: force, direction (world), point (base frame),
start, duration) is applied through `xfrc_applied` of the base body, which acts
at the base centre of mass (= the base origin for this robot): force f and
moment (R p + x_origin - x_com) x f, so the line of action passes through the
push point exactly as the project's generalized force Q = J_point^T f.  It is
set per MuJoCo substep on [start, start + duration) and cleared afterwards.

CSV columns: t, x, y, z, roll, pitch, yaw; per foot (LF, LH, RH, RF) the
displacement from the start (dx, dy, dz, world, m) and its tangential norm
(slide, m, in the ground plane); the contact force on each foot (fx, fy, fz,
world, N, from mj_contactForce); tau_<joint> (N m, as sent by the controller);
min_edge_moment; push_fx; q_<joint> (rad); the push force (push_fx, push_fy,
push_fz, world, N); the controller's predicted force on each foot
(<leg>_fx_pred, ..., world, N) and its edge moments (edge_41, edge_34,
edge_23, edge_12, N m); qp_status, fallback.

Beside the CSV, `write_replay` writes the run's replay page (<csv stem>.replay.html,
`pushrec.write_replay`: the same page `pushrec simulate` writes), and with
`--with-ours` a second page with our simulator's run of the same scenario
overlaid (<csv stem>.vs_ours.replay.html).

Fall detection (the run stops): base height drop > FALL_HEIGHT or base tilt
(roll / pitch away from the start) > FALL_TILT, as runtime/src/run.rs, or a
foot sliding more than SLIDE_LIMIT.
"""

from __future__ import annotations

import argparse
import copy
import csv
import dataclasses
import math
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

import common
from common import PackageController, Server
from scene import SceneSettings, build_scene, initial_state, load_robot, load_scenario, terrain_of
from state import to_q, foot_positions

FALL_HEIGHT = 0.15
FALL_TILT = 0.6
SLIDE_LIMIT = 0.02
LEGS = ("LF", "LH", "RH", "RF")
EDGES = ("41", "34", "23", "12")


# ----------------------------------------------------------------------------- scenario files

def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def dump_toml(data: dict) -> str:
    """Minimal TOML writer for scenario files (top-level keys, one level of tables and arrays of
    tables such as walking's `[[command]]`)."""
    def table_array(v) -> bool:
        return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict) and not table_array(v)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
        elif table_array(v):
            for x in v:
                lines.append(f"\n[[{k}]]")
                lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in x.items()]
    return "\n".join(lines) + "\n"


def modified_scenario(path: Path, law: str | None = None, force: float | None = None,
                      duration: float | None = None, push_duration: float | None = None,
                      tmpdir: Path | None = None, **control) -> tuple[dict, Path]:
    """The scenario at `path` with overrides, written to a temp file if anything changed."""
    sc = load_scenario(path)
    new = copy.deepcopy(sc)
    if law is not None:
        new["control"]["torque_law"] = law
    if force is not None:
        new.setdefault("push", {})["force"] = float(force)
    if push_duration is not None:
        new["push"]["duration"] = float(push_duration)
    if duration is not None:
        new["duration"] = float(duration)
        if "snapshots" in new:
            new["snapshots"] = [s for s in new["snapshots"] if s <= duration]
        if "push" in new:
            new["push"]["start"] = min(new["push"]["start"], duration)
            new["push"]["duration"] = min(new["push"]["duration"], duration)
    for k, v in control.items():
        new["control"][k] = v
    if new == sc:
        return sc, Path(path)
    tmpdir = Path(tmpdir or tempfile.mkdtemp(prefix="pushrec_mj_"))
    tmpdir.mkdir(parents=True, exist_ok=True)
    out = tmpdir / f"{new['name']}_{law or 'x'}_{force if force is not None else 'f'}_{duration or 'd'}.toml"
    out.write_text(dump_toml(new))
    return new, out


# ----------------------------------------------------------------------------- contact forces

def foot_contact_forces(scene, data) -> np.ndarray:
    """World force (N) on each foot from all its contacts, shape (4, 3)."""
    out = np.zeros((4, 3))
    f6 = np.zeros(6)
    geom_to_foot = {int(g): k for k, g in enumerate(scene.foot_geoms)}
    for i in range(data.ncon):
        c = data.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if g1 in geom_to_foot:
            foot, sign = geom_to_foot[g1], -1.0
        elif g2 in geom_to_foot:
            foot, sign = geom_to_foot[g2], 1.0
        else:
            continue
        mujoco.mj_contactForce(scene.model, data, i, f6)
        frame = c.frame.reshape(3, 3)   # rows: normal (geom1 -> geom2), tangents
        out[foot] += sign * (frame.T @ f6[:3])
    return out


# ----------------------------------------------------------------------------- the run

def _finite_rows(rows: np.ndarray) -> int:
    """The number of leading rows with every number finite."""
    bad = np.flatnonzero(~np.all(np.isfinite(rows), axis=1))
    return int(bad[0]) if bad.size else len(rows)


@dataclasses.dataclass
class CaseResult:
    name: str
    scenario_path: Path
    law: str
    columns: list[str]
    rows: np.ndarray                 # one row per tick, numeric columns
    status: list[tuple[str, str]]    # qp_status, fallback per tick
    fell: str | None
    max_slide: float                 # m, any foot, tangential
    max_slide_foot: np.ndarray       # m, per foot
    final_error: np.ndarray          # |base q(end) - q0| (6)
    error_at_3s: np.ndarray | None
    peak_tau: float
    not_ok: int                      # controller answers with ok = false
    wall: float
    scenario: dict | None = None     # the scenario as run (overrides applied)
    joint_names: tuple[str, ...] = ()
    feet0: np.ndarray | None = None  # MuJoCo's foot sites at the start (4, 3), world, m

    def col(self, name: str) -> np.ndarray:
        return self.rows[:, self.columns.index(name)]

    def cols(self, names: list[str]) -> np.ndarray:
        return self.rows[:, [self.columns.index(n) for n in names]]

    def replay_run(self, label: str | None = None) -> dict:
        """The run for `pushrec.write_replay`: MuJoCo's base pose, joints and
        foot forces up to the first non-finite one (a run that blew up); the
        controller's predicted forces and edge moments and the push where
        every value of theirs is finite."""
        axes = ("x", "y", "z")
        names = {
            "q": (["x", "y", "z", "roll", "pitch", "yaw"] + [f"q_{j}" for j in self.joint_names], (18,)),
            "force_true": ([f"{l}_f{a}" for l in LEGS for a in axes], (4, 3)),
            "force_predicted": ([f"{l}_f{a}_pred" for l in LEGS for a in axes], (4, 3)),
            "edge_moments": ([f"edge_{e}" for e in EDGES], (4,)),
            "push": ([f"push_f{a}" for a in axes], (3,)),
        }
        n = _finite_rows(self.cols(["t"] + names["q"][0] + names["force_true"][0]))
        run = {"label": label or f"MuJoCo, {self.law}", "t": np.ascontiguousarray(self.col("t")[:n])}
        for key, (columns, shape) in names.items():
            values = self.cols(columns)[:n]
            if key in ("q", "force_true") or np.isfinite(values).all():
                run[key] = np.ascontiguousarray(values.reshape((n, *shape)))
        return run

    def write_replay(self, path: Path, with_ours: bool = False) -> Path:
        """Writes this run's replay page to `path`; with `with_ours`, our
        simulator's run of the same scenario (`pushrec.simulate`) overlaid."""
        import pushrec
        runs = [self.replay_run()]
        if with_ours:
            log = pushrec.simulate(self.scenario)["log"]
            runs.insert(0, {"label": f"ours, {self.law}", **{k: log[k] for k in (
                "t", "q", "force_true", "force_predicted", "edge_moments", "push", "base_desired")}})
        title = f"{self.name} in MuJoCo ({self.law})" + (" and ours" if with_ours else "")
        path.parent.mkdir(parents=True, exist_ok=True)
        pushrec.write_replay(path, self.scenario, runs, title=title)
        return path

    @property
    def recovered(self) -> bool:
        e = self.final_error
        return self.fell is None and max(e[:3]) < 0.01 and max(e[3:]) < 0.02

    def write_csv(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(self.columns + ["qp_status", "fallback"])
            for r, s in zip(self.rows, self.status):
                w.writerow([f"{x:.9g}" for x in r] + list(s))


def run_case(scenario_path: Path, law: str | None = None, force: float | None = None,
             duration: float | None = None, push_duration: float | None = None,
             settings: SceneSettings | None = None, stop_on_fall: bool = True,
             slide_limit: float = SLIDE_LIMIT, verbose: bool = False,
             controller: str = "package", robot: Path | None = None) -> CaseResult:
    scenario, path = modified_scenario(Path(scenario_path), law=law, force=force, duration=duration,
                                       push_duration=push_duration)
    terrain = terrain_of(scenario)
    scene = build_scene(terrain, robot=load_robot(robot) if robot else None, settings=settings)
    m = scene.model
    d = mujoco.MjData(m)
    q0, d.qpos[:], d.qvel[:] = initial_state(scene)
    mujoco.mj_forward(m, d)
    rate = float(scenario["control"].get("rate_hz", 1000.0))
    dt_ctrl = 1.0 / rate
    sub = max(1, round(dt_ctrl / m.opt.timestep))
    ticks = round(float(scenario["duration"]) / dt_ctrl)
    push = common.BasePush(scenario.get("push"))
    n = terrain.normal
    feet0 = foot_positions(m, d, scene.foot_sites).reshape(4, 3)
    joint_names = scene.robot.joint_names
    columns = ["t", "x", "y", "z", "roll", "pitch", "yaw"]
    for leg in LEGS:
        columns += [f"{leg}_dx", f"{leg}_dy", f"{leg}_dz", f"{leg}_slide"]
    for leg in LEGS:
        columns += [f"{leg}_fx", f"{leg}_fy", f"{leg}_fz"]
    columns += [f"tau_{j}" for j in joint_names] + ["min_edge_moment", "push_fx"]
    columns += [f"q_{j}" for j in joint_names] + ["push_fy", "push_fz"]
    columns += [f"{leg}_f{a}_pred" for leg in LEGS for a in "xyz"] + [f"edge_{e}" for e in EDGES]
    rows, status = [], []
    fell = None
    not_ok = 0
    max_slide_foot = np.zeros(4)
    t0 = time.time()
    connect = {"package": PackageController, "serve": Server}[controller]
    with connect(path) as server:
        q, qd = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
        server.ask(0.0, q, qd)          # priming tick, as runtime/src/run.rs
        for k in range(ticks):
            t = k * dt_ctrl
            q, qd = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
            ans = server.ask(t, q, qd)
            if not ans.get("ok", False):
                not_ok += 1
                if verbose and not_ok < 5:
                    print("controller:", ans.get("error"))
            tau = np.array(ans["tau"], float)
            d.ctrl[:] = tau
            mujoco.mj_kinematics(m, d)   # site_xpos of this state, not of the last substep's start
            feet = foot_positions(m, d, scene.foot_sites).reshape(4, 3)
            disp = feet - feet0
            slide = np.linalg.norm(disp - np.outer(disp @ n, n), axis=1)
            max_slide_foot = np.maximum(max_slide_foot, slide)
            applied = np.zeros(3)
            row = [t, *q[:6]]
            for l in range(4):
                row += [*disp[l], slide[l]]
            # Step (torques held), push per substep.
            for s in range(sub):
                force = push.apply(scene, d, t + s * m.opt.timestep)
                if force.any():
                    applied = force
                mujoco.mj_step(m, d)
            # Contact forces of the last substep (computed with this tick's torques).
            row += list(foot_contact_forces(scene, d).reshape(12))
            row += list(tau) + [float(ans.get("min_edge_moment", math.nan) or math.nan), applied[0]]
            row += list(q[6:]) + list(applied[1:])
            row += list(ans.get("forces_predicted") or [math.nan] * 12)
            row += list(ans.get("edge_moments") or [math.nan] * 4)
            rows.append(row)
            status.append((str(ans.get("qp_status", "")), str(ans.get("fallback", ""))))
            if fell is None:
                why = []
                if q0[2] - q[2] > FALL_HEIGHT:
                    why.append(f"base height drop {q0[2] - q[2]:.3f} m")
                if max(abs(q[3] - q0[3]), abs(q[4] - q0[4])) > FALL_TILT:
                    why.append("base tilt beyond %.2f rad" % FALL_TILT)
                if slide.max() > slide_limit:
                    why.append(f"foot {LEGS[int(slide.argmax())]} slid {slide.max() * 1e3:.1f} mm")
                if not np.all(np.isfinite(d.qpos)):
                    why.append("non-finite state")
                if why:
                    fell = f"t = {t:.3f} s: " + "; ".join(why)
                    if stop_on_fall:
                        break
    rows = np.array(rows)
    qend, _ = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
    tcol = rows[:, 0]
    base = rows[:, 1:7]
    final = np.abs(base[-1] - q0[:6])
    at3 = None
    if tcol[-1] >= 3.0 - 1e-9:
        at3 = np.abs(base[np.searchsorted(tcol, 3.0 - 1e-9)] - q0[:6])
    taus = rows[:, [columns.index(f"tau_{j}") for j in joint_names]]
    return CaseResult(scenario["name"], path, scenario["control"].get("torque_law", "paper"), columns, rows,
                      status, fell, float(max_slide_foot.max()), max_slide_foot, final, at3,
                      float(np.abs(taus).max()), not_ok, time.time() - t0, scenario, tuple(joint_names), feet0)


def replay_path(csv_path: Path, with_ours: bool = False) -> Path:
    """Where the replay page of the run logged at `csv_path` goes (beside it)."""
    return csv_path.with_name(csv_path.stem + (".vs_ours" if with_ours else "") + ".replay.html")


def summary_line(r: CaseResult) -> str:
    e = r.final_error
    return (f"{r.name} [{r.law}] fell={r.fell} recovered={r.recovered} "
            f"final |dx|={e[0]*1e3:.2f} mm |dz|={e[2]*1e3:.2f} mm |dpitch|={e[4]:.4f} rad, "
            f"max slide {r.max_slide*1e3:.3f} mm (per foot {np.round(r.max_slide_foot*1e3, 3)}), "
            f"peak |tau| {r.peak_tau:.2f} N m, not-ok answers {r.not_ok}, {r.wall:.1f} s wall")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", type=Path)
    ap.add_argument("--law", choices=["paper", "consistent", "optimal"])
    ap.add_argument("--force", type=float)
    ap.add_argument("--duration", type=float)
    ap.add_argument("--soft-model", choices=["pad", "solref"], default="pad")
    ap.add_argument("--controller", choices=["package", "serve"], default="package",
                    help="pushrec.Controller in-process, or `pushrec serve --stdio`")
    ap.add_argument("--robot", type=Path,
                    help="robot.toml of the scene (default: the paper's robot); the controller "
                         "must be built for the same robot (PUSHREC_BIN / the package)")
    ap.add_argument("--foot-radius", type=float,
                    help="MuJoCo foot sphere radius, m (default: the robot's own, 0.001 for point feet)")
    ap.add_argument("--out", type=Path, help="CSV path (default target/mujoco/<name>_<law>.csv)")
    ap.add_argument("--with-ours", action="store_true",
                    help="also write a replay page with our simulator's run of the same scenario overlaid")
    args = ap.parse_args()
    settings = SceneSettings(soft_model=args.soft_model, foot_radius=args.foot_radius)
    r = run_case(args.scenario, law=args.law, force=args.force, duration=args.duration,
                 settings=settings, verbose=True, controller=args.controller, robot=args.robot)
    out = args.out or common.REPO / "target" / "mujoco" / f"{r.name}_{r.law}.csv"
    r.write_csv(out)
    print(summary_line(r))
    print("csv:", out)
    print("replay:", r.write_replay(replay_path(out)))
    if args.with_ours:
        print("replay with ours:", r.write_replay(replay_path(out, with_ours=True), with_ours=True))


if __name__ == "__main__":
    main()
