"""pytest: the suite's own builds (pushrec per robot, the rolling test, the
Python extension) reuse the workspace's release build: no unit outside the
packages each must compile itself (``shared_builds.py``; cargo's unit graphs,
nothing is built)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import shared_builds  # noqa: E402

BUILDS = shared_builds.builds()


@pytest.fixture(scope="module")
def workspace_units():
    return shared_builds.units(shared_builds.WORKSPACE_BUILD)


@pytest.mark.parametrize("name, cmd, allowed", BUILDS, ids=[name for name, _, _ in BUILDS])
def test_build_shares_the_workspace_build(name, cmd, allowed, workspace_units):
    stray = [pkg for pkg in shared_builds.unshared(cmd, workspace_units) if pkg not in allowed]
    assert not stray, f"{name} compiles these again with other features (see workspace-hack/Cargo.toml): {stray}"
