#!/usr/bin/env python3
"""Check the kernels for optimal control against Pinocchio.

The kernels (``mass_matrix_inverse``, ``forward_dynamics``,
``rnea_derivatives`` and ``forward_dynamics_derivatives``) are evaluated by
``cargo run --release -p pushrec-generated --example optimal_io`` (and its
``--generic`` reference) on random states and compared with Pinocchio under
the composite root ``PX PY PZ RZ RY RX`` (``model_pin.PinModel``):

* ``M^-1``: ``computeMinverse``;
* ``qdd``: ``aba`` with ``[0; tau] + J^T F`` (J: Pinocchio's frame Jacobians);
* ``tau``: ``rnea``;
* ``dtau/dq``, ``dtau/dqd`` (and ``dqdd/dq``, ``dqdd/dqd`` at F = 0):
  ``computeRNEADerivatives`` (``computeABADerivatives``) on the leg joints'
  columns.  Pinocchio 4.1.0 gets the composite root's columns wrong (they
  differ from differences of its own ``rnea``/``aba`` by as much as the
  entries themselves), so every column is also compared with five-point
  central differences of Pinocchio's ``rnea`` / ``aba`` with
  ``J(q)^T F`` (steps 1e-3 for rnea and 1e-4 for aba along q, 0.1 along q̇,
  where both are quadratic and the rule is exact up to rounding);
* ``dqdd/dtau = M^-1[:, 6:]``, ``dqdd/dF = M^-1 J^T`` from Pinocchio's (J with
  rolling ball feet as in ``model_pin``; a robot with ball feet, HyQ, is checked
  with F = 0 otherwise, since ``aba`` with ``J^T F`` here uses point feet).

Acceptance: max abs error <= 1e-9 * max |entry| of the reference over the sample.

    .venv/bin/python verify/check_optimal.py [--states 200] [--robots all]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from check_kernels import DEFAULT_SEED, draw_states, select_robots  # noqa: E402
from model_pin import LWA, PinModel  # noqa: E402
from robot_toml import REPO_DIR  # noqa: E402

TOL = 1e-9
BIN_DIR = REPO_DIR / "target" / "verify-bin"
PAPER_ROBOT = "starleth18"
STEP = 1e-3          # five-point differences of Pinocchio's rnea along q
V_STEP = 0.1         # along q̇: rnea and aba are quadratic in q̇, which the five-point rule differentiates exactly
ABA_STEP = 1e-4      # of aba along q (its higher derivatives are large; 1e-3 leaves 1e-8 relative)


def build(robot) -> Path:
    """Builds ``optimal_io`` for the robot; the paper's robot with PUSHREC_ROBOT unset (the default build),
    as ``cargo test --workspace --release`` builds the examples (the same features, so after scripts/test's
    ``cargo test`` nothing is rebuilt; ``-p pushrec-generated`` alone would rebuild it with other features)."""
    env = dict(os.environ)
    env.pop("PUSHREC_ROBOT", None)
    cmd = ["cargo", "test", "--workspace", "--release", "-q", "--no-run"]
    if robot.name != PAPER_ROBOT:
        env["PUSHREC_ROBOT"] = str(robot.toml_path)
        cmd = ["cargo", "build", "--release", "-q", "-p", "pushrec-generated", "--example", "optimal_io"]
    subprocess.run(cmd, cwd=REPO_DIR, env=env, check=True)
    BIN_DIR.mkdir(parents=True, exist_ok=True)
    path = BIN_DIR / f"optimal_io-{robot.name}"
    shutil.copy2(REPO_DIR / "target" / "release" / "examples" / "optimal_io", path)
    return path


SIZES = [("Minv", 324), ("fd", 18), ("tau", 18), ("dtau_dq", 324), ("dtau_dqd", 324),
         ("qdd", 18), ("dqdd_dq", 324), ("dqdd_dqd", 324), ("dqdd_dtau", 216), ("dqdd_dF", 216)]


def run_binary(path: Path, inputs: np.ndarray, generic: bool) -> dict[str, np.ndarray]:
    text = "\n".join(" ".join(repr(float(x)) for x in row) for row in inputs) + "\n"
    args = [str(path)] + (["--generic"] if generic else [])
    out = subprocess.run(args, input=text, capture_output=True, text=True, check=True).stdout
    values = np.array([[float(x) for x in line.split()] for line in out.splitlines()])
    result, at = {}, 0
    for name, size in SIZES:
        result[name] = values[:, at:at + size]
        at += size
    return result


class Reference:
    """Pinocchio's quantities in project coordinates."""

    def __init__(self, pm: PinModel):
        self.pm, self.model, self.data = pm, pm.model, pm.data
        self.ix = np.ix_(pm.perm, pm.perm)

    def jacobian(self, qp: np.ndarray) -> np.ndarray:
        """Contact Jacobian (12 x 18, project columns) of point feet at Pinocchio's q."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        return np.vstack([pin.getFrameJacobian(model, data, f, LWA)[:3, self.pm.perm]
                          for f in self.pm.foot_frames])

    def generalized(self, qp, tau, forces):
        """``[0; tau] + J^T F`` in Pinocchio's order."""
        return self.pm.to_pin(np.concatenate([np.zeros(6), tau]) + self.jacobian(qp).T @ forces)

    def aba(self, qp, vp, tau, forces):
        return pin.aba(self.model, self.data, qp, vp, self.generalized(qp, tau, forces))

    def five_point(self, f, x, step=STEP):
        """Columns d f / d x_j (Pinocchio order) by five-point central differences."""
        cols = []
        for j in range(18):
            e = np.zeros(18)
            e[j] = step
            cols.append((8 * (f(x + e) - f(x - e)) - (f(x + 2 * e) - f(x - 2 * e))) / (12 * step))
        return np.array(cols).T

    def state(self, q, qd, qdd, tau, forces) -> dict[str, np.ndarray]:
        model, data, perm, ix = self.model, self.data, self.pm.perm, self.ix
        qp, vp, ap = self.pm.to_pin(q), self.pm.to_pin(qd), self.pm.to_pin(qdd)
        minv = pin.computeMinverse(model, data, qp).copy()
        out = {"Minv": minv[ix], "tau": pin.rnea(model, data, qp, vp, ap)[perm]}
        out["fd"] = self.aba(qp, vp, tau, forces)[perm]
        out["qdd"] = out["fd"]
        d_q, d_v, _ = pin.computeRNEADerivatives(model, data, qp, vp, ap)
        out["dtau_dq legs"], out["dtau_dqd legs"] = d_q[ix][:, 6:], d_v[ix][:, 6:]
        out["dtau_dq"] = self.five_point(lambda x: pin.rnea(model, data, x, vp, ap), qp)[ix]
        out["dtau_dqd"] = self.five_point(lambda x: pin.rnea(model, data, qp, x, ap), vp, V_STEP)[ix]
        tau_p = self.generalized(qp, tau, forces)
        if not forces.any():
            a_q, a_v, _ = pin.computeABADerivatives(model, data, qp, vp, tau_p)
            out["dqdd_dq legs"], out["dqdd_dqd legs"] = a_q[ix][:, 6:], a_v[ix][:, 6:]
        out["dqdd_dq"] = self.five_point(lambda x: self.aba(x, vp, tau, forces), qp, ABA_STEP)[ix]
        out["dqdd_dqd"] = self.five_point(lambda x: pin.aba(model, data, qp, x, tau_p), vp, V_STEP)[ix]
        m_inv = out["Minv"]
        # The contact Jacobian of the conventions (ball feet roll: J_foot + r [n]x J_shank), level ground.
        jac = self.pm.kernels(q, qd)["J"]
        out["dqdd_dtau"], out["dqdd_dF"] = m_inv[:, 6:], m_inv @ jac.T
        return {k: v.reshape(-1) for k, v in out.items()}


def inputs_for(robot, pm, n, seed):
    """n states with F != 0, then the same states with F = 0 (78 numbers each).
    A robot with ball feet gets F = 0 throughout: this reference has point feet."""
    Q, QD, _ = draw_states(robot, n, seed, pm)
    rng = np.random.default_rng(seed + 7)
    QDD, TAU, F = rng.uniform(-20, 20, (n, 18)), rng.uniform(-30, 30, (n, 12)), rng.uniform(-150, 150, (n, 12))
    if any(robot.foot_radii):
        F[:] = 0.0
    with_forces = np.hstack([Q, QD, QDD, TAU, F])
    return np.vstack([with_forces, np.hstack([Q, QD, QDD, TAU, np.zeros_like(F)])])


def check_robot(robot, n, seed, build_binary=True):
    """Rows (subject, quantity, reference, max abs err, scale) for one robot."""
    pm = PinModel(robot)
    ref = Reference(pm)
    path = build(robot) if build_binary else BIN_DIR / f"optimal_io-{robot.name}"
    inputs = inputs_for(robot, pm, n, seed)
    refs = [ref.state(x[:18], x[18:36], x[36:54], x[54:66], x[66:78]) for x in inputs]
    rows = []
    for subject, generic in (("generated", False), ("generic", True)):
        ours = run_binary(path, inputs, generic)
        for name in dict.fromkeys(k for r in refs for k in r):
            quantity = name.split()[0]
            picked = [(i, r[name]) for i, r in enumerate(refs) if name in r]
            have = np.array([ours[quantity][i] for i, _ in picked])
            if name.endswith("legs"):
                have = have.reshape(len(picked), 18, 18)[:, :, 6:].reshape(len(picked), -1)
            want = np.array([v for _, v in picked])
            method = "pin" if name.endswith("legs") or quantity in ("Minv", "tau", "fd", "qdd") else "pin (5-point)"
            if quantity in ("dqdd_dtau", "dqdd_dF"):
                method = "pin Minv, J"
            rows.append((robot.name, subject, name, method, np.abs(have - want).max(), np.abs(want).max()))
    return rows


def print_rows(rows):
    print(f"{'robot':<12} {'subject':<10} {'quantity':<16} {'reference':<14} {'rel err':>9}  ok")
    for robot, subject, name, method, err, scale in rows:
        rel = err / scale
        print(f"{robot:<12} {subject:<10} {name:<16} {method:<14} {rel:9.1e}  {'ok' if rel <= TOL else 'FAIL'}")


def failures(rows):
    return [r for r in rows if not r[4] <= TOL * r[5]]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--states", type=int, default=200)
    parser.add_argument("--robots", nargs="*", default=[PAPER_ROBOT],
                        help="robot names or robot.toml paths; 'all' for every verified robot")
    args = parser.parse_args()
    names = None if args.robots == ["all"] else args.robots
    robots = select_robots(names)
    rows = []
    for robot in robots:
        rows += check_robot(robot, args.states, DEFAULT_SEED)
    print_rows(rows)
    sys.exit(1 if failures(rows) else 0)


if __name__ == "__main__":
    main()
