"""Check Pinocchio's generated optimal-control code against Python Pinocchio.

``pinocchio_optimal_codegen_bench --dump`` writes, per model, kernel and state,
the input x it passed and the output y it got.  Here Python Pinocchio (pin
wheel, the same version the C was generated from) evaluates the native
algorithm on exactly that x with a model of the same root:

* minv             ``computeMinverse`` (upper triangle, row by row);
* aba              ``aba(q, v, tau)`` (Convention.WORLD, as CodeGenABA);
* rnea_derivatives ``computeRNEADerivatives(q, v, a)``: dtau_dq, dtau_dv, dtau_da = M;
* aba_derivatives  ``computeABADerivatives(q, v, tau)``: ddq_dq, ddq_dv, ddq_dtau = M^-1.

Composite root: ``model_pin.root_joint()`` (pushrec's coordinates).  Acceptance:
per kernel and output, max abs error <= TOL * max |reference entry| (TOL = 1e-9).
What this checks is that the generated C computes what native Pinocchio does on
the same state; that pushrec's kernels agree with Pinocchio is verify/check_optimal.py.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from model_pin import root_joint  # noqa: E402
from robot_toml import GRAVITY, Robot  # noqa: E402

TOL = 1e-9


def models(robot: Robot) -> dict:
    out = {}
    for label, root in (("composite", root_joint()), ("freeflyer", pin.JointModelFreeFlyer())):
        model = pin.buildModelFromUrdf(str(robot.urdf_path), root)
        model.gravity.linear = np.array(GRAVITY)
        out[label] = (model, model.createData())
    return out


def reference(model, data, kernel: str, x: np.ndarray) -> dict:
    nq, nv = model.nq, model.nv
    q = x[:nq]
    if kernel == "minv":
        Minv = pin.computeMinverse(model, data, q)
        return {"Minv": Minv[np.triu_indices(nv)]}
    v, third = x[nq:nq + nv], x[nq + nv:nq + 2 * nv]
    if kernel == "aba":
        return {"ddq": pin.aba(model, data, q, v, third, pin.Convention.WORLD).copy()}
    if kernel == "rnea_derivatives":
        d = pin.computeRNEADerivatives(model, data, q, v, third)
        # dtau_da is M: upper triangle only, as for ddq_dtau below.
        return {"dtau_dq": d[0].ravel(), "dtau_dv": d[1].ravel(), "dtau_da": d[2].copy()}
    if kernel == "aba_derivatives":
        d = pin.computeABADerivatives(model, data, q, v, third)
        # ddq_dtau is M^-1; only its upper triangle is compared (Pinocchio's
        # algorithms fill the upper triangle of M and Minv; the lower one is not
        # the symmetric half: native dtau_da differed from the generated one by
        # 3.6e-3 relative there).
        return {"ddq_dq": d[0].ravel(), "ddq_dv": d[1].ravel(), "ddq_dtau": d[2].copy()}
    raise ValueError(kernel)


def check(robot: Robot, dump: Path, tol: float = TOL) -> tuple[dict, list]:
    """{(model, kernel): worst relative error}, and the failures [(model, kernel, output, rel)]."""
    ms = models(robot)
    err: dict = {}
    scale: dict = {}
    for line in dump.read_text().splitlines():
        head, xs, ys = line.split("|")
        model_name, kernel, _ = head.split()
        x, y = np.array(xs.split(), float), np.array(ys.split(), float)
        model, data = ms[model_name]
        ref = reference(model, data, kernel, x)
        i = 0
        for name, r in ref.items():
            got = y[i:i + r.size]
            i += r.size
            if name in ("ddq_dtau", "dtau_da"):
                upper = np.triu_indices(r.shape[0])
                got, r = got.reshape(r.shape)[upper], r[upper]
            key = (model_name, kernel, name)
            err[key] = max(err.get(key, 0.0), float(np.max(np.abs(got - r))))
            scale[key] = max(scale.get(key, 0.0), float(np.max(np.abs(r))))
        assert i == y.size, (kernel, i, y.size)
    worst: dict = {}
    failures = []
    for key, e in err.items():
        rel = e / max(scale[key], 1e-300)
        worst[key[:2]] = max(worst.get(key[:2], 0.0), rel)
        if not rel <= tol:
            failures.append((*key, rel))
    return worst, failures
