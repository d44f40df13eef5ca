"""The optimal-control bindings (`mass_matrix_inverse`, `forward_dynamics`,
`rnea_derivatives`, `forward_dynamics_derivatives` and the batched forms)
against Pinocchio, with check_optimal.py's reference (composite root, our
coordinates): M⁻¹, q̈ and τ to 1e-9 relative; the derivatives against five-point
differences of Pinocchio's rnea / aba to 1e-6; the batch equal to the single
calls bit for bit, and bad shapes raise."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import pushrec

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from check_optimal import Reference, inputs_for  # noqa: E402
from model_pin import PinModel  # noqa: E402
from robot_toml import default_robot_tomls, load_robot  # noqa: E402

N = 12
ROBOT = next(load_robot(t) for t in default_robot_tomls() if t.parent.name == pushrec.robot()["name"])


@pytest.fixture(scope="module")
def cases():
    pm = PinModel(ROBOT)
    ref = Reference(pm)
    inputs = inputs_for(ROBOT, pm, N, 4242)
    return inputs, [ref.state(x[:18], x[18:36], x[36:54], x[54:66], x[66:78]) for x in inputs]


def rel(have, want):
    return np.abs(np.asarray(have).reshape(-1) - want).max() / max(np.abs(want).max(), 1e-300)


def test_against_pinocchio(cases):
    inputs, refs = cases
    worst: dict[str, float] = {}
    for x, r in zip(inputs, refs):
        q, qd, qdd, tau, f = x[:18], x[18:36], x[36:54], x[54:66], x[66:78]
        got = {"Minv": pushrec.mass_matrix_inverse(q), "fd": pushrec.forward_dynamics(q, qd, tau, f)}
        got.update(pushrec.rnea_derivatives(q, qd, qdd))
        fd = pushrec.forward_dynamics_derivatives(q, qd, tau, f)
        got.update({"qdd": fd["qdd"], "dqdd_dq": fd["dqdd_dq"], "dqdd_dqd": fd["dqdd_dqd"],
                    "dqdd_dtau": fd["dqdd_dtau"], "dqdd_dF": fd["dqdd_dforces"]})
        for name, want in r.items():
            if name.endswith("legs"):
                continue
            worst[name] = max(worst.get(name, 0.0), rel(got[name], want))
    print(worst)
    for name, e in worst.items():
        tol = 1e-9 if name in ("Minv", "fd", "qdd", "tau", "dqdd_dtau", "dqdd_dF") else 1e-6
        assert e <= tol, (name, e)


def test_batch_equals_single_calls(cases):
    inputs, _ = cases
    q, qd, tau, f = (np.ascontiguousarray(inputs[:, a:b]) for a, b in ((0, 18), (18, 36), (54, 66), (66, 78)))
    qdd = pushrec.forward_dynamics_batch(q, qd, tau, f)
    d = pushrec.forward_dynamics_derivatives_batch(q, qd, tau, f)
    assert qdd.shape == (len(q), 18) and d["dqdd_dq"].shape == (len(q), 18, 18)
    assert d["dqdd_dtau"].shape == (len(q), 18, 12)
    for i in range(len(q)):
        assert np.array_equal(qdd[i], pushrec.forward_dynamics(q[i], qd[i], tau[i], f[i]))
        single = pushrec.forward_dynamics_derivatives(q[i], qd[i], tau[i], f[i])
        for key, value in single.items():
            assert np.array_equal(d[key][i], value), key


def test_bad_input_raises():
    q, v = np.zeros(18), np.zeros(18)
    with pytest.raises(ValueError, match='"tau" must have 12 numbers'):
        pushrec.forward_dynamics(q, v, np.zeros(11), np.zeros(12))
    with pytest.raises(TypeError):
        pushrec.mass_matrix_inverse(np.zeros(18, dtype=np.float32))
    with pytest.raises(ValueError, match="rows"):
        pushrec.forward_dynamics_batch(np.zeros((3, 18)), np.zeros((2, 18)), np.zeros((3, 12)), np.zeros((3, 12)))
    bad = q.copy()
    bad[4] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        pushrec.rnea_derivatives(bad, v, v)
