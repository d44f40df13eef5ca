#!/usr/bin/env python3
"""The kernels for optimal control (issue 26) against Pinocchio, native and generated.

    .venv/bin/python verify/bench/compare_optimal.py [--robot starleth18] [--quick]
        [--rounds 3] [--cg-kernels minv,aba,rnea_derivatives,aba_derivatives]
        [--out bench/results_optimal.md]

(also ``compare.py --optimal``).  Columns, all over the same 256 states of
compare.py (``write_states``), in interleaved rounds:

* ours: the criterion bench ``generated/benches/kernels.rs`` (groups
  mass_matrix_inverse, forward_dynamics, rnea_derivatives,
  contact_force_derivatives, fd_derivatives), built with PUSHREC_ROBOT for the
  robot as compare.py builds it;
* Pinocchio native (``pinocchio_optimal_bench.cpp``, g++ -O3): computeMinverse,
  aba, computeRNEADerivatives, computeABADerivatives, composite and free-flyer root;
* Pinocchio's code generation (``pinocchio_optimal_codegen.cpp``: CodeGenMinv,
  CodeGenABA, CodeGenRNEADerivatives, CodeGenABADerivatives, both roots; the C
  compiled with gcc -O3 and called from ``pinocchio_optimal_codegen_bench.c``).

The inputs are those of our bench: q, q̇ from the states file, q̈ = q̇ for the
RNEA derivatives, τ = 3 q̇[0..12] on the leg joints; ours also take the contact
forces F = 15 q̇[0..12] (Pinocchio's aba has none: ours does the more work).

Before timing, the generated code's outputs on every state (inputs and outputs
dumped by the harness) are checked against Python Pinocchio's native algorithms
on the same inputs (``check_optimal_outputs.py``, 1e-9 relative); a failing
column is left out with the reason.  Ours against Pinocchio is
``verify/check_optimal.py`` (run it for the robot; not repeated here).  The
flop-per-cycle column is as in compare.py (KERNEL_COSTS, clock from cpu_clock.c);
fd_derivatives is a run-time composition, its count is the sum of its kernels'
(forward_dynamics_parts, rnea_derivatives) plus the
operations of its multi-right-hand-side solve as executed (``solve_flops``:
vectors of four, 60 columns of which 57 are used, a multiply-add counted as two).
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH_DIR.parent))
sys.path.insert(0, str(BENCH_DIR))

import bench_build as build  # noqa: E402
import compare  # noqa: E402
from check_optimal_outputs import check  # noqa: E402
from robot_toml import REPO_DIR  # noqa: E402

NV = 18
# row: (label, our criterion group, native kernel, codegen kernel)
ROWS = [
    ("M⁻¹", "mass_matrix_inverse", "computeMinverse", "minv"),
    ("q̈ (forward dynamics; Pinocchio: aba, no contact forces)", "forward_dynamics", "aba", "aba"),
    ("τ, ∂τ/∂q, ∂τ/∂q̇ (Pinocchio: computeRNEADerivatives, no τ; cg also ∂τ/∂q̈ = M)",
     "rnea_derivatives", "computeRNEADerivatives", "rnea_derivatives"),
    ("q̈ and ∂q̈/∂(q, q̇, τ, F) (Pinocchio: computeABADerivatives, no F)",
     "fd_derivatives", "computeABADerivatives", "aba_derivatives"),
    ("∂(JᵀF)/∂q (no Pinocchio counterpart)", "contact_force_derivatives", None, None),
]
OURS = [r[1] for r in ROWS]
FILTER = "^(" + "|".join(OURS) + ")/generated$"


def flops(c: dict) -> int:
    return c["adds"] + c["muls"] + c["divs"] + c["negs"]


def solve_flops() -> int:
    """Operations of the solve in ``codegen/src/kernels/solve.rs``, as executed:
    the right-hand sides (∂τ/∂q − ∂(JᵀF)/∂q subtracted, ∂τ/∂q̇ negated, 15 + 18
    per row), then on rows of 15 vectors of four (a multiply-add is two flops):
    each leg's backward pass and scaling on the vectors its rows can be nonzero
    in (the base's 3 and 1–2 per block of the leg's own 4 blocks): 3 in-leg and
    18 base multiply-adds and 3 scalings per vector; the base's backward pass
    (15 multiply-adds per vector), scaling (6) and forward pass (15); and the
    legs' forward passes over full rows (6 + k multiply-adds for joint k)."""
    lanes, width = 4, 15
    support = [3 + 4 * ((3 * leg + 2) // 4 - (3 * leg) // 4 + 1) for leg in range(4)]
    rhs = NV * (15 + 18)
    legs = sum(lanes * s * (2 * (3 + 6 * 3) + 3) for s in support)
    base = lanes * width * (2 * 15 + 6 + 2 * 15)
    forward_legs = lanes * width * 2 * 4 * (6 + 7 + 8)
    return rhs + legs + base + forward_legs


def our_flops(costs: dict) -> dict:
    out = {k: flops(costs[k]) for k in OURS if k in costs}
    parts = ["forward_dynamics_parts", "rnea_derivatives"]
    if all(p in costs for p in parts):
        out["fd_derivatives"] = sum(flops(costs[p]) for p in parts) + solve_flops()
    return out


def run_ours(exe: Path, states: Path, quick: bool) -> dict:
    home = build.OUT_DIR / "criterion_optimal"
    shutil.rmtree(home, ignore_errors=True)
    env = dict(os.environ, PUSHREC_BENCH_STATES=str(states), CRITERION_HOME=str(home))
    args = ["--warm-up-time", "0.5", "--measurement-time", "1.5", "--sample-size", "20"] if quick \
        else ["--warm-up-time", "1", "--measurement-time", "3", "--sample-size", "50"]
    compare.run([str(exe), "--bench", *args, FILTER], env=env, cwd=REPO_DIR / "generated")
    import json
    out = {}
    for k in OURS:
        est = home / k / "generated" / "new" / "estimates.json"
        if est.exists():
            out[("ours", k)] = json.loads(est.read_text())["median"]["point_estimate"]
    return out


def run_native(binary: Path, robot, states: Path) -> dict:
    text = compare.run([str(binary), str(robot.urdf_path), str(states),
                        ",".join(robot.joint_names)], timeout=1200).stdout
    out = {}
    for line in text.splitlines():
        p = line.split()
        if len(p) >= 4 and p[0] == "RESULT":
            out[("freeflyer" if p[1] == "free-flyer" else p[1], p[2])] = float(p[3])
    return out


def run_cg(binary: Path, layout: Path, states: Path, quick: bool) -> dict:
    cmd = [str(binary), str(layout), str(states), "0.2" if quick else "0.6", "11" if quick else "21"]
    return compare.parse_results(compare.run(cmd, timeout=1200).stdout)


def fmt(ns: float | None, ours: float | None) -> str:
    if ns is None:
        return "-"
    s = compare.fmt_ns(ns)
    return s if ours is None or ns == ours else f"{s} ({ns / ours:.1f}×)"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", default=compare.PAPER_ROBOT)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cg-kernels", default=",".join(build.OPTIMAL_CG_KERNELS))
    ap.add_argument("--out", default=str(REPO_DIR / "bench" / "results_optimal.md"))
    ap.add_argument("--no-restore", action="store_true",
                    help="do not rebuild the bench for starleth18 after another robot")
    args = ap.parse_args(argv)
    robot = compare.select_robot(args.robot)
    cg_kernels = [k for k in args.cg_kernels.split(",") if k]
    notes: list[str] = []
    states = build.OUT_DIR / f"states_{robot.name}.txt"
    compare.write_states(robot, states)
    build_seconds: dict = {}

    t0 = time.monotonic()
    compare.log(f"[build] cargo bench --no-run -p pushrec-generated ({robot.name})")
    exe, costs = compare.build_criterion(robot)
    build_seconds["cargo bench --no-run (ours)"] = time.monotonic() - t0
    if robot.name != compare.PAPER_ROBOT and not args.no_restore:
        compare.log("[build] restoring the default robot")
        compare.build_criterion(compare.select_robot(compare.PAPER_ROBOT))
    t0 = time.monotonic()
    native = build.build_optimal_native()
    build_seconds["g++ -O3 pinocchio_optimal_bench"] = time.monotonic() - t0
    cg = None
    cg_failed: set = set()
    if cg_kernels:
        try:
            t0 = time.monotonic()
            cg, layout, cg_seconds = build.build_optimal_codegen(robot, cg_kernels)
            build_seconds["Pinocchio codegen, all steps"] = time.monotonic() - t0
            build_seconds.update(cg_seconds)
            dump = build.OUT_DIR / f"cg_optimal_{robot.name}" / "dump.txt"
            compare.run([str(cg), str(layout), str(states), "--dump", str(dump)])
            worst, failures = check(robot, dump)
            for (m, k), rel in sorted(worst.items()):
                notes.append(f"check: cg_{m} {k} vs Python Pinocchio native on the same inputs: "
                             f"worst {rel:.1e} relative")
            if failures:
                notes.append(f"codegen kernels left out (check failed): {failures}")
                cg_failed = {k for _, k, _, _ in failures}
        except Exception as exc:  # noqa: BLE001 - reported in the table notes
            notes.append(f"codegen columns left out: {str(exc)[-600:]}")
            cg = None
    for line in notes:
        compare.log(line)

    ghz, clock_how = compare.measure_clock()
    loads = [os.getloadavg()]
    runners = [("ours", lambda: run_ours(exe, states, args.quick)),
               ("native", lambda: run_native(native, robot, states))]
    if cg is not None:
        runners.append(("cg", lambda: run_cg(cg, layout, states, args.quick)))
    rounds = []
    started = dt.datetime.now(dt.timezone.utc)
    for r in range(args.rounds):
        result: dict = {}
        for name, fn in runners[r % len(runners):] + runners[:r % len(runners)]:
            compare.log(f"[round {r + 1}] {name}")
            result.update(fn())
        rounds.append(result)
        loads.append(os.getloadavg())
    ended = dt.datetime.now(dt.timezone.utc)
    keys = {k for k in set().union(*rounds)
            if not (k[0].startswith("cg_") and k[1] in cg_failed)}
    res = {k: statistics.median([rd[k] for rd in rounds if k in rd]) for k in keys}

    fl = our_flops(costs)
    header = ["quantity", "ours generated", "Pinocchio composite", "Pinocchio free-flyer",
              "cg composite", "cg free-flyer", "vs native free-flyer", "vs cg free-flyer",
              "our flops", "flop per cycle"]
    rows = [header]
    for label, ours_k, nat_k, cg_k in ROWS:
        o = res.get(("ours", ours_k))
        vals = [res.get(("composite", nat_k)), res.get(("freeflyer", nat_k)),
                res.get(("cg_composite", cg_k)), res.get(("cg_freeflyer", cg_k))]
        ratio = lambda v: f"**{v / o:.1f}×**" if v and o else "-"  # noqa: E731
        f = fl.get(ours_k)
        fpc = f"{f / (o * ghz):.2f}" if f and o else "-"
        rows.append([label, compare.fmt_ns(o) if o else "-", *[fmt(v, o) for v in vals],
                     ratio(vals[1]), ratio(vals[3]), f"{f:,}" if f else "-", fpc])
    md = compare.render_md(rows)
    print(compare.render_text(rows))
    spread = []
    for k in sorted(keys):
        spread.append(f"{k[0]} {k[1]}: " + ", ".join(compare.fmt_ns(rd[k]) for rd in rounds if k in rd))
    load_s = ", ".join(f"{a:.2f}/{b:.2f}/{c:.2f}" for a, b, c in loads)
    section = [f"## {robot.name}", "",
               f"{started:%Y-%m-%d %H:%M}–{ended:%H:%M} UTC, {compare.cpu_model()}, "
               f"{os.cpu_count()} logical CPUs, {platform.platform()}; load average (1/5/15 min) "
               f"before and after each round: {load_s}. {args.rounds} rounds"
               f"{' (quick)' if args.quick else ''}; median of the rounds' medians, ns per call; "
               f"in brackets: time relative to ours. Clock {ghz:.2f} GHz ({clock_how}).", "",
               md, "", "Per round (ns):", "", *[f"- {s}" for s in spread], "",
               "Checks and notes:", "", *[f"- {n}" for n in notes], "",
               "Build seconds (this run; a step under 1 s was up to date and not rebuilt, "
               "the gcc lines are from when the generated C was last compiled):", "", *[f"- {k}: {v:.1f}" for k, v in build_seconds.items()], ""]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    text = out.read_text() if out.exists() else ""
    head = ("# Optimal-control kernel benchmarks\n\nProduced by `verify/bench/compare_optimal.py` "
            "(see its docstring). Numbers are from a shared machine; compare ratios.\n\n")
    import re
    parts = re.split(r"(?m)^(?=## )", text) if text.startswith("# Optimal") else [head]
    kept = [s for s in parts[1:] if not s.startswith(f"## {robot.name}\n")]
    out.write_text(parts[0] + "".join(sorted(kept + ["\n".join(section).rstrip() + "\n\n"])))
    compare.log(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
