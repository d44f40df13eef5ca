#!/usr/bin/env python3
"""Which units of the suite's own builds are not shared with the workspace's.

``scripts/test`` builds ``cargo test --workspace --release --no-run`` first, and
the verification suite then builds pushrec per robot (``check_kernels.BUILD``
with ``OTHER_ROBOT_PROFILE``, in a copy of ``target/release``), the rolling test
(``check_kernels.ROLLING_TEST``)
and the Python extension (maturin into ``target/``). Those reuse the workspace's
artefacts only if cargo resolves every dependency with the same features, which
``workspace-hack/`` arranges. This compares cargo's unit graphs (``--unit-graph``,
read with ``RUSTC_BOOTSTRAP=1``; nothing is built) and lists, per build, the units
the workspace's build does not have: a unit's identity is its package, target,
mode, profile, features and, recursively, its dependencies', as in cargo's
metadata hash.

    python3 verify/shared_builds.py      # exit 1 if a build compiles more than it must
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

REPO_DIR = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_kernels  # noqa: E402

WORKSPACE_BUILD = ["cargo", "test", "--workspace", "--release", "--no-run"]
# maturin's build of python/ (python/pyproject.toml's features).
EXTENSION_BUILD = ["cargo", "build", "--release", "--manifest-path", "python/Cargo.toml",
                   "--features", "extension-module"]
# The packages each build may compile on its own: the robot's kernels and what
# uses them for a robot build; pyo3, numpy and the extension for maturin's.
ROBOT_PACKAGES = {"pushrec-generated", "pushrec-sim", "pushrec"}
EXTENSION_PACKAGES = {"pushrec-python", "pyo3", "pyo3-ffi", "pyo3-build-config", "pyo3-macros",
                      "pyo3-macros-backend", "numpy", "ndarray", "rustc-hash", "target-lexicon"}


def units(cmd: list[str]) -> dict[str, str]:
    """Unit identity -> package name, for every unit of the cargo command."""
    env = dict(os.environ, RUSTC_BOOTSTRAP="1")
    proc = subprocess.run(cmd + ["-Z", "unstable-options", "--unit-graph"], cwd=REPO_DIR, env=env,
                          capture_output=True, text=True, check=True)
    graph = json.loads(proc.stdout)["units"]
    keys: list[str | None] = [None] * len(graph)

    def key(i: int) -> str:
        if keys[i] is None:
            u = graph[i]
            deps = sorted(key(d["index"]) for d in u["dependencies"])
            text = json.dumps([u["pkg_id"], u["target"]["kind"], u["target"]["name"], u["profile"],
                               sorted(u["features"]), u["mode"], u.get("platform"), deps])
            keys[i] = hashlib.sha1(text.encode()).hexdigest()
        return keys[i]

    return {key(i): graph[i]["pkg_id"].split("#")[-1].split("@")[0] for i in range(len(graph))}


def unshared(cmd: list[str], workspace: dict[str, str]) -> list[str]:
    """Packages of the units of cmd that the workspace's build does not have."""
    return sorted({pkg for k, pkg in units(cmd).items() if k not in workspace})


def builds() -> list[tuple[str, list[str], set[str]]]:
    """(name, cargo command, the packages it may compile on its own)."""
    other = check_kernels.OTHER_ROBOT_PROFILE
    return [("robot build", check_kernels.BUILD + other, ROBOT_PACKAGES),
            ("rolling test", check_kernels.ROLLING_TEST + other + ["--no-run"], ROBOT_PACKAGES),
            ("Python extension", EXTENSION_BUILD, ROBOT_PACKAGES | EXTENSION_PACKAGES)]


def main() -> int:
    workspace = units(WORKSPACE_BUILD)
    failed = False
    for name, cmd, allowed in builds():
        extra = unshared(cmd, workspace)
        stray = [pkg for pkg in extra if pkg not in allowed]
        failed |= bool(stray)
        print(f"{name} ({' '.join(cmd)}): {len(extra)} packages not shared"
              + (f", {len(stray)} of them must be: {', '.join(stray)}" if stray else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
