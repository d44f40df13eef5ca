"""`pushrec.Controller` with the step supervisor: a scenario's `[stepping]`
just works, `stepping=` switches it on, off or sets it, its ticks answer as
`pushrec serve --stdio` with the same scenario line for line (the phase,
foothold, capture point and steps included), and bad stepping arguments raise."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

import pushrec
from helpers import SCENARIOS, served

FLAT = SCENARIOS / "robots" / "starleth18" / "flat.toml"


def stepping_scenario() -> dict:
    s = tomllib.loads(FLAT.read_text())
    s["stepping"] = {}
    return s


def standing() -> np.ndarray:
    """The robot's stance with its feet' mean height on the ground (as pushrec_sim::standing_state)."""
    q = np.zeros(18)
    q[6:] = pushrec.robot()["stance"]
    feet = pushrec.kernels(q, np.zeros(18))["feet"].reshape(4, 3)
    q[2] = -feet[:, 2].mean()
    return q


def pushed_lines() -> list[dict]:
    """A standing line, then 0.4 s of a state moving 1.7 m/s diagonally; `contact` on some lines."""
    q = standing()
    qd = np.zeros(18)
    qd[:2] = 1.2
    lines = [{"t": 0.0, "q": q.tolist(), "qd": [0.0] * 18}]
    for k in range(1, 400):
        line = {"t": 0.001 * k, "q": q.tolist(), "qd": qd.tolist()}
        if k > 300:
            line["contact"] = [True, True, True, True]
        lines.append(line)
    return lines


def test_scenario_stepping_equals_serve(tmp_path):
    path = tmp_path / "stepping.toml"
    path.write_text(FLAT.read_text() + "\n[stepping]\n")
    lines = pushed_lines()
    answers = served(path, lines)
    for c in (pushrec.Controller(path), pushrec.Controller(stepping_scenario()),
              pushrec.Controller(FLAT, stepping=True)):
        assert c.stepping
        for k, (line, want) in enumerate(zip(lines, answers)):
            extra = {"contact": line["contact"]} if "contact" in line else {}
            _, d = c.tick(np.array(line["q"]), np.array(line["qd"]), t=line["t"], **extra)
            assert d.to_dict() == want, f"line {k + 1}"
    modes = [a["step_mode"] for a in answers]
    assert "swinging" in modes and answers[-1]["steps"] >= 1
    swing = next(a for a in answers if a["step_mode"] == "swinging")
    assert d.phase is not None and len(d.phase) == 4
    leg = swing["phase"].index("swing")
    assert swing["foothold"][leg] is not None and sum(f is not None for f in swing["foothold"]) == 1


def test_attributes_and_switching_off():
    c = pushrec.Controller(stepping_scenario())
    q = standing()
    _, d = c.tick(q, np.zeros(18))
    assert (d.step_mode, d.steps, d.phase, d.step_trigger) == ("standing", 0, ["stance"] * 4, None)
    assert d.foothold == [None] * 4 and len(d.capture_point) == 2
    qd = np.zeros(18)
    qd[:2] = 1.2
    _, d = c.tick(q, qd)                       # no t: one control period later
    assert d.step_mode == "swinging" and d.phase.count("swing") == 1 and d.stance != "1234"
    assert d.step_trigger in ("capture point",) or d.step_trigger.startswith("unloaded")
    off = pushrec.Controller(stepping_scenario(), stepping=False)
    assert not off.stepping
    _, d = off.tick(q, qd)
    assert (d.phase, d.foothold, d.capture_point, d.steps, d.step_mode) == (None,) * 5
    assert "phase" not in d.to_dict() and d.stance == "1234"
    assert not pushrec.Controller(FLAT).stepping


def test_bad_stepping_arguments_raise():
    with pytest.raises(ValueError, match="unknown field `swing_time`"):
        pushrec.Controller(FLAT, stepping={"swing_time": 0.3})
    with pytest.raises(ValueError, match="swing_duration"):
        pushrec.Controller(FLAT, stepping={"swing_duration": 5.0})
    with pytest.raises(TypeError, match="stepping must be None, a bool or a dict"):
        pushrec.Controller(FLAT, stepping="yes")
    with pytest.raises(ValueError, match="either \\[lift\\] or \\[stepping\\]"):
        pushrec.Controller(SCENARIOS / "lift_leg.toml", stepping=True)
    c = pushrec.Controller(FLAT, stepping={"swing_duration": 0.3})
    q = standing()
    with pytest.raises(ValueError, match='"contact" must have 4 booleans'):
        c.tick(q, np.zeros(18), contact=[True, True])
    with pytest.raises(ValueError, match=r'"contact"\[1\] must be a bool, found int'):
        c.tick(q, np.zeros(18), contact=[True, 1, True, True])
    with pytest.raises(ValueError, match='"t" must be finite'):
        c.tick(q, np.zeros(18), t=float("nan"))


def test_write_replay_draws_a_stepping_runs_swing_foot(tmp_path):
    """A run given with `stance` and `swing_target` (as verify/mujoco/stepping.py gives
    MuJoCo's) is drawn with its support triangle and the swing foot in the air."""
    c = pushrec.Controller(stepping_scenario())
    q = standing()
    qd = np.zeros(18)
    t, qs, stance, target = [], [], [], []
    for k in range(60):
        _, d = c.tick(q, qd if k else np.zeros(18), t=0.001 * k)
        qd[:2] = 1.2
        t.append(0.001 * k)
        qs.append(q.copy())
        stance.append([1.0 if p == "stance" else 0.0 for p in d.phase])
        target.append([x if x is not None else [0.0] * 3 for x in d.to_dict()["swing_target"]])
    assert min(map(sum, stance)) == 3.0, "a foot swings"
    run = {"label": "stepping", "t": np.array(t), "q": np.array(qs), "force_true": np.zeros((60, 4, 3)),
           "stance": np.array(stance), "swing_target": np.array(target)}
    page = tmp_path / "replay.html"
    pushrec.write_replay(page, stepping_scenario(), [run])
    text = page.read_text()
    start = text.index('id="replay-data">') + len('id="replay-data">')
    data = json.loads(text[start:text.index("</script>", start)])
    drawn = next(r for r in data["runs"] if r["label"] == "stepping")
    ticks = [round(tf / 0.001) for tf in drawn["t"]]          # the page's frames are a subsample
    swinging = [f for f, k in enumerate(ticks) if sum(stance[k]) == 3.0]
    assert swinging and all(len(drawn["support"][f]) == 3 for f in swinging), "the triangle while a foot swings"
    f = swinging[0]
    leg = stance[ticks[f]].index(0.0)
    assert drawn["flags"][f][leg] & 16, "the swing foot is drawn in the air"
    assert not drawn["flags"][f][leg] & 2, "not as a lift-off"
    bad = dict(run, stance=np.full((60, 4), 0.5))
    with pytest.raises(ValueError, match=r"stance\[0\]\[0\] = 0.5 must be 0 \(swing\) or 1 \(stance\)"):
        pushrec.write_replay(tmp_path / "bad.html", stepping_scenario(), [bad])
