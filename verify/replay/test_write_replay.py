"""`pushrec.write_replay`: the replay page of a run recorded outside pushrec.

- Given our own run (the log of `pushrec.simulate`), it writes the frames
  `pushrec simulate` writes for that run: the same page source, and the feet,
  contact-frame forces and slip / lift-off flags it fills in agree with the
  simulator's own.
- Bad runs raise TypeError or ValueError naming the run and the array.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pushrec

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
PUSHREC = REPO / "target" / "release" / "pushrec"
SCENARIO = HERE / "short_push.toml"
GIVEN = ("t", "q", "force_true", "force_predicted", "edge_moments", "push", "base_desired")


def embedded_data(page: Path) -> dict:
    text = page.read_text()
    start = text.index('id="replay-data">') + len('id="replay-data">')
    return json.loads(text[start:text.index("</script>", start)])


@pytest.fixture(scope="module")
def log():
    return pushrec.simulate(SCENARIO)["log"]


def run_of(log: dict, **changes) -> dict:
    run = {"label": "given", **{k: log[k] for k in GIVEN}}
    run.update(changes)
    return {k: v for k, v in run.items() if v is not None}


def test_our_run_given_from_python_gives_the_page_of_pushrec_simulate(log, tmp_path):
    assert PUSHREC.is_file(), f"{PUSHREC} is missing: cargo build --release -p pushrec"
    subprocess.run([str(PUSHREC), "simulate", str(SCENARIO), "--out", str(tmp_path / "cli")],
                   check=True, capture_output=True, text=True)
    cli = embedded_data(tmp_path / "cli" / "replay.html")["runs"][0]
    pushrec.write_replay(tmp_path / "given.html", SCENARIO, [run_of(log)])
    given = embedded_data(tmp_path / "given.html")["runs"][0]
    assert given["label"] == "given"
    # feet (kinematics at q), force_true_local (ground frame) and flags are filled in by write_replay
    for key in ("t", "q", "base_desired", "force_true", "force_predicted", "force_true_local", "feet",
                "push", "edge_moments", "mu", "flags", "push_point"):
        a, b = np.array(given[key], dtype=float), np.array(cli[key], dtype=float)
        assert a.shape == b.shape, key
        # the feet: our kinematics at q against the simulator's generated kernels, both rounded to 1e-5 m
        assert np.allclose(a, b, atol=1.01e-5 if key == "feet" else 0.0, rtol=0, equal_nan=True), key
    flags = np.array(given["flags"])
    print(f"{len(given['t'])} frames equal to `pushrec simulate`'s; {int((flags & 2).any(axis=0).sum())} feet"
          f" lift off, {int((flags & 1).any(axis=0).sum())} slip")


def test_optional_columns_are_left_out_and_the_target_defaults_to_the_first_pose(log, tmp_path):
    run = run_of(log, force_predicted=None, edge_moments=None, push=None, base_desired=None)
    pushrec.write_replay(tmp_path / "bare.html", SCENARIO, [run, run_of(log, label="full")])
    bare, full = embedded_data(tmp_path / "bare.html")["runs"]
    assert all(v is None for row in bare["force_predicted"] + bare["edge_moments"] + bare["push"] for v in row)
    assert np.allclose(np.array(bare["base_desired"]), np.array(bare["q"])[0, :6], atol=0, rtol=0)
    assert full["label"] == "full" and full["edge_moments"][0][0] is not None


def bad(log, **changes):
    return [run_of(log, **changes)]


@pytest.mark.parametrize("runs, error, message", [
    ("runs", TypeError, "runs must be a list of dicts"),
    ([], ValueError, "runs is empty"),
    ([1.0], TypeError, "runs[0] must be a dict, found float"),
])
def test_bad_run_lists_are_refused(tmp_path, runs, error, message):
    with pytest.raises(error) as e:
        pushrec.write_replay(tmp_path / "x.html", SCENARIO, runs)
    assert message in str(e.value)
    assert not (tmp_path / "x.html").exists()


def test_bad_runs_are_refused_with_the_array_named(log, tmp_path):
    n = len(log["t"])
    nan_force = log["force_true"].copy()
    nan_force[7, 2, 1] = np.nan
    cases = [
        (bad(log, q=log["q"][:, :17].copy()), ValueError, '"runs[0].q" must have shape (N, 18), found'),
        (bad(log, force_true=log["force_true"].reshape(n, 12).copy()), ValueError,
         '"runs[0].force_true" must have shape (N, 4, 3), found'),
        (bad(log, force_true=nan_force), ValueError, '"runs[0].force_true"[7, 2, 1] is not finite'),
        (bad(log, edge_moments=log["edge_moments"][:-1].copy()), ValueError,
         f"runs[0].edge_moments has {n - 1} rows, runs[0].t has {n}"),
        (bad(log, t=log["t"][::-1].copy()), ValueError, "runs[0].t must increase strictly"),
        (bad(log, q=log["q"].astype(np.float32)), TypeError, '"runs[0].q" must be a float64 array'),
        (bad(log, q=log["q"].T), ValueError, '"runs[0].q" must have shape (N, 18)'),
        (bad(log, q=np.asfortranarray(log["q"])), ValueError, "\"runs[0].q\" must be C-contiguous"),
        (bad(log, push_point=np.zeros(2)), ValueError, '"runs[0].push_point" must have 3 numbers'),
        (bad(log, label=None), ValueError, 'runs[0]: "label" is missing'),
        (bad(log, label=3), TypeError, "runs[0].label must be a str"),
        (bad(log, forces=log["force_true"]), ValueError, 'runs[0]: unknown key "forces"'),
        (bad(log, t=np.zeros(0), q=np.zeros((0, 18)), force_true=np.zeros((0, 4, 3)), force_predicted=None,
             edge_moments=None, push=None, base_desired=None), ValueError, "runs[0].t is empty"),
    ]
    for runs, error, message in cases:
        with pytest.raises(error) as e:
            pushrec.write_replay(tmp_path / "x.html", SCENARIO, runs)
        assert message in str(e.value), (message, str(e.value))
    assert not (tmp_path / "x.html").exists()


def test_an_unwritable_path_is_an_os_error(log, tmp_path):
    with pytest.raises(OSError, match="no_such_dir"):
        pushrec.write_replay(tmp_path / "no_such_dir" / "x.html", SCENARIO, [run_of(log)])
