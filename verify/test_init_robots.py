"""pytest: ``pushrec robot init`` on the verified robots' URDFs and on an
example-robot-data quadruped the project does not ship (Go1).

* ``test_init_gives_the_shipped_legs[robot]`` - legs, joints and feet equal
  the shipped robot.toml's, in the same order.
* ``test_init_stance_by_pinocchio[robot]`` - Pinocchio's forward kinematics at
  init's stance: the contact points level, straight under the HFE joints, the
  joints within their URDF limits, the leg Jacobians far from singular and
  every edge moment positive.
* ``test_init_refuses[case]`` - a URDF init cannot use exits 1 naming what is wrong.
* ``test_unshipped_robot_in_the_loop`` - Go1 built from init's robot.toml: its
  kernels against Pinocchio, standing 2 s within 1 mm, the flat push recovered.

Go1 builds in its own target dir (``target/verify-robots/init_go1``, from a
copy of init's robot.toml there, so the build is current from run to run);
``VERIFY_SKIP_BUILD=1`` reuses ``target/verify-bin/pushrec-init_go1``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_kernels  # noqa: E402
import init_robots  # noqa: E402
from robot_toml import example_robot_data_dir  # noqa: E402

STATES = int(os.environ.get("VERIFY_STATES", "1000"))
BUILD = os.environ.get("VERIFY_SKIP_BUILD", "") not in ("1", "true", "yes")
VERIFIED = [r.name for r in check_kernels.select_robots(None)]


def verified(name: str):
    return check_kernels.select_robots([name])[0]


def init_urdf(name: str, urdf: Path, tmp_path: Path):
    return init_robots.run_init(init_robots.default_binary(), urdf, tmp_path / f"init_{name}")


@pytest.mark.parametrize("robot", VERIFIED)
def test_init_gives_the_shipped_legs(robot, tmp_path):
    shipped = verified(robot)
    made, _ = init_urdf(robot, shipped.urdf_path, tmp_path)
    assert [leg.name for leg in made.legs] == [leg.name for leg in shipped.legs]
    assert made.joint_names == shipped.joint_names
    assert made.foot_names == shipped.foot_names
    assert made.foot_radii == shipped.foot_radii


@pytest.mark.parametrize("robot", VERIFIED + list(init_robots.UNSHIPPED))
def test_init_stance_by_pinocchio(robot, tmp_path):
    urdf = verified(robot).urdf_path if robot in VERIFIED else init_robots.unshipped_urdf(robot)
    made, printed = init_urdf(robot, urdf, tmp_path)
    facts = init_robots.stance_facts(made)
    height = float(next(line.split()[1] for line in printed.splitlines() if line.startswith("height:")))
    assert abs(facts["height"] - height) < 1e-5, (facts, printed)
    assert facts["level"] < 1e-5 and facts["under_hips"] < 1e-5, facts
    assert facts["within_limits"], facts
    assert max(facts["condition"]) < init_robots.MAX_CONDITION, facts
    assert facts["min_edge_moment"] > 0, facts


@pytest.mark.parametrize("case", sorted(init_robots.REFUSED))
def test_init_refuses(case, tmp_path):
    rel, element, problem = init_robots.REFUSED[case]
    proc = init_robots.init(init_robots.default_binary(), example_robot_data_dir() / rel, tmp_path)
    assert proc.returncode == 1, proc.stdout
    assert f"{element}: " in proc.stderr and problem in proc.stderr, proc.stderr
    assert not (tmp_path / "robot.toml").exists()


def test_unshipped_robot_in_the_loop(tmp_path):
    made, _ = init_urdf("go1", init_robots.unshipped_urdf("go1"), tmp_path)
    binary = check_kernels.binary_path(made)
    if BUILD or not binary.exists():
        error = check_kernels.build_binary(made)
        assert not error, error
    assert init_robots.kernel_errors(binary, made, STATES) <= check_kernels.TOL
    loop = init_robots.loop_facts(binary, made, tmp_path)
    stand, push = loop["stand"], loop["flat"]
    assert stand["robot"] == "go1"
    assert abs(stand["start_height"] - loop["stance_height"]) < 1e-6, "the binary has another stance"
    assert stand["ended_early"] is None and stand["drift"] < init_robots.STAND_TOLERANCE, stand
    assert push["ended_early"] is None and push["recovery_time"] is not None, push
    assert push["fallback_ticks"] == 0 and push["cone_ticks"] == 0, push
