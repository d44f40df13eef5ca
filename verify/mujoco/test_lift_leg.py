"""`lift_leg` (issue 23) in MuJoCo, `paper` law, the full 6 s episode through
`pushrec serve --stdio` with MuJoCo's contacts as `"contact"`: RF lifts, is held
at its target height, the robot is pushed, RF touches down and the robot
settles (the MuJoCo acceptance of issue 23, see lift_leg.py)."""

from __future__ import annotations

import pytest

import common
from lift_leg import BASE_TOL, SLIDE_TOL, SWING_TOL, run_lift

pytestmark = pytest.mark.usefixtures("pushrec_binary")


def test_lift_leg_paper_in_mujoco():
    r = run_lift(common.SCENARIOS / "lift_leg.toml", law="paper")
    f = r.figures
    print({k: f[k] for k in ("base_err_end", "angle_err_end", "swing_err_held", "slide_max",
                             "touch_down", "fric_max")}, f"{r.wall:.1f} s")
    assert r.fell is None and r.not_ok == 0
    assert f["stance_sets"] == ["123", "1234"]
    # RF leaves the ground at lift_start and lands while it is being lowered (3.0 s + 0.5 s).
    t_up = next(t for t, s in zip(r.col("t"), r.stance) if s == "123")
    assert abs(t_up - 1.3) < 0.01
    assert f["touch_down"] is not None and 3.0 < f["touch_down"] < 3.5
    assert f["swing_err_held"] < SWING_TOL
    assert f["base_err_end"] < BASE_TOL and f["angle_err_end"] < 0.02
    assert f["slide_max"] < SLIDE_TOL
    assert max(f["fric_max"].values()) < 1.0            # no stance foot at the cone (but RF's landing tick)
    assert sum(f["unloaded_ticks"].values()) == 0
    assert r.accepted
