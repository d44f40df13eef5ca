"""`pushrec.Controller` with the crawl gait: a scenario's `[walking]` runs it,
its ticks answer as `pushrec serve --stdio` with the same scenario line for
line (a `command` keyword as a line's `"command"`), and a command beyond the
gait raises ValueError naming the limit."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import pushrec
from helpers import SCENARIOS, pushrec_bin, served
from test_controller_stepping import standing

FLAT = SCENARIOS / "robots" / "starleth18" / "flat.toml"


def walking_lines() -> list[dict]:
    """Standing lines, a command on the fourth, then state-only lines."""
    q = standing().tolist()
    lines = [{"t": 0.001 * k, "q": q, "qd": [0.0] * 18} for k in range(300)]
    lines[3]["command"] = [0.08, 0.0, 0.02]
    return lines


def test_walking_ticks_equal_serve(tmp_path):
    path = tmp_path / "walking.toml"
    path.write_text(FLAT.read_text() + "\n[walking]\n")
    lines = walking_lines()
    answers = served(path, lines)
    c = pushrec.Controller(path)
    assert c.stepping, "the crawl gait runs where the supervisor would"
    for k, (line, want) in enumerate(zip(lines, answers)):
        extra = {"command": line["command"]} if "command" in line else {}
        _, d = c.tick(np.array(line["q"]), np.array(line["qd"]), t=line["t"], **extra)
        assert d.to_dict() == want, f"line {k + 1}"
    assert d.command == [0.08, 0.0, 0.02] and d.step_mode == "shifting"
    assert answers[2]["step_mode"] == "standing" and answers[3]["step_mode"] == "shifting"


def test_a_command_beyond_the_gait_raises_with_its_limit(tmp_path):
    path = tmp_path / "walking.toml"
    path.write_text(FLAT.read_text() + "\n[walking]\n")
    c = pushrec.Controller(path)
    q = standing()
    c.tick(q, np.zeros(18), t=0.0)
    with pytest.raises(ValueError, match=r"at most \("):
        c.tick(q, np.zeros(18), t=0.001, command=[2.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="needs a scenario with \\[walking\\]"):
        pushrec.Controller(FLAT).tick(q, np.zeros(18), command=[0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match="command"):
        c.tick(q, np.zeros(18), command=[0.1, 0.0])


def test_a_schedule_beyond_the_gait_is_refused_up_front(tmp_path):
    """As `pushrec simulate` and `serve` refuse it: before any tick, naming the limit."""
    path = tmp_path / "fast.toml"
    text = (SCENARIOS / "walk_forward.toml").read_text().replace("v = [0.11, 0.0, 0.0]", "v = [0.5, 0.0, 0.0]")
    path.write_text(text)
    with pytest.raises(ValueError, match=r"command\[0\] at 0.5 s: .* at most \(0.150"):
        pushrec.Controller(path)
    out = subprocess.run([pushrec_bin(), "serve", "--stdio", "--scenario", str(path)], text=True,
                         input="", capture_output=True)
    assert out.returncode != 0 and "at most (0.150" in out.stderr
