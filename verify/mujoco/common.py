"""Paths and the pushrec subprocess helpers shared by the MuJoCo cross-check."""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))
PUSHREC = Path(os.environ.get("PUSHREC_BIN", REPO / "target" / "release" / "pushrec"))
SCENARIOS = REPO / "scenarios"


def have_pushrec() -> bool:
    return PUSHREC.is_file() and os.access(PUSHREC, os.X_OK)


def pushrec_has(subcommand: str) -> bool:
    if not have_pushrec():
        return False
    out = subprocess.run([str(PUSHREC), "--help"], capture_output=True, text=True)
    return any(line.strip().startswith(subcommand + " ") or line.strip() == subcommand
               for line in out.stdout.splitlines())


def kernels(states: list[tuple[np.ndarray, np.ndarray]]) -> list[dict]:
    """Evaluates `pushrec kernels` on (q, qd) pairs; returns one dict per state."""
    text = "".join(json.dumps({"q": list(map(float, q)), "qd": list(map(float, qd))}) + "\n"
                   for q, qd in states)
    out = subprocess.run([str(PUSHREC), "kernels"], input=text, capture_output=True, text=True, check=True)
    return [json.loads(line) for line in out.stdout.splitlines() if line.strip()]


class PackageController:
    """The controller through the `pushrec` Python package, with `Server`'s
    interface: `ask` returns the reply `serve` would give (same dict)."""

    def __init__(self, scenario: Path, law: str | None = None):
        import pushrec
        self.controller = pushrec.Controller(scenario, law=law)
        self.lines = 0

    def ask(self, t: float, q: np.ndarray, qd: np.ndarray, **extra) -> dict:
        arrays = {k: np.ascontiguousarray(v, dtype=float) for k, v in extra.items()}
        _, diagnostics = self.controller.tick(np.ascontiguousarray(q, dtype=float),
                                              np.ascontiguousarray(qd, dtype=float), **arrays)
        self.lines += 1
        return diagnostics.to_dict()

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Server:
    """`pushrec serve --stdio --scenario FILE`: one JSON line in, one out."""

    def __init__(self, scenario: Path, extra: list[str] | None = None, binary: Path | None = None):
        cmd = [str(binary or PUSHREC), "serve", "--stdio", "--scenario", str(scenario)] + (extra or [])
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, bufsize=1)
        self.lines = 0

    def ask(self, t: float, q: np.ndarray, qd: np.ndarray, **extra) -> dict:
        msg = {"t": float(t), "q": [float(x) for x in q], "qd": [float(x) for x in qd]}
        for k, v in extra.items():   # booleans ("stance", "contact") stay booleans
            msg[k] = [bool(x) if isinstance(x, (bool, np.bool_)) else float(x) for x in v]
        self.proc.stdin.write(json.dumps(msg) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        self.lines += 1
        if not line:
            err = self.proc.stderr.read()
            raise RuntimeError(f"pushrec serve closed its output after {self.lines} lines: {err}")
        return json.loads(line)

    def close(self):
        if self.proc.poll() is None:
            try:
                self.proc.stdin.close()
            except OSError:
                pass
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class ScenarioPackage:
    """A scenario (dict or path) in `pushrec.Controller`, ticked with the time and
    MuJoCo's contacts (and any other keyword `tick` takes, e.g. `command`);
    `ask` returns the reply as `serve` gives it (`Diagnostics.to_dict()`)."""

    def __init__(self, scenario):
        import pushrec
        self.c = pushrec.Controller(scenario if isinstance(scenario, dict) else Path(scenario))

    def ask(self, t, q, qd, contact, **extra):
        _, d = self.c.tick(np.ascontiguousarray(q), np.ascontiguousarray(qd), t=float(t), contact=contact,
                           **extra)
        return d.to_dict()

    def close(self):
        pass


class ScenarioServe:
    """The same through `pushrec serve --stdio --scenario FILE` (PUSHREC, or `binary`), a dict scenario
    written to a temporary file first."""

    def __init__(self, scenario, binary: Path | None = None):
        if isinstance(scenario, dict):
            from run_case import dump_toml   # run_case imports this module
            self.dir = Path(tempfile.mkdtemp(prefix="pushrec_serve_"))
            path = self.dir / "scenario.toml"
            path.write_text(dump_toml(scenario))
        else:
            path = Path(scenario)
        self.s = Server(path, binary=binary)

    def ask(self, t, q, qd, contact, **extra):
        return self.s.ask(t, q, qd, contact=contact, **extra)

    def close(self):
        self.s.close()


class BasePush:
    """A scenario's ``[push]`` on the base body (``None``: no push): the force
    (world, N) along ``direction`` through ``point`` (base frame, m) from
    ``start`` for ``duration`` s, as ``xfrc_applied`` of the base body (the
    force and its moment about the base's centre of mass)."""

    def __init__(self, push: dict | None):
        push = push or {"force": 0.0, "direction": [1.0, 0.0, 0.0], "start": 0.0, "duration": 0.0}
        direction = np.array(push["direction"], float)
        self.force = float(push["force"]) * direction / np.linalg.norm(direction)
        self.point = np.array(push.get("point", [0.0, 0.0, 0.0]), float)
        self.start, self.end = float(push["start"]), float(push["start"]) + float(push["duration"])

    def force_at(self, t: float) -> np.ndarray:
        """The force acting at time ``t`` (s), world, N."""
        return self.force.copy() if self.start <= t < self.end else np.zeros(3)

    def apply(self, scene, d, t: float) -> np.ndarray:
        """Sets ``d.xfrc_applied`` of the scene's base body for time ``t``; the force applied."""
        from state import rot_zyx, to_q
        base = scene.base_body
        force = self.force_at(t)
        if not force.any():
            d.xfrc_applied[base] = 0.0
            return force
        R = rot_zyx(*to_q(d.qpos, d.qvel, scene.joint_qpos, scene.joint_dof)[0][3:6])
        arm = R @ (self.point - scene.model.body_ipos[base])   # push point - base CoM, world
        d.xfrc_applied[base, :3] = force
        d.xfrc_applied[base, 3:] = np.cross(arm, force)
        return force


def largest_survived(fails, lower: float, upper: float, tol: float) -> tuple[float, float, str]:
    """The bisection of ``pushrec sweep`` (runtime/src/sweep/bisect.rs): ``fails(force)``
    gives the failure's name or None. Returns (largest survived, smallest failed,
    that failure), to within ``tol``: (0, lower, f) if ``lower`` already fails, and
    (upper, nan, "") if ``upper`` survives."""
    first = fails(lower)
    if first:
        return 0.0, lower, first
    lo, hi, failure = lower, upper, None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        f = fails(mid)
        if f is None:
            lo = mid
        else:
            hi, failure = mid, f
    if failure is None:
        failure = fails(upper)
        if failure is None:
            return upper, math.nan, ""
    return lo, hi, failure


def pool_map(fn, tasks: list, jobs: int, label: str) -> list:
    """fn over tasks in ``jobs`` spawned processes, in the order they finish, with a
    progress line on stderr (done, elapsed, left)."""
    out, start = [], time.time()

    def progress():
        elapsed = time.time() - start
        left = elapsed / len(out) * (len(tasks) - len(out)) if out else math.nan
        sys.stderr.write(f"\r{label}: {len(out)}/{len(tasks)}, {elapsed:.0f} s elapsed, ~{left:.0f} s left ")
        sys.stderr.flush()

    progress()
    with multiprocessing.get_context("spawn").Pool(jobs) as pool:
        for row in pool.imap_unordered(fn, tasks):
            out.append(row)
            progress()
    sys.stderr.write("\n")
    return out
