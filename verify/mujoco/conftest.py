"""Builds `target/release/pushrec` once per session for the MuJoCo tests, so
they never skip on a fresh tree (set PUSHREC_BIN to test another binary)."""

from __future__ import annotations

import os
import subprocess

import pytest

import common


@pytest.fixture(scope="session")
def pushrec_binary():
    if "PUSHREC_BIN" not in os.environ:
        # The selection of the robot builds (verify/check_kernels.py): it reuses `cargo test`'s build.
        print("[build] cargo build --release --workspace --bin pushrec", flush=True)
        subprocess.run(["cargo", "build", "--release", "--workspace", "--bin", "pushrec"],
                       cwd=common.REPO, check=True)
    if not common.pushrec_has("serve"):
        pytest.fail(f"{common.PUSHREC} is missing or has no `serve` subcommand")
    return common.PUSHREC
