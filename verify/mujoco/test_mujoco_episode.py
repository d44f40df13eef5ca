"""A short closed-loop episode in MuJoCo through `pushrec serve --stdio` and
through the Python package's `pushrec.Controller`:
0.3 s on flat ground, 50 N along +x for 0.05 s from t = 0.1 s; the robot stays
up and the feet stay put."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

import common
from run_case import dump_toml, modified_scenario, run_case
from scene import load_scenario

pytestmark = pytest.mark.usefixtures("pushrec_binary")


@pytest.mark.parametrize("controller", ["serve", "package"])
@pytest.mark.parametrize("law", ["optimal", "paper"])
def test_short_episode_stays_up(law, controller):
    sc = load_scenario(common.SCENARIOS / "case_a.toml")
    sc["name"] = "mujoco_episode"
    sc["duration"] = 0.3
    sc["snapshots"] = [0.0, 0.1, 0.2]
    sc["push"].update(force=50.0, start=0.1, duration=0.05)
    sc.pop("paper", None)
    tmp = Path(tempfile.mkdtemp(prefix="pushrec_ep_"))
    path = tmp / "episode.toml"
    path.write_text(dump_toml(sc))
    r = run_case(path, law=law, controller=controller)
    print(f"{law}: fell={r.fell} max slide {r.max_slide * 1e3:.4f} mm, peak tau {r.peak_tau:.2f}, "
          f"dx {r.final_error[0] * 1e3:.2f} mm, {r.wall:.1f} s")
    assert r.not_ok == 0
    assert r.fell is None
    assert r.max_slide < 0.5e-3
    z = r.col("z")
    assert abs(z[-1] - z[0]) < 0.01
    fz = sum(r.col(f"{l}_fz") for l in ("LF", "LH", "RH", "RF"))
    assert abs(fz[0] - 50.0 * 9.81) < 5.0          # the feet carry the weight
