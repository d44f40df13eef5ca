"""The replay page of a stepping run (scenarios/step_diagonal.toml, cut to
1.5 s), in headless Chromium: the capture point the page draws is the log's
(`capture_point_x/y` of the frame's tick), while a foot swings the page shows
its planned foothold where the log plans it, and on four feet no foothold is
shown; no console error on the way.
"""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
PUSHREC = REPO / "target" / "release" / "pushrec"
sys.path.insert(0, str(HERE))
from browser import Browser  # noqa: E402

LEGS = ["LF", "LH", "RH", "RF"]


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    assert PUSHREC.is_file(), f"{PUSHREC} is missing: cargo build --release -p pushrec"
    out = tmp_path_factory.mktemp("replay_step")
    scenario = (REPO / "scenarios" / "step_diagonal.toml").read_text().replace("duration = 5.6", "duration = 1.5")
    (out / "step.toml").write_text(scenario.replace("5.6]", "1.5]"))
    subprocess.run([str(PUSHREC), "simulate", str(out / "step.toml"), "--out", str(out / "run")],
                   check=True, capture_output=True, text=True)
    with open(out / "run" / "log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    with Browser() as browser:
        browser.open((out / "run" / "replay.html").as_uri(), "window.replay && window.replay.ready")
        yield browser, rows


def row_at(rows, t):
    return min(rows, key=lambda r: abs(float(r["t"]) - t))


def test_the_page_draws_the_logged_capture_point_and_footholds(page):
    browser, rows = page
    swinging = [r for r in rows if r["step_mode"] == "swinging"]
    assert swinging, "the run takes a step"
    for t in (0.3, float(swinging[len(swinging) // 2]["t"]), 1.4):
        t = round(t / 0.005) * 0.005
        browser.evaluate(f"window.replay.seek({t})")
        row = row_at(rows, t)
        cp = browser.evaluate("window.replay.capturePoint()")
        assert abs(cp[0] - float(row["capture_point_x"])) < 2e-4 and abs(cp[1] - float(row["capture_point_y"])) < 2e-4, (t, cp)
        shown = browser.evaluate("window.replay.footholds()")
        for leg, mark in zip(LEGS, shown):
            planned = [float(row[f"foothold_{leg}_{a}"]) for a in "xyz"]
            if row[f"swing_{leg}"] == "1":
                assert mark is not None and abs(mark[0] - planned[0]) < 2e-4 and abs(mark[1] - planned[1]) < 2e-4, (t, leg, mark, planned)
            else:
                assert mark is None, (t, leg, mark)
    assert browser.errors == []
