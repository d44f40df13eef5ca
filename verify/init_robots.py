"""``pushrec robot init`` on URDFs: its robot.toml, checked with Pinocchio and in the loop.

* :func:`run_init` runs ``pushrec robot init URDF --out DIR`` and loads the robot.toml it wrote.
* :func:`stance_facts` checks the stance with Pinocchio alone: the feet's
  contact points level, under the HFE joints, the joints within their URDF
  limits, the leg Jacobians far from singular, every edge moment positive.
* :func:`flat_scenario` writes a scenario like ``scenarios/robots/<name>/flat.toml``
  for a robot the project does not ship (gains Froude-scaled by the stance
  height, a push of 0.4·m·g), or the same with no push (standing).
* :func:`loop_facts` runs both in our simulator with a binary built for the robot.

Used by ``verify/test_init_robots.py`` and ``scripts/robots --init``.
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from model_pin import PinModel  # noqa: E402
from robot_toml import REPO_DIR, Robot, example_robot_data_dir, load_robot  # noqa: E402

# Quadrupeds of example-robot-data that the project does not ship, and URDFs init must refuse.
UNSHIPPED = {"go1": "go1_description/urdf/go1.urdf"}
# name: (URDF, the element the error names, what it says)
REFUSED = {
    "solo8": ("solo_description/robots/solo.urdf", "joint 'FL_HFE'", "has 2 moving joints"),
    "anymal_kinova": ("anymal_b_simple_description/robots/anymal-kinova.urdf", "link 'base' (the root)",
                      "5 chains of moving joints start from it"),
}
MAX_CONDITION = 10.0     # leg Jacobian condition number a stance may have
STAND_TOLERANCE = 1e-3   # m, base drift allowed over a standing run
G = 9.81


def default_binary() -> Path:
    """A ``pushrec`` binary for ``robot init`` (any robot's: init needs no kernels)."""
    binary = REPO_DIR / "target" / "release" / "pushrec"
    if not binary.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "pushrec"], cwd=REPO_DIR, check=True)
    return binary


def init(binary: Path, urdf: Path, out: Path, *args: str) -> subprocess.CompletedProcess:
    """``pushrec robot init urdf --out out --force [args]``."""
    cmd = [str(binary), "robot", "init", str(urdf), "--out", str(out), "--force", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=60)


def run_init(binary: Path, urdf: Path, out: Path, *args: str) -> tuple[Robot, str]:
    """The robot init wrote for ``urdf`` into ``out`` (a folder named after the robot) and what it printed."""
    proc = init(binary, urdf, out, *args)
    if proc.returncode != 0:
        raise RuntimeError(f"pushrec robot init {urdf} failed: {proc.stderr.strip()}")
    return load_robot(out / "robot.toml"), proc.stdout


def unshipped_urdf(name: str) -> Path:
    return example_robot_data_dir() / UNSHIPPED[name]


def stance_q(robot: Robot) -> np.ndarray:
    """The robot.toml stance with the base at the origin."""
    return np.concatenate([np.zeros(6), [a for leg in robot.legs for a in leg.stance]])


def stance_facts(robot: Robot) -> dict:
    """Pinocchio's view of the stance (base at the origin, at rest)."""
    pin_model = PinModel(robot)
    q = stance_q(robot)
    k = pin_model.kernels(q, np.zeros(18))
    feet = k["feet"].reshape(4, 3)
    hips = hip_positions(pin_model, q)
    J = k["J"]
    cond = [float(np.linalg.cond(J[3 * i:3 * i + 3, 6 + 3 * i:9 + 3 * i])) for i in range(4)]
    pq = pin_model.to_pin(q)
    lower, upper = pin_model.model.lowerPositionLimit, pin_model.model.upperPositionLimit
    within = bool(np.all((pq[6:] >= lower[6:] - 1e-9) & (pq[6:] <= upper[6:] + 1e-9)))
    return {
        "height": float(-feet[:, 2].mean()),
        "level": float(np.ptp(feet[:, 2])),
        "under_hips": float(np.abs(feet[:, 0] - hips[:, 0]).max()),
        "within_limits": within,
        "condition": cond,
        "min_edge_moment": float(k["L2"].min()),
        "mass": float(pin_model.masses.sum()),
    }


def hip_positions(pin_model: PinModel, q: np.ndarray) -> np.ndarray:
    """World positions (4 × 3) of the legs' HFE joints at q."""
    import pinocchio as pin
    model, data = pin_model.model, pin_model.data
    pin.forwardKinematics(model, data, pin_model.to_pin(q))
    hfe = [leg.joints[1] for leg in pin_model.robot.legs]
    return np.array([data.oMi[model.getJointId(name)].translation for name in hfe])


def flat_scenario(name: str, mass: float, height: float, push: bool, duration: float) -> str:
    """A flat-ground scenario as scenarios/robots/<name>/flat.toml: case B/C's gains
    Froude-scaled by ``height``, μ = 0.5, the optimal law, 0.4·m·g along +x (or no push)."""
    kp, kv = 20.0 * (0.3735 / height), 15.0 * math.sqrt(0.3735 / height)
    gains = f"kp = [{', '.join([f'{kp:.2f}'] * 6)}]\nkv = [{', '.join([f'{kv:.2f}'] * 6)}]\n"
    text = (f"# {name}: {mass:.1f} kg, base {height:.4f} m above the feet (pushrec robot init's stance).\n"
            f'name = "{name}_{"flat" if push else "stand"}"\nduration = {duration}\nsnapshots = [0.0]\n\n'
            f'[control]\n{gains}torque_law = "optimal"\n\n[terrain]\nkind = "flat"\nmu = 0.5\n')
    if push:
        text += (f"\n[push]\nforce = {0.4 * mass * G:.4f}\ndirection = [1.0, 0.0, 0.0]\n"
                 "point = [0.0, 0.0, 0.0]\nstart = 0.5\nduration = 0.1\n")
    return text


def base_drift(log: Path) -> tuple[float, float]:
    """The base's start height (m) and its largest distance (m) from the start over a run's log.csv."""
    with open(log, newline="") as f:
        rows = list(csv.DictReader(f))
    start = np.array([float(rows[0][c]) for c in "xyz"])
    return float(start[2]), max(float(np.linalg.norm([float(r[c]) for c in "xyz"] - start)) for r in rows)


def loop_facts(binary: Path, robot: Robot, folder: Path, stand_s: float = 2.0, push_s: float = 4.0) -> dict:
    """Stand (no push) and the flat push in our simulator with ``binary`` (built for ``robot``)."""
    import robots_loop
    facts = stance_facts(robot)
    results = {"stance_height": facts["height"]}
    for push, duration in ((False, stand_s), (True, push_s)):
        kind = "flat" if push else "stand"
        scenario = folder / f"{kind}.toml"
        scenario.write_text(flat_scenario(robot.name, facts["mass"], facts["height"], push, duration))
        summary = robots_loop.simulate(binary, scenario, folder / kind)
        start_height, drift = base_drift(folder / kind / "log.csv")
        results[kind] = {
            "ended_early": summary["ended_early"],
            "fallback_ticks": summary["metrics"]["qp"]["fallback_ticks"],
            "cone_ticks": robots_loop.cone_ticks(summary),
            "drift": drift,
            "start_height": start_height,
            "recovery_time": summary["metrics"]["recovery_time"],
            "x_max": summary["metrics"]["x"]["max"],
            "torque_ratio": summary["metrics"]["torque"]["ratio"],
            "robot": summary["run"]["robot"],
        }
    return results


# --------------------------------------------------------------------------
# scripts/robots --init: every robot from its URDF alone
# --------------------------------------------------------------------------

def urdf_of(name: str) -> tuple[str, Path]:
    """(name, URDF) of a verified robot, an unshipped example-robot-data one, or a URDF path."""
    import check_kernels
    verified = {r.name: r for r in check_kernels.select_robots(None)}
    if name in verified:
        return name, verified[name].urdf_path
    if name in UNSHIPPED:
        return name, unshipped_urdf(name)
    path = Path(name).resolve()
    if not path.is_file():
        raise SystemExit(f"--init {name}: neither a verified robot, one of {sorted(UNSHIPPED)}, nor a URDF file")
    return path.stem, path


def build(robot: Robot, skip: bool) -> Path:
    """pushrec built for robot in target/robots/init (one target dir for every init robot),
    copied to target/robots/init/pushrec-<name>; with ``skip``, that copy as it is."""
    import os
    import shutil
    target = REPO_DIR / "target" / "robots" / "init"
    binary = target / f"pushrec-{robot.name}"
    if not skip:
        env = dict(os.environ, PUSHREC_ROBOT=str(robot.toml_path), CARGO_TARGET_DIR=str(target))
        print(f"[build] {robot.name}: PUSHREC_ROBOT={robot.toml_path} CARGO_TARGET_DIR={target}", flush=True)
        subprocess.run(["cargo", "build", "--release", "-p", "pushrec"], cwd=REPO_DIR, env=env, check=True)
        shutil.copy2(target / "release" / "pushrec", binary)
    return binary


def kernel_errors(binary: Path, robot: Robot, n_states: int) -> float:
    """Largest relative error of the generated kernels against Pinocchio over n random states."""
    import check_kernels
    Q, QD, normals, ref_pin, _ = check_kernels.references(robot, n_states, check_kernels.DEFAULT_SEED,
                                                         casadi=False)
    rows = check_kernels.run_rows(robot.name, "rust", binary, "", {"pin": ref_pin},
                                  Q=Q, QD=QD, generic=False, normals=normals)
    if any(r.note for r in rows):
        raise RuntimeError("; ".join(r.note for r in rows if r.note))
    return max(r.rel for r in rows)


def check_kernels_tol() -> float:
    import check_kernels
    return check_kernels.TOL


def report(names: list[str], out: Path, skip_build: bool = False, n_states: int = 1000) -> Path:
    """init, build, kernels against Pinocchio, stand and the flat push for each robot; out/report.md."""
    import time
    lines = ["# pushrec robot init: every robot from its URDF alone\n",
             "`pushrec robot init URDF` with its defaults; the stance it chose stands 2 s with no push "
             "and takes the flat push of `scenarios/robots` (0.4·m·g along +x for 0.1 s, 4 s) in our "
             f"simulator; the kernels against Pinocchio over {n_states} random states.\n",
             "| robot | knees | base height (m) | LF stance (rad) | leg cond. | stand drift (mm) | "
             "push x max (m) | recovery (s) | peak \\|τ\\|/τ_max | fallback / cone ticks | "
             "kernels max rel. err | outcome |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    binary_init = default_binary()
    for name in names:
        started = time.monotonic()
        name, urdf = urdf_of(name)
        folder = out / name
        robot, printed = run_init(binary_init, urdf, folder / f"init_{name}")
        print(printed, flush=True)
        facts = stance_facts(robot)
        binary = build(robot, skip_build)
        err = kernel_errors(binary, robot, n_states)
        loop = loop_facts(binary, robot, folder)
        stand, push = loop["stand"], loop["flat"]
        if abs(stand["start_height"] - facts["height"]) > 1e-6:
            raise RuntimeError(f"{binary} starts {name} at {stand['start_height']} m, not at init's stance")
        knees = next(line.split()[1] for line in printed.splitlines() if line.startswith("knees:"))
        ticks = sum(r["fallback_ticks"] + r["cone_ticks"] for r in (stand, push))
        ok = (stand["ended_early"] is None and push["ended_early"] is None and stand["drift"] < STAND_TOLERANCE
              and push["recovery_time"] is not None and max(facts["condition"]) < MAX_CONDITION and ticks == 0
              and err <= check_kernels_tol())
        rec = f"{push['recovery_time']:.2f}" if push["recovery_time"] is not None else "–"
        lines.append(f"| {name} | {knees} | {facts['height']:.4f} | "
                     f"{', '.join(f'{a:.4f}' for a in robot.legs[0].stance)} | {max(facts['condition']):.1f} | "
                     f"{stand['drift'] * 1e3:.1e} | {push['x_max']:.4f} | {rec} | {push['torque_ratio']:.2f} | "
                     f"{push['fallback_ticks']} / {push['cone_ticks']} | {err:.1e} | "
                     f"{'stands, recovered' if ok else 'FAILED'} |")
        print(f"[init] {name}: {lines[-1]} ({time.monotonic() - started:.0f} s)", flush=True)
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
