"""Checks of verify/stepping_budget.py's pieces against closed forms and Newton's law."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import stepping_budget as sb

PAPER = Path(__file__).resolve().parents[1] / "robots" / "starleth18" / "robot.toml"


def test_the_impulse_bound_at_a_constant_deceleration_is_the_closed_form():
    mass, a, travel = 50.0, 4.0, 0.14  # the deceleration on a 1 cm grid over 0.14 m
    # ½(F/m − a)T² + ((F/m − a)T)²/(2a) = travel, solved for e = F/m − a.
    T = sb.PUSH_DURATION
    e = (-(0.5 * T * T) + math.sqrt((0.5 * T * T) ** 2 + 4 * (T * T / (2 * a)) * travel)) / (2 * T * T / (2 * a))
    expected = mass * (e + a) * T
    got = sb.impulse_bound(mass, np.full(15, a), 0.01)
    assert got == pytest.approx(expected, rel=2e-3)


@pytest.fixture(scope="module")
def budget() -> sb.Budget:
    return sb.Budget(PAPER, mu=0.5)


def test_the_deceleration_obeys_newton_on_the_whole_robot(budget):
    """Pinocchio's centre-of-mass acceleration for the LP's q̈ times the mass is
    the LP's contact forces plus gravity, and no more than friction allows."""
    u = np.array([1.0, 0.0, 0.0])
    a, f, _ = budget.solve(budget.q0, u, (True,) * 4)
    k = budget.pm.kernels(budget.q0, np.zeros(18))
    S, _ = sb.stance_map(k["J"].reshape(4, 3, 18), k["Jdot_qd"].reshape(4, 3))
    beta = np.zeros(6)
    beta[:3] = -a * u
    model, data = budget.pm.model, budget.pm.data
    pin.centerOfMass(model, data, budget.pm.to_pin(budget.q0), np.zeros(18), budget.pm.to_pin(S @ beta))
    total = f.reshape(4, 3).sum(axis=0)
    weight = np.array([0.0, 0.0, -9.81]) * budget.mass
    assert budget.mass * data.acom[0] == pytest.approx(total + weight, abs=1e-6)
    assert abs(total[0]) <= budget.mu * total[2] + 1e-9
    assert a > 0


def test_a_leading_foot_lifted_leaves_no_deceleration_and_a_trailing_one_some(budget):
    """Pushed along +x the base stands on the diagonal of either triangle
    without a front foot: slowing it would need the centre of pressure off it."""
    u = np.array([1.0, 0.0, 0.0])
    without = lambda leg: tuple(l != leg for l in range(4))  # noqa: E731
    front = [budget.deceleration(budget.q0, u, without(l))[0] for l in (0, 3)]
    hind = [budget.deceleration(budget.q0, u, without(l))[0] for l in (1, 2)]
    assert max(front) < 1e-6
    assert min(hind) > 1.0


def test_the_time_to_the_end_of_travel_at_a_constant_deceleration_is_the_closed_form():
    mass, a, travel, force = 50.0, 4.0, 0.14, 800.0
    T, e = sb.PUSH_DURATION, force / mass - a
    s_push, v_push = 0.5 * e * T * T, e * T  # the push ends before the travel does
    # s_push + v_push τ − ½ a τ² = travel, τ after the push.
    tau = (v_push - math.sqrt(v_push ** 2 - 2 * a * (travel - s_push))) / a
    got = sb.end_of_travel_time(mass, np.full(15, a), 0.01, force * T)
    assert got == pytest.approx(T + tau, abs=2e-3)
    assert sb.end_of_travel_time(mass, np.full(15, a), 0.01, 0.5 * sb.impulse_bound(mass, np.full(15, a), 0.01)) == math.inf


def test_each_legs_travel_is_where_its_foot_leaves_the_reach_sphere(budget):
    """The base moved by s along u puts the hip at h + s u; the leg is `margin`
    short of full reach where |f − h − s u| = reach − margin."""
    margin, hips = 0.02, budget._hips(budget.q0)
    for deg in (0.0, 30.0, 90.0, 200.0):
        u = np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg)), 0.0])
        got = budget.leg_travels(budget.nominal, u, margin)
        for leg in range(4):
            d = budget.feet[leg] - hips[leg]
            r = budget.reach[leg] - margin
            expected = -(d @ u) + math.sqrt((d @ u) ** 2 - d @ d + r * r)
            assert got[leg] == pytest.approx(expected, abs=1.5e-3), (deg, leg)
