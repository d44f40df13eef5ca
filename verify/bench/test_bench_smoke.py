"""Smoke test of the benchmark harnesses: build pinocchio_bench and run it briefly on starleth18.

Skips (with the reason) only when no C++ compiler is installed; any other
failure (missing headers that cannot be installed, a compile error, a crash)
fails.  About a minute when the harness must be compiled, seconds otherwise.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

BENCH_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH_DIR.parent))
sys.path.insert(0, str(BENCH_DIR))

import bench_build as build  # noqa: E402
from robot_toml import REPO_DIR, load_robot  # noqa: E402

KERNELS = {"mass_matrix", "coriolis", "gravity", "foot_jacobian", "foot_bias",
           "stance_map", "edge_rows", "all", "all_computeAllTerms"}


def test_pinocchio_harness_runs(tmp_path):
    if shutil.which("g++") is None:
        pytest.skip("no C++ compiler (g++) on PATH: the Pinocchio benchmark harness cannot be built")
    robot = load_robot(REPO_DIR / "robots" / "starleth18" / "robot.toml")
    binary = build.build_pinocchio()
    # Three states: nominal stance at rest, and two arbitrary ones.
    stance = [0, 0, 0.5, 0, 0, 0] + [-0.0, 0.5, -1.0] * 4
    other = [0.1, -0.05, 0.45, 0.1, -0.2, 0.3] + [0.1, 0.4, -0.9, -0.1, -0.4, 0.9] * 2
    states = tmp_path / "states.txt"
    lines = [" ".join(map(str, stance + [0.0] * 18)),
             " ".join(map(str, other + [0.5] * 18)),
             " ".join(map(str, stance[:6] + other[6:] + [-1.0] * 18))]
    states.write_text(f"{len(lines)}\n" + "\n".join(lines) + "\n")
    cmd = [str(binary), str(robot.urdf_path), str(states), ",".join(robot.foot_names),
           ",".join(robot.joint_names), "0", "3"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    seen = {}
    for line in proc.stdout.splitlines():
        tag, model, kernel, ns, batches, calls = line.split()
        assert tag == "RESULT"
        assert float(ns) > 0 and int(batches) >= 3 and int(calls) >= 8 * int(batches)
        seen[(model, kernel)] = float(ns)
    assert set(seen) == {(m, k) for m in ("composite", "freeflyer") for k in KERNELS}
