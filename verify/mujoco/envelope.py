"""The push-recovery envelope measured in MuJoCo, next to our simulator's.

    .venv/bin/python verify/mujoco/envelope.py [--spec sweeps/quick.toml]
        [--ours out/sweep_quick] [--jobs 2] [--out target/mujoco/envelope]
        [--every k] [--sweep-criterion-only] [--replot]

For every direction and variant of the sweep spec (flat ground only), the
largest survivable push is bisected exactly as `pushrec sweep` does it (same
push: through the base origin, from the spec's start, for its duration; same
bounds, tolerance, horizon, gains and laws) but in MuJoCo, with the controller
in the loop through `pushrec.Controller`, in a process pool with a progress bar.

Survival in MuJoCo = the sweep's criterion plus "no foot slides more than
5 mm": no fall (base 0.15 m lower or 0.6 rad tilted), no foot lift-off (a
foot with no normal contact force at a tick), no foot sliding more than 5 mm
in the ground plane (MuJoCo keeps the contact force in the friction cone, so
a force that would leave it makes the foot slide instead), and the base back
within the criterion's position/angle tolerance of its target for the last
`dwell` seconds of the horizon.

Every bisection is also run under a second criterion, "unloaded feet
allowed": the same without the lift-off rule (a foot may lose its normal force
for a while; it must still not slide 5 mm, and the base must not fall and must
come back). The gap between the two MuJoCo envelopes is how much of the
difference to ours is the strict lift-off rule rather than a fall. Each row
also records, for the closest failing push, how long a foot went without
normal force and how high it rose, and the largest slide.

A failure is named by what happened first in time (a lift-off before the
fall is a lift-off), as the sweep names it.

Our envelope is read from `pushrec sweep SPEC --out DIR` (DIR/results.csv);
without --ours it is run into OUT/ours. Writes OUT/results.csv, OUT/envelope.md
(table of differences) and OUT/envelope.png/.svg (polar plot, both envelopes).
"""

from __future__ import annotations

import argparse
import copy
import csv
import json
import math
import multiprocessing
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import common  # noqa: E402
from run_case import dump_toml, run_case  # noqa: E402

SLIDE_LIMIT = 0.005
GAIN_PRESETS = {"damped": ([20.0] * 6, [15.0] * 6)}


# ----------------------------------------------------------------------------- the plan

def load_plan(spec_path: Path) -> dict:
    spec = tomllib.loads(spec_path.read_text())
    base = tomllib.loads((spec_path.parent / spec["base"]).read_text())
    for t in spec.get("terrains", [{"kind": "flat"}]):
        if t.get("kind", base["terrain"]["kind"]) != "flat" or base["terrain"]["kind"] != "flat" or "mu" in t:
            raise SystemExit(f"{spec_path}: envelope.py runs flat terrains of the base scenario only")
    n = int(spec["directions"])
    offset = float(spec.get("direction_offset_deg", 0.0))
    directions = spec.get("directions_deg") or [offset + 360.0 * k / n for k in range(n)]
    variants = []
    for v in spec["variants"]:
        kp, kv = base["control"]["kp"], base["control"]["kv"]
        if "gains" in v and v["gains"] != "scenario":
            if v["gains"] not in GAIN_PRESETS:
                raise SystemExit(f"{spec_path}: gains preset {v['gains']!r} not known to envelope.py")
            kp, kv = GAIN_PRESETS[v["gains"]]
        kp, kv = v.get("kp", kp), v.get("kv", kv)
        variants.append({"name": v["name"], "torque_law": v.get("torque_law", base["control"].get("torque_law")),
                         "stability": v.get("stability", base["control"].get("stability", "full")),
                         "kp": kp, "kv": kv})
    bisection, criterion = spec["bisection"], spec["criterion"]
    push_start = float(spec.get("push_start", base.get("push", {}).get("start", 0.5)))
    return {"name": spec["name"], "base": base, "directions": directions, "durations": spec["durations"],
            "variants": variants, "bisection": bisection, "criterion": criterion, "push_start": push_start}


def job_scenario(plan: dict, variant: dict, direction_deg: float, duration: float, force: float) -> dict:
    """The scenario of one attempt, as runtime/src/sweep/bisect.rs `Plan::scenario` builds it."""
    s = copy.deepcopy(plan["base"])
    s["name"] = f"{plan['name']}_flat_{variant['name']}"
    for key in ("torque_law", "stability", "kp", "kv"):
        s["control"][key] = variant[key]
    a = math.radians(direction_deg)
    s["push"] = {"force": float(force), "direction": [math.cos(a), math.sin(a), 0.0], "point": [0.0, 0.0, 0.0],
                 "start": plan["push_start"], "duration": float(duration)}
    s["duration"] = plan["push_start"] + duration + float(plan["bisection"]["horizon"])
    s["snapshots"] = []
    s.pop("paper", None)
    return s


# ----------------------------------------------------------------------------- one attempt, one bisection

CRITERIA = {"sweep": "the sweep's criterion + no 5 mm slide", "unloaded-ok": "unloaded feet allowed"}


def attempt(plan: dict, scenario: dict, tmp: Path, lift_off_fails: bool) -> tuple[str | None, dict]:
    """Runs one push in MuJoCo. Returns what failed first in time (None if it
    survived) and what the feet did: the longest time any foot spent without
    normal force (s), the highest any foot rose above its start (mm), the
    largest slide (mm)."""
    path = tmp / f"attempt_{time.perf_counter_ns()}.toml"
    path.write_text(dump_toml(scenario))
    r = run_case(path, controller="package", stop_on_fall=True, slide_limit=SLIDE_LIMIT)
    path.unlink()
    legs = ("LF", "LH", "RH", "RF")
    fz = np.stack([r.col(f"{leg}_fz") for leg in legs], axis=1)
    rise = np.stack([r.col(f"{leg}_dz") for leg in legs], axis=1)
    unloaded = fz <= 0.0
    dt = float(r.col("t")[1] - r.col("t")[0]) if len(r.rows) > 1 else 0.0
    info = {"unloaded_s": longest_run(unloaded) * dt, "max_rise_mm": float(rise.max(initial=0.0)) * 1e3,
            "max_slide_mm": r.max_slide * 1e3}
    # With stop_on_fall the last row is the tick the fall (or slide) was seen at.
    first_lift_off = int(np.argmax(unloaded.any(axis=1))) if unloaded.any() else None
    if lift_off_fails and first_lift_off is not None and (r.fell is None or first_lift_off < len(r.rows) - 1):
        return "lift-off", info
    if r.fell is not None:
        return ("slide" if "slid" in r.fell else "fall"), info
    c = plan["criterion"]
    t = r.col("t")
    late = t >= t[-1] - float(c["dwell"]) - 1e-9
    # The controller's target: the base pose of the first tick (the standing state).
    err = np.abs(r.rows[late][:, 1:7] - r.rows[0, 1:7])
    if (err[:, :3] > float(c["position"])).any() or (err[:, 3:] > float(c["angle"])).any():
        return "not-recovered", info
    return None, info


def longest_run(flags: np.ndarray) -> int:
    """The longest run of consecutive True ticks in any column of `flags` (ticks × feet)."""
    best = 0
    for column in flags.T:
        run = 0
        for f in column:
            run = run + 1 if f else 0
            best = max(best, run)
    return best


def bisect(args) -> dict:
    plan, variant, direction_deg, duration, criterion = args
    b = plan["bisection"]
    tmp = Path(tempfile.mkdtemp(prefix="pushrec_env_"))
    runs = 0
    details = {}

    def fails(force):
        nonlocal runs
        runs += 1
        failure, info = attempt(plan, job_scenario(plan, variant, direction_deg, duration, force), tmp,
                                lift_off_fails=criterion == "sweep")
        if failure is not None:
            details[force] = info
        return failure

    row = {"variant": variant["name"], "criterion": criterion, "direction_deg": direction_deg,
           "duration_s": duration}

    def done(max_force, fail_force, failed_first):
        info = details.get(fail_force, {"unloaded_s": math.nan, "max_rise_mm": math.nan, "max_slide_mm": math.nan})
        return {**row, "max_force_N": max_force, "fail_force_N": fail_force, "failed_first": failed_first,
                "runs": runs, **{f"fail_{k}": v for k, v in info.items()}}

    return done(*common.largest_survived(fails, float(b["lower"]), float(b["upper"]), float(b["tolerance"])))


# ----------------------------------------------------------------------------- ours, the pool, the outputs

def our_envelope(spec: Path, ours: Path | None, out: Path) -> dict:
    if ours is None:
        ours = out / "ours"
        if not (ours / "results.csv").exists():
            print(f"running `pushrec sweep {spec} --out {ours}` for our envelope", file=sys.stderr)
            subprocess.run([str(common.PUSHREC), "sweep", str(spec), "--out", str(ours)], check=True)
    with open(ours / "results.csv") as f:
        return {(r["variant"], round(float(r["direction_deg"]), 6)): r for r in csv.DictReader(f)}


def run_pool(plan: dict, jobs: int, criteria: list[str]) -> list[dict]:
    tasks = [(plan, v, d, dur, c) for c in criteria for dur in plan["durations"] for v in plan["variants"]
             for d in plan["directions"]]
    rows = common.pool_map(bisect, tasks, jobs, "bisections")
    names = [v["name"] for v in plan["variants"]]
    return sorted(rows, key=lambda r: (criteria.index(r["criterion"]), names.index(r["variant"]), r["direction_deg"]))


def find(rows: list[dict], variant: str, direction: float, criterion: str) -> dict | None:
    return next((r for r in rows if r["variant"] == variant and r["criterion"] == criterion
                 and abs(r["direction_deg"] - direction) < 1e-6), None)


def write_outputs(plan: dict, rows: list[dict], ours: dict, out: Path, wall: float, jobs: int,
                  keep_ours: bool = False):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    keys = ["variant", "criterion", "direction_deg", "duration_s", "max_force_N", "fail_force_N", "failed_first",
            "runs", "fail_unloaded_s", "fail_max_rise_mm", "fail_max_slide_mm", "ours_max_force_N",
            "ours_failed_first"]
    if not keep_ours:   # --replot: results.csv already holds our envelope
        for r in rows:
            o = ours.get((r["variant"], round(r["direction_deg"], 6)), {})
            r["ours_max_force_N"] = float(o.get("max_force_N", "nan"))
            r["ours_failed_first"] = o.get("failed_first", "")
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows({k: r[k] for k in keys} for r in rows)
    (out / "run.json").write_text(json.dumps({"wall_s": wall, "jobs": jobs}) + "\n")

    variants = [v["name"] for v in plan["variants"]]
    criteria = [c for c in CRITERIA if any(r["criterion"] == c for r in rows)]
    fig, axes = plt.subplots(1, len(variants), subplot_kw={"projection": "polar"},
                             figsize=(4.2 * len(variants), 4.8))
    curves = [("sweep", "ours_max_force_N", "pushrec sim (feet held)", "--"),
              ("sweep", "max_force_N", "MuJoCo", "-"),
              ("unloaded-ok", "max_force_N", "MuJoCo, unloaded feet allowed", ":")]
    for ax, name in zip(np.atleast_1d(axes), variants):
        for criterion, key, label, style in curves:
            mine = [r for r in rows if r["variant"] == name and r["criterion"] == criterion]
            if not mine:
                continue
            ang = np.radians([r["direction_deg"] for r in mine] + [mine[0]["direction_deg"]])
            vals = [r[key] * r["duration_s"] for r in mine]
            ax.plot(ang, vals + vals[:1], style, marker="o", ms=3, label=label)
        ax.set_title(name)
    handles, labels = np.atleast_1d(axes)[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9, frameon=False)
    fig.suptitle(f"{plan['name']}: largest survivable impulse (N·s) per push direction")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    for ext in ("png", "svg"):
        fig.savefig(out / f"envelope.{ext}", dpi=110)

    (out / "envelope.md").write_text("\n".join(report_lines(plan, rows, variants, criteria, wall, jobs)) + "\n")
    print((out / "envelope.md").read_text())


def report_lines(plan, rows, variants, criteria, wall, jobs) -> list[str]:
    """The table of differences: directions with identical rows are joined (the robot is symmetric)."""
    unloaded = "unloaded-ok" in criteria
    lines = [f"# Push-recovery envelope `{plan['name']}`: MuJoCo against pushrec's simulator", "",
             f"{len(rows)} bisections ({len(criteria)} criteria), {sum(r['runs'] for r in rows)} MuJoCo runs, "
             f"{wall:.0f} s wall on {jobs} processes. Largest survived force of a {plan['durations']} s push, N; "
             "Δ = MuJoCo − ours" + ("; MuJoCo* = unloaded feet allowed" if unloaded else "") + ".", "",
             "| direction (°) | " + " | ".join(
                 f"`{v}` ours / MuJoCo{' / MuJoCo*' if unloaded else ''} | Δ | fails by"
                 for v in variants) + " |",
             "|---|" + "---|---|---|" * len(variants)]
    groups: dict[tuple, list[float]] = {}
    for d in plan["directions"]:
        cells = []
        for v in variants:
            r = find(rows, v, d, "sweep")
            star = find(rows, v, d, "unloaded-ok")
            delta = r["max_force_N"] - r["ours_max_force_N"]
            rel = delta / r["ours_max_force_N"] * 100 if r["ours_max_force_N"] > 0 else math.nan
            values = f"{r['ours_max_force_N']:g} / {r['max_force_N']:g}" + (f" / {star['max_force_N']:g}" if star else "")
            fails = [r["ours_failed_first"], r["failed_first"]] + ([star["failed_first"]] if star else [])
            cells += [values, f"{delta:+g} ({rel:+.0f} %)", " / ".join(f or "–" for f in fails)]
        groups.setdefault(tuple(cells), []).append(d)
    for cells, dirs in groups.items():
        lines.append("| " + ", ".join(f"{d:g}" for d in dirs) + " | " + " | ".join(cells) + " |")
    lines += ["", "| variant | criterion | mean ours (N) | mean MuJoCo (N) | mean Δ (N) | largest \\|Δ\\| (N, at °) | "
              "MuJoCo failures (slide / lift-off / fall / not-recovered) | lift-off failures: longest time a foot "
              "was unloaded, highest it rose (worst direction) |", "|---|---|---|---|---|---|---|---|"]
    for c in criteria:
        for v in variants:
            mine = [r for r in rows if r["variant"] == v and r["criterion"] == c]
            d = np.array([r["max_force_N"] - r["ours_max_force_N"] for r in mine])
            worst = mine[int(np.nanargmax(np.abs(d)))]
            kinds = [sum(r["failed_first"] == k for r in mine) for k in ("slide", "lift-off", "fall", "not-recovered")]
            lifts = [r for r in mine if r["failed_first"] == "lift-off"]
            feet = (f"{max(r['fail_unloaded_s'] for r in lifts):.3f} s, "
                    f"{max(r['fail_max_rise_mm'] for r in lifts):.3f} mm" if lifts else "–")
            lines.append(f"| {v} | {CRITERIA[c]} | {np.mean([r['ours_max_force_N'] for r in mine]):.0f} | "
                         f"{np.mean([r['max_force_N'] for r in mine]):.0f} | {np.nanmean(d):+.0f} | "
                         f"{np.nanmax(np.abs(d)):g} at {worst['direction_deg']:g} | {' / '.join(map(str, kinds))} | "
                         f"{feet} |")
    return lines


def read_results(out: Path) -> tuple[list[dict], float, int]:
    """The rows of OUT/results.csv and the wall time and pool size of OUT/run.json (for --replot)."""
    numeric = {"direction_deg", "duration_s", "max_force_N", "fail_force_N", "fail_unloaded_s", "fail_max_rise_mm",
               "fail_max_slide_mm", "ours_max_force_N"}
    with open(out / "results.csv") as f:
        rows = [{k: (float(v) if k in numeric else int(v) if k == "runs" else v) for k, v in r.items()}
                for r in csv.DictReader(f)]
    run = json.loads((out / "run.json").read_text())
    return rows, float(run["wall_s"]), int(run["jobs"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", type=Path, default=common.REPO / "sweeps" / "quick.toml")
    ap.add_argument("--ours", type=Path, help="folder of `pushrec sweep SPEC --out DIR` (default: run it)")
    ap.add_argument("--jobs", type=int, default=multiprocessing.cpu_count())
    ap.add_argument("--out", type=Path, default=common.REPO / "target" / "mujoco" / "envelope")
    ap.add_argument("--every", type=int, default=1, help="only every k-th direction of the spec (a quick look)")
    ap.add_argument("--replot", action="store_true",
                    help="rewrite the plot and table from OUT/results.csv and OUT/run.json, without running MuJoCo")
    ap.add_argument("--sweep-criterion-only", action="store_true",
                    help="skip the second bisection with unloaded feet allowed (half the time)")
    args = ap.parse_args()
    plan = load_plan(args.spec)
    plan["directions"] = plan["directions"][::max(1, args.every)]
    if args.replot:
        rows, wall, jobs = read_results(args.out)
        write_outputs(plan, rows, {}, args.out, wall, jobs, keep_ours=True)
        return
    ours = our_envelope(args.spec, args.ours, args.out)
    start = time.time()
    rows = run_pool(plan, args.jobs, ["sweep"] if args.sweep_criterion_only else list(CRITERIA))
    write_outputs(plan, rows, ours, args.out, time.time() - start, args.jobs)


if __name__ == "__main__":
    main()
