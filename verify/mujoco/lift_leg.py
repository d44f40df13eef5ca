"""`lift_leg` (issue 23) in MuJoCo: three feet on the ground, with the lift run by `pushrec serve`.

    .venv/bin/python verify/mujoco/lift_leg.py [--laws paper,consistent,optimal]
        [--scenario scenarios/lift_leg.toml] [--duration s] [--out target/mujoco] [--jobs 1]
        [--section FILE [--report-dir DIR]]

The controller is `pushrec serve --stdio --scenario FILE --law L` (the lift of
the scenario's `[lift]` runs inside serve).  Each tick the loop sends `"t"`,
`"q"`, `"qd"` and `"contact"`: which feet MuJoCo has on the ground, i.e. whose
foot sphere has a contact with positive normal force (from `mj_contactForce`,
the last substep of the previous tick).  serve answers with the torques of all
twelve joints (the swing leg's too) and its stance set ("123" while RF is up).

The scene is `scene.py`'s, with the paper's robot on its own feet: its model
has point feet (robots/starleth18 gives no `foot_radius` and its URDF no foot
sphere), so MuJoCo gets a 0.001 m sphere centred at each foot point and the
floor offset by 0.001 m (the model's contact point lies on the plane).  The
push is applied as in run_case.py.

serve does not answer with its targets, so this file recomputes the plan's
(gait/src/lift.rs, the same quintics): the base target (x, y shift towards the
centroid of LF, LH, RH by `shift_fraction`, back from `shift_back_start`; z and
the angles held at the start pose) and the swing target height of RF (its start
height + `height` while held; lowering towards 2 cm below its start).

Measured per law (``LiftResult.figures``):

* base error against the plan's target over the last 0.5 s (the target is the
  start pose again; ≥ 2 s after the touch-down in the scenario's timing);
* |RF height - target| while held up (lift end to lower start);
* each stance foot's slide: the largest tangential move of its foot point from
  where it stood when that stance began (RF: before the lift, and from its
  touch-down on), in mm;
* touch-down time (first answer with "1234" after the lift), RF's peak normal
  force in the 50 ms after it and its ∫F dt;
* friction use of the stance feet, |f_t| / (mu f_n) of MuJoCo's contact
  force: an elliptic cone keeps MuJoCo's forces inside the cone by
  construction, so "cone violations" of the true force cannot occur; a foot at
  the cone's boundary (use ≥ 0.999) is sliding, which is what the slide
  measures.  Also counted: stance-foot ticks with no normal force (unloaded),
  and the controller's predicted forces outside the cone.

Acceptance (issue 23, "in MuJoCo the same within 2 cm"): no fall, every answer
ok, base within 2 cm and 0.02 rad of its target at the end, RF within 2 cm of
its target height while held, stance feet sliding < 5 mm.

Writes OUT/lift_leg.md, OUT/lift_leg.png (base x, y against the target, RF
height against its target, stance over time; the laws side by side) and
OUT/lift_leg_<law>.csv.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import mujoco
import numpy as np

import common
from common import Server
from run_case import LEGS, foot_contact_forces, modified_scenario
from scene import SceneSettings, build_scene, initial_state, terrain_of
from state import foot_positions, to_q

LAWS = ("paper", "consistent", "optimal")
PRESS_DEPTH = 0.02        # gait/src/lift.rs
SETTLE_WINDOW = 0.5       # s, the end window of the base error
BASE_TOL, ANGLE_TOL, SWING_TOL, SLIDE_TOL = 0.02, 0.02, 0.02, 0.005
FALL_HEIGHT, FALL_TILT = 0.15, 0.6


def quintic(t: float, start: float, duration: float, a: float, b: float) -> float:
    tau = min(max((t - start) / duration, 0.0), 1.0)
    return b if tau >= 1.0 else a + (b - a) * tau ** 3 * (10.0 + tau * (-15.0 + 6.0 * tau))


@dataclasses.dataclass
class Plan:
    """The lift plan of a scenario's `[lift]` from the start pose and feet (gait/src/lift.rs)."""
    lift: dict
    base0: np.ndarray           # (6,)
    feet0: np.ndarray           # (4, 3) contact points = foot points (point feet)

    @property
    def leg(self) -> int:
        return LEGS.index(self.lift["leg"])

    @property
    def shifted(self) -> np.ndarray:
        others = [l for l in range(4) if l != self.leg]
        c = self.feet0[others, :2].mean(axis=0)
        return self.base0[:2] + float(self.lift["shift_fraction"]) * (c - self.base0[:2])

    def base_target(self, t: float) -> np.ndarray:
        p = self.lift
        out = self.base0.copy()
        s = self.shifted
        for k in range(2):
            if t < p["shift_back_start"]:
                out[k] = quintic(t, p["shift_start"], p["shift_duration"], self.base0[k], s[k])
            else:
                out[k] = quintic(t, p["shift_back_start"], p["shift_duration"], s[k], self.base0[k])
        return out

    def swing_z(self, t: float) -> float:
        p = self.lift
        z0 = self.feet0[self.leg, 2]
        up = z0 + p["height"]
        if t < p["lower_start"]:
            return quintic(t, p["lift_start"], p["lift_duration"], z0, up)
        return quintic(t, p["lower_start"], p["lower_duration"], up, z0 - PRESS_DEPTH)

    @property
    def held(self) -> tuple[float, float]:
        return self.lift["lift_start"] + self.lift["lift_duration"], self.lift["lower_start"]


def feet_in_contact(scene, data) -> tuple[list[bool], np.ndarray]:
    """Which feet have a contact with positive normal force, and the world force on each (4, 3)."""
    on = [False] * 4
    f6 = np.zeros(6)
    geom_to_foot = {int(g): k for k, g in enumerate(scene.foot_geoms)}
    for i in range(data.ncon):
        c = data.contact[i]
        foot = geom_to_foot.get(int(c.geom1), geom_to_foot.get(int(c.geom2)))
        if foot is None:
            continue
        mujoco.mj_contactForce(scene.model, data, i, f6)
        if f6[0] > 0.0:
            on[foot] = True
    return on, foot_contact_forces(scene, data)


@dataclasses.dataclass
class LiftResult:
    law: str
    columns: list[str]
    rows: np.ndarray
    stance: list[str]
    fell: str | None
    not_ok: int
    wall: float
    figures: dict
    scenario: dict
    scenario_path: Path | None = None
    ours: dict | None = None        # our simulator's run of the same scenario (`ours`)

    def col(self, name: str) -> np.ndarray:
        return self.rows[:, self.columns.index(name)]

    def write_csv(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(self.columns + ["stance"])
            for r, s in zip(self.rows, self.stance):
                w.writerow([f"{x:.9g}" for x in r] + [s])

    @property
    def accepted(self) -> bool:
        f = self.figures
        return (self.fell is None and self.not_ok == 0 and f["touch_down"] is not None
                and f["base_err_end"] < BASE_TOL and f["angle_err_end"] < ANGLE_TOL
                and f["swing_err_held"] < SWING_TOL and f["slide_max"] < SLIDE_TOL)


def run_lift(scenario_path: Path, law: str = "paper", duration: float | None = None,
             settings: SceneSettings | None = None, verbose: bool = False) -> LiftResult:
    scenario, path = modified_scenario(Path(scenario_path), law=law, duration=duration)
    lift = scenario["lift"]
    terrain = terrain_of(scenario)
    mu = float(scenario["terrain"].get("mu", 0.5))
    scene = build_scene(terrain, settings=settings)
    m = scene.model
    d = mujoco.MjData(m)
    q0, d.qpos[:], d.qvel[:] = initial_state(scene)
    mujoco.mj_forward(m, d)
    dt = 1.0 / float(scenario["control"].get("rate_hz", 1000.0))
    sub = max(1, round(dt / m.opt.timestep))
    ticks = round(float(scenario["duration"]) / dt)
    push = common.BasePush(scenario.get("push"))
    nrm = terrain.normal
    feet0 = foot_positions(m, d, scene.foot_sites).reshape(4, 3)
    q, qd = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
    plan = Plan(lift, q[:6].copy(), feet0)
    columns = ["t", "x", "y", "z", "roll", "pitch", "yaw", "x_des", "y_des",
               "rf_z", "rf_z_target", "min_edge_moment"]
    columns += [f"{l}_c" for l in LEGS] + [f"{l}_slide" for l in LEGS]
    columns += [f"{l}_f{a}" for l in LEGS for a in "xyz"] + [f"{l}_fric" for l in LEGS]
    columns += [f"{l}_f{a}_pred" for l in LEGS for a in "xyz"]
    rows, stances = [], []
    fell, not_ok = None, 0
    anchor: list[np.ndarray | None] = [None] * 4
    unloaded = [0] * 4
    pred_outside = 0
    t0 = time.time()
    with Server(path, extra=["--law", law]) as server:
        contact, _ = feet_in_contact(scene, d)
        server.ask(0.0, q, qd, contact=contact)            # priming tick, as runtime/src/run.rs
        for k in range(ticks):
            t = k * dt
            q, qd = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
            contact, forces = feet_in_contact(scene, d)
            ans = server.ask(t, q, qd, contact=contact)
            if not ans.get("ok", False):
                not_ok += 1
                if verbose and not_ok < 5:
                    print("controller:", ans.get("error"))
            stance = str(ans.get("stance", ""))
            d.ctrl[:] = np.array(ans["tau"], float)
            mujoco.mj_kinematics(m, d)
            feet = foot_positions(m, d, scene.foot_sites).reshape(4, 3)
            slide = np.full(4, math.nan)
            fric = np.full(4, math.nan)
            for l in range(4):
                in_stance = str(l + 1) in stance
                if not in_stance:
                    anchor[l] = None
                    continue
                if anchor[l] is None:
                    anchor[l] = feet[l].copy()
                disp = feet[l] - anchor[l]
                slide[l] = np.linalg.norm(disp - (disp @ nrm) * nrm)
                fn = forces[l] @ nrm
                ft = np.linalg.norm(forces[l] - fn * nrm)
                fric[l] = ft / (mu * fn) if fn > 0 else math.inf
                if fn <= 0:
                    unloaded[l] += 1
                fp = np.array((ans.get("forces_predicted") or [math.nan] * 12)[3 * l:3 * l + 3], float)
                fpn = fp @ nrm
                if np.linalg.norm(fp - fpn * nrm) > mu * fpn + 1e-6:
                    pred_outside += 1
            bt = plan.base_target(t)
            row = [t, *q[:6], bt[0], bt[1], feet[plan.leg, 2], plan.swing_z(t),
                   float(ans.get("min_edge_moment", math.nan) or math.nan)]
            row += [float(c) for c in contact] + list(slide)
            row += list(forces.reshape(12)) + list(fric)
            row += list(ans.get("forces_predicted") or [math.nan] * 12)
            for s in range(sub):
                push.apply(scene, d, t + s * m.opt.timestep)
                mujoco.mj_step(m, d)
            rows.append(row)
            stances.append(stance)
            why = []
            if q0[2] - q[2] > FALL_HEIGHT:
                why.append(f"base height drop {q0[2] - q[2]:.3f} m")
            if max(abs(q[3] - q0[3]), abs(q[4] - q0[4])) > FALL_TILT:
                why.append(f"base tilt beyond {FALL_TILT:.2f} rad")
            if not np.all(np.isfinite(d.qpos)):
                why.append("non-finite state")
            if why:
                fell = f"t = {t:.3f} s: " + "; ".join(why)
                break
    wall = time.time() - t0
    rows = np.array(rows)
    res = LiftResult(law, columns, rows, stances, fell, not_ok, wall, {}, scenario, path)
    res.figures = figures(res, plan, unloaded, pred_outside)
    return res


def figures(r: LiftResult, plan: Plan, unloaded: list[int], pred_outside: int) -> dict:
    t = r.col("t")
    dur = float(r.scenario["duration"])
    end = t >= dur - SETTLE_WINDOW - 1e-9
    targets = np.array([plan.base_target(x) for x in t])
    base = r.rows[:, 1:7]
    err = np.abs(base - targets)
    h0, h1 = plan.held
    held = (t >= h0) & (t < h1)
    sw_err = np.abs(r.col("rf_z") - r.col("rf_z_target"))
    lower = plan.lift["lower_start"]
    td = next((float(x) for x, s in zip(t, r.stance) if x >= lower and s == "1234"), None)
    leg = LEGS[plan.leg]
    # Friction use from the second tick on (the first tick's forces are those
    # of the unactuated initial state) and, for RF, not on its touch-down tick.
    fric = {l: r.col(f"{l}_fric") for l in LEGS}
    later = t > t[0]
    if td is not None:
        later_rf = later & (t != td)
    f = {
        "base_err_end": float(err[end, :3].max()) if end.any() else math.nan,
        "base_err_end_xy": float(np.hypot(err[end, 0], err[end, 1]).max()) if end.any() else math.nan,
        "angle_err_end": float(err[end, 3:].max()) if end.any() else math.nan,
        "base_err_max": float(err[:, :3].max()),
        "swing_err_held": float(sw_err[held].max()) if held.any() else math.nan,
        "swing_height_held": float((r.col("rf_z") - plan.feet0[plan.leg, 2])[held].mean()) if held.any() else math.nan,
        "slide": {l: float(np.nanmax(np.append(r.col(f"{l}_slide"), 0.0))) for l in LEGS},
        "touch_down": td,
        "unloaded_ticks": dict(zip(LEGS, unloaded)),
        "pred_outside_cone": pred_outside,
        "fric_max": {l: float(np.nanmax(np.append(fric[l][later], 0.0))) for l in LEGS},
        "stance_sets": sorted(set(r.stance)),
        "swing_ticks": sum(s != "1234" for s in r.stance),
    }
    if td is not None:
        f["fric_max"][leg] = float(np.nanmax(np.append(fric[leg][later_rf], 0.0)))
        f["fric_td"] = float(fric[leg][t == td][0])
    f["slide_max"] = max(f["slide"].values())
    f["fric_ticks_at_cone"] = int(sum(np.sum(fric[l][later] >= 0.999) for l in LEGS))
    if td is not None:
        win = (t >= td) & (t < td + 0.05)
        fz = r.col(f"{leg}_fz")[win]
        f["td_peak_fz"] = float(fz.max())
        f["td_impulse_50ms"] = float(fz.sum() * (t[1] - t[0]))
        # The impact: RF's normal force above what the controller asked of it, first 20 ms.
        win = (t >= td) & (t < td + 0.02)
        f["td_excess_impulse"] = float((r.col(f"{leg}_fz") - r.col(f"{leg}_fz_pred"))[win].sum() * (t[1] - t[0]))
        k = int(np.searchsorted(t, td))
        f["td_rf_z"] = float(r.col("rf_z")[k] - plan.feet0[plan.leg, 2])
    return f


# ----------------------------------------------------------------------------- ours

def ours(scenario_path: Path, law: str) -> dict[str, np.ndarray] | None:
    """Our simulator's run of the same scenario (`pushrec simulate --law`): its log's
    t, base pose, base target, stance and RF's swing target; None without the binary."""
    import subprocess
    import tempfile
    if not common.pushrec_has("simulate"):
        return None
    with tempfile.TemporaryDirectory(prefix="pushrec_ll_") as tmp:
        subprocess.run([str(common.PUSHREC), "simulate", str(scenario_path), "--law", law, "--out", tmp],
                       check=True, capture_output=True)
        with open(Path(tmp) / "log.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    keys = ["t", "x", "y", "z", "roll", "pitch", "yaw", "x_d", "y_d", "swing_target_RF_z"]
    out = {k: np.array([float(r[k]) for r in rows]) for k in keys}
    out["stance"] = [r["stance"] for r in rows]
    return out


def compare_ours(r: LiftResult, o: dict) -> dict:
    """MuJoCo against ours on MuJoCo's time grid."""
    t = r.col("t")
    keep = t <= o["t"][-1] + 1e-9
    diff = {k: np.abs(r.col(k)[keep] - np.interp(t[keep], o["t"], o[k]))
            for k in ("x", "y", "z", "roll", "pitch", "yaw")}
    lower = r.scenario["lift"]["lower_start"]
    td = next((x for x, s in zip(o["t"], o["stance"]) if x >= lower and s == "1234"), None)
    plan_vs_ours = max(float(np.abs(r.col(a)[keep] - np.interp(t[keep], o["t"], o[b])).max())
                       for a, b in (("x_des", "x_d"), ("y_des", "y_d")))
    return {"base_vs_ours_max": float(max(diff[k].max() for k in ("x", "y", "z"))),
            "angle_vs_ours_max": float(max(diff[k].max() for k in ("roll", "pitch", "yaw"))),
            "touch_down_ours": float(td) if td is not None else None,
            "target_vs_ours_log": plan_vs_ours}


# ----------------------------------------------------------------------------- report

def plot(results: dict[str, LiftResult], path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    laws = list(results)
    fig, axes = plt.subplots(4, len(laws), figsize=(4.2 * len(laws), 10), sharex=True, squeeze=False)
    for j, law in enumerate(laws):
        r = results[law]
        t = r.col("t")
        ax = axes[0, j]
        ax.plot(t, r.col("x") * 1e3, "C0", label="x")
        ax.plot(t, r.col("x_des") * 1e3, "C0--", lw=0.8, label="x target")
        ax.plot(t, r.col("y") * 1e3, "C1", label="y")
        ax.plot(t, r.col("y_des") * 1e3, "C1--", lw=0.8, label="y target")
        if r.ours is not None:
            ax.plot(r.ours["t"], r.ours["x"] * 1e3, color="0.5", lw=0.7, label="x, y ours")
            ax.plot(r.ours["t"], r.ours["y"] * 1e3, color="0.5", lw=0.7)
        ax.set_title(f"{law}" + ("" if r.fell is None else " (fell)"))
        ax.set_ylabel("base (mm)")
        ax = axes[1, j]
        z0 = r.col("rf_z")[0]
        ax.plot(t, (r.col("rf_z") - z0) * 1e3, "C2", label="RF height")
        after = (t >= r.scenario["lift"]["lower_start"]) & np.array([s == "1234" for s in r.stance])
        target = np.where(after, np.nan, r.col("rf_z_target"))   # none once RF is down again
        ax.plot(t, (target - z0) * 1e3, "k--", lw=0.8, label="target (swing)")
        ax.set_ylabel("RF foot z - start (mm)")
        ax = axes[2, j]
        for l, leg in enumerate(LEGS):
            ax.plot(t, r.col(f"{leg}_slide") * 1e3, f"C{l}", label=leg)
        ax.set_ylabel("stance slide (mm)")
        ax = axes[3, j]
        ax.plot(t, [len(s) for s in r.stance], "k", label="feet in stance (serve)")
        ax.plot(t, r.col("RF_c") + 0.05, "C3", lw=0.8, label="RF contact (MuJoCo)")
        ax.set_ylim(-0.2, 4.5)
        ax.set_ylabel("stance / contact")
        ax.set_xlabel("t (s)")
        if j == 0:
            for a in axes[:, 0]:
                a.legend(fontsize=7, loc="best")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def markdown(results: dict[str, LiftResult], png: str, heading: str = "#") -> str:
    any_r = next(iter(results.values()))
    sc = any_r.scenario
    lines = [f"{heading} lift_leg in MuJoCo", "",
             f"`{sc['name']}` ({sc['duration']} s: {sc.get('description', '')}) in MuJoCo with "
             "`pushrec serve --stdio` in the loop; serve runs the lift from `\"t\"` and MuJoCo's "
             "`\"contact\"` (a foot sphere with positive normal force). The paper's robot on its own "
             "(point) feet: 1 mm spheres, floor offset 1 mm. Targets recomputed from the plan "
             "(`verify/mujoco/lift_leg.py`).", "",
             f"Acceptance (\"in MuJoCo the same within 2 cm\"): base within {BASE_TOL * 100:.0f} cm and "
             f"{ANGLE_TOL} rad of its target over the last {SETTLE_WINDOW} s, RF within "
             f"{SWING_TOL * 100:.0f} cm of its target height while held, stance feet sliding under "
             f"{SLIDE_TOL * 1e3:.0f} mm, no fall, every answer ok.", "",
             "| law | base err end (mm) | angle err end (rad) | max base err (mm) | RF err held (mm) | "
             "RF held height (mm) | slide LF/LH/RH/RF (mm) | touch-down (s) | RF at touch-down: peak f_z / impact impulse / friction use "
             "| friction use max | unloaded stance ticks | predicted outside cone | base vs ours max (mm) | "
             "touch-down ours (s) | wall (s) | accepted |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for law, r in results.items():
        f = r.figures
        slide = "/".join(f"{f['slide'][l] * 1e3:.2f}" for l in LEGS)
        td = f"{f['touch_down']:.3f}" if f["touch_down"] is not None else "none"
        tdf = (f"{f['td_peak_fz']:.0f} N / {f['td_excess_impulse']:.3f} N s / {f['fric_td']:.2f}"
               if f["touch_down"] is not None else "-")
        fric = max(f["fric_max"].values())
        lines.append(
            f"| {law} | {f['base_err_end'] * 1e3:.2f} | {f['angle_err_end']:.4f} | {f['base_err_max'] * 1e3:.1f} | "
            f"{f['swing_err_held'] * 1e3:.2f} | {f['swing_height_held'] * 1e3:.1f} | {slide} | {td} | {tdf} | "
            f"{fric:.3f} | {sum(f['unloaded_ticks'].values())} | {f['pred_outside_cone']} | "
            f"{f.get('base_vs_ours_max', math.nan) * 1e3:.2f} | "
            f"{f['touch_down_ours'] if f.get('touch_down_ours') is not None else '-'} | {r.wall:.0f} | "
            f"{'yes' if r.accepted else 'NO' + ('' if r.fell is None else ', fell ' + r.fell)} |")
    lines += ["", "Base error: max over x, y, z of |base - plan's target|; the target is the start pose "
              "again after the shift back. Slide: each stance foot's largest tangential move from where "
              "its stance began (RF: before the lift and from its touch-down). Friction use: |f_t| / "
              "(mu f_n) of MuJoCo's contact force on a stance foot; MuJoCo's elliptic cone keeps it ≤ 1, so "
              "true-force cone violations cannot occur in MuJoCo, a foot at 1 slides (the slide column). "
              "Base vs ours: the largest |MuJoCo - `pushrec simulate`| of x, y, z over the run (ours in "
              "grey in the plot). Touch-down: serve's first `1234` after the lowering starts; impact impulse = ∫ (RF f_z - "
              "the controller's predicted f_z) over the 20 ms after it; friction use on the touch-down "
              "tick itself (not in the friction column).", "",
              f"![lift_leg in MuJoCo]({png})", ""]
    return "\n".join(lines)


def _one(args):
    scenario, law, duration = args
    r = run_lift(scenario, law=law, duration=duration)
    o = ours(r.scenario_path, law)
    if o is not None:
        r.ours = o
        r.figures.update(compare_ours(r, o))
    return r


def run_all(scenario: Path, laws, duration=None, jobs: int = 1) -> dict[str, LiftResult]:
    work = [(scenario, law, duration) for law in laws]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            return dict(zip(laws, pool.map(_one, work)))
    return {law: _one(w) for law, w in zip(laws, work)}


def write_report(results: dict[str, LiftResult], out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    for law, r in results.items():
        r.write_csv(out / f"lift_leg_{law}.csv")
    plot(results, out / "lift_leg.png")
    md = out / "lift_leg.md"
    md.write_text(markdown(results, "lift_leg.png"))
    return md


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", type=Path, default=common.SCENARIOS / "lift_leg.toml")
    ap.add_argument("--laws", default=",".join(LAWS))
    ap.add_argument("--duration", type=float)
    ap.add_argument("--jobs", type=int, default=1, help="laws in parallel processes")
    ap.add_argument("--out", type=Path, default=common.REPO / "target" / "mujoco")
    ap.add_argument("--section", type=Path,
                    help="also write the table as a `##` section to this file (scripts/reproduce "
                         "appends it to out/reproduce/report.md)")
    ap.add_argument("--report-dir", type=Path,
                    help="the section's links are relative to this folder (default: the section's own)")
    args = ap.parse_args()
    laws = [x for x in args.laws.split(",") if x]
    started = time.time()
    results = run_all(args.scenario, laws, args.duration, args.jobs)
    md = write_report(results, args.out)
    if args.section:
        import os
        report_dir = (args.report_dir or args.section.parent).resolve()
        png = os.path.relpath((args.out / "lift_leg.png").resolve(), report_dir)
        text = markdown(results, png, heading="##")
        text += (f"\nWall {time.time() - started:.0f} s for the {len(laws)} laws; per law CSV "
                 f"`{os.path.relpath(args.out.resolve(), report_dir)}/lift_leg_<law>.csv`.\n")
        args.section.write_text(text)
    for law, r in results.items():
        print(law, "fell" if r.fell else "", {k: v for k, v in r.figures.items()}, f"{r.wall:.1f} s")
    print(f"{md} ({time.time() - started:.0f} s)")
    return 0 if all(r.accepted for r in results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
