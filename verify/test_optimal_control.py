"""pytest: the kernels for optimal control (M^-1, forward dynamics, the RNEA
and forward-dynamics derivatives) of the built robot against Pinocchio
(``check_optimal.py``; ``VERIFY_OPTIMAL_STATES``, default 100 states with
contact forces and the same 100 without)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_optimal  # noqa: E402

STATES = int(os.environ.get("VERIFY_OPTIMAL_STATES", "100"))


def test_optimal_control_kernels_against_pinocchio():
    robot = check_optimal.select_robots([check_optimal.PAPER_ROBOT])[0]
    rows = check_optimal.check_robot(robot, STATES, check_optimal.DEFAULT_SEED)
    check_optimal.print_rows(rows)
    bad = check_optimal.failures(rows)
    assert not bad, "\n".join(map(str, bad))
