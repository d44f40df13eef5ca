"""Runs of our own simulator (`pushrec simulate SCENARIO --out DIR`, writing DIR/log.csv and
DIR/summary.json) for comparison."""

from __future__ import annotations

import csv
import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from common import PUSHREC


def simulate(scenario: Path, out_dir: Path | None = None, extra: list[str] | None = None) -> dict:
    """Runs `pushrec simulate`; returns {"columns", "data" (dict name -> array), "summary", "dir"}."""
    out_dir = Path(out_dir or tempfile.mkdtemp(prefix="pushrec_sim_"))
    out_dir.mkdir(parents=True, exist_ok=True)
    cmd = [str(PUSHREC), "simulate", str(scenario), "--out", str(out_dir)] + (extra or [])
    proc = subprocess.run(cmd, capture_output=True, text=True)
    ts = out_dir / "log.csv"
    if not ts.is_file():
        ts = out_dir / "timeseries.csv"
    if not ts.is_file():
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr[-2000:]}")
    with open(ts) as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [r for r in reader if r]
    data = {}
    for i, name in enumerate(header):
        try:
            data[name] = np.array([float(r[i]) for r in rows])
        except ValueError:
            data[name] = np.array([r[i] for r in rows])
    summary = {}
    sj = out_dir / "summary.json"
    if sj.is_file():
        summary = json.loads(sj.read_text())
    return {"columns": header, "data": data, "summary": summary, "dir": out_dir,
            "returncode": proc.returncode, "stderr": proc.stderr}


def survived(run: dict, require_recovery: bool = True) -> tuple[bool, str]:
    """Survival of one of our runs (summary.json): it did not end early (fall or
    simulator stop), it recovered (metrics.recovery_time not null), no true
    contact force left its cone (metrics.cone_true[*].violations == 0) and the
    simulator recorded no violation interval."""
    s = run["summary"]
    m = s.get("metrics", {})
    why = []
    if s.get("ended_early"):
        why.append(f"ended early: {s['ended_early']}")
    if require_recovery and m.get("recovery_time") is None:
        why.append("not recovered")
    bad = [c["leg"] for c in m.get("cone_true", []) if c.get("violations", 0) > 0]
    if bad:
        why.append("true force outside the cone at " + ",".join(bad))
    if s.get("simulator_violations"):
        why.append(f"{len(s['simulator_violations'])} simulator violation interval(s)")
    return (not why), "; ".join(why) or "ok"
