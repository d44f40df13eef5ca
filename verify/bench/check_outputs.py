"""Check what the C/C++ benchmark harnesses compute against Python Pinocchio.

Before compare.py times a Pinocchio harness it runs it once with ``--dump`` on
the benchmark states and compares every output of every kernel with Python
Pinocchio (pin wheel) on the same states:

* composite root (PX, PY, PZ, RZ, RY, RX): against ``verify/model_pin.py``
  (:class:`model_pin.PinModel`) with point feet (the foot frames, as the
  harnesses compute), permuted into Pinocchio's layout;
* free-flyer root: Python Pinocchio with a ``JointModelFreeFlyer`` model of the
  same URDF and the same state conversion as the harnesses (quaternion of
  Rz(yaw) Ry(pitch) Rx(roll); v = qd as given, i.e. the base velocity in the
  base frame), with S, L1, L2 from ``model_pin.stance_map`` / ``stability_rows``.

Acceptance as in verify/check_kernels.py: per kernel and output, max abs error
<= TOL * max |reference entry| over the states (TOL = 1e-9).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from model_pin import LWA, PinModel, stability_rows, stance_map  # noqa: E402
from robot_toml import GRAVITY, Robot  # noqa: E402

TOL = 1e-9
BASE = [0, 1, 2, 5, 4, 3]   # composite: Pinocchio base index <-> project base index


@dataclasses.dataclass
class Failure:
    model: str
    kernel: str
    output: str
    rel: float


class FreeFlyerRef:
    """Python Pinocchio with a JointModelFreeFlyer root, in Pinocchio's layout."""

    def __init__(self, robot: Robot):
        model = pin.buildModelFromUrdf(str(robot.urdf_path), pin.JointModelFreeFlyer())
        model.gravity.linear = np.array(GRAVITY)
        self.feet = [model.getFrameId(n) for n in robot.foot_names]
        self.coms, self.masses = PinModel._add_com_frames(model)
        self.model, self.data = model, model.createData()
        joints = [model.joints[model.getJointId(n)] for n in robot.joint_names]
        self.idx_q = [j.idx_q for j in joints]
        self.idx_v = [j.idx_v for j in joints]
        self.cols = list(range(6)) + self.idx_v    # coordinate order: base, legs

    def state(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, v = np.zeros(self.model.nq), np.zeros(self.model.nv)
        x[:3], v[:6] = q[:3], qd[:6]
        roll, pitch, yaw = q[3:6]
        x[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(roll, pitch, yaw)).coeffs()
        x[self.idx_q], v[self.idx_v] = q[6:], qd[6:]
        return x, v

    def outputs(self, q: np.ndarray, qd: np.ndarray) -> dict[str, np.ndarray]:
        model, data = self.model, self.data
        x, v = self.state(q, qd)
        M = pin.crba(model, data, x).copy()
        g = pin.computeGeneralizedGravity(model, data, x).copy()
        nle = pin.nonLinearEffects(model, data, x, v).copy()
        pin.forwardKinematics(model, data, x, v, np.zeros(model.nv))
        pin.computeJointJacobians(model, data, x)
        pin.updateFramePlacements(model, data)

        def point_terms(frames):
            pos = np.array([data.oMf[f].translation for f in frames])
            jac = np.array([pin.getFrameJacobian(model, data, f, LWA)[:3] for f in frames])
            acc = np.array([pin.getFrameClassicalAcceleration(model, data, f, LWA).linear
                            for f in frames])
            return pos, jac, acc

        feet, J, bias = point_terms(self.feet)
        J_coord = J[:, :, self.cols]
        S, c = stance_map(J_coord, bias)
        p_com, J_com, a_com = point_terms(self.coms)
        rows = stability_rows(feet, J_coord, bias, self.masses, p_com, J_com[:, :, self.cols], a_com)
        return {"M": M[np.triu_indices(18)], "nle": nle, "g": g, "J": J.reshape(-1),
                "bias": bias.reshape(-1), "S": S.reshape(-1), "c": c,
                "L1": rows["L1"].reshape(-1), "L2": rows["L2"]}


def composite_outputs(ref: PinModel, q: np.ndarray, qd: np.ndarray) -> dict[str, np.ndarray]:
    """model_pin.PinModel's kernels in Pinocchio's (composite) layout."""
    k = ref.kernels(q, qd)
    perm = ref.perm                      # project index -> Pinocchio index
    inv = np.argsort(perm)               # Pinocchio index -> project index
    coord = BASE + list(range(6, 18))    # harness coordinate order -> project index
    S, c = stance_map(k["J"].reshape(4, 3, 18), k["Jdot_qd"].reshape(4, 3))
    M = k["M"][np.ix_(inv, inv)]
    return {"M": M[np.triu_indices(18)], "nle": (k["V"] + k["G"])[inv], "g": k["G"][inv],
            "J": k["J"][:, inv].reshape(-1), "bias": k["Jdot_qd"],
            "S": S[np.ix_(coord, BASE)].reshape(-1), "c": c[coord],
            "L1": k["L1"][:, BASE].reshape(-1), "L2": k["L2"]}


def references(robot: Robot, Q: np.ndarray, QD: np.ndarray) -> dict[str, list[dict]]:
    """Per model, the reference outputs at every state.

    Point feet for both: the C++ harnesses compute the quantities of the foot
    frames (Pinocchio has no ball contact), so a robot with ball feet (HyQ) is
    checked, and timed, on its point-foot quantities."""
    comp, ff = PinModel(robot.with_foot_radius(0.0)), FreeFlyerRef(robot)
    return {"composite": [composite_outputs(comp, q, qd) for q, qd in zip(Q, QD)],
            "freeflyer": [ff.outputs(q, qd) for q, qd in zip(Q, QD)]}


# Outputs of the code-generated kernels (one vector each).
CODEGEN_OUTPUT = {"mass_matrix": "M", "coriolis": "nle", "coriolis_rnea": "nle", "gravity": "g",
                  "foot_jacobian": "J", "foot_bias": "bias"}


def parse_pinocchio_dump(path: Path) -> dict:
    """pinocchio_bench --dump -> {(model, kernel): {output: [state -> vector]}}."""
    out: dict = {}
    for line in path.read_text().splitlines():
        model, kernel, state, *fields = line.split()
        slot = out.setdefault((model, kernel), {})
        for field in fields:
            name, values = field.split("=", 1)
            slot.setdefault(name, {})[int(state)] = np.array(values.split(","), dtype=float)
    return out


def parse_codegen_dump(path: Path) -> dict:
    """pinocchio_codegen_bench --dump -> same shape as parse_pinocchio_dump."""
    out: dict = {}
    for line in path.read_text().splitlines():
        model, kernel, state, *values = line.split()
        out.setdefault((model, kernel), {}).setdefault(CODEGEN_OUTPUT[kernel], {})[int(state)] = \
            np.array(values, dtype=float)
    return out


def compare(dump: dict, refs: dict[str, list[dict]], n_states: int) -> tuple[list, list[Failure]]:
    """Rows (model, kernel, output, rel error) and the failures among them."""
    rows, failures = [], []
    for (model, kernel), outputs in sorted(dump.items()):
        for name, by_state in outputs.items():
            if sorted(by_state) != list(range(n_states)):
                failures.append(Failure(model, kernel, name, float("inf")))
                continue
            got = np.array([by_state[s] for s in range(n_states)])
            want = np.array([refs[model][s][name] for s in range(n_states)])
            if got.shape != want.shape:
                rel = float("inf")
            else:
                scale = np.max(np.abs(want))
                err = np.max(np.abs(got - want))
                rel = err / scale if scale > 0 else err
                rel = float("inf") if not np.isfinite(rel) else float(rel)
            rows.append((model, kernel, name, rel))
            if not rel <= TOL:
                failures.append(Failure(model, kernel, name, rel))
    return rows, failures
