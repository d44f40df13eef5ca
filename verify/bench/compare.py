#!/usr/bin/env python3
"""Benchmark the generated kernels against the generic reference, Pinocchio and CasADi.

One command builds and runs everything and prints one table of median ns per
call per kernel and implementation, with each implementation's ratio to ours
(the generated kernels); the table is written to ``bench/results.md`` with the
CPU model and the date.

Implementations (all evaluate the same pre-drawn random states, cycling):

* ours, generated:  ``pushrec_generated::kernels::*`` (criterion bench
  ``generated/benches/kernels.rs``, the Rust benchmark of record, built once
  with ``cargo bench --no-run`` and run directly each round; medians from
  ``target/bench/criterion/**/new/estimates.json``);
* ours, generic:    ``GenericKernels`` through the ``Kernels`` trait (same bench),
  and the bare algorithms ``algo::crba`` (M), ``algo::rnea`` (V+G),
  ``algo::point_jacobian`` x 4 (J), each with its forward kinematics;
* Pinocchio 4.1.0 (pin wheel, C++, g++ -O3), model with a composite root joint
  PX,PY,PZ,RZ,RY,RX (our coordinates) and with a JointModelFreeFlyer
  (``verify/bench/pinocchio_bench.cpp``);
* CasADi 3.8.2: C generated from ``verify/model_casadi.py`` (``cse`` on),
  gcc -O3 (``verify/bench/casadi_bench.c``).

Rounds alternate the implementations (order rotated every round); the table
gives the median over rounds of each round's median.  Also reports the cost
of building the kernels: a clean ``cargo build --release -p pushrec-generated``
in a separate target dir, an incremental rebuild after touching the URDF, and
the generated line count.

    .venv/bin/python verify/bench/compare.py [--robot starleth18|anymal_b|solo12|hyq]
        [--quick] [--rounds 3] [--no-build-cost] [--out bench/results.md]

For a robot other than starleth18 the crate is built with PUSHREC_ROBOT (as
verify/check_kernels.py does) and rebuilt for starleth18 afterwards.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
VERIFY_DIR = BENCH_DIR.parent
sys.path.insert(0, str(VERIFY_DIR))
sys.path.insert(0, str(BENCH_DIR))

import bench_build as build  # noqa: E402
from robot_toml import REPO_DIR, Robot, default_robot_tomls, load_robot  # noqa: E402

PAPER_ROBOT = "starleth18"
SEED = 20240611
N_STATES = 256
KERNELS = ["mass_matrix", "coriolis", "gravity", "foot_jacobian", "foot_bias",
           "stance_map", "edge_rows", "all"]
# Column key -> header.
COLUMNS = {
    "generated": "ours generated",
    "generic": "ours generic (trait)",
    "algo": "ours generic (bare algo)",
    "composite": "Pinocchio composite",
    "freeflyer": "Pinocchio free-flyer",
    "casadi": "CasADi C",
}
NOTES = {
    "mass_matrix": "Pinocchio: crba (upper triangle); algo: crba",
    "coriolis": "Pinocchio: nonLinearEffects = V+G; algo: rnea(q, qd, 0) with gravity = V+G",
    "gravity": "Pinocchio: computeGeneralizedGravity",
    "foot_jacobian": "Pinocchio: computeJointJacobians + 4 getFrameJacobian (LWA); algo: FK + 4 point_jacobian",
    "foot_bias": "Pinocchio: forwardKinematics(q, v, 0) + 4 getFrameClassicalAcceleration",
    "stance_map": "Pinocchio: kinematics + 4 foot J, Jdot qd + 3x3 solves (C++, Eigen); CasADi: S only",
    "edge_rows": "Pinocchio: stance map + CoM frames + L1, L2 (C++, Eigen)",
    "all": "Pinocchio: crba + gravity + nle + edge_rows path; CasADi: all nine outputs",
}


def log(msg: str) -> None:
    print(msg, flush=True)


def select_robot(name: str) -> Robot:
    by_name = {t.parent.name: t for t in default_robot_tomls()}
    if name in by_name:
        return load_robot(by_name[name])
    if Path(name).exists():
        return load_robot(name)
    raise SystemExit(f"unknown robot {name!r}; known: {', '.join(sorted(by_name))}")


def cargo_env(robot: Robot) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PUSHREC_ROBOT", None)
    if robot.name != PAPER_ROBOT:
        env["PUSHREC_ROBOT"] = str(robot.toml_path)
    return env


def run(cmd, env=None, timeout=3600, cwd=REPO_DIR) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {proc.returncode}:\n"
                           + proc.stderr[-3000:])
    return proc


# --------------------------------------------------------------------------
# States
# --------------------------------------------------------------------------

def write_states(robot: Robot, path: Path) -> None:
    """N_STATES random states (check_kernels.draw_states: within limits, legs non-singular)."""
    from check_kernels import draw_states
    from model_pin import PinModel
    Q, QD, _ = draw_states(robot, N_STATES, SEED, PinModel(robot))
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write(f"{len(Q)}\n")
        for q, qd in zip(Q, QD):
            f.write(" ".join(repr(float(x)) for x in [*q, *qd]) + "\n")


# --------------------------------------------------------------------------
# Runners: each returns {(column, kernel): ns}
# --------------------------------------------------------------------------

def build_criterion(robot: Robot) -> Path:
    """``cargo bench --no-run`` for robot; returns the bench executable.

    The rounds run this executable directly, so every round times the same
    build even if the workspace changes meanwhile."""
    proc = run(["cargo", "bench", "-p", "pushrec-generated", "--bench", "kernels", "--no-run",
                "--message-format=json"], env=cargo_env(robot))
    exe = None
    for line in proc.stdout.splitlines():
        try:
            msg = json.loads(line)
        except ValueError:
            continue
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") \
                and msg.get("target", {}).get("name") == "kernels":
            exe = Path(msg["executable"])
    if exe is None:
        raise RuntimeError("cargo bench --no-run: no executable for bench 'kernels'")
    # Keep a copy per robot: a later build for another robot replaces the original.
    copy = build.OUT_DIR / f"criterion_kernels_{robot.name}"
    shutil.copy2(exe, copy)
    return copy


def run_criterion(exe: Path, states: Path, quick: bool) -> dict:
    home = build.OUT_DIR / "criterion"
    env = dict(os.environ, PUSHREC_BENCH_STATES=str(states), CRITERION_HOME=str(home))
    args = ["--warm-up-time", "0.5", "--measurement-time", "1.5", "--sample-size", "20"] if quick \
        else ["--warm-up-time", "1", "--measurement-time", "3", "--sample-size", "50"]
    run([str(exe), "--bench", *args], env=env, cwd=REPO_DIR / "generated")
    out = {}
    for kernel in KERNELS:
        for column in ("generated", "generic", "algo"):
            est = home / kernel / column / "new" / "estimates.json"
            if est.exists():
                out[(column, kernel)] = json.loads(est.read_text())["median"]["point_estimate"]
    return out


def parse_results(text: str) -> dict:
    out = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[0] == "RESULT":
            out[(parts[1], parts[2])] = float(parts[3])
    return out


def run_pinocchio(binary: Path, robot: Robot, states: Path, quick: bool) -> dict:
    cmd = [str(binary), str(robot.urdf_path), str(states), ",".join(robot.foot_names),
           ",".join(robot.joint_names), "0.2" if quick else "0.6", "11" if quick else "21"]
    return parse_results(run(cmd, timeout=1200).stdout)


def run_casadi(binary: Path, states: Path, quick: bool) -> dict:
    cmd = [str(binary), str(states), "0.2" if quick else "0.6", "11" if quick else "21"]
    return parse_results(run(cmd, timeout=1200).stdout)


# --------------------------------------------------------------------------
# Build cost
# --------------------------------------------------------------------------

def build_cost(robot: Robot) -> dict:
    """Clean and incremental release build of pushrec-generated, in target/bench-buildcost."""
    root = REPO_DIR / "target" / "bench-buildcost"
    shutil.rmtree(root, ignore_errors=True)
    # A copy of the robot, so touching its URDF does not make everyone else rebuild.
    robot_dir = root / "robot"
    robot_dir.mkdir(parents=True)
    toml = robot_dir / robot.toml_path.name
    shutil.copy2(robot.toml_path, toml)
    shutil.copy2(robot.urdf_path, robot_dir / robot.urdf_path.name)
    env = dict(os.environ, CARGO_TARGET_DIR=str(root / "target"), PUSHREC_ROBOT=str(toml))
    cmd = ["cargo", "build", "--release", "-p", "pushrec-generated"]
    log(f"[build-cost] clean: CARGO_TARGET_DIR={root / 'target'} {' '.join(cmd)}")
    t0 = time.monotonic()
    run(cmd, env=env)
    clean = time.monotonic() - t0
    (robot_dir / robot.urdf_path.name).touch()
    log("[build-cost] incremental after touching the URDF")
    t0 = time.monotonic()
    run(cmd, env=env)
    incremental = time.monotonic() - t0
    sources = sorted((root / "target" / "release" / "build").glob("pushrec-generated-*/out/kernels.rs"),
                     key=lambda p: p.stat().st_mtime)
    lines = sum(1 for _ in open(sources[-1])) if sources else None
    return {"clean_s": clean, "incremental_s": incremental, "lines": lines,
            "command": f"PUSHREC_ROBOT=<copy of {robot.toml_path.relative_to(REPO_DIR)}> "
                       f"CARGO_TARGET_DIR=target/bench-buildcost/target {' '.join(cmd)}"}


# --------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------

def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def fmt_ns(ns: float) -> str:
    return f"{ns:,.0f}" if ns >= 100 else f"{ns:.1f}"


def table(results: dict) -> list[list[str]]:
    """Rows of cells: kernel, then 'ns (ratio)' per column."""
    header = ["kernel"] + [COLUMNS[c] + " ns" for c in COLUMNS]
    rows = [header]
    for kernel in KERNELS + ["all_computeAllTerms"]:
        ours = results.get(("generated", "all" if kernel == "all_computeAllTerms" else kernel))
        cells = ["all (Pinocchio computeAllTerms)" if kernel == "all_computeAllTerms" else kernel]
        any_value = False
        for column in COLUMNS:
            ns = results.get((column, kernel))
            if ns is None:
                cells.append("-")
                continue
            any_value = True
            ratio = f" ({ns / ours:.1f}x)" if ours and column != "generated" else ""
            cells.append(fmt_ns(ns) + ratio)
        if any_value:
            rows.append(cells)
    return rows


def render_text(rows) -> str:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in
                               enumerate(zip(r, widths))) for r in rows)


def render_md(rows) -> str:
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" + "---:|" * (len(rows[0]) - 1)]
    lines += ["| " + " | ".join(r) + " |" for r in rows[1:]]
    return "\n".join(lines)


def combine(rounds: list[dict]) -> dict:
    keys = {k for r in rounds for k in r}
    return {k: statistics.median([r[k] for r in rounds if k in r]) for k in keys}


def spread_md(rounds: list[dict]) -> str:
    keys = sorted({k for r in rounds for k in r}, key=lambda k: (k[1], list(COLUMNS).index(k[0])
                                                               if k[0] in COLUMNS else 99))
    lines = ["| implementation | kernel | " + " | ".join(f"round {i + 1}" for i in range(len(rounds)))
             + " |", "|---|---|" + "---:|" * len(rounds)]
    for k in keys:
        lines.append(f"| {k[0]} | {k[1]} | " + " | ".join(fmt_ns(r[k]) if k in r else "-"
                                                      for r in rounds) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default=PAPER_ROBOT, help="robot name or robot.toml path")
    parser.add_argument("--quick", action="store_true", help="shorter timings (development)")
    parser.add_argument("--rounds", type=int, default=None, help="rounds (default 3, quick 2)")
    parser.add_argument("--no-build-cost", action="store_true", help="skip the build-time measurement")
    parser.add_argument("--out", default=str(REPO_DIR / "bench" / "results.md"))
    args = parser.parse_args(argv)
    rounds_n = args.rounds or (2 if args.quick else 3)
    robot = select_robot(args.robot)
    started = dt.datetime.now(dt.timezone.utc)
    load_start = os.getloadavg()

    states = build.OUT_DIR / f"states_{robot.name}.txt"
    log(f"[bench] {robot.name}: {N_STATES} states (seed {SEED}) -> {states}")
    write_states(robot, states)

    log("[build] Pinocchio harness (about a minute when stale)")
    pin_bin = build.build_pinocchio()
    log("[build] CasADi C (a few minutes when stale)")
    cas_bin = build.build_casadi(robot)
    log(f"[build] cargo bench --no-run -p pushrec-generated ({robot.name})")
    try:
        crit_exe = build_criterion(robot)
    finally:
        if robot.name != PAPER_ROBOT:
            log("[build] restoring the default robot: cargo bench --no-run -p pushrec-generated")
            build_criterion(select_robot(PAPER_ROBOT))
    # Clear previous criterion estimates so a missing benchmark cannot reuse old numbers.
    shutil.rmtree(build.OUT_DIR / "criterion", ignore_errors=True)

    runners = [
        ("rust (criterion)", lambda: run_criterion(crit_exe, states, args.quick)),
        ("pinocchio", lambda: run_pinocchio(pin_bin, robot, states, args.quick)),
        ("casadi", lambda: run_casadi(cas_bin, states, args.quick)),
    ]
    rounds = []
    for r in range(rounds_n):
        merged = {}
        order = runners[r % len(runners):] + runners[:r % len(runners)]
        for name, fn in order:
            log(f"[round {r + 1}/{rounds_n}] {name}")
            merged.update(fn())
        rounds.append(merged)
    results = combine(rounds)
    cost = None if args.no_build_cost else build_cost(robot)
    load_end = os.getloadavg()

    rows = table(results)
    text = render_text(rows)
    print()
    print(f"{robot.name}: median ns per call (ratio to ours generated), {N_STATES} states, "
          f"{rounds_n} rounds{' (quick)' if args.quick else ''}")
    print(text)
    if cost:
        print(f"build: clean {cost['clean_s']:.1f} s, incremental after touching the URDF "
              f"{cost['incremental_s']:.1f} s, generated kernels.rs {cost['lines']} lines")

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    section = [f"## {robot.name}", "",
               f"- date: {started.strftime('%Y-%m-%d %H:%M UTC')}",
               f"- CPU: {cpu_model()} ({os.cpu_count()} logical CPUs); load average "
               f"{load_start[0]:.1f} at start, {load_end[0]:.1f} at end (shared machine)",
               f"- command: `.venv/bin/python verify/bench/compare.py --robot {robot.name}"
               f"{' --quick' if args.quick else ''}{' --no-build-cost' if args.no_build_cost else ''}`",
               f"- {N_STATES} random states (seed {SEED}, verify/check_kernels.py draw_states), one "
               f"state per call, cycling; {rounds_n} rounds alternating the implementations; "
               "median over rounds of each round's median ns per call; (Nx) = ratio to ours generated.",
               "", render_md(rows), "", "What each Pinocchio / CasADi entry times:", ""]
    section += [f"- {k}: {v}" for k, v in NOTES.items()]
    section += ["- all (Pinocchio computeAllTerms): computeAllTerms (also centroidal terms, energy) "
                "+ the edge_rows post-processing", ""]
    if cost:
        section += ["Build cost:", "",
                    f"- clean `cargo build --release -p pushrec-generated` (all dependencies, separate "
                    f"target dir): {cost['clean_s']:.1f} s",
                    f"- incremental rebuild after touching the URDF: {cost['incremental_s']:.1f} s",
                    f"- generated kernels.rs: {cost['lines']} lines",
                    f"- command: `{cost['command']}`", ""]
    section += ["<details><summary>per-round medians (ns)</summary>", "", spread_md(rounds), "",
                "</details>", ""]
    write_section(out, robot.name, "\n".join(section))
    print(f"written to {out}")
    return 0


def write_section(path: Path, robot: str, section: str) -> None:
    """Replace the robot's section of results.md (other robots' sections are kept)."""
    head = ("# Kernel benchmarks\n\nProduced by `verify/bench/compare.py` "
            "(see its docstring). Numbers are from a shared machine; compare ratios, "
            "not absolute times.\n\n")
    text = path.read_text() if path.exists() else head
    if not text.startswith("# Kernel benchmarks"):
        text = head
    sections = re.split(r"(?m)^(?=## )", text)
    kept = [s for s in sections[1:] if not s.startswith(f"## {robot}\n")]
    path.write_text(sections[0] + "".join(sorted(kept + [section.rstrip() + "\n\n"])))


if __name__ == "__main__":
    sys.exit(main())
