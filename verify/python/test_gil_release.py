"""The batched optimal-control forms release the GIL: while another thread
runs a long `forward_dynamics_derivatives_batch` (or `forward_dynamics_batch`,
or `stance_map_derivatives_batch`),
the main Python thread keeps incrementing a counter.

The counter's rate during the call is compared with its rate while the other
thread sleeps (GIL released, no CPU taken) and while it runs `sum(range(…))`,
a C loop that holds the GIL throughout: there the counter moves only in the
switch intervals around the call (1 ms here), about 1 % of the sleeping
rate, which the check must see as held (so it would fail on a batch that kept
the GIL). The batch, which takes both cores from the counter too, must keep
it at 10 % of the sleeping rate or more (about 35 % measured). No timing of
the calls is asserted."""

from __future__ import annotations

import sys
import threading
import time

import numpy as np
import pytest

import pushrec


def inputs(n: int):
    rng = np.random.default_rng(7)
    stance = np.asarray(pushrec.robot()["stance"])
    k = 64
    q = np.column_stack([rng.uniform(-0.2, 0.2, (k, 2)), 0.4 + rng.uniform(-0.05, 0.05, k),
                         rng.uniform(-0.3, 0.3, (k, 3)), stance + rng.uniform(-0.4, 0.4, (k, 12))])
    qd = rng.uniform(-2.0, 2.0, (k, 18))
    tau = rng.uniform(-30.0, 30.0, (k, 12))
    forces = rng.uniform(-150.0, 150.0, (k, 12))
    reps = -(-n // k)
    return [np.ascontiguousarray(np.tile(a, (reps, 1))[:n]) for a in (q, qd, tau, forces)]


def counter_rate(target) -> tuple[float, float]:
    """Runs `target` in a thread while this thread counts; the counter's
    increments per second within the call, and the call's duration (s)."""
    window: dict[str, float] = {}

    def run():
        window["start"] = time.perf_counter()
        target()
        window["end"] = time.perf_counter()

    worker = threading.Thread(target=run)
    stamps: list[tuple[float, int]] = []
    n = 0
    worker.start()
    while worker.is_alive():
        n += 1
        if n % 256 == 0:
            stamps.append((time.perf_counter(), n))
    worker.join()
    start, end = window["start"], window["end"]
    during = [c for t, c in stamps if start <= t <= end]
    advanced = during[-1] - during[0] if len(during) >= 2 else 0
    return advanced / (end - start), end - start


@pytest.mark.parametrize("name, n", [("forward_dynamics_derivatives_batch", 20_000),
                                     ("forward_dynamics_batch", 400_000),
                                     ("stance_map_derivatives_batch", 40_000)])
def test_batch_releases_the_gil(name, n):
    call = getattr(pushrec, name)
    q, qd, tau, forces = inputs(n)
    args = (q, qd, np.ascontiguousarray(tau[:, :6])) if name.startswith("stance") else (q, qd, tau, forces)
    call(*args)  # the first call's page faults out of the way
    old = sys.getswitchinterval()
    sys.setswitchinterval(0.001)
    try:
        free, _ = counter_rate(lambda: time.sleep(0.2))
        held, held_s = counter_rate(lambda: sum(range(20_000_000)))
        batch, batch_s = counter_rate(lambda: call(*args))
    finally:
        sys.setswitchinterval(old)
    print(f"{name}: counter {free:.2e}/s beside a sleep, {held / free:.3f} of that beside a GIL-holding "
          f"C loop ({held_s * 1e3:.0f} ms), {batch / free:.3f} beside the batch of {n} ({batch_s * 1e3:.0f} ms)")
    assert batch_s > 0.03 and held_s > 0.03, "calls too short to tell"
    assert held < 0.1 * free, "the check does not see a held GIL"
    assert batch >= 0.1 * free, f"the counter stalled during {name}: {batch / free:.3f} of its rate"
