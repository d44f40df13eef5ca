#!/usr/bin/env python3
"""Check the generated Rust kernels against Pinocchio and an independent CasADi model.

For every robot: build ``pushrec`` for it (``PUSHREC_ROBOT=... cargo build
--release -p pushrec`` in the robot's own target dir ``target/verify-robots/<name>``,
copied to ``target/verify-bin/pushrec-<name>``; ``target/release`` is left
alone), draw random states with a fixed seed, pipe them through
``pushrec kernels`` and ``pushrec kernels --generic`` and compare every kernel.
CasADi is also compared with Pinocchio, which validates the references
themselves even when no binary exists.

Ball feet: a robot whose feet have a radius (robot.toml or the URDF's foot
sphere) gets a random ground normal under each foot in every state (tilted up
to ~27 degrees from z), sent to the kernels as ``"normals"``.  Every robot is
also checked with ``pushrec kernels --generic --foot-radius 0.02`` against
Pinocchio with 0.02 m balls (no rebuild); ``--ball-variants`` additionally
builds each robot with ``foot_radius = 0.02`` in a copy of its robot.toml and
checks the generated kernels (opt-in: one more build per robot).

Acceptance per kernel: max abs error <= tol * max |entry| of the reference
over the sample (tol = 1e-9).  Exit status 1 on any FAIL.

    .venv/bin/python verify/check_kernels.py [--quick] [--robots anymal_b solo12]
    .venv/bin/python verify/check_kernels.py --build-only   # the binaries only (scripts/test)

A robot's target dir starts as a copy of ``target/release``, the build of
``cargo test --workspace --release`` (everything but its executables; in
``scripts/test``, of ``--lib --no-run``, its dependencies and libraries). The robot
is built with the same package selection (``--workspace --bin pushrec``) and, by
``workspace-hack/``, the same features, so cargo rebuilds only what the robot
changes (``pushrec-generated``, ``pushrec-sim``, ``pushrec``; the last two at
opt-level 1, ``OTHER_ROBOT_PROFILE``), not every dependency; the paper robot
(no ``PUSHREC_ROBOT``) only links its binary. The
next run finds each robot's build current instead of rebuilding the robots in
turn over one another. Without ``target/release`` a robot builds from scratch.
"""

from __future__ import annotations

import argparse
import dataclasses
import fcntl
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from model_casadi import CasadiModel, joint_limits  # noqa: E402
from model_pin import PinModel  # noqa: E402
from robot_toml import KERNEL_SHAPES, REPO_DIR, Robot, default_robot_tomls, load_robot  # noqa: E402

TOL = 1e-9
MAX_LEG_COND = 1e4          # states with a near-singular leg Jacobian are redrawn
BIN_DIR = REPO_DIR / "target" / "verify-bin"
ROBOT_TARGETS = REPO_DIR / "target" / "verify-robots"   # one cargo target dir per robot
SEED_TARGET = REPO_DIR / "target" / "release"            # what each robot's dir starts from
PAPER_ROBOT = "starleth18"
PAPER_TOML = REPO_DIR / "robots" / PAPER_ROBOT / "robot.toml"   # generated/build.rs's default
# The package selection of the workspace's build (see the module's doc): its artefacts are reused.
BUILD = ["cargo", "build", "--release", "--workspace", "--bin", "pushrec"]
# The other robots' binaries run the kernel checks and short episodes, never a benchmark,
# so the two crates they recompile besides the kernels build at opt-level 1: 25 CPU s
# less per robot (102 -> 77 CPU s, Solo12, 2026-12-18, AMD host). The kernels
# (`pushrec-generated`), the code these checks verify, stay at the release profile's
# opt-level 3; optimisation does not change Rust's floating-point results.
OTHER_ROBOT_PROFILE = ["--config", "profile.release.package.pushrec.opt-level=1",
                       "--config", "profile.release.package.pushrec-sim.opt-level=1"]
DEFAULT_SEED = 20240611
BALL_RADIUS = 0.02          # m, the radius of the --foot-radius and ball-variant checks


@dataclasses.dataclass
class Row:
    """One line of the result table."""
    robot: str
    subject: str        # what is checked: casadi, rust, rust --generic
    kernel: str
    reference: str      # pin or casadi
    err: float = math.nan
    scale: float = math.nan
    note: str = ""

    @property
    def rel(self) -> float:
        return self.err / self.scale if self.scale > 0 else self.err

    @property
    def passed(self) -> bool:
        return not self.note and self.err <= TOL * self.scale


# --------------------------------------------------------------------------
# States
# --------------------------------------------------------------------------

def leg_conditions(J: np.ndarray) -> np.ndarray:
    """Condition numbers of the four 3x3 leg Jacobians J_L,i."""
    return np.array([np.linalg.cond(J[3 * i:3 * i + 3, 6 + 3 * i:9 + 3 * i]) for i in range(4)])


def stance_state(robot: Robot) -> tuple[np.ndarray, np.ndarray] | None:
    """Nominal stance from robot.toml at rest, base 0.5 m up (None without stances)."""
    if not all(leg.stance for leg in robot.legs):
        return None
    q = np.concatenate([[0, 0, 0.5, 0, 0, 0], [a for leg in robot.legs for a in leg.stance]])
    return q, np.zeros(18)


def draw_normals(n: int, seed: int) -> np.ndarray:
    """(n, 4, 3) random unit ground normals, each within ~27 degrees of world z."""
    rng = np.random.default_rng(seed + 1)
    v = np.concatenate([rng.uniform(-0.5, 0.5, (n, 4, 2)), np.ones((n, 4, 1))], axis=2)
    return v / np.linalg.norm(v, axis=2, keepdims=True)


def draw_states(robot: Robot, n: int, seed: int, pin_model: PinModel):
    """n random (q, qd) within joint limits; the first is the nominal stance at rest."""
    rng = np.random.default_rng(seed)
    limits = np.clip(joint_limits(robot), -np.pi, np.pi)
    Q, QD, redrawn = [], [], 0
    while len(Q) < n:
        q = np.concatenate([rng.uniform(-0.2, 0.2, 3) + [0, 0, 0.5], rng.uniform(-0.5, 0.5, 3),
                            rng.uniform(limits[:, 0], limits[:, 1])])
        qd = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-10, 10, 15)])
        if not Q and stance_state(robot) is not None:
            q, qd = stance_state(robot)
        if leg_conditions(pin_model.kernels(q, qd)["J"]).max() > MAX_LEG_COND:
            redrawn += 1
            continue
        Q.append(q)
        QD.append(qd)
    return np.array(Q), np.array(QD), redrawn


# --------------------------------------------------------------------------
# Binary
# --------------------------------------------------------------------------

def binary_path(robot: Robot) -> Path:
    return BIN_DIR / f"pushrec-{robot.name}"


def robot_target(robot: Robot) -> Path:
    """The robot's own cargo target dir."""
    return ROBOT_TARGETS / robot.name


def _seed_target(target: Path) -> None:
    """Start a new robot target dir as a copy of the workspace's release build
    (everything but its executables); nothing to do if it exists or there is no seed."""
    seed = SEED_TARGET
    if target.exists() or not (seed / ".fingerprint").is_dir():
        return
    # scripts/test's --build-only may be seeding it while the tests start.
    ROBOT_TARGETS.mkdir(parents=True, exist_ok=True)
    with open(ROBOT_TARGETS / ".seed.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not target.exists():
            _copy_seed(seed, target)


ARTEFACTS = (".rlib", ".rmeta", ".so", ".d")   # what deps/ holds for later builds (not executables)


def _copy_seed(seed: Path, target: Path) -> None:
    """Copy the seed's fingerprints, build-script outputs and libraries. The
    workspace may be building beside it (scripts/test builds the extension and
    runs clippy while the robots build): a file that goes away while it is
    copied was a compiler's temporary, and a file being written belongs to a
    unit the robot's build does not use, so neither stops the copy."""
    tmp = target.with_name(target.name + ".seeding")
    shutil.rmtree(tmp, ignore_errors=True)
    for sub in (".fingerprint", "build", "deps"):
        only = ARTEFACTS if sub == "deps" else None
        for dirpath, _, names in os.walk(seed / sub):
            into = tmp / "release" / Path(dirpath).relative_to(seed)
            into.mkdir(parents=True, exist_ok=True)
            for name in names:
                if only is None or name.endswith(only):
                    try:
                        shutil.copy2(Path(dirpath) / name, into / name)
                    except FileNotFoundError:
                        pass
    tmp.rename(target)


def _stable_toml(robot: Robot, target: Path) -> Path:
    """robot.toml as cargo sees it: the file itself for a robot of the repository;
    for one elsewhere (a temporary folder, as ``pushrec robot init`` writes in the
    tests) a copy in the robot's target dir, with the URDF's absolute path (init
    writes a relative one when the URDF is near) and no comments, rewritten only when it changes,
    so PUSHREC_ROBOT (which the build script watches) stays the same from run to run."""
    if REPO_DIR in robot.toml_path.parents:
        return robot.toml_path
    # Comments too: init's first line names the URDF by the same relative path.
    kept = [line for line in robot.toml_path.read_text().splitlines() if not line.startswith(("urdf", "#"))]
    text = f"urdf = {json.dumps(str(robot.urdf_path))}\n" + "\n".join(kept) + "\n"
    copy = target / "robot" / robot.name / "robot.toml"
    if not copy.exists() or copy.read_text() != text:
        copy.parent.mkdir(parents=True, exist_ok=True)
        copy.write_text(text)
    return copy


def cargo_env(robot: Robot) -> tuple[dict[str, str], Path]:
    """The environment of a cargo command for robot (its target dir and robot.toml), and the dir."""
    target = robot_target(robot)
    _seed_target(target)
    env = dict(os.environ, CARGO_TARGET_DIR=str(target))
    # The paper robot is the build script's default: unset, as in the seed, its kernels stay current.
    env.pop("PUSHREC_ROBOT", None)
    if robot.toml_path.resolve() != PAPER_TOML.resolve():
        env["PUSHREC_ROBOT"] = str(_stable_toml(robot, target))
    return env, target


def robot_command(env: dict[str, str], cmd: list[str]) -> list[str]:
    """cmd for the robot of env (:func:`cargo_env`): the other robots' profile
    (``OTHER_ROBOT_PROFILE``) unless it is the paper robot, whose build is the seed's."""
    return cmd + (OTHER_ROBOT_PROFILE if "PUSHREC_ROBOT" in env else [])


def _cargo_line(env: dict[str, str], cmd: list[str]) -> str:
    """The command as a shell line with the variables that select the robot."""
    robot = f"PUSHREC_ROBOT={env['PUSHREC_ROBOT']} " if "PUSHREC_ROBOT" in env else ""
    return f"{robot}CARGO_TARGET_DIR={env['CARGO_TARGET_DIR']} {' '.join(cmd)}"


def build_binary(robot: Robot) -> str:
    """Build pushrec for robot in its target dir; return '' on success or an error message."""
    try:
        env, target = cargo_env(robot)
    except OSError as exc:
        return f"cannot prepare {robot_target(robot)}: {exc}"
    cmd = robot_command(env, BUILD)
    print(f"[build] {_cargo_line(env, cmd)}", flush=True)
    t0 = time.monotonic()
    try:
        proc = subprocess.run(cmd, cwd=REPO_DIR,
                              env=env, capture_output=True, text=True, timeout=3600)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"cargo build failed: {exc}"
    print(f"[build] {robot.name}: {time.monotonic() - t0:.0f} s", flush=True)
    if proc.returncode != 0:
        lines = proc.stderr.strip().splitlines()
        print(f"[build] FAILED for {robot.name}:\n" + "\n".join(lines[-15:]), flush=True)
        first = next((line for line in lines if line.startswith("error")), "")
        return f"cargo build failed: {first[:120]}"
    built = target / "release" / "pushrec"
    if not built.exists():
        return f"cargo build succeeded but {built} is missing"
    BIN_DIR.mkdir(parents=True, exist_ok=True)
    # Copied and renamed into place: the binary there may be running (a test beside --build-only).
    tmp = binary_path(robot).with_name(f".{binary_path(robot).name}.{os.getpid()}")
    shutil.copy2(built, tmp)
    os.replace(tmp, binary_path(robot))
    return ""


# `--workspace` as in BUILD: the test then reuses that build instead of compiling the kernels once more.
ROLLING_TEST = ["cargo", "test", "--release", "--workspace", "--test", "rolling"]


def run_rolling_sim_test(robot: Robot) -> str:
    """``cargo test -p pushrec-sim --test rolling`` for robot (ball feet held at
    their contact points in our simulator); '' on success, else the failure.
    Run it right after :func:`build_binary` of the same robot: it then compiles
    only the test (in the robot's target dir)."""
    env, target = cargo_env(robot)
    cmd = robot_command(env, ROLLING_TEST) + ["--", "--nocapture"]
    print(f"[test] {_cargo_line(env, cmd)}", flush=True)
    proc = subprocess.run(cmd, cwd=REPO_DIR, env=env, capture_output=True, text=True, timeout=3600)
    print("\n".join(l for l in proc.stdout.splitlines() if l.startswith(("rigid", "soft", "test "))),
          flush=True)
    if proc.returncode != 0:
        return (proc.stdout + proc.stderr).strip()[-1500:]
    return ""


def find_binary(robot: Robot) -> Path | None:
    """Binary for robot without building (paper robot falls back to target/release)."""
    path = binary_path(robot)
    if path.exists():
        return path
    release = REPO_DIR / "target" / "release" / "pushrec"
    return release if robot.name == PAPER_ROBOT and release.exists() else None


def run_binary(binary: Path, Q: np.ndarray, QD: np.ndarray, generic: bool,
               normals: np.ndarray | None = None, foot_radius: float | None = None):
    """Pipe all states through ``pushrec kernels [--generic [--foot-radius r]]``
    (with the ground normals, if given); kernels as (N, ...) arrays."""
    def line(i):
        state = {"q": Q[i].tolist(), "qd": QD[i].tolist()}
        if normals is not None:
            state["normals"] = normals[i].reshape(12).tolist()
        return json.dumps(state) + "\n"
    lines = "".join(line(i) for i in range(len(Q)))
    cmd = [str(binary), "kernels"] + (["--generic"] if generic else [])
    if foot_radius is not None:
        cmd += ["--foot-radius", repr(foot_radius)]
    proc = subprocess.run(cmd, input=lines, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()[-500:]}")
    records = [json.loads(line) for line in proc.stdout.splitlines() if line.strip()]
    if len(records) != len(Q):
        raise RuntimeError(f"{' '.join(cmd)}: {len(records)} output lines for {len(Q)} states")
    out = {}
    for name, shape in KERNEL_SHAPES.items():
        if name not in records[0]:
            raise RuntimeError(f"{' '.join(cmd)}: output has no key {name!r}")
        arr = np.array([r[name] for r in records], dtype=float)
        if arr.shape[1:] != shape:
            raise RuntimeError(f"{' '.join(cmd)}: {name} has shape {arr.shape[1:]}, want {shape}")
        out[name] = arr
    return out


# --------------------------------------------------------------------------
# Comparison
# --------------------------------------------------------------------------

def compare(robot: str, subject: str, reference: str, got, want) -> list[Row]:
    """One row per kernel: max abs error of got vs want over the sample."""
    rows = []
    for name in KERNEL_SHAPES:
        err = np.abs(got[name] - want[name]).max()
        row = Row(robot, subject, name, reference, float(err), float(np.abs(want[name]).max()))
        if not np.isfinite(got[name]).all():
            row.note = "non-finite output"
        rows.append(row)
    return rows


def failed_row(robot: str, subject: str, note: str) -> Row:
    """A single FAIL row for a subject that could not be evaluated at all."""
    return Row(robot, subject, "*", "-", note=note)


def pin_kernels(pin_model: PinModel, Q, QD, normals) -> dict[str, np.ndarray]:
    """Pinocchio's kernels at every state, as (N, ...) arrays."""
    per_state = [pin_model.kernels(q, qd, n) for q, qd, n in zip(Q, QD, normals)]
    return {name: np.array([k[name] for k in per_state]) for name in KERNEL_SHAPES}


def references(robot: Robot, n_states: int, seed: int, casadi: bool = True):
    """Random states, ground normals (world z for point feet) and the
    Pinocchio and CasADi kernels at them."""
    pin_model = PinModel(robot)
    Q, QD, redrawn = draw_states(robot, n_states, seed, pin_model)
    balls = any(robot.foot_radii)
    normals = draw_normals(n_states, seed) if balls else np.tile([0.0, 0.0, 1.0], (n_states, 4, 1))
    feet = ", ".join(f"{r:g}" for r in robot.foot_radii)
    print(f"[{robot.name}] {n_states} states (seed {seed}, {redrawn} near-singular redrawn), "
          f"foot radii [{feet}] m", flush=True)
    ref_cas = CasadiModel(robot).kernels_batch(Q, QD, normals) if casadi else None
    return Q, QD, normals, pin_kernels(pin_model, Q, QD, normals), ref_cas


def check_references(robot: Robot, n_states: int, seed: int) -> list[Row]:
    """CasADi against Pinocchio only (no Rust needed)."""
    _, _, _, ref_pin, ref_cas = references(robot, n_states, seed)
    return compare(robot.name, "casadi", "pin", ref_cas, ref_pin)


def run_rows(robot: str, subject: str, binary: Path | None, error: str, refs: dict, **run_args):
    """Rows of one binary run against each reference in ``refs``."""
    if error:
        return [failed_row(robot, subject, error)]
    try:
        got = run_binary(binary, **run_args)
    except (RuntimeError, OSError, ValueError, subprocess.TimeoutExpired) as exc:
        print(f"[{robot}] {subject}: {exc}", flush=True)
        return [failed_row(robot, subject, str(exc).splitlines()[0][:160])]
    return [row for name, ref in refs.items() for row in compare(robot, subject, name, got, ref)]


def check_robot(robot: Robot, n_states: int, seed: int, build: bool) -> list[Row]:
    """All comparisons for one robot: CasADi vs Pinocchio, Rust vs both, and the
    generic reference with 0.02 m balls vs Pinocchio."""
    Q, QD, normals, ref_pin, ref_cas = references(robot, n_states, seed)
    rows = compare(robot.name, "casadi", "pin", ref_cas, ref_pin)
    error = build_binary(robot) if build else ""
    binary = None if error else find_binary(robot)
    if binary is None and not error:
        error = f"no binary {binary_path(robot)} (run without --skip-build)"
    refs = {"pin": ref_pin, "casadi": ref_cas}
    for generic in (False, True):
        subject = "rust --generic" if generic else "rust"
        rows += run_rows(robot.name, subject, binary, error, refs,
                         Q=Q, QD=QD, generic=generic, normals=normals)
    balls = robot.with_foot_radius(BALL_RADIUS)
    ball_normals = draw_normals(n_states, seed)
    ball_pin = pin_kernels(PinModel(balls), Q, QD, ball_normals)
    rows += run_rows(robot.name, f"rust --generic r={BALL_RADIUS:g}", binary, error,
                     {"pin": ball_pin}, Q=Q, QD=QD, generic=True, normals=ball_normals,
                     foot_radius=BALL_RADIUS)
    return rows


def ball_variant(robot: Robot, radius: float) -> Robot:
    """A copy of robot.toml with ``foot_radius = radius`` (URDF path absolute),
    under target/verify/robots/<name>_r<mm>/."""
    folder = REPO_DIR / "target" / "verify" / "robots" / f"{robot.name}_r{radius * 1000:g}mm"
    folder.mkdir(parents=True, exist_ok=True)
    # Top-level urdf and every foot_radius (a leg's own would win) are replaced.
    kept = [line for line in robot.toml_path.read_text().splitlines()
            if not line.startswith("urdf") and not line.strip().startswith("foot_radius")]
    text = f'urdf = "{robot.urdf_path}"\nfoot_radius = {radius!r}\n' + "\n".join(kept)
    (folder / "robot.toml").write_text(text + "\n")
    return load_robot(folder / "robot.toml")


def check_ball_variant(robot: Robot, radius: float, n_states: int, seed: int) -> list[Row]:
    """The generated kernels of robot with every foot a ball of ``radius``."""
    variant = ball_variant(robot, radius)
    Q, QD, normals, ref_pin, ref_cas = references(variant, n_states, seed)
    rows = compare(variant.name, "casadi", "pin", ref_cas, ref_pin)
    error = build_binary(variant)
    binary = None if error else binary_path(variant)
    rows += run_rows(variant.name, "rust", binary, error, {"pin": ref_pin, "casadi": ref_cas},
                     Q=Q, QD=QD, generic=False, normals=normals)
    return rows


# --------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------

HEADER = ("robot", "checked", "kernel", "reference", "max abs err", "max |entry|", "rel err", "result")


def row_cells(row: Row) -> tuple[str, ...]:
    result = "PASS" if row.passed else "FAIL" + (f" ({row.note})" if row.note else "")
    return (row.robot, row.subject, row.kernel, row.reference, f"{row.err:.3e}",
            f"{row.scale:.3e}", f"{row.rel:.3e}", result)


def print_table(rows: list[Row]) -> None:
    cells = [HEADER] + [row_cells(r) for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(HEADER) - 1)]
    for c in cells:
        print("  ".join(x.ljust(w) for x, w in zip(c, widths)) + "  " + c[-1])


def md_row(cells) -> str:
    """A markdown table row, with literal pipes escaped."""
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def write_markdown(rows: list[Row], path: Path, n_states: int, seed: int) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"# Kernel verification ({n_states} states per robot, seed {seed}, "
             f"tolerance {TOL:g} x max |entry|)", "",
             md_row(HEADER), "|" + "---|" * len(HEADER)]
    lines += [md_row(row_cells(r)) for r in rows]
    path.write_text("\n".join(lines) + "\n")


def select_robots(names: list[str] | None) -> list[Robot]:
    """Robots by name or toml path (default: all), paper robot last."""
    robots = [load_robot(t) for t in default_robot_tomls()]
    if names:
        by_name = {r.name: r for r in robots}
        robots = [by_name[n] if n in by_name else load_robot(n) for n in names]
    return sorted(robots, key=lambda r: r.name == PAPER_ROBOT)


def run(names=None, n_states=1000, seed=DEFAULT_SEED, build=True, out_md=None,
        ball_variants=False) -> list[Row]:
    """Check the given robots; print the table, write markdown; return all rows."""
    rows = []
    robots = select_robots(names)
    if ball_variants:
        for robot in robots:
            rows += check_ball_variant(robot, BALL_RADIUS, n_states, seed)
    for robot in robots:
        rows += check_robot(robot, n_states, seed, build)
    print_table(rows)
    if out_md:
        write_markdown(rows, Path(out_md), n_states, seed)
        print(f"table written to {out_md}")
    return rows


def build_all() -> int:
    """``--build-only``: what the verification suite builds, so that its tests
    find it current (scripts/test runs this beside the Rust steps): pushrec
    for every verified robot (the paper's first, the seed of the others), the
    rolling-contact test for a robot with ball feet, and pushrec for each
    robot ``pushrec robot init`` makes in ``test_init_robots.py``."""
    import tempfile
    import init_robots
    # In the order the tests need them: test_init_robots.py comes before test_kernels.py.
    paper, *others = sorted(select_robots(None), key=lambda r: r.name != PAPER_ROBOT)
    for robot in [paper, *others]:   # copied now, before the workspace's next commands add to it
        _seed_target(robot_target(robot))
    error = build_binary(paper)
    with tempfile.TemporaryDirectory() as tmp:
        for name in [] if error else init_robots.UNSHIPPED:
            made, _ = init_robots.run_init(binary_path(paper), init_robots.unshipped_urdf(name),
                                           Path(tmp) / f"init_{name}")
            error = error or build_binary(made)
    for robot in others:
        error = error or build_binary(robot)
        if not error and any(robot.foot_radii):
            env, _ = cargo_env(robot)
            cmd = robot_command(env, ROLLING_TEST) + ["--no-run"]
            print(f"[build] {robot.name}: {' '.join(cmd)}", flush=True)
            if subprocess.run(cmd, cwd=REPO_DIR, env=env).returncode != 0:
                error = f"{robot.name}: the rolling test did not build"
    if error:
        print(f"[build] {error}", flush=True)
    return 1 if error else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--states", type=int, default=1000, help="random states per robot")
    parser.add_argument("--quick", action="store_true", help="100 states (development)")
    parser.add_argument("--robots", nargs="+", help="robot names or robot.toml paths")
    parser.add_argument("--skip-build", action="store_true", help="use the binaries as they are")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED)
    parser.add_argument("--ball-variants", action="store_true",
                        help=f"also build each robot with {BALL_RADIUS} m ball feet and check it")
    parser.add_argument("--out-md", default=str(REPO_DIR / "target" / "verify" / "kernels.md"))
    parser.add_argument("--build-only", action="store_true",
                        help="build what the verification suite builds, check nothing")
    args = parser.parse_args(argv)
    if args.build_only:
        return build_all()
    rows = run(args.robots, 100 if args.quick else args.states, args.seed,
               not args.skip_build, args.out_md, args.ball_variants)
    failed = [r for r in rows if not r.passed]
    print(f"{len(rows) - len(failed)}/{len(rows)} checks passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
