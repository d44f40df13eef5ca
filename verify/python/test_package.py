"""The `pushrec` Python package against the `pushrec` command line: kernels
equal `pushrec kernels`, the batched form equals the single calls, the
controller equals `pushrec serve` on a recorded pushed run, `simulate` equals
`pushrec simulate`, and every bad input raises the documented exception."""

from __future__ import annotations

import json
import subprocess
import threading
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

import pushrec
from helpers import SCENARIOS, WRITTEN_KEYS, cli_error, cli_kernels, pushrec_bin, random_states, served

ROBOT = pushrec.robot()


def test_robot_facts():
    assert len(ROBOT["coordinates"]) == 18 and ROBOT["coordinates"][:6] == ["x", "y", "z", "roll", "pitch", "yaw"]
    assert [leg["name"] for leg in ROBOT["legs"]] == ["LF", "LH", "RH", "RF"]
    assert ROBOT["total_mass"] == pytest.approx(sum(ROBOT["masses"].values()))
    assert ROBOT["torque_limits"].shape == (12,) and ROBOT["stance"].shape == (12,)
    # The stance at rest is a state the kernels accept.
    q = np.concatenate([[0, 0, 0.4, 0, 0, 0], ROBOT["stance"]])
    assert (pushrec.kernels(q, np.zeros(18))["L2"] > 0).all()


def test_kernels_equal_cli():
    q, qd = random_states(ROBOT, 200)
    reference = cli_kernels(q, qd)
    assert sorted(pushrec.KERNEL_KEYS) == sorted(set(reference[0]) - set(WRITTEN_KEYS))
    assert reference[0]["stance"] == "1234" and reference[0]["edges"] == ["41", "34", "23", "12"]
    worst = 0.0
    for i, ref in enumerate(reference):
        ours = pushrec.kernels(q[i], qd[i])
        assert sorted(ours) == sorted(pushrec.KERNEL_KEYS)
        for key in pushrec.KERNEL_KEYS:
            want = ref[key]
            got = ours[key].reshape(want.shape)
            worst = max(worst, float(np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))))
    print(f"worst relative difference to `pushrec kernels`: {worst:.1e}")
    assert worst <= 1e-15
    # Into the caller's arrays: the same dict back, holding the same values.
    out = {key: np.full(value.shape, np.nan) for key, value in pushrec.kernels(q[0], qd[0]).items()}
    for i in (0, 1, 2):
        assert pushrec.kernels(q[i], qd[i], out=out) is out
        for key in pushrec.KERNEL_KEYS:
            want = reference[i][key]
            np.testing.assert_array_equal(out[key].reshape(want.shape), want)


def test_batch_equals_single_calls():
    q, qd = random_states(ROBOT, 300, seed=3)
    batch = pushrec.kernels_batch(q, qd)
    assert sorted(batch) == sorted(pushrec.KERNEL_KEYS)
    for i in range(len(q)):
        single = pushrec.kernels(q[i], qd[i])
        for key, value in single.items():
            assert batch[key].shape == (len(q),) + value.shape
            np.testing.assert_array_equal(batch[key][i], value)
    empty = pushrec.kernels_batch(np.zeros((0, 18)), np.zeros((0, 18)))
    assert empty["M"].shape == (0, 18, 18)
    # Into the caller's arrays: the same dict back, every array overwritten with the same values.
    out = {key: np.full_like(value, np.nan) for key, value in batch.items()}
    assert pushrec.kernels_batch(q, qd, out=out) is out
    for key, value in batch.items():
        np.testing.assert_array_equal(out[key], value)


def test_batch_releases_the_gil():
    q, qd = random_states(ROBOT, 20000, seed=4)
    window = {}

    def work():
        window["start"] = time.perf_counter()
        pushrec.kernels_batch(q, qd)
        window["end"] = time.perf_counter()

    worker = threading.Thread(target=work)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    inside = [t for t in ticks if window["start"] < t < window["end"]]
    assert inside, "the main thread never ran while kernels_batch was working"


def short_case_a(tmp: Path) -> Path:
    """Case A cut to 1.2 s (the push is at 0.5-0.6 s), as a scenario file."""
    text = (SCENARIOS / "case_a.toml").read_text()
    assert text.count("\nduration = 8.0\n") == 1
    path = tmp / "case_a_short.toml"
    text = text.replace("\nduration = 8.0\n", "\nduration = 1.2\n")
    text = "\n".join("snapshots = [0.0, 0.6, 1.2]" if line.startswith("snapshots") else line
                     for line in text.splitlines())
    path.write_text(text + "\n")
    return path


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    path = short_case_a(tmp_path_factory.mktemp("recorded"))
    return path, pushrec.simulate(path)


@pytest.mark.parametrize("law", ["paper", "consistent", "optimal"])
def test_controller_equals_serve(recorded_run, law):
    path, run = recorded_run
    q, qd = run["log"]["q"], run["log"]["qd"]
    assert len(q) == 1200 and np.ptp(run["log"]["push"][:, 0]) > 0, "the recorded run includes the push"
    lines = [{"t": 0.001 * k, "q": a.tolist(), "qd": b.tolist()} for k, (a, b) in enumerate(zip(q, qd))]
    answers = served(path, lines, "--law", law)
    controller = pushrec.Controller(path, law=law)
    into = pushrec.Controller(path, law=law)
    buffer = np.full(12, np.nan)
    assert controller.law == law
    for k, reply in enumerate(answers):
        tau, diagnostics = controller.tick(q[k], qd[k])
        np.testing.assert_array_equal(tau, np.asarray(reply["tau"]))
        tau_into, _ = into.tick(q[k], qd[k], out=buffer)
        assert tau_into is buffer
        np.testing.assert_array_equal(buffer, np.asarray(reply["tau"]))
        assert diagnostics.to_dict() == reply
        assert diagnostics.stance == reply["stance"] == "1234"
        assert diagnostics.support_edges == reply["support_edges"] == ["41", "34", "23", "12"]
        assert diagnostics.qp_iterations == reply["qp_iterations"]
        assert diagnostics.fallback == reply["fallback"]
    assert controller.held_target == pytest.approx(q[0][:6].tolist(), abs=0)


def test_controller_from_dict_equals_file(recorded_run):
    path, run = recorded_run
    q, qd = run["log"]["q"], run["log"]["qd"]
    from_file = pushrec.Controller(path, backend="clarabel")
    from_dict = pushrec.Controller(tomllib.loads(path.read_text()), backend="clarabel")
    target = q[0][:6].copy()
    for k in range(0, 1200, 7):
        a, _ = from_file.tick(q[k], qd[k], base_desired=target)
        b, _ = from_dict.tick(q[k], qd[k], base_desired=target, base_rate_desired=np.zeros(6))
        np.testing.assert_array_equal(a, b)


def test_simulate_equals_cli(recorded_run, tmp_path):
    path, run = recorded_run
    out = tmp_path / "simulate"
    subprocess.run([pushrec_bin(), "simulate", str(path), "--out", str(out)], capture_output=True, check=True)
    summary = json.loads((out / "summary.json").read_text())
    ours = json.loads(json.dumps(run["summary"]))
    # QP wall times differ between runs; everything else is deterministic.
    for s in (summary, ours):
        s["metrics"].pop("qp", None)
    assert ours == summary
    log = run["log"]
    assert log["t"].shape == (1200,) and log["tau"].shape == (1200, 12) and log["force_true"].shape == (1200, 4, 3)
    assert log["fallback"].dtype == bool and log["qp_iterations"].dtype == np.int64
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    csv = np.loadtxt(out / "log.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(csv[:, header.index("t")], log["t"])
    np.testing.assert_array_equal(csv[:, header.index("x")], log["q"][:, 0])


# ---- bad input: (call, exception, message fragment) -------------------------------------------

Q0 = np.concatenate([[0, 0, 0.4, 0, 0, 0], ROBOT["stance"]])
ZERO = np.zeros(18)


def with_value(array, index, value):
    out = np.array(array, dtype=float)
    out[index] = value
    return out


BATCH_IN = (np.tile(Q0, (4, 1)), np.zeros((4, 18)))


def read_only(array):
    array.flags.writeable = False
    return array


def batch_out(drop=None, same=(), **replace):
    """Output arrays for the 4 states of BATCH_IN, one dropped or replaced, or two keys sharing one array."""
    out = {key: np.zeros((4,) + value.shape) for key, value in pushrec.kernels(Q0, ZERO).items() if key != drop}
    if same:
        out[same[1]] = out[same[0]]
    return {**out, **replace}


def single_out(drop=None, same=(), **replace):
    """Output arrays for one state, one dropped or replaced, or two keys sharing one array."""
    out = {key: np.zeros(value.shape) for key, value in pushrec.kernels(Q0, ZERO).items() if key != drop}
    if same:
        out[same[1]] = out[same[0]]
    return {**out, **replace}


BAD_KERNEL_CALLS = {
    "short q": (lambda: pushrec.kernels(np.zeros(17), ZERO), ValueError, '"q" must have 18 numbers, found 17'),
    "2-D q": (lambda: pushrec.kernels(np.zeros((2, 18)), ZERO), ValueError, '"q" must have shape (18,), found (2, 18)'),
    "float32": (lambda: pushrec.kernels(Q0.astype(np.float32), ZERO), TypeError, "must be a float64 array"),
    "int": (lambda: pushrec.kernels(Q0, np.zeros(18, dtype=int)), TypeError, '"qd" must be a float64 array'),
    "list": (lambda: pushrec.kernels(list(Q0), ZERO), TypeError, "must be a float64 NumPy array, found list"),
    "None": (lambda: pushrec.kernels(None, ZERO), TypeError, "found NoneType"),
    "strided": (lambda: pushrec.kernels(np.zeros(36)[::2], ZERO), ValueError, "C-contiguous"),
    "NaN": (lambda: pushrec.kernels(with_value(Q0, 3, np.nan), ZERO), ValueError, '"q"[3] is not finite'),
    "inf": (lambda: pushrec.kernels(Q0, with_value(ZERO, 17, np.inf)), ValueError, '"qd"[17] is not finite'),
    "batch 1-D": (lambda: pushrec.kernels_batch(Q0, ZERO), ValueError, '"q" must have shape (N, 18), found (18,)'),
    "batch cols": (lambda: pushrec.kernels_batch(np.zeros((3, 17)), np.zeros((3, 17))), ValueError, "(N, 18)"),
    "batch rows": (lambda: pushrec.kernels_batch(np.zeros((3, 18)), np.zeros((2, 18))), ValueError,
                   '"q" has 3 rows but "qd" has 2'),
    "batch NaN": (lambda: pushrec.kernels_batch(with_value(np.zeros((9, 18)), (5, 2), np.nan), np.zeros((9, 18))),
                  ValueError, '"q"[5, 2] is not finite'),
    "batch Fortran": (lambda: pushrec.kernels_batch(np.asfortranarray(np.zeros((4, 18))), np.zeros((4, 18))),
                      ValueError, "C-contiguous"),
    "batch float32": (lambda: pushrec.kernels_batch(np.zeros((4, 18), np.float32), np.zeros((4, 18))),
                      TypeError, "float64"),
    "out list": (lambda: pushrec.kernels(Q0, ZERO, out=[]), TypeError, '"out" must be a dict of float64 arrays'),
    "out key": (lambda: pushrec.kernels(Q0, ZERO, out=single_out(drop="S")), ValueError, '"out" has no "S"'),
    "out shape": (lambda: pushrec.kernels(Q0, ZERO, out=single_out(J=np.zeros((18, 12)))), ValueError,
                  '"out[\'J\']" must have shape (12, 18), found (18, 12)'),
    "out read-only": (lambda: pushrec.kernels(Q0, ZERO, out=single_out(L1=read_only(np.zeros((4, 6))))),
                      ValueError, '"out[\'L1\']" is read-only'),
    "out twice": (lambda: pushrec.kernels(Q0, ZERO, out=single_out(same=("V", "G"))), ValueError,
                  '"out[\'G\']" overlaps another array of the call'),
    "batch out list": (lambda: pushrec.kernels_batch(*BATCH_IN, out=[]), TypeError,
                       '"out" must be a dict of float64 arrays, found list'),
    "batch out key": (lambda: pushrec.kernels_batch(*BATCH_IN, out=batch_out(drop="L2")), ValueError,
                      '"out" has no "L2"'),
    "batch out shape": (lambda: pushrec.kernels_batch(*BATCH_IN, out=batch_out(M=np.zeros((3, 18, 18)))),
                        ValueError, '"out[\'M\']" must have shape (4, 18, 18), found (3, 18, 18)'),
    "batch out dtype": (lambda: pushrec.kernels_batch(*BATCH_IN, out=batch_out(V=np.zeros((4, 18), np.float32))),
                        TypeError, '"out[\'V\']" must be a float64 array'),
    "batch out read-only": (lambda: pushrec.kernels_batch(*BATCH_IN, out=batch_out(G=read_only(np.zeros((4, 18))))),
                            ValueError, '"out[\'G\']" is read-only'),
    "batch out is q": (lambda: pushrec.kernels_batch(*BATCH_IN, out=batch_out(V=BATCH_IN[0])), ValueError,
                       '"out[\'V\']" overlaps another array of the call'),
    "batch out twice": (lambda: pushrec.kernels_batch(*BATCH_IN, out=batch_out(same=("V", "G"))), ValueError,
                        '"out[\'G\']" overlaps another array of the call'),
}


@pytest.mark.parametrize("case", sorted(BAD_KERNEL_CALLS))
def test_bad_kernel_input_raises(case):
    call, exception, message = BAD_KERNEL_CALLS[case]
    with pytest.raises(exception) as info:
        call()
    assert message in str(info.value)


def test_length_message_is_the_cli_s():
    line = json.dumps({"q": [0.0] * 17, "qd": [0.0] * 18}) + "\n"
    with pytest.raises(ValueError) as info:
        pushrec.kernels(np.zeros(17), ZERO)
    assert cli_error(["kernels"], line) == f"line 1: {info.value}"


def bad_controller_calls():
    case_a = SCENARIOS / "case_a.toml"
    controller = pushrec.Controller(case_a)
    return {
        "missing file": (lambda: pushrec.Controller("no/such.toml"), ValueError, "no/such.toml: cannot read"),
        "not a scenario": (lambda: pushrec.Controller(42), TypeError, "path (str or os.PathLike) or a dict"),
        "unknown key": (lambda: pushrec.Controller({**tomllib.loads(case_a.read_text()), "bogus": 1}), ValueError,
                        "unknown field `bogus`"),
        "object in dict": (lambda: pushrec.Controller({"name": object()}), TypeError, "name: cannot put"),
        "law": (lambda: pushrec.Controller(case_a, law="fast"), ValueError, "law: unknown variant `fast`"),
        "backend": (lambda: pushrec.Controller(case_a, backend="osqp"), ValueError,
                    "backend: unknown variant `osqp`"),
        "tick NaN": (lambda: controller.tick(with_value(Q0, 0, np.nan), ZERO), ValueError, '"q"[0] is not finite'),
        "tick short": (lambda: controller.tick(Q0, np.zeros(12)), ValueError, '"qd" must have 18 numbers, found 12'),
        "tick target": (lambda: controller.tick(Q0, ZERO, base_desired=np.zeros(5)), ValueError,
                        '"base_desired" must have 6 numbers, found 5'),
        "tick rate dtype": (lambda: controller.tick(Q0, ZERO, base_rate_desired=np.zeros(6, np.float32)), TypeError,
                            '"base_rate_desired" must be a float64 array'),
        "tick out short": (lambda: controller.tick(Q0, ZERO, out=np.zeros(18)), ValueError,
                           '"out" must have 12 numbers, found 18'),
        "tick out read-only": (lambda: controller.tick(Q0, ZERO, out=read_only(np.zeros(12))), ValueError,
                               '"out" is read-only'),
        "tick out strided": (lambda: controller.tick(Q0, ZERO, out=np.zeros(24)[::2]), ValueError, "C-contiguous"),
        "tick out int": (lambda: controller.tick(Q0, ZERO, out=np.zeros(12, int)), TypeError,
                         '"out" must be a float64 array'),
        "simulate law": (lambda: pushrec.simulate(case_a, law="none"), ValueError, "law: unknown variant"),
    }


@pytest.mark.parametrize("case", sorted(bad_controller_calls()))
def test_bad_controller_input_raises(case):
    call, exception, message = bad_controller_calls()[case]
    with pytest.raises(exception) as info:
        call()
    assert message in str(info.value)


def test_scenario_messages_are_the_cli_s(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((SCENARIOS / "case_a.toml").read_text().replace("duration = 8.0", "duration = -1.0"))
    for path in (tmp_path / "missing.toml", bad):
        with pytest.raises(ValueError) as info:
            pushrec.Controller(path)
        assert cli_error(["serve", "--stdio", "--scenario", str(path)]) == str(info.value)


def test_controller_survives_bad_ticks():
    """A refused tick leaves the controller usable: the next good tick equals a fresh controller's."""
    fresh, used = pushrec.Controller(SCENARIOS / "case_a.toml"), pushrec.Controller(SCENARIOS / "case_a.toml")
    with pytest.raises(ValueError):
        used.tick(with_value(Q0, 7, np.inf), ZERO)
    with pytest.raises(ValueError):
        used.tick(Q0 + 0.01, ZERO, out=read_only(np.zeros(12)))
    assert used.held_target is None, "a refused tick holds no target"
    np.testing.assert_array_equal(fresh.tick(Q0, ZERO)[0], used.tick(Q0, ZERO)[0])
