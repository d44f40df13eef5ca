"""Reference kernels from Pinocchio, in the project's coordinates.

The URDF is loaded under a composite root joint PX, PY, PZ, RZ, RY, RX, so
Pinocchio's configuration is ``[x, y, z, yaw, pitch, roll, joints...]`` with
``v = dq/dt``; :class:`PinModel` maps that to and from the project's
``q = [x, y, z, roll, pitch, yaw, legs LF, LH, RH, RF]`` by joint name.

M, V, G, J, Jdot_qd and feet come straight from Pinocchio algorithms.  S, L1
and L2 (which Pinocchio does not have) are assembled with numpy from
Pinocchio's frame Jacobians and classical accelerations, using one extra
frame at the centre of mass of every body with mass.

Ball feet (radius r, ground normal n under the foot): the contact point is
``p_foot - r n``, ``J = J_foot + r [n]x J_shank`` with J_foot the foot frame's
linear and J_shank the shank joint's angular Jacobian (both LOCAL_WORLD_ALIGNED),
and ``Jdot_qd = a_foot + r n x alpha_shank`` (classical acceleration of the foot
frame and angular acceleration of the shank at qdd = 0).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robot_toml import EDGES, GRAVITY, Robot, beta_columns, stance_mask

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def root_joint() -> pin.JointModelComposite:
    """Composite free-flyer giving position + intrinsic Z-Y-X Euler angles."""
    root = pin.JointModelComposite()
    for joint in (pin.JointModelPX(), pin.JointModelPY(), pin.JointModelPZ(),
                  pin.JointModelRZ(), pin.JointModelRY(), pin.JointModelRX()):
        root.addJoint(joint)
    return root


class PinModel:
    """Pinocchio model of one robot, evaluated in the project's coordinates."""

    def __init__(self, robot: Robot):
        self.robot = robot
        model = pin.buildModelFromUrdf(str(robot.urdf_path), root_joint())
        if model.nq != 18 or model.nv != 18:
            raise ValueError(f"{robot.urdf_path}: expected 18 DoF, Pinocchio has {model.nv}")
        model.gravity.linear = np.array(GRAVITY)
        missing = [n for n in robot.foot_names + robot.joint_names if not model.existFrame(n)]
        if missing:
            raise ValueError(f"{robot.urdf_path}: no link/joint named {missing}")
        self.foot_frames = [model.getFrameId(name) for name in robot.foot_names]
        self.shank_joints = [model.frames[f].parentJoint for f in self.foot_frames]
        self.radii = np.array(robot.foot_radii)
        self.com_frames, self.masses = self._add_com_frames(model)
        self.model, self.data = model, model.createData()
        # perm[k] = Pinocchio index of project coordinate k.
        perm = [0, 1, 2, 5, 4, 3]
        for name in robot.joint_names:
            perm.append(model.joints[model.getJointId(name)].idx_q)
        self.perm = np.array(perm)

    @staticmethod
    def _add_com_frames(model: pin.Model) -> tuple[list[int], np.ndarray]:
        """Add a frame at the CoM of every (folded) body with mass > 0."""
        frames, masses = [], []
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            if inertia.mass > 0:
                frame = pin.Frame(f"com_{model.names[i]}", i, 0,
                                  pin.SE3(np.eye(3), inertia.lever), pin.FrameType.OP_FRAME)
                frames.append(model.addFrame(frame))
                masses.append(inertia.mass)
        return frames, np.array(masses)

    def to_pin(self, x: np.ndarray) -> np.ndarray:
        """Project-ordered q or qd -> Pinocchio order."""
        out = np.empty(18)
        out[self.perm] = x
        return out

    def _point_terms(self, frames: list[int]):
        """Positions, LWA linear Jacobians and qdd=0 classical accelerations."""
        model, data = self.model, self.data
        pos = np.array([data.oMf[f].translation for f in frames])
        jac = np.array([pin.getFrameJacobian(model, data, f, LWA)[:3, self.perm] for f in frames])
        acc = np.array([pin.getFrameClassicalAcceleration(model, data, f, LWA).linear
                        for f in frames])
        return pos, jac, acc

    def _contact_terms(self, normals: np.ndarray):
        """Contact points, rolling Jacobians and their Jdot_qd of the four feet."""
        model, data = self.model, self.data
        pos, jac, acc = self._point_terms(self.foot_frames)
        for i, (joint, r) in enumerate(zip(self.shank_joints, self.radii)):
            if r == 0:
                continue
            n = normals[i]
            n_x = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
            j_w = pin.getJointJacobian(model, data, joint, LWA)[3:, self.perm]
            alpha = pin.getAcceleration(model, data, joint, LWA).angular
            pos[i] = pos[i] - r * n
            jac[i] = jac[i] + r * n_x @ j_w
            acc[i] = acc[i] + r * np.cross(n, alpha)
        return pos, jac, acc

    def kernels(self, q: np.ndarray, qd: np.ndarray,
                normals: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """All kernels at one state (project coordinates); ``normals`` (4, 3)
        are the ground normals under the feet (world z by default)."""
        model, data = self.model, self.data
        qp, vp = self.to_pin(q), self.to_pin(qd)
        ix = np.ix_(self.perm, self.perm)
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        G = pin.computeGeneralizedGravity(model, data, qp).copy()
        V = pin.nonLinearEffects(model, data, qp, vp) - G
        pin.forwardKinematics(model, data, qp, vp, np.zeros(18))
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        normals = np.tile([0.0, 0.0, 1.0], (4, 1)) if normals is None else np.asarray(normals)
        feet, J, Jdot_qd = self._contact_terms(normals)
        out = {"M": M[ix], "V": V[self.perm], "G": G[self.perm], "J": J.reshape(12, 18),
               "Jdot_qd": Jdot_qd.reshape(12), "feet": feet.reshape(12)}
        out.update(stability_rows(feet, J, Jdot_qd, self.masses, *self._point_terms(self.com_frames)))
        return out


def stance_map(J_feet: np.ndarray, Jdot_qd_feet: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """S (18x6) and c (18) of qdd = S beta_dd + c with all four feet in stance."""
    S, c = np.zeros((18, 6)), np.zeros(18)
    S[:6] = np.eye(6)
    for i in range(4):
        rows = slice(6 + 3 * i, 9 + 3 * i)
        J_L = J_feet[i][:, rows]
        S[rows] = -np.linalg.solve(J_L, J_feet[i][:, :6])
        c[rows] = -np.linalg.solve(J_L, Jdot_qd_feet[i])
    return S, c


def stance_set_map(J_feet: np.ndarray, Jdot_qd_feet: np.ndarray,
                   stance: str) -> tuple[np.ndarray, np.ndarray]:
    """S_P (18 x dim beta) and c_P of a stance set (e.g. ``"123"``): each stance
    leg's joints solved from ``J_i qdd + Jdot_qd_i = 0`` with the rest of qdd in
    beta, a swing leg's rows the identity on its entries of beta."""
    cols = beta_columns(stance)
    S, c = np.zeros((18, len(cols))), np.zeros(18)
    S[cols, np.arange(len(cols))] = 1.0
    for i, down in enumerate(stance_mask(stance)):
        if down:
            own = slice(6 + 3 * i, 9 + 3 * i)
            J_L = J_feet[i][:, own]
            S[own] = -np.linalg.solve(J_L, J_feet[i][:, cols])
            c[own] = -np.linalg.solve(J_L, Jdot_qd_feet[i])
    return S, c


def edge_rows(feet, S, c, masses, p_com, J_com, Jdot_qd_com, edges=EDGES):
    """L1 (edges x dim beta) and L2 of the edge moments for qdd = S beta_dd + c,
    summed over the segments (numpy)."""
    g = np.array(GRAVITY)
    # CoM acceleration a_k = A_k beta_dd + b_k.
    A = J_com @ S                                    # (K, 3, dim beta)
    b = J_com @ c + Jdot_qd_com                      # (K, 3)
    L1, L2 = np.zeros((len(edges), S.shape[1])), np.zeros(len(edges))
    for row, (i, j) in enumerate(edges):
        P_i, P_j = feet[i - 1], feet[j - 1]
        e = (P_i - P_j) / np.linalg.norm(P_i - P_j)
        r = p_com - P_j                              # (K, 3)
        # e . (r x F) = F . (e x r)
        w = np.cross(e, r) * masses[:, None]         # (K, 3)
        L1[row] = -np.einsum("ka,kab->b", w, A)
        L2[row] = np.einsum("ka,ka->", w, g - b)
    return L1, L2


def stability_rows(feet, J_feet, Jdot_qd_feet, masses, p_com, J_com, Jdot_qd_com):
    """S, L1 (4x6) and L2 (4) from foot and segment-CoM kinematics (numpy)."""
    S, c = stance_map(J_feet, Jdot_qd_feet)
    L1, L2 = edge_rows(feet, S, c, masses, p_com, J_com, Jdot_qd_com)
    return {"S": S, "L1": L1, "L2": L2}
