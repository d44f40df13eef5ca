"""Smoke test of the benchmark harnesses: build pinocchio_bench, check its outputs
against Python Pinocchio and run it briefly on starleth18.

Never skips: without g++ it installs it with apt-get when running as root, and
fails otherwise, as it fails on missing headers that cannot be installed, a
compile error, a crash or a wrong output.  One to five minutes when the harness
must be compiled (heavy templates; 2-core machine), seconds otherwise.

The Pinocchio code-generation harness is not built here: its generator
(verify/bench/pinocchio_codegen.cpp) takes about 2.5 min of CPU (5 min wall on
the shared 2-core machine) to compile; compare.py builds and checks it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

BENCH_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH_DIR.parent))
sys.path.insert(0, str(BENCH_DIR))

import bench_build as build  # noqa: E402
import check_outputs  # noqa: E402
from robot_toml import REPO_DIR, load_robot  # noqa: E402

KERNELS = {"mass_matrix", "coriolis", "gravity", "foot_jacobian", "foot_bias",
           "stance_map", "edge_rows", "all", "all_computeAllTerms"}


def ensure_gxx() -> None:
    """g++ on PATH: apt-get install it when root, else fail with what to do."""
    if shutil.which("g++") is not None:
        return
    assert os.geteuid() == 0 and shutil.which("apt-get"), \
        "no C++ compiler (g++) on PATH and not root: apt-get install g++"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(["apt-get", "update"], env=env, check=True)
    subprocess.run(["apt-get", "install", "-y", "--no-install-recommends", "g++"], env=env,
                   check=True)
    assert shutil.which("g++") is not None, "apt-get install g++ left no g++ on PATH"


# Three states: nominal stance at rest, and two arbitrary ones (q[18], qd[18]).
STANCE = [0, 0, 0.5, 0, 0, 0] + [-0.0, 0.5, -1.0] * 4
OTHER = [0.1, -0.05, 0.45, 0.1, -0.2, 0.3] + [0.1, 0.4, -0.9, -0.1, -0.4, 0.9] * 2
STATES = [STANCE + [0.0] * 18, OTHER + [0.5] * 18,
          STANCE[:6] + OTHER[6:] + [-1.0 + 0.1 * k for k in range(18)]]


def write_states(path: Path) -> Path:
    path.write_text(f"{len(STATES)}\n" + "\n".join(" ".join(map(str, s)) for s in STATES) + "\n")
    return path


def test_pinocchio_harness_outputs_match_python_pinocchio(tmp_path):
    ensure_gxx()
    robot = load_robot(REPO_DIR / "robots" / "starleth18" / "robot.toml")
    binary = build.build_pinocchio()
    states = write_states(tmp_path / "states.txt")
    dump = tmp_path / "dump.txt"
    cmd = [str(binary), str(robot.urdf_path), str(states), ",".join(robot.foot_names),
           ",".join(robot.joint_names), "--dump", str(dump)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    x = np.array(STATES, dtype=float)
    refs = check_outputs.references(robot, x[:, :18], x[:, 18:])
    rows, failures = check_outputs.compare(check_outputs.parse_pinocchio_dump(dump), refs, len(x))
    assert not failures, failures
    # Every output of every kernel of both models was compared.
    assert {(m, k) for m, k, _, _ in rows} == {(m, k) for m in ("composite", "freeflyer")
                                               for k in KERNELS}
    assert len(rows) == 2 * (1 + 1 + 1 + 1 + 1 + 4 + 6 + 9 + 9)


def test_pinocchio_harness_runs(tmp_path):
    ensure_gxx()
    robot = load_robot(REPO_DIR / "robots" / "starleth18" / "robot.toml")
    binary = build.build_pinocchio()
    states = write_states(tmp_path / "states.txt")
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
