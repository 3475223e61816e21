"""Session fixtures for the arm tests: each URDF is parsed once, the paper's path is sampled once.

Hypothesis: no per-example deadline (the machines are shared and noisy; speed is measured in benchmarks/), and in
CI a derandomized run so a red CI is reproducible; locally every run draws new examples.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import settings

from loopkin.crosschecks import tool_positions as fk_positions
from loopkin.inputs import FloatArray
from loopkin.robots import ARM_NAMES, Arm, load_arm
from loopkin.trajectory import CartesianSamples, Plan, plan_loop
from paper_corner import CORNER, DELTA, VMAX

settings.register_profile("local", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True, print_blob=True)
settings.load_profile("ci" if os.environ.get("CI") else "local")


@pytest.fixture(scope="session")
def arms() -> dict[str, Arm]:
    """The three arms on their default bases. Shared by every test: do not modify them."""
    return {name: load_arm(name) for name in ARM_NAMES}


@pytest.fixture(scope="session", params=ARM_NAMES)
def arm(request: pytest.FixtureRequest, arms: dict[str, Arm]) -> Arm:
    """Each arm in turn (read-only)."""
    return arms[request.param]


@pytest.fixture(scope="session")
def paper_plan() -> Plan:
    """Table 1's plan (B, M, E, Δ = 0.02 m, v_max = 0.25 m/s; tests/paper_corner.py). Shared: do not modify it."""
    return plan_loop(*CORNER, vmax=VMAX, delta=DELTA)


@pytest.fixture(scope="session")
def paper_samples(paper_plan: Plan) -> CartesianSamples:
    """Table 1's path (B, M, E, Δ = 0.02 m, v_max = 0.25 m/s) sampled every 1 ms in the world frame: 815 samples."""
    return paper_plan.sample_uniform(0.001)


@pytest.fixture(scope="session")
def tool_positions() -> Callable[[Arm, FloatArray], FloatArray]:
    """Pinocchio FK of the tool frame: ``f(arm, q (N, nq)) -> (N, 3)`` [m] in the arm's base frame."""

    def positions(arm: Arm, q: FloatArray) -> FloatArray:
        return fk_positions(arm.model, arm.model.createData(), arm.tool_frame_id, np.atleast_2d(q))

    return positions
