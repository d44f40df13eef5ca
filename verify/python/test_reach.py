"""Legs short of full extension, judged by Pinocchio: case A's push (paper
law) through `pushrec.simulate`, the hip-foot distance of every leg at every
tick from Pinocchio's forward kinematics of the logged `q` (the hip-pitch
joint's origin to the foot frame), its full extension from a dense scan of
the knee angle, and the knee's side from the sign of its bend there.

With the reach rows (case A as shipped) no leg comes within the margin of
full extension, no knee changes side and no tick falls back; without them
(the paper's QP as published) both hind knees go through straight, which is
what the rows are for. The log's own `leg_reach` column agrees with
Pinocchio's distances."""

from __future__ import annotations

import tomllib

import numpy as np
import pinocchio as pin
import pytest

import pushrec
from helpers import SCENARIOS

ROBOT = pushrec.robot()


class Legs:
    """Pinocchio's kinematics of the built robot's legs (fixed base: only the joints matter)."""

    def __init__(self):
        self.model = pin.buildModelFromUrdf(ROBOT["urdf"])
        self.data = self.model.createData()
        self.hips = [self.model.getJointId(leg["joints"][1]) for leg in ROBOT["legs"]]
        self.feet = [self.model.getFrameId(leg["foot"]) for leg in ROBOT["legs"]]
        self.index = [[self.model.joints[self.model.getJointId(j)].idx_q for j in leg["joints"]]
                      for leg in ROBOT["legs"]]

    def distances(self, joints: np.ndarray) -> np.ndarray:
        """Hip-foot distance of each leg (4, m) for the 12 joint angles."""
        q = pin.neutral(self.model)
        for l, idx in enumerate(self.index):
            q[idx] = joints[3 * l:3 * l + 3]
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([np.linalg.norm(self.data.oMf[f].translation - self.data.oMi[h].translation)
                         for h, f in zip(self.hips, self.feet)])

    def full_extension(self, leg: int) -> tuple[float, float]:
        """(knee angle, distance) of the leg's longest reach over a 0.1 mrad scan of the knee."""
        knees = np.linspace(-np.pi, np.pi, 62832)
        joints = np.zeros(12)
        best = (0.0, 0.0)
        for k in knees[::100]:
            joints[3 * leg + 2] = k
            best = max(best, (self.distances(joints)[leg], k))
        coarse = best[1]
        for k in np.linspace(coarse - 0.011, coarse + 0.011, 221):
            joints[3 * leg + 2] = k
            best = max(best, (self.distances(joints)[leg], k))
        return best[1], best[0]


@pytest.fixture(scope="module")
def legs():
    return Legs()


def run(reach_rows: bool) -> dict:
    scenario = tomllib.loads((SCENARIOS / "case_a.toml").read_text())
    scenario["duration"], scenario["snapshots"] = 2.5, []
    scenario["control"]["reach_rows"] = reach_rows
    if not reach_rows:
        scenario["control"]["max_leg_condition"] = float("inf")
    return pushrec.simulate(scenario, law="paper")


def knee_sides(legs: Legs, joints: np.ndarray) -> np.ndarray:
    """Sign of each knee's bend from straight (4)."""
    straight = np.array([legs.full_extension(l)[0] for l in range(4)])
    bend = (joints[:, [2, 5, 8, 11]] - straight + np.pi) % (2 * np.pi) - np.pi
    return np.sign(bend)


def test_with_reach_rows_no_leg_comes_within_the_margin_of_full_extension(legs):
    out = run(True)
    log, q = out["log"], out["log"]["q"]
    margin = tomllib.loads((SCENARIOS / "case_a.toml").read_text())["control"].get("reach_margin", 0.01)
    d = np.array([legs.distances(row[6:]) for row in q])
    d_max = np.array([legs.full_extension(l)[1] for l in range(4)])
    assert np.all(d <= d_max - margin + 1e-6), f"least shortfall {np.min(d_max - d, axis=0) * 1e3} mm"
    sides = knee_sides(legs, q[:, 6:])
    assert np.all(sides == sides[0]), "a knee changed the side it bends to"
    assert not log["fallback"].any(), "a tick fell back"
    assert np.allclose(log["leg_reach"], d / d_max, atol=1e-9), "the log's reach column is Pinocchio's"


def test_without_reach_rows_the_hind_knees_go_through_straight(legs):
    q = run(False)["log"]["q"]
    sides = knee_sides(legs, q[:, 6:])
    flipped = np.any(sides != sides[0], axis=0)
    assert list(flipped) == [False, True, True, False], f"knees that changed side: {flipped}"
