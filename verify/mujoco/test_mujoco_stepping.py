"""Stepping in MuJoCo (issue 24): a diagonal push at 1.5× our simulator's
standing limit (45°, 333 N for 0.1 s) fails the standing robot and the
stepping robot recovers from it, on the paper's robot's own (point) feet,
with `pushrec.Controller` running the scenario's `[stepping]` from MuJoCo's
contacts (see stepping.py; ~10 s)."""

from __future__ import annotations

import stepping


def test_a_diagonal_push_beyond_the_standing_limit_is_stepped_out_of():
    force = 1.5 * stepping.OUR_STANDING[45.0]
    standing = stepping.run_push(stepping.push_scenario(45.0, force, stepping=False))
    print(standing.summary())
    assert standing.failure is not None, "the standing robot should not survive 1.5× its limit"
    stepped = stepping.run_push(stepping.push_scenario(45.0, force, stepping=True))
    print(stepped.summary())
    assert stepped.survived, stepped.why
    assert stepped.steps >= 1 and stepped.footholds
    # Every foothold is on the ground (the plane through the stepping foot, which MuJoCo's
    # contact presses a few µm in), and the robot stands still on four feet at the end.
    assert all(abs(at[2]) < 1e-3 for _, _, at in stepped.footholds), stepped.footholds
    assert stepped.max_slide < stepping.SLIDE_LIMIT
