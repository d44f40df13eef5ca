"""pytest: a short closed-loop episode per verified robot in our simulator.

Uses the binaries ``test_kernels.py`` built (``target/verify-bin/``), building
one only if it is missing. Each robot's flat scenario (``scenarios/robots/<name>/
flat.toml``: 0.4·m·g through the base origin for 0.1 s) runs for 2 s: the robot
must not fall, take no QP fallback, keep the true forces inside the friction
cone, and be on its way back (base x error at the end below half its peak).
"""

from __future__ import annotations

import csv
import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_kernels  # noqa: E402
import robots_loop  # noqa: E402

ROBOTS = [r.name for r in check_kernels.select_robots(None)]
EPISODE_S = 2.0


def binary_for(robot) -> Path:
    binary = check_kernels.find_binary(robot)
    if binary is None:
        error = check_kernels.build_binary(robot)
        assert not error, error
        binary = check_kernels.binary_path(robot)
    return binary


def short_scenario(robot, tmp_path: Path) -> Path:
    text = robots_loop.scenario_path(robot, "flat").read_text()
    text, n = re.subn(r"(?m)^duration = .*$", f"duration = {EPISODE_S}", text, count=1)
    assert n == 1
    text = re.sub(r"(?m)^snapshots = .*$", "snapshots = [0.0]", text, count=1)
    path = tmp_path / "flat_short.toml"
    path.write_text(text)
    return path


def x_errors(log: Path) -> list[float]:
    with open(log, newline="") as f:
        rows = list(csv.DictReader(f))
    return [float(r["x"]) - float(rows[0]["x"]) for r in rows]  # the target is the start pose


@pytest.mark.parametrize("robot", ROBOTS)
def test_short_push_episode(robot, tmp_path):
    model = check_kernels.select_robots([robot])[0]
    out = tmp_path / "run"
    summary = robots_loop.simulate(binary_for(model), short_scenario(model, tmp_path), out)
    m = summary["metrics"]
    assert summary["ended_early"] is None, summary["ended_early"]
    urdf_name = re.search(r'<robot[^>]*name="([^"]+)"', model.urdf_path.read_text()).group(1)
    assert summary["run"]["robot"] == urdf_name, "the binary was built for another robot"
    assert robots_loop.cone_ticks(summary) == 0, m["cone_true"]
    assert m["qp"]["fallback_ticks"] == 0
    errors = x_errors(out / "log.csv")
    peak = max(abs(e) for e in errors)
    assert peak > 1e-3, f"the push moved the base by only {peak} m"
    assert abs(errors[-1]) < 0.5 * peak, f"x error {errors[-1]} m at {EPISODE_S} s, peak {peak} m"


WALK_S = 6.0


@pytest.mark.parametrize("robot", ROBOTS)
def test_short_walk(robot, tmp_path):
    """Each robot's walk (``scenarios/robots/<name>/walk.toml``; the paper
    robot's is ``scenarios/walk_forward.toml``) for 6 s: every leg steps at
    least twice, the base goes forward at least 40 % of the commanded distance
    since the command's start, no fall, no true-force cone violation, every
    edge moment at least the scenario's m_min."""
    model = check_kernels.select_robots([robot])[0]
    path = robots_loop.scenario_path(model, "walk")
    text, n = re.subn(r"(?m)^duration = .*$", f"duration = {WALK_S}", path.read_text(), count=1)
    assert n == 1
    text = re.sub(r"(?m)^snapshots = .*$", "snapshots = [0.0]", text, count=1)
    short = tmp_path / "walk_short.toml"
    short.write_text(text)
    scenario = robots_loop.tomllib.loads(text)
    command = scenario["command"][0]
    summary = robots_loop.simulate(binary_for(model), short, tmp_path / "run")
    assert summary["ended_early"] is None, summary["ended_early"]
    assert robots_loop.cone_ticks(summary) == 0
    m_min = scenario["control"]["min_edge_moment"]
    assert summary["metrics"]["stability"]["min"] >= m_min - 1e-6
    with open(tmp_path / "run" / "log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert int(rows[-1]["steps"]) >= 8, f"{rows[-1]['steps']} steps in {WALK_S} s"
    advanced = float(rows[-1]["x"]) - float(rows[0]["x"])
    commanded = command["v"][0] * (WALK_S - command["t"])
    assert advanced >= 0.4 * commanded, f"{advanced:.3f} m of {commanded:.3f} m commanded"
