"""Stance sets from Python (issue 23): `kernels(stance=)` and `kernels_batch(stance=)` equal
`pushrec kernels` with `"stance"` on all seven sets, bad sets raise ValueError with the
command line's words, and `Controller.tick(stance=, swing_targets=)` lifts a foot (three
feet: finite torques within the limits, the swing leg's differing from four feet's) or
refuses two feet for the paper law with the controller's message, and balances them with the optimal law."""

from __future__ import annotations

import json

import numpy as np
import pytest

import pushrec
from helpers import SCENARIOS, cli_error, cli_kernels, random_states, served

ROBOT = pushrec.robot()
Q0 = np.concatenate([[0, 0, 0.4, 0, 0, 0], ROBOT["stance"]])
ZERO = np.zeros(18)

#: The stance sets of the conventions: all four, the four three-foot sets, the two diagonals.
SETS = ["1234", "123", "124", "134", "234", "13", "24"]
EDGES = {"1234": ["41", "34", "23", "12"], "123": ["31", "23", "12"], "124": ["41", "24", "12"],
         "134": ["41", "34", "13"], "234": ["42", "34", "23"], "13": ["31", "13"], "24": ["42", "24"]}


def feet_of(written: str) -> list[bool]:
    return [str(leg) in written for leg in (1, 2, 3, 4)]


def shapes(written: str) -> dict[str, tuple]:
    dim, m = 6 + 3 * (4 - len(written)), len(written)
    return {"S": (18, dim), "c": (18,), "L1": (m, dim), "L2": (m,)}


@pytest.mark.parametrize("written", SETS)
def test_kernels_with_stance_equal_cli(written):
    q, qd = random_states(ROBOT, 60, seed=23)
    reference = cli_kernels(q, qd, stance=feet_of(written))
    assert reference[0]["stance"] == written and reference[0]["edges"] == EDGES[written]
    worst = 0.0
    for i, ref in enumerate(reference):
        ours = pushrec.kernels(q[i], qd[i], stance=feet_of(written))
        assert sorted(ours) == sorted(pushrec.KERNEL_KEYS)
        for key, shape in shapes(written).items():
            assert ours[key].shape == shape, key
        for key in pushrec.KERNEL_KEYS:
            want = ref[key]
            assert ours[key].size == want.size, key
            worst = max(worst, float(np.max(np.abs(ours[key].reshape(want.shape) - want)
                                            / np.maximum(1.0, np.abs(want)), initial=0.0)))
        # The written form and a bool array give the same set.
        for other in (written, np.array(feet_of(written))):
            again = pushrec.kernels(q[i], qd[i], stance=other)
            for key in pushrec.KERNEL_KEYS:
                np.testing.assert_array_equal(again[key], ours[key])
    print(f"{written}: worst relative difference to `pushrec kernels`: {worst:.1e}")
    assert worst <= 1e-15


def test_four_feet_equal_no_stance():
    q, qd = random_states(ROBOT, 40, seed=5)
    for i in range(len(q)):
        plain, four = pushrec.kernels(q[i], qd[i]), pushrec.kernels(q[i], qd[i], stance=[True] * 4)
        for key in pushrec.KERNEL_KEYS:
            np.testing.assert_array_equal(four[key], plain[key])


@pytest.mark.parametrize("written", SETS)
def test_batch_with_stance_equals_single_calls(written):
    q, qd = random_states(ROBOT, 150, seed=7)
    batch = pushrec.kernels_batch(q, qd, stance=feet_of(written))
    for i in range(len(q)):
        single = pushrec.kernels(q[i], qd[i], stance=feet_of(written))
        for key, value in single.items():
            assert batch[key].shape == (len(q),) + value.shape
            np.testing.assert_array_equal(batch[key][i], value)
    out = {key: np.full_like(value, np.nan) for key, value in batch.items()}
    assert pushrec.kernels_batch(q, qd, out=out, stance=written) is out
    for key, value in batch.items():
        np.testing.assert_array_equal(out[key], value)


def test_out_with_stance():
    single = pushrec.kernels(Q0, ZERO, stance="123")
    out = {key: np.full(value.shape, np.nan) for key, value in single.items()}
    assert pushrec.kernels(Q0, ZERO, out=out, stance="123") is out
    for key, value in single.items():
        np.testing.assert_array_equal(out[key], value)
    # An `out` dict of the old keys (no "c") still works.
    old = {key: np.zeros(value.shape) for key, value in pushrec.kernels(Q0, ZERO).items() if key != "c"}
    pushrec.kernels(Q0, ZERO, out=old)
    np.testing.assert_array_equal(old["S"], pushrec.kernels(Q0, ZERO)["S"])


def four_foot_out():
    return {key: np.zeros(value.shape) for key, value in pushrec.kernels(Q0, ZERO).items()}


BAD_STANCE = {
    "three bools": (lambda: pushrec.kernels(Q0, ZERO, stance=[True] * 3),
                    '"stance" must have 4 booleans (leg order LF, LH, RH, RF), found 3'),
    "ints": (lambda: pushrec.kernels(Q0, ZERO, stance=[1, 1, 1, 0]), '"stance"[0] must be a bool, found int'),
    "one foot": (lambda: pushrec.kernels(Q0, ZERO, stance=[False, False, True, False]),
                 '"stance": a stance set needs at least two feet on the ground, this one has 1'),
    "no foot": (lambda: pushrec.kernels(Q0, ZERO, stance=[False] * 4),
                '"stance": a stance set needs at least two feet on the ground, this one has 0'),
    "written badly": (lambda: pushrec.kernels(Q0, ZERO, stance="125"), '"stance": `5` is not a stance set'),
    "a number": (lambda: pushrec.kernels(Q0, ZERO, stance=3), '"stance" must be 4 booleans'),
    "a set": (lambda: pushrec.kernels(Q0, ZERO, stance=set("LFRH")),
              '"stance" must be 4 booleans (leg order LF, LH, RH, RF) or a set like "123", found set'),
    "batch one foot": (lambda: pushrec.kernels_batch(np.tile(Q0, (2, 1)), np.zeros((2, 18)), stance="1"),
                       "at least two feet on the ground, this one has 1"),
    "out of four feet": (lambda: pushrec.kernels(Q0, ZERO, out=four_foot_out(), stance="123"),
                         '"out[\'S\']" must have shape (18, 9), found (18, 6)'),
    "batch out of four feet": (lambda: pushrec.kernels_batch(np.tile(Q0, (2, 1)), np.zeros((2, 18)),
                                                             out={k: np.zeros((2,) + v.shape)
                                                                  for k, v in four_foot_out().items()},
                                                             stance="13"),
                               '"out[\'S\']" must have shape (2, 18, 12), found (2, 18, 6)'),
}


@pytest.mark.parametrize("case", sorted(BAD_STANCE))
def test_bad_stance_raises(case):
    call, message = BAD_STANCE[case]
    with pytest.raises(ValueError) as info:
        call()
    assert message in str(info.value)


def test_stance_message_is_the_cli_s():
    """The refusal of too few feet is the one of `StanceSet::new`, as `pushrec kernels` words it."""
    line = json.dumps({"q": Q0.tolist(), "qd": ZERO.tolist(), "stance": [True, False, False, False]}) + "\n"
    with pytest.raises(ValueError) as info:
        pushrec.kernels(Q0, ZERO, stance=[True, False, False, False])
    assert cli_error(["kernels"], line) == f"line 1: {info.value}"


# ---- the controller ---------------------------------------------------------------------------

CASE_A = SCENARIOS / "case_a.toml"


def lift_targets(written: str, height: float = 0.05) -> np.ndarray:
    """Each foot's contact point at Q0, the swing feet's raised by `height` (world z)."""
    feet = pushrec.kernels(Q0, ZERO)["feet"].reshape(4, 3).copy()
    for leg in range(4):
        if str(leg + 1) not in written:
            feet[leg, 2] += height
    return feet


@pytest.mark.parametrize("written", ["123", "124", "134", "234"])
def test_three_feet_tick(written):
    limits = ROBOT["torque_limits"]
    tau4, d4 = pushrec.Controller(CASE_A).tick(Q0, ZERO)
    controller = pushrec.Controller(CASE_A)
    buffer = np.full(12, np.nan)
    tau, d = controller.tick(Q0, ZERO, stance=feet_of(written), swing_targets=lift_targets(written),
                             swing_velocities=np.zeros((4, 3)), swing_accelerations=np.zeros((4, 3)))
    assert d.error is None and d.fallback == "None", d
    assert np.isfinite(tau).all() and (np.abs(tau) <= limits + 1e-9).all()
    swing = [leg for leg in range(4) if str(leg + 1) not in written][0]
    joints = slice(3 * swing, 3 * swing + 3)
    print(f"{written}: swing leg {swing + 1} torques {tau[joints]} (four feet: {tau4[joints]})")
    assert np.max(np.abs(tau[joints] - tau4[joints])) > 1e-3
    assert d.stance == written and d.support_edges == EDGES[written]
    assert d.forces_predicted[swing].tolist() == [0.0, 0.0, 0.0]
    assert d.edge_moments[3] == 0.0 and d.min_edge_moment == d.edge_moments[:3].min()
    line = d.to_dict()
    assert line["ok"] and line["stance"] == written and line["support_edges"] == EDGES[written]
    assert line["min_edge_moment"] == d.min_edge_moment and line["edge_moments"] == d.edge_moments.tolist()
    # Into the caller's array: the same torques (a fresh controller, the same tick).
    again, _ = pushrec.Controller(CASE_A).tick(Q0, ZERO, out=buffer, stance=written,
                                               swing_targets=lift_targets(written))
    assert again is buffer
    np.testing.assert_array_equal(buffer, tau)


@pytest.mark.parametrize("written", ["123", "124", "134", "234", "24"])
def test_stance_ticks_equal_serve(written):
    """`tick(stance=, swing_targets=)` equals `serve` given the same `"stance"` and `"swing_target"`, line for line."""
    rng = np.random.default_rng(9)
    q, qd = Q0 + rng.normal(0.0, 0.003, (40, 18)), rng.normal(0.0, 0.05, (40, 18))
    targets = lift_targets(written)
    lines = [{"t": 0.001 * k, "q": a.tolist(), "qd": b.tolist(), "stance": feet_of(written),
              "swing_target": targets.ravel().tolist()} for k, (a, b) in enumerate(zip(q, qd))]
    answers = served(CASE_A, lines)
    assert len(answers) == len(q) and answers[0]["stance"] == written
    controller = pushrec.Controller(CASE_A)
    for k, reply in enumerate(answers):
        tau, d = controller.tick(q[k], qd[k], stance=written, swing_targets=targets)
        np.testing.assert_array_equal(tau, np.asarray(reply["tau"]))
        assert d.to_dict() == reply
        assert d.support_edges == reply["support_edges"] == EDGES[written]


def test_four_feet_default_and_explicit_agree():
    a, da = pushrec.Controller(CASE_A).tick(Q0, ZERO)
    b, db = pushrec.Controller(CASE_A).tick(Q0, ZERO, stance=[True] * 4, swing_targets=np.ones((4, 3)))
    np.testing.assert_array_equal(a, b)
    assert da.to_dict() == db.to_dict() and da.stance == "1234"


@pytest.mark.parametrize("written", ["13", "24"])
def test_two_feet_are_refused_by_the_paper_law(written):
    controller = pushrec.Controller(CASE_A)
    safe, _ = pushrec.Controller(CASE_A).tick(Q0, ZERO, stance="12", swing_targets=lift_targets("12"))
    tau, d = controller.tick(Q0, ZERO, stance=written, swing_targets=lift_targets(written))
    assert d.error == (f"stance set {written}: on two feet the controller needs the `optimal` torque law; "
                       "the `paper` and `consistent` laws need three or four feet down")
    assert d.fallback == "SafeTorques" and not d.to_dict()["ok"] and d.stance == written
    assert np.isfinite(tau).all()
    np.testing.assert_array_equal(tau, safe)


@pytest.mark.parametrize("written", ["13", "24"])
def test_two_feet_balance_with_the_optimal_law(written):
    """On a diagonal the optimal law's QP answers (no fallback): the swing feet
    carry nothing and the two stance feet the robot's weight, to the
    tipping about the line the robot starts on (a few percent at rest)."""
    controller = pushrec.Controller(CASE_A, law="optimal")
    tau, d = controller.tick(Q0, ZERO, stance=written, swing_targets=lift_targets(written))
    assert d.error is None and d.fallback == "None" and d.stance == written, d.to_dict()
    forces = np.asarray(d.forces_predicted)
    swing = [leg for leg in range(4) if str(leg + 1) not in written]
    np.testing.assert_array_equal(forces[swing], 0.0)
    weight = pushrec.Controller(CASE_A, law="optimal").tick(Q0, ZERO)[1]
    standing = np.asarray(weight.forces_predicted)[:, 2].sum()
    assert abs(forces[:, 2].sum() - standing) < 0.1 * standing
    assert np.isfinite(tau).all()


def bad_tick_calls():
    controller = pushrec.Controller(CASE_A)
    targets = lift_targets("123")
    nan_target = targets.copy()
    nan_target[3, 2] = np.nan
    return {
        "no targets": (lambda: controller.tick(Q0, ZERO, stance="123"), ValueError,
                       '"swing_targets" (4, 3) is needed when a foot is in the air (stance 123)'),
        "flat targets": (lambda: controller.tick(Q0, ZERO, stance="123", swing_targets=targets.ravel()), ValueError,
                         '"swing_targets" must have shape (4, 3), found (12,)'),
        "NaN target": (lambda: controller.tick(Q0, ZERO, stance="123", swing_targets=nan_target), ValueError,
                       '"swing_targets"[3, 2] is not finite'),
        "velocity shape": (lambda: controller.tick(Q0, ZERO, stance="123", swing_targets=targets,
                                                   swing_velocities=np.zeros((3, 4))), ValueError,
                           '"swing_velocities" must have shape (4, 3), found (3, 4)'),
        "acceleration dtype": (lambda: controller.tick(Q0, ZERO, stance="123", swing_targets=targets,
                                                       swing_accelerations=np.zeros((4, 3), np.float32)), TypeError,
                               '"swing_accelerations" must be a float64 array'),
        "one foot": (lambda: controller.tick(Q0, ZERO, stance=[True, False, False, False]), ValueError,
                     '"stance": a stance set needs at least two feet on the ground, this one has 1'),
        "five bools": (lambda: controller.tick(Q0, ZERO, stance=[True] * 5), ValueError,
                       '"stance" must have 4 booleans'),
    }


@pytest.mark.parametrize("case", sorted(bad_tick_calls()))
def test_bad_tick_input_raises(case):
    call, exception, message = bad_tick_calls()[case]
    with pytest.raises(exception) as info:
        call()
    assert message in str(info.value)


def test_refused_stance_leaves_the_controller_untouched():
    fresh, used = pushrec.Controller(CASE_A), pushrec.Controller(CASE_A)
    with pytest.raises(ValueError):
        used.tick(Q0 + 0.01, ZERO, stance="123")
    assert used.held_target is None
    np.testing.assert_array_equal(fresh.tick(Q0, ZERO)[0], used.tick(Q0, ZERO)[0])
