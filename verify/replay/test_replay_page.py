"""The replay page of a real run in a real browser (headless Chromium).

`pushrec simulate` runs a 0.3 s push (short_push.toml) and writes replay.html;
Chromium opens it from file:// with no network. Checked:
- no console error and no uncaught exception;
- the 3D view draws: its pixels vary, and they change when the time changes;
- scrubbing to a time shows the base pose the log has at that time (the pose
  read back from the page's own forward kinematics against log.csv);
- the drawn feet sit where the generated kernels (`pushrec kernels`) put them
  for the drawn configuration.
"""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
PUSHREC = REPO / "target" / "release" / "pushrec"
sys.path.insert(0, str(HERE))
from browser import Browser  # noqa: E402

SCRUB_TIMES = [0.0, 0.05, 0.137, 0.2, 0.263, 0.3]


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    assert PUSHREC.is_file(), f"{PUSHREC} is missing: cargo build --release -p pushrec"
    out = tmp_path_factory.mktemp("replay")
    subprocess.run([str(PUSHREC), "simulate", str(HERE / "short_push.toml"), "--out", str(out)],
                   check=True, capture_output=True, text=True)
    html = out / "replay.html"
    assert html.is_file()
    with Browser() as browser:
        browser.open(html.as_uri(), "window.replay && window.replay.ready")
        yield browser, out


def log_rows(out: Path) -> dict[str, np.ndarray]:
    with open(out / "log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def canvas_pixels(browser: Browser) -> np.ndarray:
    rect = browser.evaluate("(() => { const r = document.getElementById('scene').getBoundingClientRect();"
                            " return [r.left, r.top, r.right, r.bottom].map(Math.round); })()")
    image = Image.open(io.BytesIO(browser.screenshot())).convert("RGB")
    scale = image.width / browser.evaluate("window.innerWidth")
    return np.asarray(image.crop(tuple(int(v * scale) for v in rect)), dtype=np.int16)


def test_no_console_errors(page):
    browser, _ = page
    for t in SCRUB_TIMES:
        browser.evaluate(f"window.replay.seek({t})")
    assert browser.errors == []


def test_scene_draws_and_moves(page):
    browser, _ = page
    browser.evaluate("window.replay.seek(0.0)")
    before = canvas_pixels(browser)
    colours = len(np.unique(before.reshape(-1, 3), axis=0))
    print(f"3D view {before.shape[1]}x{before.shape[0]} px, {colours} distinct colours")
    assert colours > 200, "the 3D view is (nearly) one colour"
    assert before.std(axis=(0, 1)).max() > 10.0
    browser.evaluate("window.replay.seek(0.3)")
    after = canvas_pixels(browser)
    changed = np.abs(after - before).max(axis=2) > 30
    print(f"{changed.mean():.1%} of the pixels change between t = 0 and 0.3 s")
    assert changed.mean() > 0.002, "the drawing does not follow the time"
    assert browser.errors == []


def test_scrubbing_shows_the_logged_base_pose(page):
    browser, out = page
    log = log_rows(out)
    names = ["x", "y", "z", "roll", "pitch", "yaw"]
    worst = 0.0
    for t in SCRUB_TIMES:
        shown = browser.evaluate(f"window.replay.seek({t})")
        assert abs(shown - t) <= 0.0026, f"seek({t}) showed t = {shown}"
        k = int(np.argmin(np.abs(log["t"] - shown)))
        assert abs(log["t"][k] - shown) < 1e-9
        pose = np.array(browser.evaluate("window.replay.basePose()"))
        logged = np.array([log[n][k] for n in names])
        worst = max(worst, float(np.abs(pose - logged).max()))
        assert np.allclose(pose, logged, atol=2e-6, rtol=0), f"t = {shown}: page {pose}, log {logged}"
    moved = log["x"][-1] - log["x"][0]
    print(f"base pose shown vs log.csv: worst {worst:.2e} (m or rad) over {len(SCRUB_TIMES)} times;"
          f" the base moved {moved:.3f} m in x")
    assert moved > 0.05      # the comparison is not between constant poses


def test_drawn_feet_match_the_generated_kernels(page):
    browser, _ = page
    frames = []
    for t in SCRUB_TIMES[1:]:
        browser.evaluate(f"window.replay.seek({t})")
        frames.append((browser.evaluate("window.replay.frame()")["q"],
                       np.array(browser.evaluate("window.replay.footPositions()"))))
    text = "".join(json.dumps({"q": q, "qd": [0.0] * 18}) + "\n" for q, _ in frames)
    lines = subprocess.run([str(PUSHREC), "kernels"], input=text, capture_output=True, text=True,
                           check=True).stdout.splitlines()
    worst = 0.0
    for (_, drawn), line in zip(frames, lines):
        kernel = np.array(json.loads(line)["feet"]).reshape(4, 3)
        worst = max(worst, float(np.abs(drawn - kernel).max()))
    print(f"drawn feet vs generated kernels: worst {worst:.2e} m")
    assert worst < 1e-9
