"""Shared set-up of the package tests: random states, the `pushrec` binary."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
PUSHREC = Path(os.environ.get("PUSHREC_BIN", REPO / "target" / "release" / "pushrec"))
SCENARIOS = REPO / "scenarios"


def pushrec_bin() -> str:
    """The CLI binary the package is compared with (built by `cargo test --release` in scripts/test)."""
    assert PUSHREC.is_file(), f"{PUSHREC} missing: run `cargo build --release -p pushrec` first"
    return str(PUSHREC)


def served(scenario: Path, lines: list[dict], *args: str) -> list[dict]:
    """`pushrec serve --stdio --scenario scenario [args]`'s answers to lines (one dict each)."""
    text = "".join(json.dumps(line) + "\n" for line in lines)
    out = subprocess.run([pushrec_bin(), "serve", "--stdio", "--scenario", str(scenario), *args], input=text,
                         capture_output=True, text=True, check=True)
    return [json.loads(answer) for answer in out.stdout.splitlines()]


def random_states(robot: dict, n: int, seed: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """n states as in verify/: joints across their range, base angles within
    ±0.5 rad, velocities up to 10 rad/s and 2 m/s."""
    rng = np.random.default_rng(seed)
    ranges = np.nan_to_num(robot["joint_ranges"], nan=np.pi)
    ranges[np.isnan(robot["joint_ranges"][:, 0]), 0] = -np.pi
    q = np.empty((n, 18))
    q[:, :3] = rng.uniform(-1.0, 1.0, (n, 3))
    q[:, 3:6] = rng.uniform(-0.5, 0.5, (n, 3))
    q[:, 6:] = rng.uniform(ranges[:, 0], ranges[:, 1], (n, 12))
    qd = np.empty((n, 18))
    qd[:, :3] = rng.uniform(-2.0, 2.0, (n, 3))
    qd[:, 3:] = rng.uniform(-10.0, 10.0, (n, 15))
    return q, qd


def cli_kernels(q: np.ndarray, qd: np.ndarray, stance: list[bool] | None = None) -> list[dict]:
    """`pushrec kernels` on the rows of q, qd (with `"stance"` on every line when given): one dict
    per state, the numbers as arrays; `"stance"` (e.g. "123") and `"edges"` (e.g. ["31", ...]) as written."""
    extra = {} if stance is None else {"stance": [bool(s) for s in stance]}
    text = "".join(json.dumps({"q": a.tolist(), "qd": b.tolist(), **extra}) + "\n" for a, b in zip(q, qd))
    out = subprocess.run([pushrec_bin(), "kernels"], input=text, capture_output=True, text=True, check=True)
    return [{k: v if k in WRITTEN_KEYS else np.asarray(v, dtype=float) for k, v in json.loads(line).items()}
            for line in out.stdout.splitlines() if line.strip()]


#: The keys of `pushrec kernels` that are not arrays: the stance set and its support edges, as written.
WRITTEN_KEYS = ("stance", "edges")


def cli_error(args: list[str], stdin: str = "") -> str:
    """The message a failing CLI call prints (without its `error: ` prefix)."""
    out = subprocess.run([pushrec_bin(), *args], input=stdin, capture_output=True, text=True)
    assert out.returncode != 0, f"{args} succeeded"
    return out.stderr.strip().removeprefix("error: ")
