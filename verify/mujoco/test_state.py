"""The MuJoCo scene and state mapping against the project's kernels.

* q, qd -> qpos, qvel -> q, qd round trip;
* foot positions, foot velocities J.qd, the foot Jacobian, the mass matrix and
  gravity vector from MuJoCo (converted to the project's coordinates) against
  `pushrec kernels` at random states;
* a standing robot holding the nominal stance (feed-forward holding torques
  from the kernels plus a joint PD) keeps its feet still (< 0.5 mm over 2 s) on
  flat, inclined and soft ground.

Run: .venv/bin/python -m pytest verify/mujoco/test_state.py -q
"""

from __future__ import annotations

import numpy as np
import pytest
import mujoco

import common  # noqa: F401  (sets sys.path)
from common import kernels
from scene import Terrain, build_scene, initial_state
from state import euler_rate_matrix, from_q, rot_zyx, to_q, foot_positions, foot_velocities

needs_pushrec = pytest.mark.usefixtures("pushrec_binary")


def random_states(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = np.zeros(18)
        q[:3] = rng.uniform(-0.5, 0.5, 3) + [0, 0, 0.4]
        q[3:6] = rng.uniform(-0.6, 0.6, 3) * [1, 1, 3]
        q[6:] = rng.uniform(-0.7, 0.7, 12)
        qd = rng.uniform(-2.0, 2.0, 18)
        out.append((q, qd))
    return out


def velocity_map(scene, q: np.ndarray) -> np.ndarray:
    """T (nv x 18) with qvel = T qd."""
    m = scene.model
    T = np.zeros((m.nv, 18))
    T[:3, :3] = np.eye(3)
    T[3:6, 3:6] = rot_zyx(*q[3:6]).T @ euler_rate_matrix(q[4], q[5])
    for i, d in enumerate(scene.joint_dof):
        T[d, 6 + i] = 1.0
    return T


def mujoco_terms(scene, q, qd):
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = from_q(q, qd, scene.joint_qpos, m, scene.joint_dof)
    mujoco.mj_forward(m, d)
    feet = foot_positions(m, d, scene.foot_sites)
    vel = foot_velocities(m, d, scene.foot_sites)
    T = velocity_map(scene, q)
    J = np.zeros((12, m.nv))
    jacp = np.zeros((3, m.nv))
    for k, s in enumerate(scene.foot_sites):
        mujoco.mj_jacSite(m, d, jacp, None, int(s))
        J[3 * k:3 * k + 3] = jacp
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    d0 = mujoco.MjData(m)
    d0.qpos[:] = d.qpos
    mujoco.mj_forward(m, d0)
    return feet, vel, J @ T, T.T @ M @ T, T.T @ d0.qfrc_bias


@pytest.fixture(scope="module")
def flat():
    return build_scene(Terrain(kind="flat"))


def test_roundtrip(flat):
    worst = 0.0
    for q, qd in random_states(200):
        qpos, qvel = from_q(q, qd, flat.joint_qpos, flat.model, flat.joint_dof)
        q2, qd2 = to_q(qpos, qvel, flat.joint_qpos, flat.joint_dof)
        worst = max(worst, np.abs(q2 - q).max(), np.abs(qd2 - qd).max())
    print(f"round trip max error {worst:.2e}")
    assert worst < 1e-13


@needs_pushrec
def test_kinematics_and_dynamics_match_kernels(flat):
    states = random_states(100)
    ours = kernels(states)
    err = dict(feet=0.0, vel=0.0, J=0.0, M=0.0, G=0.0)
    for (q, qd), k in zip(states, ours):
        feet, vel, J, M, G = mujoco_terms(flat, q, qd)
        Jk = np.array(k["J"])
        err["feet"] = max(err["feet"], np.abs(feet - np.array(k["feet"])).max())
        err["vel"] = max(err["vel"], np.abs(vel - Jk @ qd).max())
        err["J"] = max(err["J"], np.abs(J - Jk).max())
        err["M"] = max(err["M"], np.abs(M - np.array(k["M"])).max())
        err["G"] = max(err["G"], np.abs(G - np.array(k["G"])).max())
    print("max |MuJoCo - kernels|: " + ", ".join(f"{k} {v:.2e}" for k, v in err.items()))
    assert err["feet"] < 1e-12 and err["vel"] < 1e-12 and err["J"] < 1e-12
    assert err["M"] < 1e-10 and err["G"] < 1e-10


def holding_torques(q: np.ndarray) -> np.ndarray:
    """tau = G_j - J_j^T F with F the minimum-norm forces solving G_b = J_b^T F."""
    k = kernels([(q, np.zeros(18))])[0]
    G = np.array(k["G"])
    J = np.array(k["J"])
    Jb, Jj = J[:, :6], J[:, 6:]
    F = Jb @ np.linalg.solve(Jb.T @ Jb, G[:6])
    return G[6:] - Jj.T @ F


def stand(scene, seconds: float = 2.0, kp: float = 200.0, kd: float = 5.0):
    """Holds the stance (feed-forward + joint PD at 1 kHz); returns max foot drift (m)
    and the base drift (m)."""
    m = scene.model
    d = mujoco.MjData(m)
    q0, d.qpos[:], d.qvel[:] = initial_state(scene)
    mujoco.mj_forward(m, d)
    ff = holding_torques(q0)
    feet0 = foot_positions(m, d, scene.foot_sites).reshape(4, 3)
    base0 = d.qpos[:3].copy()
    sub = round(1e-3 / m.opt.timestep)
    drift = 0.0
    for _ in range(round(seconds / 1e-3)):
        q, qd = to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)
        d.ctrl[:] = ff + kp * (q0[6:] - q[6:]) - kd * qd[6:]
        for _ in range(sub):
            mujoco.mj_step(m, d)
        feet = foot_positions(m, d, scene.foot_sites).reshape(4, 3)
        drift = max(drift, np.linalg.norm(feet - feet0, axis=1).max())
    return drift, np.linalg.norm(d.qpos[:3] - base0)


@needs_pushrec
@pytest.mark.parametrize("kind", ["flat", "incline", "soft"])
def test_standing_feet_still(kind):
    scene = build_scene(Terrain(kind=kind, incline_deg=10.0 if kind == "incline" else 0.0))
    drift, base = stand(scene)
    print(f"{kind}: max foot drift over 2 s {drift * 1e3:.4f} mm, base drift {base * 1e3:.4f} mm")
    assert drift < 0.5e-3
