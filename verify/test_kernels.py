"""pytest entry point: ``pytest verify/``.

* ``test_references_agree[robot]`` - the CasADi derivation matches Pinocchio
  (needs no Rust).
* ``test_stance_is_stable[robot]`` - at the robot.toml stance, at rest, every
  edge moment L2 is positive (edge orientation as in the conventions).
* ``test_kernels[robot]`` - builds ``pushrec`` for the robot and checks
  ``pushrec kernels`` and ``--generic`` against both references; for a robot
  with ball feet (HyQ) it then runs the simulator's rolling-contact test
  (``sim/tests/rolling.rs``) for that robot while its build is current.

Environment: ``VERIFY_STATES`` (default 1000), ``VERIFY_SKIP_BUILD=1`` to use
the binaries already in target/verify-bin/.  Each robot builds in its own
target dir (``target/verify-robots/<name>``, see ``check_kernels.py``), which
``scripts/test`` has built beforehand, so here cargo finds it current.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_kernels  # noqa: E402

STATES = int(os.environ.get("VERIFY_STATES", "1000"))
BUILD = os.environ.get("VERIFY_SKIP_BUILD", "") not in ("1", "true", "yes")
ROBOTS = [r.name for r in check_kernels.select_robots(None)]


def _failures(rows):
    """Failed rows as readable lines (empty if all passed)."""
    return "\n".join(" ".join(check_kernels.row_cells(r)) for r in rows if not r.passed)


@pytest.mark.parametrize("robot", ROBOTS)
def test_references_agree(robot):
    model = check_kernels.select_robots([robot])[0]
    rows = check_kernels.check_references(model, STATES, check_kernels.DEFAULT_SEED)
    assert not _failures(rows), "\n" + _failures(rows)


@pytest.mark.parametrize("robot", ROBOTS)
def test_stance_is_stable(robot):
    model = check_kernels.select_robots([robot])[0]
    q, qd = check_kernels.stance_state(model)
    assert (check_kernels.PinModel(model).kernels(q, qd)["L2"] > 0).all()


@pytest.mark.parametrize("robot", ROBOTS)
def test_kernels(robot):
    model = check_kernels.select_robots([robot])[0]
    rows = check_kernels.check_robot(model, STATES, check_kernels.DEFAULT_SEED, BUILD)
    check_kernels.print_table(rows)
    assert not _failures(rows), "\n" + _failures(rows)
    if BUILD and any(model.foot_radii):
        failure = check_kernels.run_rolling_sim_test(model)
        assert not failure, failure
