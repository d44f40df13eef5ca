"""The push-recovery envelope measured in MuJoCo, next to our simulator's.

    .venv/bin/python verify/mujoco/envelope.py [--spec sweeps/quick.toml]
        [--ours out/sweep_quick] [--jobs 2] [--out target/mujoco/envelope]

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

Our envelope is read from `pushrec sweep SPEC --out DIR` (DIR/results.csv);
without --ours it is run into OUT/ours. Writes OUT/results.csv, OUT/envelope.md
(table of differences) and OUT/envelope.png/.svg (polar plot, both envelopes).
"""

from __future__ import annotations

import argparse
import copy
import csv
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

def attempt(plan: dict, scenario: dict, tmp: Path) -> str | None:
    """Runs one push in MuJoCo; None if survived, else what failed first."""
    path = tmp / f"attempt_{time.perf_counter_ns()}.toml"
    path.write_text(dump_toml(scenario))
    r = run_case(path, controller="package", stop_on_fall=True, slide_limit=SLIDE_LIMIT)
    path.unlink()
    if r.fell is not None:
        return "slide" if "slid" in r.fell else "fall"
    fz = np.stack([r.col(f"{leg}_fz") for leg in ("LF", "LH", "RH", "RF")], axis=1)
    if (fz <= 0.0).any():
        return "lift-off"
    c = plan["criterion"]
    t = r.col("t")
    late = t >= t[-1] - float(c["dwell"]) - 1e-9
    # The controller's target: the base pose of the first tick (the standing state).
    err = np.abs(r.rows[late][:, 1:7] - r.rows[0, 1:7])
    if (err[:, :3] > float(c["position"])).any() or (err[:, 3:] > float(c["angle"])).any():
        return "not-recovered"
    return None


def bisect(args) -> dict:
    plan, variant, direction_deg, duration = args
    b = plan["bisection"]
    tmp = Path(tempfile.mkdtemp(prefix="pushrec_env_"))
    runs = 0

    def fails(force):
        nonlocal runs
        runs += 1
        return attempt(plan, job_scenario(plan, variant, direction_deg, duration, force), tmp)

    row = {"variant": variant["name"], "direction_deg": direction_deg, "duration_s": duration}
    lower, upper, tol = float(b["lower"]), float(b["upper"]), float(b["tolerance"])
    first = fails(lower)
    if first:
        return {**row, "max_force_N": 0.0, "fail_force_N": lower, "failed_first": first, "runs": runs}
    lo, hi, failure = lower, upper, None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        f = fails(mid)
        if f is None:
            lo = mid
        else:
            hi, failure = mid, f
    if failure is None:
        failure = fails(upper)
        if failure is None:
            return {**row, "max_force_N": upper, "fail_force_N": math.nan, "failed_first": "", "runs": runs}
    return {**row, "max_force_N": lo, "fail_force_N": hi, "failed_first": failure, "runs": runs}


# ----------------------------------------------------------------------------- ours, the pool, the outputs

def our_envelope(spec: Path, ours: Path | None, out: Path) -> dict:
    if ours is None:
        ours = out / "ours"
        if not (ours / "results.csv").exists():
            print(f"running `pushrec sweep {spec} --out {ours}` for our envelope", file=sys.stderr)
            subprocess.run([str(common.PUSHREC), "sweep", str(spec), "--out", str(ours)], check=True)
    with open(ours / "results.csv") as f:
        return {(r["variant"], round(float(r["direction_deg"]), 6)): r for r in csv.DictReader(f)}


def progress(done: int, total: int, start: float):
    width = 30
    filled = int(width * done / max(total, 1))
    elapsed = time.time() - start
    eta = elapsed / done * (total - done) if done else math.nan
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} bisections, "
                     f"{elapsed:.0f} s elapsed, ~{eta:.0f} s left ")
    sys.stderr.flush()


def run_pool(plan: dict, jobs: int) -> list[dict]:
    tasks = [(plan, v, d, dur) for dur in plan["durations"] for v in plan["variants"] for d in plan["directions"]]
    rows, start = [], time.time()
    progress(0, len(tasks), start)
    with multiprocessing.get_context("spawn").Pool(jobs) as pool:
        for row in pool.imap_unordered(bisect, tasks):
            rows.append(row)
            progress(len(rows), len(tasks), start)
    sys.stderr.write("\n")
    return sorted(rows, key=lambda r: ([v["name"] for v in plan["variants"]].index(r["variant"]), r["direction_deg"]))


def write_outputs(plan: dict, rows: list[dict], ours: dict, out: Path, wall: float, jobs: int):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    keys = ["variant", "direction_deg", "duration_s", "max_force_N", "fail_force_N", "failed_first", "runs",
            "ours_max_force_N", "ours_failed_first"]
    for r in rows:
        o = ours.get((r["variant"], round(r["direction_deg"], 6)), {})
        r["ours_max_force_N"] = float(o.get("max_force_N", "nan"))
        r["ours_failed_first"] = o.get("failed_first", "")
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows({k: r[k] for k in keys} for r in rows)

    variants = [v["name"] for v in plan["variants"]]
    fig, axes = plt.subplots(1, len(variants), subplot_kw={"projection": "polar"},
                             figsize=(4.2 * len(variants), 4.6))
    for ax, name in zip(np.atleast_1d(axes), variants):
        mine = [r for r in rows if r["variant"] == name]
        ang = np.radians([r["direction_deg"] for r in mine] + [mine[0]["direction_deg"]])
        for key, label, style in (("ours_max_force_N", "pushrec sim (feet held)", "--"),
                                  ("max_force_N", "MuJoCo", "-")):
            vals = [r[key] * r["duration_s"] for r in mine]
            ax.plot(ang, vals + vals[:1], style, marker="o", ms=3, label=label)
        ax.set_title(name)
    np.atleast_1d(axes)[0].legend(loc="lower left", bbox_to_anchor=(-0.1, -0.25), fontsize=8)
    fig.suptitle(f"{plan['name']}: largest survivable impulse (N·s) per push direction")
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(out / f"envelope.{ext}", dpi=110)

    lines = [f"# Push-recovery envelope `{plan['name']}`: MuJoCo against pushrec's simulator", "",
             f"{len(rows)} bisections, {sum(r['runs'] for r in rows)} MuJoCo runs, {wall:.0f} s wall on "
             f"{jobs} processes. Impulse = largest survived force × {plan['durations']} s; "
             "Δ = MuJoCo − ours.", "",
             "| direction (°) | " + " | ".join(f"{v}: ours / MuJoCo (N) | Δ | MuJoCo fails by" for v in variants) + " |",
             "|---|" + "---|---|---|" * len(variants)]
    for d in plan["directions"]:
        cells = [f"{d:.1f}"]
        for v in variants:
            r = next(r for r in rows if r["variant"] == v and abs(r["direction_deg"] - d) < 1e-6)
            delta = r["max_force_N"] - r["ours_max_force_N"]
            rel = delta / r["ours_max_force_N"] * 100 if r["ours_max_force_N"] > 0 else math.nan
            cells += [f"{r['ours_max_force_N']:.0f} / {r['max_force_N']:.0f}", f"{delta:+.0f} ({rel:+.0f} %)",
                      r["failed_first"] or "–"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "| variant | mean ours (N) | mean MuJoCo (N) | mean Δ (N) | largest \\|Δ\\| (N, at °) | "
              "MuJoCo failures (slide / lift-off / fall / not-recovered) |", "|---|---|---|---|---|---|"]
    for v in variants:
        mine = [r for r in rows if r["variant"] == v]
        d = np.array([r["max_force_N"] - r["ours_max_force_N"] for r in mine])
        worst = mine[int(np.nanargmax(np.abs(d)))]
        kinds = [sum(r["failed_first"] == k for r in mine) for k in ("slide", "lift-off", "fall", "not-recovered")]
        lines.append(f"| {v} | {np.mean([r['ours_max_force_N'] for r in mine]):.0f} | "
                     f"{np.mean([r['max_force_N'] for r in mine]):.0f} | {np.nanmean(d):+.0f} | "
                     f"{np.nanmax(np.abs(d)):.0f} at {worst['direction_deg']:.1f} | {' / '.join(map(str, kinds))} |")
    (out / "envelope.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", type=Path, default=common.REPO / "sweeps" / "quick.toml")
    ap.add_argument("--ours", type=Path, help="folder of `pushrec sweep SPEC --out DIR` (default: run it)")
    ap.add_argument("--jobs", type=int, default=multiprocessing.cpu_count())
    ap.add_argument("--out", type=Path, default=common.REPO / "target" / "mujoco" / "envelope")
    ap.add_argument("--every", type=int, default=1, help="only every k-th direction of the spec (a quick look)")
    args = ap.parse_args()
    plan = load_plan(args.spec)
    plan["directions"] = plan["directions"][::max(1, args.every)]
    ours = our_envelope(args.spec, args.ours, args.out)
    start = time.time()
    rows = run_pool(plan, args.jobs)
    write_outputs(plan, rows, ours, args.out, time.time() - start, args.jobs)


if __name__ == "__main__":
    main()
