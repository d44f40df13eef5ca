"""MuJoCo qpos/qvel <-> the project's q, qd (/work/shared/spec/conventions.md).

MuJoCo's free joint: qpos = [x, y, z, qw, qx, qy, qz] (root link frame in the
world), qvel = [v (world frame, m/s), w (body frame, rad/s)].  The project's
q = [x, y, z, roll, pitch, yaw, 12 joints in leg order], R = Rz(yaw) Ry(pitch)
Rx(roll), qd = dq/dt with Euler-angle rates: w_world = E(q) [roll_d, pitch_d,
yaw_d], E's columns Rz Ry e_x, Rz e_y, e_z (runtime/src/sim/push.rs).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np


def rot_zyx(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
    ry = np.array([[cp, 0, sp], [0, 1.0, 0], [-sp, 0, cp]])
    rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def euler_zyx(R: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll), |pitch| < pi/2."""
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


def euler_rate_matrix(pitch: float, yaw: float) -> np.ndarray:
    sp, cp = math.sin(pitch), math.cos(pitch)
    sy, cy = math.sin(yaw), math.cos(yaw)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    return R.reshape(3, 3)


def mat_to_quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    return q


def to_q(qpos: np.ndarray, qvel: np.ndarray, joint_qpos: np.ndarray, joint_dof: np.ndarray,
         root_qpos: int = 0, root_dof: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo state -> (q, qd), 18 each."""
    q = np.zeros(18)
    qd = np.zeros(18)
    q[:3] = qpos[root_qpos:root_qpos + 3]
    R = quat_to_mat(qpos[root_qpos + 3:root_qpos + 7])
    roll, pitch, yaw = euler_zyx(R)
    q[3:6] = roll, pitch, yaw
    q[6:] = qpos[joint_qpos]
    qd[:3] = qvel[root_dof:root_dof + 3]
    w_world = R @ qvel[root_dof + 3:root_dof + 6]
    qd[3:6] = np.linalg.solve(euler_rate_matrix(pitch, yaw), w_world)
    qd[6:] = qvel[joint_dof]
    return q, qd


def from_q(q: np.ndarray, qd: np.ndarray, joint_qpos: np.ndarray, model: mujoco.MjModel,
           joint_dof: np.ndarray | None = None, qpos: np.ndarray | None = None,
           qvel: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(q, qd) -> MuJoCo (qpos, qvel); the root free joint is assumed at address 0.
    Other coordinates (soft-ground pads) keep `qpos`/`qvel` (default: qpos0 / 0)."""
    qpos = model.qpos0.copy() if qpos is None else qpos.copy()
    qvel = np.zeros(model.nv) if qvel is None else qvel.copy()
    if joint_dof is None:
        names = [model.joint(int(np.where(model.jnt_qposadr == a)[0][0])).id for a in joint_qpos]
        joint_dof = np.array([model.jnt_dofadr[j] for j in names])
    R = rot_zyx(*q[3:6])
    qpos[:3] = q[:3]
    qpos[3:7] = mat_to_quat(R)
    qpos[joint_qpos] = q[6:]
    qvel[:3] = qd[:3]
    qvel[3:6] = R.T @ (euler_rate_matrix(q[4], q[5]) @ qd[3:6])
    qvel[joint_dof] = qd[6:]
    return qpos, qvel


def foot_positions(model: mujoco.MjModel, data: mujoco.MjData, foot_sites: np.ndarray) -> np.ndarray:
    """World foot points (12) after mj_kinematics."""
    return np.concatenate([data.site_xpos[s] for s in foot_sites])


def foot_velocities(model: mujoco.MjModel, data: mujoco.MjData, foot_sites: np.ndarray) -> np.ndarray:
    """World linear velocities of the foot points (12): MuJoCo's site Jacobian times qvel."""
    out = []
    jacp = np.zeros((3, model.nv))
    for s in foot_sites:
        mujoco.mj_jacSite(model, data, jacp, None, int(s))
        out.append(jacp @ data.qvel)
    return np.concatenate(out)
