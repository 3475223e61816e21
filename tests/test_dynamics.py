"""The torque stage's threading: one thread unless asked (parallelism comes from processes and requests)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from loopkin.dynamics import PARALLEL_MIN_SAMPLES, rnea_torques
from loopkin.robots import Arm


def test_rnea_defaults_to_one_thread_and_more_on_request(arms: dict[str, Arm], monkeypatch) -> None:
    arm = arms["anthropomorphic"]
    model, data = arm.model, arm.model.createData()
    n = 4 * PARALLEL_MIN_SAMPLES  # enough samples for the batched call on any number of cores
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.normal(size=(n, 3)) for _ in range(3))
    seen: list[int] = []
    real = pin.rneaInParallel

    def spy(threads: int, *args: object) -> None:
        seen.append(threads)
        real(threads, *args)

    monkeypatch.setattr(pin, "rneaInParallel", spy)
    one = rnea_torques(model, data, q, qd, qdd)
    two = rnea_torques(model, data, q, qd, qdd, num_threads=2)
    assert seen == [1, 2]
    np.testing.assert_array_equal(one, two)  # same algorithm per sample: bit for bit
