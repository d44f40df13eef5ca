"""envelope.py's judge on real MuJoCo runs of the quick sweep's pushes: no push
survives under both criteria with the feet still, the largest push of the
bisection range fails under both, and the longest unloaded stretch is counted
per foot in consecutive ticks."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest

import common
import envelope

pytestmark = pytest.mark.usefixtures("pushrec_binary")

PLAN = envelope.load_plan(common.REPO / "sweeps" / "quick.toml")
OPTIMAL = next(v for v in PLAN["variants"] if v["name"] == "optimal")


def test_the_bisection_brackets_the_threshold_within_the_tolerance():
    tried = []

    def fails(force):
        tried.append(force)
        return "fall" if force > 437.0 else None

    lo, hi, failure = common.largest_survived(fails, 0.0, 1200.0, 20.0)
    assert lo <= 437.0 < hi and hi - lo <= 20.0 and failure == "fall"
    assert tried[0] == 0.0 and len(tried) == 1 + 6            # lower, then halvings of 1200 down to 18.75
    assert common.largest_survived(lambda f: "slide", 10.0, 1200.0, 20.0) == (0.0, 10.0, "slide")
    lo, hi, failure = common.largest_survived(lambda f: None, 0.0, 1200.0, 20.0)
    assert (lo, failure) == (1200.0, "") and np.isnan(hi)      # the upper end survives too


def test_longest_run_counts_consecutive_ticks_per_foot():
    flags = np.zeros((10, 4), bool)
    flags[[1, 2, 3, 6], 0] = True      # 3 in a row on foot 0
    flags[[4, 5], 1] = True            # 2 on foot 1, overlapping nothing
    flags[[3, 4], 2] = True            # rows 3-4 unloaded across feet 0 and 2 do not join
    assert envelope.longest_run(flags) == 3
    assert envelope.longest_run(np.zeros((5, 4), bool)) == 0


@pytest.mark.parametrize("lift_off_fails", [True, False])
def test_no_push_survives_and_the_largest_fails(lift_off_fails):
    tmp = Path(tempfile.mkdtemp(prefix="pushrec_envtest_"))
    lower, upper = float(PLAN["bisection"]["lower"]), float(PLAN["bisection"]["upper"])
    calm = envelope.job_scenario(PLAN, OPTIMAL, 45.0, 0.1, lower)
    assert calm["duration"] == pytest.approx(0.5 + 0.1 + 3.0)
    failure, info = envelope.attempt(PLAN, calm, tmp, lift_off_fails)
    assert failure is None, f"no push failed by {failure} ({info})"
    assert info["max_slide_mm"] < 0.5 and info["unloaded_s"] == 0.0
    failure, info = envelope.attempt(PLAN, envelope.job_scenario(PLAN, OPTIMAL, 45.0, 0.1, upper), tmp, lift_off_fails)
    assert failure in ({"lift-off", "fall", "slide"} if lift_off_fails else {"fall", "slide"}), (failure, info)
