#!/usr/bin/env python3
"""Check the stance-set rows of ``pushrec kernels`` (S_P, c_P, L1_P, L2_P) against
Pinocchio, CasADi and the whole-body Newton-Euler equations.

For every robot and stance set (conventions, *Stance sets*: 1234, 123, 124, 134,
234, the diagonals 13 and 24, and the adjacent pairs 12, 14, 23, 34) on random
states (``check_kernels.draw_states``, seeded, keeping only states whose legs'
Jacobians have condition numbers <= 100; ball feet get random ground normals),
the binary's answer to a line with
``"stance": [4 booleans]`` (``pushrec kernels`` and ``--generic``) is compared
with:

* **Pinocchio**: S_P and c_P solved from Pinocchio's foot Jacobians and J̇q̇
  (``model_pin.stance_set_map``: each stance leg's joints from
  ``J_i q̈ + J̇_i q̇ = 0``, a swing leg's rows the identity on its entries of β);
  L¹_P and L²_P assembled from the segment-CoM Jacobians and accelerations
  (``model_pin.edge_rows``); and ``L¹_P β̈ + L²_P`` at a random β̈ (swing
  entries included) against the edge moments summed directly over the segments
  from Pinocchio's CoM accelerations at ``q̈ = S_P β̈ + c_P`` (forward
  kinematics with that q̈).
* **CasADi** (``model_casadi.build_stance_functions``): S_P, c_P from the
  symbolic contact Jacobian, ``L¹ = ∂M_e/∂β̈``, ``L² = M_e(β̈ = 0)``.
  CasADi is also compared with Pinocchio, which validates the references.
* **Newton-Euler** (physics identity): Pinocchio's M, h = V + G, the stance
  feet's J and J̇q̇ and random joint torques τ give q̈ and the contact forces F
  from ``[M −J_Pᵀ; J_P 0][q̈; F] = [[0; τ] − h; −J̇_P q̇]`` (swing feet free).
  Whole-body Newton-Euler about any point P, with the joint torques internal:
  ``Σ_k (p_k − P) × m_k (g − a_k) = Σ_k (I_k ω̇_k + ω_k × I_k ω_k) − Σ_c (p_c − P) × F_c``,
  so with P = P_j on edge ij, projected on e_ij (the stance feet on the edge
  drop out):
  ``M_e(β̈) = e · Σ_k (I_k ω̇_k + ω_k × I_k ω_k) − Σ_{c off the edge} e · ((p_c − P_j) × F_c)``,
  with β̈ = (q̈[0:6], the swing legs' q̈), the rotational terms (world frame,
  about each segment's CoM) from Pinocchio's body velocities, accelerations and
  inertias at that q̈. Also ``S_P β̈ + c_P = q̈`` (the stance feet stay put).
  Two feet down: both forces lie on the segment, so the two opposite "edges"
  carry the rotational term about the segment line alone and ``M_21 = −M_12``.
* Four feet: the answer with ``"stance"`` equals the one without, bit for bit.

Acceptance: max abs error <= tol * max |entry| of the reference over the sample
(``check_kernels.Row``), tol 1e-9 for the kernel comparisons, 1e-8 for the
Newton-Euler identity (it goes through a 30-odd-unknown KKT solve).
Exit status 1 on any FAIL.

    .venv/bin/python verify/check_stance_sets.py [--robots all | starleth18 hyq ...]
        [--states 200] [--sets 123 13] [--skip-build | --build]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_kernels as ck  # noqa: E402
from model_casadi import build_stance_functions, evaluate_batch  # noqa: E402
from model_pin import LWA, PinModel, edge_rows, stance_set_map  # noqa: E402
from robot_toml import (GRAVITY, REPO_DIR, STANCE_SETS, Robot, beta_columns,  # noqa: E402
                        stance_edges, stance_mask)

TOL = ck.TOL
IDENTITY_TOL = 1e-8
DEFAULT_STATES = 200
# Other states than check_kernels' (DEFAULT_SEED), drawn the same way.
STANCE_SEED = ck.DEFAULT_SEED + 23
ROWS = ("S", "c", "L1", "L2")
# States are kept only if every leg's 3x3 Jacobian has condition number <= this
# (check_kernels redraws above 1e4): one state near a singularity would set the
# scale of S and c for the whole sample and hide errors at all the others.
STANCE_MAX_COND = 100.0


@dataclasses.dataclass
class StanceRow(ck.Row):
    """A :class:`check_kernels.Row` with its own tolerance."""
    tol: float = TOL

    @property
    def passed(self) -> bool:
        return not self.note and self.err <= self.tol * self.scale


def row(robot, subject, kernel, reference, got, want, tol=TOL) -> StanceRow:
    """Max abs error of got vs want over the sample, scaled by max |want|."""
    got, want = np.asarray(got, float), np.asarray(want, float)
    r = StanceRow(robot, subject, kernel, reference, float(np.abs(got - want).max()),
                  float(np.abs(want).max()), tol=tol)
    if not np.isfinite(got).all():
        r.note = "non-finite output"
    return r


def failed(robot, subject, note) -> StanceRow:
    return StanceRow(robot, subject, "*", "-", note=note)


def edge_names(stance: str) -> list[str]:
    return [f"{i}{j}" for i, j in stance_edges(stance)]


# --------------------------------------------------------------------------
# Pinocchio: per-state quantities, stance-set rows, direct moments, KKT
# --------------------------------------------------------------------------

def draw_states(robot: Robot, n: int, seed: int, pm: PinModel):
    """The first n of ``check_kernels.draw_states``' states (same seed) whose legs'
    condition numbers are all <= STANCE_MAX_COND; also how many were passed over."""
    m = n
    while True:
        Q, QD, redrawn = ck.draw_states(robot, 2 * m, seed, pm)
        cond = np.array([ck.leg_conditions(pm.kernels(q, qd)["J"]).max() for q, qd in zip(Q, QD)])
        keep = np.flatnonzero(cond <= STANCE_MAX_COND)
        if len(keep) >= n:
            last = keep[n - 1]
            return Q[keep[:n]], QD[keep[:n]], redrawn + last + 1 - n
        m *= 2


class PinStance:
    """Pinocchio quantities of one robot at one state, shared by all sets."""

    def __init__(self, pm: PinModel, q, qd, normals):
        self.pm, self.q, self.qd = pm, q, qd
        k = pm.kernels(q, qd, normals)
        self.M, self.h = k["M"], k["V"] + k["G"]
        self.J, self.Jdot_qd = k["J"].reshape(4, 3, 18), k["Jdot_qd"].reshape(4, 3)
        self.feet = k["feet"].reshape(4, 3)
        self.p_com, self.J_com, self.a0_com = pm._point_terms(pm.com_frames)

    def rows(self, stance: str) -> dict[str, np.ndarray]:
        S, c = stance_set_map(self.J, self.Jdot_qd, stance)
        L1, L2 = edge_rows(self.feet, S, c, self.pm.masses, self.p_com, self.J_com, self.a0_com,
                           stance_edges(stance))
        return {"S": S, "c": c, "L1": L1, "L2": L2}

    def motion(self, qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """At q̈: the segment CoM accelerations (K, 3) and the world-frame sum
        Σ_k (I_k ω̇_k + ω_k × I_k ω_k) about each segment's CoM (3)."""
        pm, model, data = self.pm, self.pm.model, self.pm.data
        pin.forwardKinematics(model, data, pm.to_pin(self.q), pm.to_pin(self.qd), pm.to_pin(qdd))
        pin.updateFramePlacements(model, data)
        acc = np.array([pin.getFrameClassicalAcceleration(model, data, f, LWA).linear
                        for f in pm.com_frames])
        rot = np.zeros(3)
        for f in pm.com_frames:
            i = model.frames[f].parentJoint
            I, w, dw = model.inertias[i].inertia, data.v[i].angular, data.a[i].angular
            rot += data.oMi[i].rotation @ (I @ dw + np.cross(w, I @ w))
        return acc, rot

    def direct_moments(self, stance: str, qdd: np.ndarray) -> np.ndarray:
        """M_e = e · Σ_k (p_k − P_j) × m_k (g − a_k) at q̈, for the set's edges."""
        acc, _ = self.motion(qdd)
        force = self.pm.masses[:, None] * (np.array(GRAVITY) - acc)
        out = []
        for i, j in stance_edges(stance):
            e = self.feet[i - 1] - self.feet[j - 1]
            e /= np.linalg.norm(e)
            out.append(e @ np.cross(self.p_com - self.feet[j - 1], force).sum(axis=0))
        return np.array(out)

    def kkt(self, stance: str, tau: np.ndarray):
        """q̈ and the stance feet's contact forces (k, 3) under joint torques τ."""
        legs = [l for l, down in enumerate(stance_mask(stance)) if down]
        J_P = np.concatenate([self.J[l] for l in legs])
        n = len(J_P)
        K = np.block([[self.M, -J_P.T], [J_P, np.zeros((n, n))]])
        rhs = np.concatenate([np.concatenate([np.zeros(6), tau]) - self.h,
                              -np.concatenate([self.Jdot_qd[l] for l in legs])])
        x = np.linalg.solve(K, rhs)
        return x[:18], dict(zip(legs, x[18:].reshape(-1, 3)))

    def newton_euler_moments(self, stance: str, qdd: np.ndarray, forces: dict) -> np.ndarray:
        """The edge moments the whole-body Newton-Euler equations give at q̈ with
        contact forces ``forces`` (leg -> F): the rotational term along e minus
        the moments of the forces of the feet off the edge (two feet: none)."""
        _, rot = self.motion(qdd)
        out = []
        for i, j in stance_edges(stance):
            P_j = self.feet[j - 1]
            e = self.feet[i - 1] - P_j
            e /= np.linalg.norm(e)
            off = [l for l in forces if l + 1 not in (i, j)]
            out.append(e @ rot - sum(e @ np.cross(self.feet[l] - P_j, forces[l]) for l in off))
        return np.array(out)


def draws(stance: str, n: int, seed: int, tau_scale: float):
    """Random β̈ (base ±5, swing joints ±20) and joint torques (±tau_scale) per state."""
    rng = np.random.default_rng([seed, int(stance)])
    dim = len(beta_columns(stance))
    beta_dd = np.concatenate([rng.uniform(-5, 5, (n, 6)), rng.uniform(-20, 20, (n, dim - 6))], axis=1)
    return beta_dd, rng.uniform(-tau_scale, tau_scale, (n, 12))


# --------------------------------------------------------------------------
# Binary
# --------------------------------------------------------------------------

def run_stance_binary(binary: Path, Q, QD, normals, stance: str, generic: bool):
    """Pipe the states with ``"stance"`` through ``pushrec kernels [--generic]``;
    S (N, 18, dim), c (N, 18), L1 (N, m, dim), L2 (N, m) as arrays."""
    mask = list(stance_mask(stance))
    lines = "".join(json.dumps({"q": q.tolist(), "qd": qd.tolist(), "normals": nn.reshape(12).tolist(),
                                "stance": mask}) + "\n" for q, qd, nn in zip(Q, QD, normals))
    cmd = [str(binary), "kernels"] + (["--generic"] if generic else [])
    proc = subprocess.run(cmd, input=lines, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
    records = [json.loads(line) for line in proc.stdout.splitlines() if line.strip()]
    if len(records) != len(Q):
        raise RuntimeError(f"{len(records)} output lines for {len(Q)} states")
    dim, m = len(beta_columns(stance)), len(stance)
    shapes = {"S": (18, dim), "c": (18,), "L1": (m, dim), "L2": (m,)}
    out = {}
    for name, shape in shapes.items():
        if name not in records[0]:
            raise RuntimeError(f"output has no key {name!r} (a binary from before stance sets?)")
        arr = np.array([r[name] for r in records], dtype=float)
        if arr.shape[1:] != shape:
            raise RuntimeError(f"{name} has shape {arr.shape[1:]}, want {shape}")
        out[name] = arr
    for r in records:
        if r.get("stance") != stance or r.get("edges") != edge_names(stance):
            raise RuntimeError(f"answered stance {r.get('stance')!r} edges {r.get('edges')}, "
                               f"want {stance!r} {edge_names(stance)}")
    return out


def answers_stance(binary: Path) -> bool:
    """Whether ``binary kernels`` takes a stance set (a build from 814daa4 on):
    one line with ``"stance"`` is answered with the set and its edges."""
    line = json.dumps({"q": [0, 0, 0.5] + [0.1, 0.5, -0.9] * 5, "qd": [0] * 18,
                       "stance": [True, True, True, False]})
    try:
        proc = subprocess.run([str(binary), "kernels"], input=line + "\n", capture_output=True,
                              text=True, timeout=60)
        answer = json.loads(proc.stdout)
    except (OSError, ValueError, subprocess.TimeoutExpired):
        return False
    return proc.returncode == 0 and answer.get("stance") == "123" and answer.get("edges") == ["31", "23", "12"]


def stance_binary(robot: Robot, build: str) -> tuple[Path | None, str]:
    """(binary, '') or (None, why not). ``build``: 'always' (check_kernels.build_binary
    first), 'missing' (build only if check_kernels.find_binary has none that takes
    a stance set), 'never'."""
    binary = None if build == "always" else ck.find_binary(robot)
    if binary is not None and answers_stance(binary):
        return binary, ""
    if build == "never":
        return None, (f"no binary for {robot.name} that takes a stance set "
                      f"({binary or ck.binary_path(robot)}; build it, or run without --skip-build)")
    error = ck.build_binary(robot)
    if error:
        return None, error
    binary = ck.find_binary(robot)
    if binary is None or not answers_stance(binary):
        return None, f"{binary or ck.binary_path(robot)} does not take a stance set after building"
    return binary, ""


# --------------------------------------------------------------------------
# One robot
# --------------------------------------------------------------------------

def check_robot(robot: Robot, n_states: int = DEFAULT_STATES, seed: int = STANCE_SEED,
                sets=STANCE_SETS, build: str = "missing") -> list[StanceRow]:
    """All stance-set rows of one robot (every set in ``sets``)."""
    t0 = time.time()
    pm = PinModel(robot)
    Q, QD, redrawn = draw_states(robot, n_states, seed, pm)
    balls = any(robot.foot_radii)
    normals = ck.draw_normals(n_states, seed) if balls else np.tile([0.0, 0.0, 1.0], (n_states, 4, 1))
    print(f"[{robot.name}] {n_states} states (seed {seed}; {redrawn} passed over, a leg "
          f"condition number over {STANCE_MAX_COND:g}), "
          f"sets {' '.join(sets)}", flush=True)
    states = [PinStance(pm, q, qd, nn) for q, qd, nn in zip(Q, QD, normals)]
    tau_scale = 2 * np.abs(states[0].h[6:]).max()   # twice the largest joint torque of state 0
    casadi = build_stance_functions(robot, sets)
    binary, error = stance_binary(robot, build)
    name, rows = robot.name, []
    for stance in sets:
        refs = {"pin": {}, "casadi": evaluate_batch(casadi[stance], Q, QD, normals)}
        per_state = [s.rows(stance) for s in states]
        refs["pin"] = {k: np.array([p[k] for p in per_state]) for k in ROWS}
        rows += [row(name, f"casadi {stance}", k, "pin", refs["casadi"][k], refs["pin"][k]) for k in ROWS]

        beta_dd, tau = draws(stance, n_states, seed, tau_scale)
        cols = beta_columns(stance)
        direct = np.array([s.direct_moments(stance, p["S"] @ b + p["c"])
                           for s, p, b in zip(states, per_state, beta_dd)])
        kkt = [s.kkt(stance, t) for s, t in zip(states, tau)]
        qdd_kkt = np.array([k[0] for k in kkt])
        beta_kkt = qdd_kkt[:, cols]
        newton_euler = np.array([s.newton_euler_moments(stance, qdd, forces)
                                 for s, (qdd, forces) in zip(states, kkt)])

        def moment_rows(subject, got):
            out = [row(name, subject, "L1 b + L2", "pin direct", affine(got, beta_dd), direct)]
            out.append(row(name, subject, "L1 b + L2 (KKT)", "Newton-Euler", affine(got, beta_kkt),
                           newton_euler, IDENTITY_TOL))
            return out

        rows += moment_rows("pin " + stance, refs["pin"]) + moment_rows("casadi " + stance, refs["casadi"])
        for generic in (False, True):
            subject = f"rust{' --generic' if generic else ''} {stance}"
            if error:
                rows.append(failed(name, subject, error))
                continue
            try:
                got = run_stance_binary(binary, Q, QD, normals, stance, generic)
            except (RuntimeError, OSError, ValueError, subprocess.TimeoutExpired) as exc:
                print(f"[{name}] {subject}: {exc}", flush=True)
                rows.append(failed(name, subject, str(exc).splitlines()[0][:160]))
                continue
            for ref_name, ref in refs.items():
                rows += [row(name, subject, k, ref_name, got[k], ref[k]) for k in ROWS]
            rows += moment_rows(subject, got)
            qdd_rust = np.einsum("nvb,nb->nv", got["S"], beta_kkt) + got["c"]
            rows.append(row(name, subject, "S b + c (KKT)", "KKT qdd", qdd_rust, qdd_kkt, IDENTITY_TOL))
            if stance == "1234":
                # Without "stance" the binary answers with the four-foot kernel: the same numbers.
                try:
                    plain = ck.run_binary(binary, Q, QD, generic, normals)
                    rows += [row(name, subject, k, "no stance (bit for bit)", got[k], plain[k], 0.0)
                             for k in ("S", "L1", "L2")]
                except (RuntimeError, OSError, ValueError, subprocess.TimeoutExpired) as exc:
                    rows.append(failed(name, subject, str(exc).splitlines()[0][:160]))
            if len(stance) == 2:
                m = affine(got, beta_dd)
                r = row(name, subject, "M_e + M_opposite", "0", m[:, 0] + m[:, 1], np.zeros(1))
                r.scale = float(np.abs(m).max())
                rows.append(r)
    print(f"[{name}] {len(rows)} checks in {time.time() - t0:.1f} s", flush=True)
    return rows


def affine(rows: dict, beta_dd: np.ndarray) -> np.ndarray:
    """L1 β̈ + L2 per state."""
    return np.einsum("neb,nb->ne", rows["L1"], beta_dd) + rows["L2"]


# --------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------

IDENTITIES = ("Newton-Euler", "KKT qdd", "0", "no stance (bit for bit)")


def category(r: StanceRow) -> str:
    """Summary column of a row: the binary against Pinocchio, CasADi or the
    identities, or the references among themselves."""
    if not r.subject.startswith("rust"):
        return "references"
    if r.reference in IDENTITIES:
        return "rust identity"
    return "rust vs pin" if r.reference.startswith("pin") else "rust vs casadi"


SUMMARY = ("rust vs pin", "rust vs casadi", "rust identity", "references")
SUMMARY_HEADER = ("robot", "set", "rust vs pin", "rust vs casadi", "rust vs Newton-Euler",
                  "references", "result")


def summary(rows: list[StanceRow]) -> list[tuple[str, ...]]:
    """Worst relative error per robot, set and column (rust and rust --generic
    pooled; 'references': CasADi vs Pinocchio, both references' L1 b + L2 vs the
    direct sum and vs Newton-Euler)."""
    table = {}
    for r in rows:
        key = (r.robot, r.subject.split()[-1])
        entry = table.setdefault(key, {c: 0.0 for c in SUMMARY} | {"ok": True})
        entry["ok"] &= r.passed
        if r.kernel != "*":
            c = category(r)
            entry[c] = max(entry[c], r.rel)
    return [(robot, stance, *(f"{v[c]:.1e}" for c in SUMMARY), "PASS" if v["ok"] else "FAIL")
            for (robot, stance), v in table.items()]


def print_summary(rows: list[StanceRow]) -> None:
    cells = [SUMMARY_HEADER] + summary(rows)
    widths = [max(len(c[i]) for c in cells) for i in range(len(SUMMARY_HEADER))]
    for c in cells:
        print("  ".join(x.ljust(w) for x, w in zip(c, widths)))


def write_markdown(rows, path: Path, n_states: int, seed: int, seconds: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"# Stance-set verification ({n_states} states per robot, seed {seed}, tolerance "
             f"{TOL:g} x max |entry|, {IDENTITY_TOL:g} for Newton-Euler; {seconds:.0f} s)", "",
             ck.md_row(SUMMARY_HEADER), "|" + "---|" * len(SUMMARY_HEADER)]
    lines += [ck.md_row(c) for c in summary(rows)]
    lines += ["", ck.md_row(ck.HEADER), "|" + "---|" * len(ck.HEADER)]
    lines += [ck.md_row(ck.row_cells(r)) for r in rows]
    path.write_text("\n".join(lines) + "\n")


def run(names=None, n_states=DEFAULT_STATES, seed=STANCE_SEED, sets=STANCE_SETS, build="missing",
        out_md=None) -> list[StanceRow]:
    t0 = time.time()
    robots = ck.select_robots(None if names in (None, ["all"]) else names)
    rows = [r for robot in robots for r in check_robot(robot, n_states, seed, sets, build)]
    bad = [r for r in rows if not r.passed]
    if bad:
        ck.print_table(bad)
    print_summary(rows)
    if out_md:
        write_markdown(rows, Path(out_md), n_states, seed, time.time() - t0)
        print(f"table written to {out_md}")
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--states", type=int, default=DEFAULT_STATES, help="random states per robot")
    parser.add_argument("--robots", nargs="+", default=["all"],
                        help="'all' (default) or robot names / robot.toml paths")
    parser.add_argument("--sets", nargs="+", default=list(STANCE_SETS), help="stance sets, e.g. 123 13")
    parser.add_argument("--seed", type=int, default=STANCE_SEED)
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--skip-build", action="store_const", dest="build", const="never",
                       help="use the binaries as they are")
    group.add_argument("--build", action="store_const", dest="build", const="always",
                       help="build every robot's binary first (check_kernels.build_binary)")
    parser.set_defaults(build="missing")
    parser.add_argument("--out-md", default=str(REPO_DIR / "target" / "verify" / "stance_sets.md"))
    args = parser.parse_args(argv)
    for s in args.sets:
        if sorted(s) != list(s) or not set(s) <= set("1234") or len(set(s)) != len(s) or len(s) < 2:
            parser.error(f"{s!r} is not a stance set of two or more feet (legs 1-4 in cycle order)")
    rows = run(args.robots, args.states, args.seed, tuple(args.sets), args.build, args.out_md)
    failed_rows = [r for r in rows if not r.passed]
    print(f"{len(rows) - len(failed_rows)}/{len(rows)} checks passed")
    return 1 if failed_rows else 0


if __name__ == "__main__":
    sys.exit(main())
