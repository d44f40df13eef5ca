"""The replay page of a MuJoCo run (verify/mujoco/run_case.py) in headless Chromium.

The MuJoCo cross-check runs short_push.toml (0.3 s, 400 N push) with the
controller in the loop (`pushrec.Controller`), logs it to CSV and writes
<stem>.replay.html beside it through `pushrec.write_replay`, and a second page
with our simulator's run of the same scenario overlaid. Checked against the
CSV that MuJoCo's state was logged to:
- no console error and no uncaught exception;
- the 3D view draws (its pixels vary) and follows the time;
- scrubbing to a time shows the base pose MuJoCo had at that time (read back
  from the page's own forward kinematics);
- the drawn feet sit where MuJoCo's foot sites were (so the joints reach the
  page in the right order);
- the overlaid page holds both runs, the MuJoCo one still at MuJoCo's pose.
"""

from __future__ import annotations

import csv
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "mujoco"))
from browser import Browser  # noqa: E402
from run_case import LEGS, replay_path, run_case  # noqa: E402
from test_replay_page import SCRUB_TIMES, canvas_pixels  # noqa: E402

READY = "window.replay && window.replay.ready"
BASE = ["x", "y", "z", "roll", "pitch", "yaw"]


@pytest.fixture(scope="module")
def mujoco_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mujoco_replay")
    run = run_case(HERE / "short_push.toml", law="optimal", controller="package")
    assert run.fell is None and run.not_ok == 0
    log = out / "short_optimal.csv"
    run.write_csv(log)
    page = run.write_replay(replay_path(log))
    overlay = run.write_replay(replay_path(log, with_ours=True), with_ours=True)
    assert page == out / "short_optimal.replay.html" and page.is_file() and overlay.is_file()
    with open(log, newline="") as f:
        rows = list(csv.DictReader(f))
    columns = {k: np.array([float(r[k]) for r in rows]) for k in rows[0] if k not in ("qp_status", "fallback")}
    try:
        with Browser() as browser:
            browser.open(page.as_uri(), READY)
            yield browser, run, columns, overlay
    finally:
        if run.scenario_path.parent.name.startswith("pushrec_mj_"):   # run_case's copy with the law set
            shutil.rmtree(run.scenario_path.parent, ignore_errors=True)


def logged_at(columns: dict, shown: float) -> int:
    k = int(np.argmin(np.abs(columns["t"] - shown)))
    assert abs(columns["t"][k] - shown) < 1e-9, f"the page shows t = {shown}, which MuJoCo did not log"
    return k


def test_no_console_errors_and_the_label(mujoco_run):
    browser, *_ = mujoco_run
    assert browser.evaluate("window.replay.runs") == ["MuJoCo, optimal"]
    for t in SCRUB_TIMES:
        browser.evaluate(f"window.replay.seek({t})")
    assert browser.errors == []


def test_scene_draws_and_moves(mujoco_run):
    browser, *_ = mujoco_run
    browser.evaluate("window.replay.seek(0.0)")
    before = canvas_pixels(browser)
    colours = len(np.unique(before.reshape(-1, 3), axis=0))
    assert colours > 200, "the 3D view is (nearly) one colour"
    assert before.std(axis=(0, 1)).max() > 10.0
    browser.evaluate("window.replay.seek(0.3)")
    changed = np.abs(canvas_pixels(browser) - before).max(axis=2) > 30
    print(f"MuJoCo page: {colours} colours at t = 0, {changed.mean():.1%} of the pixels change by 0.3 s")
    assert changed.mean() > 0.002, "the drawing does not follow the time"
    assert browser.errors == []


def test_scrubbing_shows_the_base_pose_mujoco_logged(mujoco_run):
    browser, _, columns, _ = mujoco_run
    worst = 0.0
    for t in SCRUB_TIMES:
        shown = browser.evaluate(f"window.replay.seek({t})")
        assert abs(shown - t) <= 0.0026, f"seek({t}) showed t = {shown}"
        k = logged_at(columns, shown)
        pose = np.array(browser.evaluate("window.replay.basePose()"))
        logged = np.array([columns[n][k] for n in BASE])
        worst = max(worst, float(np.abs(pose - logged).max()))
        assert np.allclose(pose, logged, atol=2e-6, rtol=0), f"t = {shown}: page {pose}, MuJoCo {logged}"
    moved = columns["x"][-1] - columns["x"][0]
    print(f"base pose shown vs MuJoCo's CSV: worst {worst:.2e} (m or rad) at {len(SCRUB_TIMES)} times;"
          f" the base moved {moved:.3f} m in x")
    assert moved > 0.05      # the comparison is not between constant poses


def test_drawn_feet_sit_on_mujocos_foot_sites(mujoco_run):
    browser, run, columns, _ = mujoco_run
    worst = 0.0
    for t in SCRUB_TIMES:
        k = logged_at(columns, browser.evaluate(f"window.replay.seek({t})"))
        drawn = np.array(browser.evaluate("window.replay.footPositions()"))
        sites = run.feet0 + np.array([[columns[f"{leg}_d{a}"][k] for a in "xyz"] for leg in LEGS])
        worst = max(worst, float(np.abs(drawn - sites).max()))
    print(f"drawn feet vs MuJoCo's foot sites: worst {worst:.2e} m")
    assert worst < 5e-6     # q is embedded to 1e-6 (m, rad)


def test_overlay_with_ours_holds_both_runs(mujoco_run):
    browser, _, columns, overlay = mujoco_run
    try:
        browser.open(overlay.as_uri(), READY)
        assert browser.evaluate("window.replay.runs") == ["ours, optimal", "MuJoCo, optimal"]
        k = logged_at(columns, browser.evaluate("window.replay.seek(0.25)"))
        mujoco = np.array(browser.evaluate("window.replay.basePose(1)"))
        ours = np.array(browser.evaluate("window.replay.basePose(0)"))
        assert np.allclose(mujoco, [columns[n][k] for n in BASE], atol=2e-6, rtol=0)
        print(f"t = 0.25 s: ours - MuJoCo base x {1e3 * (ours[0] - mujoco[0]):+.2f} mm,"
              f" pitch {1e3 * (ours[4] - mujoco[4]):+.2f} mrad")
        assert np.abs(ours - mujoco).max() < 0.02   # the same push, seen by two simulators
        assert browser.errors == []
    finally:
        browser.open("about:blank", "true")
