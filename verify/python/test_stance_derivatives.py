"""`pushrec.stance_map_derivatives` (all four feet held) against central
differences of `pushrec.kernels`' own S and c (no Pinocchio): q̈ = S β̈ + c
to 1e-12, ∂(S β̈ + c)/∂q and ∂c/∂q̇ to 1e-6 of the largest entry, on random
states around the stance with random ground normals, every leg's contact
Jacobian of condition number at most 100; the batched form equal to the
single calls (level ground) bit for bit; and bad shapes raise."""

from __future__ import annotations

import numpy as np
import pytest

import pushrec

N = 40


def states(n: int, seed: int = 26):
    rng = np.random.default_rng(seed)
    stance = np.asarray(pushrec.robot()["stance"])
    out = []
    while len(out) < n:
        q = np.concatenate([rng.uniform(-0.2, 0.2, 3) + [0, 0, 0.4], rng.uniform(-0.5, 0.5, 3),
                            stance + rng.uniform(-0.6, 0.6, 12)])
        qd = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-10, 10, 15)])
        betadd = rng.uniform(-20, 20, 6)
        tilt = rng.uniform(-0.5, 0.5, (4, 2))
        normals = np.column_stack([tilt, np.ones(4)])
        normals = (normals / np.linalg.norm(normals, axis=1, keepdims=True)).reshape(-1)
        j = pushrec.kernels(q, qd, normals)["J"]
        if max(np.linalg.cond(j[3 * l:3 * l + 3, 6 + 3 * l:9 + 3 * l]) for l in range(4)) <= 100:
            out.append((q, qd, betadd, normals))
    return out


def stance_qdd(q, qd, betadd, normals):
    k = pushrec.kernels(q, qd, normals)
    return k["S"] @ betadd + k["c"]


def rel(have, want):
    return np.abs(have - want).max() / max(np.abs(want).max(), 1e-300)


def test_against_finite_differences_of_the_stance_map():
    worst = {"qdd": 0.0, "dqdd_dq": 0.0, "dc_dqd": 0.0}
    for q, qd, betadd, normals in states(N):
        d = pushrec.stance_map_derivatives(q, qd, betadd, normals)
        assert set(d) == {"qdd", "dqdd_dq", "dc_dqd"}
        assert d["dqdd_dq"].shape == (18, 18) and d["dc_dqd"].shape == (18, 18)
        worst["qdd"] = max(worst["qdd"], rel(d["qdd"], stance_qdd(q, qd, betadd, normals)))
        hq, hqd = 1e-6, 1e-3  # c is quadratic in q̇: the central difference is exact but for rounding
        num_q, num_qd = np.empty((18, 18)), np.empty((18, 18))
        for j in range(18):
            e = np.zeros(18)
            e[j] = 1.0
            num_q[:, j] = (stance_qdd(q + hq * e, qd, betadd, normals)
                           - stance_qdd(q - hq * e, qd, betadd, normals)) / (2 * hq)
            num_qd[:, j] = (stance_qdd(q, qd + hqd * e, betadd, normals)
                            - stance_qdd(q, qd - hqd * e, betadd, normals)) / (2 * hqd)
        worst["dqdd_dq"] = max(worst["dqdd_dq"], rel(d["dqdd_dq"], num_q))
        worst["dc_dqd"] = max(worst["dc_dqd"], rel(d["dc_dqd"], num_qd))
    print(worst)
    assert worst["qdd"] <= 1e-12, worst
    assert worst["dqdd_dq"] <= 1e-6 and worst["dc_dqd"] <= 1e-6, worst


def test_bad_input_raises():
    q, v = np.zeros(18), np.zeros(18)
    with pytest.raises(ValueError, match='"betadd" must have 6 numbers'):
        pushrec.stance_map_derivatives(q, v, np.zeros(5))
    with pytest.raises(TypeError):
        pushrec.stance_map_derivatives(q, v, np.zeros(6, dtype=np.float32))


def test_batch_equals_single_calls_on_level_ground():
    rows = states(24, seed=7)
    q, qd, betadd = (np.ascontiguousarray([r[k] for r in rows]) for k in range(3))
    d = pushrec.stance_map_derivatives_batch(q, qd, betadd)
    assert {k: v.shape for k, v in d.items()} == {"qdd": (24, 18), "dqdd_dq": (24, 18, 18), "dc_dqd": (24, 18, 18)}
    for i in range(len(q)):
        single = pushrec.stance_map_derivatives(q[i], qd[i], betadd[i])
        for key, value in single.items():
            assert np.array_equal(d[key][i], value), key
    with pytest.raises(ValueError, match="rows"):
        pushrec.stance_map_derivatives_batch(q, qd[:3], betadd)
    with pytest.raises(ValueError, match='"betadd"'):
        pushrec.stance_map_derivatives_batch(q, qd, np.zeros((24, 5)))
