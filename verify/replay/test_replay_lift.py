"""The replay page of a run that lifts a foot (scenarios/lift_leg.toml), in
headless Chromium: while RF is in the air the page draws the triangle's three
support edges (31, 23, 12) and labels RF as in the air; the frame of its
touch-down labels the impulse; on four feet again the four edges are back; and
no console error on the way.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
PUSHREC = REPO / "target" / "release" / "pushrec"
sys.path.insert(0, str(HERE))
from browser import Browser  # noqa: E402


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    assert PUSHREC.is_file(), f"{PUSHREC} is missing: cargo build --release -p pushrec"
    out = tmp_path_factory.mktemp("replay_lift")
    subprocess.run([str(PUSHREC), "simulate", str(REPO / "scenarios" / "lift_leg.toml"), "--out", str(out)],
                   check=True, capture_output=True, text=True)
    with Browser() as browser:
        browser.open((out / "replay.html").as_uri(), "window.replay && window.replay.ready")
        yield browser, out


def labels_at(browser, t):
    browser.evaluate(f"window.replay.seek({t})")
    return browser.evaluate("window.replay.support()"), browser.evaluate("window.replay.footLabels()")


def touch_down_time(out: Path) -> float:
    import csv
    with open(out / "log.csv", newline="") as f:
        for row in csv.DictReader(f):
            if float(row["impulse_RF_z"]) != 0.0:
                return float(row["t"])
    raise AssertionError("no touch-down in log.csv")


def test_the_page_follows_the_stance_set(page):
    browser, out = page
    support, labels = labels_at(browser, 0.5)
    assert support == ["41", "34", "23", "12"] and labels[3] == ""
    support, labels = labels_at(browser, 2.0)
    assert support == ["31", "23", "12"], support
    assert labels[3] == "RF in the air", labels
    # The page plays 200 frames a second; a touch-down shows on the first frame at or after it.
    support, labels = labels_at(browser, math.ceil(touch_down_time(out) / 0.005 - 1e-9) * 0.005)
    assert support == ["41", "34", "23", "12"] and labels[3].startswith("RF touch-down") and "N·s" in labels[3], labels
    support, labels = labels_at(browser, 5.0)
    assert support == ["41", "34", "23", "12"] and labels[3] == ""
    assert browser.errors == []
