"""pytest: the stance-set rows of ``pushrec kernels`` (``"stance"`` per line:
S_P, c_P, L1_P, L2_P and the support edges) for every set of two or more feet,
against Pinocchio, CasADi and the whole-body Newton-Euler identity
(``verify/check_stance_sets.py``).

* ``test_stance_sets[starleth18]`` - the paper's robot, whose binary
  ``test_kernels[starleth18]`` has just built (``check_kernels.find_binary``;
  built here only if missing or from before stance sets, unless
  ``VERIFY_SKIP_BUILD=1``).
* ``VERIFY_STANCE_ALL_ROBOTS=1`` adds anymal_b, hyq and solo12 (one build each
  if their binaries are missing); so does
  ``.venv/bin/python verify/check_stance_sets.py --robots all``.

Environment: ``VERIFY_STANCE_STATES`` (default 200) random states per robot.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_kernels  # noqa: E402
import check_stance_sets  # noqa: E402

STATES = int(os.environ.get("VERIFY_STANCE_STATES", str(check_stance_sets.DEFAULT_STATES)))
BUILD = "never" if os.environ.get("VERIFY_SKIP_BUILD", "") in ("1", "true", "yes") else "missing"
ALL_ROBOTS = os.environ.get("VERIFY_STANCE_ALL_ROBOTS", "") in ("1", "true", "yes")
ROBOTS = [r.name for r in check_kernels.select_robots(None)
          if ALL_ROBOTS or r.name == check_kernels.PAPER_ROBOT]


@pytest.mark.parametrize("robot", ROBOTS)
def test_stance_sets(robot):
    model = check_kernels.select_robots([robot])[0]
    rows = check_stance_sets.check_robot(model, STATES, check_stance_sets.STANCE_SEED,
                                         check_stance_sets.STANCE_SETS, BUILD)
    check_stance_sets.print_summary(rows)
    failures = "\n".join(" ".join(check_kernels.row_cells(r)) for r in rows if not r.passed)
    assert not failures, "\n" + failures
