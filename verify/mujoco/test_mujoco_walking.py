"""Walking in MuJoCo (issue 25): the first 3.5 s of `walk_forward` (the paper's robot on its 1 mm ball
feet, 0.11 m/s from 0.5 s) through `pushrec.Controller` fed MuJoCo's contacts (see walking.py; ~2 s)."""

from __future__ import annotations

import tomllib

import walking

DURATION = 3.5


def test_the_first_steps_of_the_forward_walk_hold_their_feet():
    sc = tomllib.loads(walking.scenario_path("walk_forward").read_text())
    r = walking.walk(sc, duration=DURATION)
    print(r.summary())
    assert r.failure is None, r.why                     # no fall, no body near the ground
    assert r.body_contacts == 0 and r.min_clearance > walking.BODY_CLEARANCE
    assert r.not_ok == 0
    # The gait steps LH, LF, RH, RF, at least 4 steps completed.
    order = [walking.LEGS[leg] for _, leg in r.lift_offs]
    assert order[:4] == ["LH", "LF", "RH", "RF"], order
    assert r.steps >= 4, r.steps
    # Progress: at least 70 % of the commanded distance (0.11 m/s from the first command on, along x).
    commanded = sc["command"][0]["v"][0] * (DURATION - r.first_command)
    assert r.final[0] > 0.7 * commanded, (r.final[0], commanded)
    # Straight on: the base sways sideways over each support triangle (-4 .. +2.4 cm, as in our
    # simulator), but does not turn.
    assert abs(r.final[1]) < 0.06 and abs(r.final[5]) < 0.02, r.final
    # Every stance foot moves less than 5 mm in the ground plane between its touch-down and its lift-off.
    assert r.step_slides and len(r.step_slides) >= 4
    worst = max(r.step_slides, key=lambda s: s[2])
    assert r.max_slide < walking.SLIDE_LIMIT, f"{worst[3]} slid {worst[2] * 1e3:.2f} mm in the step at {worst[0]:.2f} s"
    # and its material contact point slips less than that (the 1 mm spheres roll a little besides).
    assert r.max_slip < walking.SLIDE_LIMIT, f"slip {r.max_slip * 1e3:.2f} mm"
