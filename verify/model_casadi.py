"""Independent symbolic derivation of all kernels in CasADi.

Nothing here is shared with Pinocchio or the Rust code: the URDF is parsed
with ``xml.etree``, forward kinematics is written out with rotation matrices,
and the dynamics follow from the Lagrangian:

* ``T(q, qd)`` = sum over links of ``m v_c^2 / 2 + w^T I w / 2`` (each link
  with its own inertial; fixed links move with their parent),
* ``M = d^2 T / d qd^2``, ``G = dU/dq`` with ``U = -sum m g . p_c``,
* ``V = d(M qd)/dq . qd - dT/dq`` (directional derivatives, ``jtimes``),
* ``J = d feet / dq``, ``Jdot_qd = d(J qd)/dq . qd``; for a ball foot of
  radius r on ground of normal n (a symbolic input) the contact point is
  ``p - r n`` and ``J qd`` is the velocity of the shank's material point
  there, ``v_p + w x (-r n)`` with ``w = vee(Rdot R^T)``,
* S from J (paper Eqs. 7-8) and the edge moments M_e (Eqs. 26-30) over the
  folded bodies (a movable joint's child plus its fixed descendants);
  ``L1 = dM_e/d beta_dd``, ``L2 = M_e(beta_dd = 0)``.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import casadi as ca
import numpy as np

from robot_toml import EDGES, GRAVITY, KERNEL_SHAPES, Robot, beta_columns, stance_edges, stance_mask

KERNELS = tuple(KERNEL_SHAPES)


# --------------------------------------------------------------------------
# URDF parsing
# --------------------------------------------------------------------------

@dataclasses.dataclass
class Inertial:
    """A link's inertial: mass, CoM position, rotation and 3x3 inertia (at CoM)."""
    mass: float
    com: np.ndarray
    rot: np.ndarray
    inertia: np.ndarray


@dataclasses.dataclass
class Joint:
    """A URDF joint (only what kinematics needs)."""
    name: str
    type: str
    parent: str
    child: str
    xyz: np.ndarray
    rot: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float


def _floats(text: str | None, default: tuple[float, ...]) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.array(default, float)


def rpy_matrix(rpy) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _origin(elem) -> tuple[np.ndarray, np.ndarray]:
    origin = elem.find("origin") if elem is not None else None
    if origin is None:
        return np.zeros(3), np.eye(3)
    return _floats(origin.get("xyz"), (0, 0, 0)), rpy_matrix(_floats(origin.get("rpy"), (0, 0, 0)))


def _parse_inertial(link) -> Inertial | None:
    elem = link.find("inertial")
    if elem is None:
        return None
    xyz, rot = _origin(elem)
    mass_elem, inertia_elem = elem.find("mass"), elem.find("inertia")
    mass = float(mass_elem.get("value", 0.0)) if mass_elem is not None else 0.0
    i = {k: float(inertia_elem.get(k, 0.0)) if inertia_elem is not None else 0.0
         for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    inertia = np.array([[i["ixx"], i["ixy"], i["ixz"]],
                        [i["ixy"], i["iyy"], i["iyz"]],
                        [i["ixz"], i["iyz"], i["izz"]]])
    return Inertial(mass, xyz, rot, inertia)


def _parse_joint(elem) -> Joint:
    xyz, rot = _origin(elem)
    axis = _floats(elem.find("axis").get("xyz") if elem.find("axis") is not None else None,
                   (1, 0, 0))
    limit = elem.find("limit")
    lower = float(limit.get("lower", -np.inf)) if limit is not None else -np.inf
    upper = float(limit.get("upper", np.inf)) if limit is not None else np.inf
    if elem.get("type") == "continuous":
        lower, upper = -np.inf, np.inf
    return Joint(elem.get("name"), elem.get("type"), elem.find("parent").get("link"),
                 elem.find("child").get("link"), xyz, rot, axis / np.linalg.norm(axis),
                 lower, upper)


class Urdf:
    """The kinematic tree of a URDF: links' inertials and joints by child link."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.inertials = {l.get("name"): _parse_inertial(l) for l in root.findall("link")}
        self.joints = [_parse_joint(j) for j in root.findall("joint")]
        self.children: dict[str, list[Joint]] = {name: [] for name in self.inertials}
        for joint in self.joints:
            self.children[joint.parent].append(joint)
        roots = set(self.inertials) - {j.child for j in self.joints}
        if len(roots) != 1:
            raise ValueError(f"{path}: expected one root link, found {sorted(roots)}")
        self.root = roots.pop()

    def joint(self, name: str) -> Joint:
        return next(j for j in self.joints if j.name == name)


# --------------------------------------------------------------------------
# Symbolic kinematics
# --------------------------------------------------------------------------

def axis_rotation(axis: np.ndarray, angle) -> ca.SX:
    """Rodrigues rotation about a unit axis by a symbolic angle."""
    k = ca.SX(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
    return ca.SX.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def base_rotation(roll, pitch, yaw) -> ca.SX:
    """R = Rz(yaw) Ry(pitch) Rx(roll) with symbolic angles."""
    return axis_rotation(np.array([0., 0, 1]), yaw) @ axis_rotation(np.array([0., 1, 0]), pitch) \
        @ axis_rotation(np.array([1., 0, 0]), roll)


def link_poses(urdf: Urdf, q: ca.SX, dof: dict[str, int]):
    """World pose (p, R) of every link and the folded body each link belongs to."""
    poses = {urdf.root: (q[0:3], base_rotation(q[3], q[4], q[5]))}
    body_of = {urdf.root: urdf.root}
    stack = [urdf.root]
    while stack:
        parent = stack.pop()
        p, R = poses[parent]
        for joint in urdf.children[parent]:
            pj, Rj = p + R @ joint.xyz, R @ joint.rot
            if joint.type == "fixed":
                body_of[joint.child] = body_of[parent]
            elif joint.type in ("revolute", "continuous"):
                Rj = Rj @ axis_rotation(joint.axis, q[dof[joint.name]])
                body_of[joint.child] = joint.child
            elif joint.type == "prismatic":
                pj = pj + Rj @ (joint.axis * q[dof[joint.name]])
                body_of[joint.child] = joint.child
            else:
                raise ValueError(f"joint {joint.name}: unsupported type {joint.type}")
            poses[joint.child] = (pj, Rj)
            stack.append(joint.child)
    return poses, body_of


def vee(w: ca.SX) -> ca.SX:
    """Vector of a skew-symmetric 3x3 matrix."""
    return ca.vertcat(w[2, 1], w[0, 2], w[1, 0])


# --------------------------------------------------------------------------
# Kernels
# --------------------------------------------------------------------------

def energies(urdf: Urdf, poses, q, qd):
    """Kinetic and potential energy summed over all links with an inertial."""
    T, U = 0, 0
    g = ca.SX(np.array(GRAVITY))
    for link, inertial in urdf.inertials.items():
        if inertial is None or inertial.mass == 0:
            continue
        p, R = poses[link]
        pc = p + R @ inertial.com
        vc = ca.jtimes(pc, q, qd)
        Rdot = ca.reshape(ca.jtimes(ca.reshape(R, 9, 1), q, qd), 3, 3)
        w_link = vee(R.T @ Rdot)
        I_link = inertial.rot @ inertial.inertia @ inertial.rot.T
        T = T + 0.5 * inertial.mass * ca.dot(vc, vc) + 0.5 * ca.dot(w_link, I_link @ w_link)
        U = U - inertial.mass * ca.dot(g, pc)
    return T, U


def segments(urdf: Urdf, poses, body_of):
    """(mass, symbolic world CoM) of every folded body with mass > 0."""
    acc: dict[str, list] = {}
    for link, inertial in urdf.inertials.items():
        if inertial is None:
            continue
        p, R = poses[link]
        entry = acc.setdefault(body_of[link], [0.0, 0])
        entry[0] += inertial.mass
        entry[1] = entry[1] + inertial.mass * (p + R @ inertial.com)
    return [(m, mp / m) for m, mp in acc.values() if m > 0]


def inv3(A: ca.SX) -> ca.SX:
    """Inverse of a symbolic 3x3 matrix by the adjugate."""
    c = lambda i, j: A[(i + 1) % 3, (j + 1) % 3] * A[(i + 2) % 3, (j + 2) % 3] \
        - A[(i + 1) % 3, (j + 2) % 3] * A[(i + 2) % 3, (j + 1) % 3]
    cof = ca.vertcat(*[ca.horzcat(*[c(i, j) for j in range(3)]) for i in range(3)])
    det = ca.dot(A[0, :].T, cof[0, :].T)
    return cof.T / det


def stance_terms(J: ca.SX, Jdot_qd: ca.SX):
    """Symbolic S and c of qdd = S beta_dd + c (four feet in stance)."""
    S_rows, c_rows = [ca.SX.eye(6)], [ca.SX.zeros(6, 1)]
    for i in range(4):
        rows = slice(3 * i, 3 * i + 3)
        J_L_inv = inv3(J[rows, 6 + 3 * i:9 + 3 * i])
        S_rows.append(-J_L_inv @ J[rows, 0:6])
        c_rows.append(-J_L_inv @ Jdot_qd[rows])
    return ca.vertcat(*S_rows), ca.vertcat(*c_rows)


def edge_moments(feet, segs, q, qd, qdd, edges=EDGES):
    """M_e for ``edges`` (default 41, 34, 23, 12; paper Eq. 26, rotational terms
    left out), summed over every segment."""
    g = ca.SX(np.array(GRAVITY))
    terms = []
    for m, pc in segs:
        a = ca.jacobian(pc, q) @ qdd + ca.jtimes(ca.jtimes(pc, q, qd), q, qd)
        terms.append((pc, m * (g - a)))
    out = []
    for i, j in edges:
        P_i, P_j = feet[3 * i - 3:3 * i], feet[3 * j - 3:3 * j]
        e = (P_i - P_j) / ca.norm_2(P_i - P_j)
        out.append(ca.dot(e, sum(ca.cross(pc - P_j, f) for pc, f in terms)))
    return ca.vertcat(*out)


def contact_kinematics(robot: Robot, poses, q, qd, normals):
    """Symbolic contact points (12), J (12 x 18) and Jdot_qd (12) of the four
    feet; a ball foot's contact point is ``p - r n`` and ``J qd`` the velocity
    of the shank's material point there."""
    feet, contact_vel = [], []
    for i, (name, r) in enumerate(zip(robot.foot_names, robot.foot_radii)):
        p, R = poses[name]
        n = normals[3 * i:3 * i + 3]
        v = ca.jtimes(p, q, qd)
        if r:
            w = vee(ca.reshape(ca.jtimes(ca.reshape(R, 9, 1), q, qd), 3, 3) @ R.T)
            p, v = p - r * n, v + ca.cross(w, -r * n)
        feet.append(p)
        contact_vel.append(v)
    feet, contact_vel = ca.vertcat(*feet), ca.vertcat(*contact_vel)
    J = ca.jacobian(contact_vel, qd)
    return feet, J, ca.jtimes(J @ qd, q, qd)


def build_function(robot: Robot) -> ca.Function:
    """CasADi Function (q, qd) -> all kernels, for one robot."""
    urdf = Urdf(robot.urdf_path)
    dof = {name: 6 + k for k, name in enumerate(robot.joint_names)}
    movable = {j.name for j in urdf.joints if j.type != "fixed"}
    if movable != set(dof):
        raise ValueError(f"{robot.urdf_path}: movable joints {sorted(movable)} != legs' joints")
    q, qd, beta_dd = ca.SX.sym("q", 18), ca.SX.sym("qd", 18), ca.SX.sym("beta_dd", 6)
    poses, body_of = link_poses(urdf, q, dof)
    T, U = energies(urdf, poses, q, qd)
    M = ca.hessian(T, qd)[0]
    V = ca.jtimes(M @ qd, q, qd) - ca.gradient(T, q)
    G = ca.gradient(U, q)
    normals = ca.SX.sym("normals", 12)
    feet, J, Jdot_qd = contact_kinematics(robot, poses, q, qd, normals)
    S, c = stance_terms(J, Jdot_qd)
    Me = edge_moments(feet, segments(urdf, poses, body_of), q, qd, S @ beta_dd + c)
    L1 = ca.jacobian(Me, beta_dd)
    L2 = ca.substitute(Me, beta_dd, ca.SX.zeros(6))
    outputs = [M, V, G, J, Jdot_qd, feet, S, L1, L2]
    return ca.Function(f"kernels_{robot.name}", [q, qd, normals], outputs, ["q", "qd", "normals"],
                       list(KERNELS))


def stance_set_terms(J: ca.SX, Jdot_qd: ca.SX, stance: str):
    """Symbolic S_P (18 x dim beta) and c_P of a stance set (conventions, *Stance
    sets*), solved from the stance feet's constraint ``J_i qdd + Jdot_qd_i = 0``
    for each stance leg's joints with every other coordinate in beta (the swing
    legs' columns of J_i enter as derived, not assumed zero); a swing leg's rows
    are the identity on its entries of beta."""
    cols = beta_columns(stance)
    S, c = ca.SX.zeros(18, len(cols)), ca.SX.zeros(18, 1)
    for b, v in enumerate(cols):
        S[v, b] = 1
    for i, down in enumerate(stance_mask(stance)):
        if down:
            rows, own = slice(3 * i, 3 * i + 3), slice(6 + 3 * i, 9 + 3 * i)
            J_L_inv = inv3(J[rows, own])
            S[own, :] = -J_L_inv @ J[rows, cols]
            c[own] = -J_L_inv @ Jdot_qd[rows]
    return S, c


def build_stance_functions(robot: Robot, stances) -> dict[str, ca.Function]:
    """For each stance set (e.g. ``"123"``): a CasADi Function (q, qd, normals)
    -> S, c, L1, L2, with ``L1 = dM_e/d beta_dd`` and ``L2 = M_e(beta_dd = 0)``
    of the set's support edges, the moments summed over every segment (swing
    legs included, their accelerations from qdd = S beta_dd + c)."""
    urdf = Urdf(robot.urdf_path)
    dof = {name: 6 + k for k, name in enumerate(robot.joint_names)}
    q, qd, normals = ca.SX.sym("q", 18), ca.SX.sym("qd", 18), ca.SX.sym("normals", 12)
    poses, body_of = link_poses(urdf, q, dof)
    feet, J, Jdot_qd = contact_kinematics(robot, poses, q, qd, normals)
    segs = segments(urdf, poses, body_of)
    out = {}
    for stance in stances:
        S, c = stance_set_terms(J, Jdot_qd, stance)
        beta_dd = ca.SX.sym("beta_dd", S.shape[1])
        Me = edge_moments(feet, segs, q, qd, S @ beta_dd + c, stance_edges(stance))
        L1 = ca.jacobian(Me, beta_dd)
        L2 = ca.substitute(Me, beta_dd, ca.SX.zeros(S.shape[1]))
        out[stance] = ca.Function(f"stance_{robot.name}_{stance}", [q, qd, normals],
                                  [S, c, L1, L2], ["q", "qd", "normals"], ["S", "c", "L1", "L2"])
    return out


def evaluate_batch(function: ca.Function, Q: np.ndarray, QD: np.ndarray,
                   normals: np.ndarray) -> dict[str, np.ndarray]:
    """``function`` (q, qd, normals) -> matrices, over N states: each output as
    an (N, rows, cols) array, vectors (one column) as (N, rows)."""
    n = len(Q)
    results = function.map(n)(Q.T, QD.T, np.asarray(normals).reshape(n, 12).T)
    results = results if isinstance(results, (list, tuple)) else [results]
    out = {}
    for k, value in enumerate(results):
        rows, cols = function.size_out(k)
        value = np.array(value).reshape(rows, n, cols).transpose(1, 0, 2)
        out[function.name_out(k)] = value[:, :, 0] if cols == 1 else value
    return out


class CasadiModel:
    """Numerical evaluation of the symbolic kernels over batches of states."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.function = build_function(robot)

    def kernels_batch(self, Q: np.ndarray, QD: np.ndarray,
                      normals: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Kernels for N states: arrays of shape (N, *kernel shape); ``normals``
        (N, 4, 3) are the ground normals under the feet (world z by default)."""
        n = len(Q)
        if normals is None:
            normals = np.tile([0.0, 0.0, 1.0], (n, 4, 1))
        results = self.function.map(n)(Q.T, QD.T, np.asarray(normals).reshape(n, 12).T)
        out = {}
        for name, value in zip(KERNELS, results):
            shape = KERNEL_SHAPES[name]
            value = np.array(value)                      # (rows, cols * n), column blocks
            if len(shape) == 1:
                out[name] = value.T.reshape(n, *shape)
            else:
                out[name] = value.reshape(shape[0], n, shape[1]).transpose(1, 0, 2)
        return out


def joint_limits(robot: Robot) -> np.ndarray:
    """(12, 2) URDF limits of the leg joints in coordinate order."""
    urdf = Urdf(robot.urdf_path)
    return np.array([[urdf.joint(n).lower, urdf.joint(n).upper] for n in robot.joint_names])
