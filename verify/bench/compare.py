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
* Pinocchio code generation (``pinocchio/codegen/`` of the pin wheel with the
  cmeel-cppad / cmeel-cppadcodegen wheels): C written by
  ``verify/bench/pinocchio_codegen.cpp`` (CodeGenCRBA, CodeGenRNEA and small
  CodeGenBase subclasses) for both roots, gcc -O3, called directly from
  ``verify/bench/pinocchio_codegen_bench.c``;
* CasADi 3.8.2: C generated from ``verify/model_casadi.py`` (``cse`` on),
  gcc -O3 (``verify/bench/casadi_bench.c``).

Before timing, both Pinocchio harnesses run once with ``--dump`` on the
benchmark states and every output is compared with Python Pinocchio
(``verify/bench/check_outputs.py``: ``model_pin.py`` for the composite root, a
free-flyer model for the free-flyer root) to 1e-9 relative; a column whose
check fails, or whose harness does not build, is left out of the table with
the reason.  The limit table gives, for each of our generated kernels, its
floating-point operation count (the generated file's KERNEL_COSTS), ns per
call and operations per cycle at the clock measured by
``verify/bench/cpu_clock.c`` (a chain of dependent integer adds).

Rounds alternate the implementations (order rotated every round); the table
gives the median over rounds of each round's median.  Also reports the cost
of building the kernels: a clean ``cargo build --release -p pushrec-generated``
in a separate target dir, an incremental rebuild after touching the URDF, and
the generated line count.

    .venv/bin/python verify/bench/compare.py [--optimal] [--robot starleth18|anymal_b|solo12|hyq]
        [--quick] [--rounds 3] [--no-build-cost] [--no-casadi] [--out bench/results.md]

With ``--optimal`` it runs ``compare_optimal.py`` instead (M⁻¹, forward dynamics and the
derivatives against native Pinocchio and CodeGenMinv, CodeGenABA, CodeGen*Derivatives).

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
# Extra table rows: row -> (label, our kernel it is compared with).
EXTRA_ROWS = {
    "coriolis_rnea": ("coriolis (Pinocchio codegen: CodeGenRNEA, a = 0 as input)", "coriolis"),
    "all_computeAllTerms": ("all (Pinocchio computeAllTerms)", "all"),
}
ROW_ORDER = ["mass_matrix", "coriolis", "coriolis_rnea", "gravity", "foot_jacobian", "foot_bias",
             "stance_map", "edge_rows", "all", "all_computeAllTerms"]
# Column key -> header.
COLUMNS = {
    "generated": "ours generated",
    "generic": "ours generic (trait)",
    "algo": "ours generic (bare algo)",
    "composite": "Pinocchio composite",
    "freeflyer": "Pinocchio free-flyer",
    "cg_composite": "Pinocchio codegen composite",
    "cg_freeflyer": "Pinocchio codegen free-flyer",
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
CODEGEN_NOTES = {
    "mass_matrix": "CodeGenCRBA (171 upper-triangle entries)",
    "coriolis": "CodeGenBase subclass: nonLinearEffects(q, v), q̈ = 0 fixed in the tape",
    "coriolis_rnea": "CodeGenRNEA (rnea(q, v, a), a an input), called with a = 0",
    "gravity": "CodeGenBase subclass: computeGeneralizedGravity(q)",
    "foot_jacobian": "CodeGenBase subclass: computeJointJacobians + 4 getFrameJacobian "
                     "(LOCAL_WORLD_ALIGNED), translation rows",
    "foot_bias": "CodeGenBase subclass: forwardKinematics(q, v, 0) + 4 "
                 "getFrameClassicalAcceleration (LOCAL_WORLD_ALIGNED), linear part",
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

def build_criterion(robot: Robot) -> tuple[Path, dict]:
    """``cargo bench --no-run`` for robot; returns the bench executable and the
    operation counts of the generated kernels (their KERNEL_COSTS).

    The rounds run this executable directly, so every round times the same
    build even if the workspace changes meanwhile."""
    proc = run(["cargo", "bench", "-p", "pushrec-generated", "--bench", "kernels", "--no-run",
                "--message-format=json"], env=cargo_env(robot))
    exe, out_dir = None, None
    for line in proc.stdout.splitlines():
        try:
            msg = json.loads(line)
        except ValueError:
            continue
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") \
                and msg.get("target", {}).get("name") == "kernels":
            exe = Path(msg["executable"])
        if msg.get("reason") == "build-script-executed" and "pushrec-generated" in \
                msg.get("package_id", "") and msg.get("out_dir"):
            out_dir = Path(msg["out_dir"])
    if exe is None:
        raise RuntimeError("cargo bench --no-run: no executable for bench 'kernels'")
    # Keep a copy per robot: a later build for another robot replaces the original.
    copy = build.OUT_DIR / f"criterion_kernels_{robot.name}"
    shutil.copy2(exe, copy)
    costs = kernel_costs(out_dir / "kernels.rs", robot) if out_dir else {}
    return copy, costs


def kernel_costs(source: Path, robot: Robot) -> dict:
    """KERNEL_COSTS of a generated kernels.rs: {kernel: {adds, muls, divs, negs, trig, sqrts}}."""
    text = source.read_text()
    toml = re.search(r'ROBOT_TOML_PATH: &str = "([^"]*)"', text)
    if not toml or Path(toml.group(1)).resolve() != robot.toml_path.resolve():
        raise RuntimeError(f"{source}: generated for {toml and toml.group(1)!r}, "
                           f"not {robot.toml_path}")
    costs = {}
    for block in re.findall(r"KernelCost \{(.*?)\}", text, flags=re.S):
        fields = dict(re.findall(r'(\w+): "?([\w]+?)"?(?:usize)?,', block))
        costs[fields.pop("name")] = {k: int(v) for k, v in fields.items() if v.isdigit()}
    return costs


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


def run_codegen(binary: Path, layout: Path, states: Path, quick: bool) -> dict:
    cmd = [str(binary), str(layout), str(states), "0.2" if quick else "0.6", "11" if quick else "21"]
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
    for kernel in ROW_ORDER:
        label, ours_kernel = EXTRA_ROWS.get(kernel, (kernel, kernel))
        ours = results.get(("generated", ours_kernel))
        cells = [label]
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


def limit_rows(results: dict, costs: dict, ghz: float) -> list[list[str]]:
    """Our generated kernels against the hardware: operations, ns, operations per cycle."""
    rows = [["kernel", "adds", "muls", "divs", "negs", "flops (a+m+d+n)", "trig", "sqrt",
             "in lanes", "ns per call", "cycles", "flops per cycle"]]
    for kernel in KERNELS:
        c, ns = costs.get(kernel), results.get(("generated", kernel))
        if not c or ns is None:
            continue
        flops = c["adds"] + c["muls"] + c["divs"] + c["negs"]
        cycles = ns * ghz
        in_lanes = f'{c["in_lanes"] / max(flops, 1):.0%}' if "in_lanes" in c else "-"
        rows.append([kernel, str(c["adds"]), str(c["muls"]), str(c["divs"]), str(c["negs"]),
                     str(flops), str(c["trig"]), str(c["sqrts"]), in_lanes, fmt_ns(ns),
                     f"{cycles:,.0f}", f"{flops / cycles:.2f}"])
    return rows


def cpu_flags() -> set[str]:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def cpuinfo_mhz() -> float | None:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("cpu MHz"):
                return float(line.split(":", 1)[1])
    except (OSError, ValueError):
        pass
    return None


def peak_lines(ghz: float) -> list[str]:
    """The machine's double-precision peaks, from its CPU flags."""
    flags = cpu_flags()
    fma = "fma" in flags
    f = 2 if fma else 1
    lines = [f"- CPU flags: FMA {'yes' if fma else 'no'}, AVX2 {'yes' if 'avx2' in flags else 'no'}, "
             f"AVX-512F {'yes' if 'avx512f' in flags else 'no'}.",
             "- Peaks in double-precision operations per cycle, assuming two FP/FMA ports "
             "(Intel since Haswell; two 512-bit FMA units on server Xeons), one add or mul per "
             "lane, port and cycle (an FMA counts 2):",
             f"  - scalar: 2 (add or mul){f', {2 * f} with FMA' if fma else ''}",
             f"  - SSE2 (2 doubles, baseline x86-64): 4{f', {4 * f} with FMA' if fma else ''}"]
    if "avx2" in flags:
        lines.append(f"  - AVX2 (4 doubles): 8{f', {8 * f} with FMA' if fma else ''}")
    if "avx512f" in flags:
        lines.append(f"  - AVX-512 (8 doubles): 16{f', {16 * f} with FMA' if fma else ''}")
    lines.append(f"- at {ghz:.2f} GHz, 1 operation per cycle is {ghz:.2f} Gflop/s. Our kernels run "
                 "their AVX + FMA build when the CPU has both (checked at run time; the portable "
                 "build otherwise): straight-line code with fused multiply-adds, in which the legs' "
                 "operations (the 'in lanes' share) are 4-lane AVX (or 2-lane) instructions, one "
                 "leg per lane, the rest scalar, and the 15 sines and cosines are one 4-lane loop. "
                 "Its roof is between the scalar FMA one, 4, and the AVX2 FMA one, 16, by the "
                 "share in lanes. "
                 "Negations are counted although most fold into subtractions or lane signs.")
    return lines


def measure_clock() -> tuple[float, str]:
    """Core clock in GHz and how it was obtained."""
    try:
        binary = build.build_cpu_clock()
        out = run([str(binary)]).stdout.split()
        return float(out[1]), ("measured with verify/bench/cpu_clock.c (a chain of dependent "
                               "integer adds, one per cycle), median of 21 runs")
    except (RuntimeError, build.ToolchainMissing, IndexError, ValueError) as exc:
        mhz = cpuinfo_mhz()
        if mhz is None:
            raise RuntimeError(f"cannot read the clock: {exc}") from exc
        return mhz / 1000, f"/proc/cpuinfo 'cpu MHz' (calibrated loop failed: {exc})"


# --------------------------------------------------------------------------
# Output checks
# --------------------------------------------------------------------------

def read_states(path: Path):
    import numpy as np
    lines = path.read_text().split("\n")[1:]
    x = np.array([[float(v) for v in line.split()] for line in lines if line.strip()])
    return x[:, :18], x[:, 18:]


def check_columns(robot: Robot, states: Path, pin_bin: Path | None,
                  cg: tuple[Path, Path] | None) -> tuple[dict, list[str]]:
    """Run the Pinocchio harnesses with --dump and compare with Python Pinocchio.

    Returns ({column: reason} for columns that failed, report lines)."""
    import check_outputs as co
    Q, QD = read_states(states)
    refs = co.references(robot, Q, QD)
    failed, lines = {}, []
    dumps = []
    harnesses = []
    if pin_bin is not None:
        dump = build.OUT_DIR / f"pinocchio_dump_{robot.name}.txt"
        harnesses.append(("", dump, co.parse_pinocchio_dump,
                          [str(pin_bin), str(robot.urdf_path), str(states),
                           ",".join(robot.foot_names), ",".join(robot.joint_names), "--dump",
                           str(dump)]))
    if cg is not None:
        dump = build.OUT_DIR / f"codegen_dump_{robot.name}.txt"
        harnesses.append(("cg_", dump, co.parse_codegen_dump,
                          [str(cg[0]), str(cg[1]), str(states), "--dump", str(dump)]))
    for prefix, dump, parse, cmd in harnesses:
        try:
            run(cmd, timeout=1200)
            dumps.append((prefix, parse(dump)))
        except (RuntimeError, ValueError, KeyError, subprocess.TimeoutExpired) as exc:
            for model in ("composite", "freeflyer"):
                failed[prefix + model] = f"--dump run failed: {exc}"
                lines.append(f"- {COLUMNS[prefix + model]}: FAILED (--dump run failed: {exc}) "
                             "- column left out")
    for prefix, dump in dumps:
        rows, failures = co.compare(dump, refs, len(Q))
        for model in ("composite", "freeflyer"):
            column = prefix + model
            mine = [r for r in rows if r[0] == model]
            bad = [f for f in failures if f.model == model]
            if not mine:
                bad = [co.Failure(model, "-", "no outputs", float("inf"))]
            worst = max((r[3] for r in mine), default=float("nan"))
            if bad:
                failed[column] = "; ".join(f"{f.kernel} {f.output}: rel. error {f.rel:.1e}"
                                           for f in bad)
                lines.append(f"- {COLUMNS[column]}: FAILED ({failed[column]}) - column left out")
            else:
                lines.append(f"- {COLUMNS[column]}: {len(mine)} outputs of "
                             f"{len({r[1] for r in mine})} kernels on {len(Q)} states, worst "
                             f"relative error {worst:.1e} (<= {co.TOL:g}): passed")
    return failed, lines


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
    argv = sys.argv[1:] if argv is None else list(argv)
    if "--optimal" in argv:   # the kernels for optimal control: compare_optimal.py
        import compare_optimal
        return compare_optimal.main([a for a in argv if a != "--optimal"])
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default=PAPER_ROBOT, help="robot name or robot.toml path")
    parser.add_argument("--quick", action="store_true", help="shorter timings (development)")
    parser.add_argument("--rounds", type=int, default=None, help="rounds (default 3, quick 2)")
    parser.add_argument("--no-build-cost", action="store_true", help="skip the build-time measurement")
    parser.add_argument("--no-casadi", action="store_true",
                        help="leave CasADi out (its C takes minutes to tens of minutes to compile)")
    parser.add_argument("--out", default=str(REPO_DIR / "bench" / "results.md"))
    args = parser.parse_args(argv)
    rounds_n = args.rounds or (2 if args.quick else 3)
    robot = select_robot(args.robot)
    started = dt.datetime.now(dt.timezone.utc)
    load_start = os.getloadavg()

    states = build.OUT_DIR / f"states_{robot.name}.txt"
    log(f"[bench] {robot.name}: {N_STATES} states (seed {SEED}) -> {states}")
    write_states(robot, states)

    failed: dict[str, str] = {}   # column -> why it is not in the table
    build_times: dict[str, float] = {}

    def try_build(column_names, what, fn):
        log(f"[build] {what}")
        t0 = time.monotonic()
        try:
            result = fn()
        except (RuntimeError, build.ToolchainMissing, FileNotFoundError) as exc:
            for c in column_names:
                failed[c] = f"{what} did not build: {exc}"
            log(f"[build] FAILED: {what}: {exc}")
            return None
        build_times[what] = time.monotonic() - t0
        return result

    pin_bin = try_build(["composite", "freeflyer"], "Pinocchio C++ harness",
                        build.build_pinocchio)
    cg = try_build(["cg_composite", "cg_freeflyer"], "Pinocchio codegen harness",
                   lambda: build.build_codegen(robot))
    cas_bin = None
    if args.no_casadi:
        failed["casadi"] = "left out with --no-casadi"
    else:
        cas_bin = try_build(["casadi"], "CasADi C", lambda: build.build_casadi(robot))
    log(f"[build] cargo bench --no-run -p pushrec-generated ({robot.name})")
    try:
        crit_exe, costs = build_criterion(robot)
    finally:
        if robot.name != PAPER_ROBOT:
            log("[build] restoring the default robot: cargo bench --no-run -p pushrec-generated")
            build_criterion(select_robot(PAPER_ROBOT))
    # Clear previous criterion estimates so a missing benchmark cannot reuse old numbers.
    shutil.rmtree(build.OUT_DIR / "criterion", ignore_errors=True)

    log("[check] Pinocchio harness outputs against Python Pinocchio")
    check_failed, check_lines = check_columns(robot, states, pin_bin, cg)
    for line in check_lines:
        log("[check] " + line[2:])
    failed.update(check_failed)
    ghz, clock_how = measure_clock()
    log(f"[clock] {ghz:.2f} GHz ({clock_how})")

    runners = [("rust (criterion)", lambda: run_criterion(crit_exe, states, args.quick))]
    if pin_bin and not {"composite", "freeflyer"} <= set(failed):
        runners.append(("pinocchio", lambda: run_pinocchio(pin_bin, robot, states, args.quick)))
    if cg and not {"cg_composite", "cg_freeflyer"} <= set(failed):
        runners.append(("pinocchio codegen", lambda: run_codegen(*cg, states, args.quick)))
    if cas_bin:
        runners.append(("casadi", lambda: run_casadi(cas_bin, states, args.quick)))
    rounds = []
    for r in range(rounds_n):
        merged = {}
        order = runners[r % len(runners):] + runners[:r % len(runners)]
        for name, fn in order:
            log(f"[round {r + 1}/{rounds_n}] {name}")
            merged.update({k: v for k, v in fn().items() if k[0] not in failed})
        rounds.append(merged)
    results = combine(rounds)
    cost = None if args.no_build_cost else build_cost(robot)
    load_end = os.getloadavg()

    rows = table(results)
    limits = limit_rows(results, costs, ghz)
    print()
    print(f"{robot.name}: median ns per call (ratio to ours generated), {N_STATES} states, "
          f"{rounds_n} rounds{' (quick)' if args.quick else ''}")
    print(render_text(rows))
    for column, why in failed.items():
        print(f"not reported: {COLUMNS[column]}: {why}")
    print()
    print(f"limit: our generated kernels at {ghz:.2f} GHz ({clock_how})")
    print(render_text(limits))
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
               f"{' --quick' if args.quick else ''}{' --no-build-cost' if args.no_build_cost else ''}"
               f"{' --no-casadi' if args.no_casadi else ''}`",
               f"- {N_STATES} random states (seed {SEED}, verify/check_kernels.py draw_states), one "
               f"state per call, cycling; {rounds_n} rounds alternating the implementations; "
               "median over rounds of each round's median ns per call; (Nx) = ratio to ours generated.",
               "", render_md(rows), ""]
    if failed:
        section += ["Columns not reported:", ""]
        section += [f"- {COLUMNS[c]}: {why}" for c, why in failed.items()] + [""]
    section += ["Outputs checked before timing (verify/bench/check_outputs.py, every output of "
                "every kernel on the benchmark states; free-flyer in Pinocchio's coordinates "
                "against Python Pinocchio with the same free-flyer model):", ""]
    section += check_lines + [""]
    section += [f"Limit: our generated kernels at {ghz:.2f} GHz ({clock_how}; /proc/cpuinfo says "
                f"{cpuinfo_mhz() or float('nan'):.0f} MHz). Operation counts from the generated "
                "kernels.rs (KERNEL_COSTS, as `pushrec codegen` prints them); flops = adds + muls "
                "+ divs + negs, sin/cos and sqrt counted apart (trig = sin and cos calls); in lanes = "
                "the share of them computed in leg-parallel lanes (four or two legs per "
                "instruction).", "",
                render_md(limits), ""]
    section += peak_lines(ghz) + [""]
    section += ["What each Pinocchio / CasADi entry times:", ""]
    section += [f"- {k}: {v}" for k, v in NOTES.items()]
    section += ["- all (Pinocchio computeAllTerms): computeAllTerms (also centroidal terms, energy) "
                "+ the edge_rows post-processing", ""]
    section += ["Pinocchio codegen (pinocchio/codegen/ of pin 4.1.0, CppADCodeGen 2.4.3, CppAD "
                "20250000.2; C compiled with gcc -O3, the generated <name>_forward_zero called "
                "directly; inputs and outputs in Pinocchio's layout):", ""]
    section += [f"- {k}: {v}" for k, v in CODEGEN_NOTES.items()]
    section += ["- stance_map, edge_rows, all: no codegen entry (no Pinocchio algorithm computes "
                "them; they would need their own CodeGenBase subclass)", ""]
    section += ["Harness build times this run (0 s when up to date): " + ", ".join(
        f"{k} {v:.0f} s" for k, v in build_times.items()), ""]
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
