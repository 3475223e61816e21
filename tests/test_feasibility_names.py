"""The keywords of loopkin.feasibility spell the parameter table's names (``fit_samples``, ``vmax``); the old
spellings (``samples=``, ``corner_plans(v_max=)``) still work for one release: the same answer, exactly, and a
DeprecationWarning naming the new one; both at once is an error naming the new one."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from loopkin.arms.registry import arm_from_spec
from loopkin.errors import InvalidInput
from loopkin.feasibility import FIT_SAMPLES, compare, corner_plans, fit, fit_times, place, radius_sweep
from loopkin.paths.polyline import plan_polyline
from loopkin.robots import Arm, arm_spec, base_pose
from loopkin.trajectory import plan_loop
from paper_corner import CORNER, DELTA, VMAX

#: A small grid: these tests compare two spellings of one call, not the fit's accuracy.
GRID = 120


def _new_and_old(call: Callable[..., Any], new: str, old: str, value: Any) -> tuple[Any, Any]:
    """``call`` with ``new=value`` (no warning allowed) and with ``old=value`` (a DeprecationWarning naming
    ``new``, at the caller's line); both at once refused naming ``new``."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fresh = call(**{new: value})
    with pytest.warns(DeprecationWarning, match=rf"^{old}= is now {new}= ") as caught:
        aliased = call(**{old: value})
    assert caught[0].filename == __file__  # the warning points at the caller's line, not into loopkin
    with pytest.raises(InvalidInput, match=rf"^{new}: given twice"):
        call(**{new: value, old: value})
    return fresh, aliased


def test_fit_takes_fit_samples(arms: dict[str, Arm]) -> None:
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    fresh, aliased = _new_and_old(
        lambda **k: fit(plan, arms["scara"], refine=False, **k), "fit_samples", "samples", GRID
    )
    assert fresh.record() == aliased.record()
    # the keyword reaches the grid: fit_times's grid of that size (a few more: a minimum on each smooth piece)
    assert fresh.samples == len(fit_times(plan, GRID)[0]) < len(fit_times(plan, FIT_SAMPLES)[0])


def test_compare_takes_fit_samples(arms: dict[str, Arm]) -> None:
    plans = {"loop": plan_loop(*CORNER, vmax=VMAX, delta=DELTA)}
    fresh, aliased = _new_and_old(
        lambda **k: compare(plans, [arms["scara"]], np.array(CORNER), common_speed=VMAX, **k),
        "fit_samples",
        "samples",
        GRID,
    )
    assert fresh.record() == aliased.record()
    assert [f.samples for f in fresh.fits.values()] == [len(fit_times(plans["loop"], GRID)[0])]


def test_radius_sweep_takes_fit_samples(arms: dict[str, Arm]) -> None:
    def loop(radius: float) -> Any:
        return plan_polyline(list(CORNER), "loop", vmax=VMAX, radius=radius)

    fresh, aliased = _new_and_old(
        lambda **k: radius_sweep(loop, arms["scara"], [0.01, 0.02], **k), "fit_samples", "samples", GRID
    )
    assert fresh.record() == aliased.record()
    # the grid reaches each fit: the sweep's speeds are those of fit on that grid (same code path, exact)
    assert fresh.v_max[0] == fit(loop(0.01), arms["scara"], fit_samples=GRID).v_max


def test_place_takes_fit_samples() -> None:
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    search = {"popsize": 1, "maxiter": 1, "starts": 1, "local_evaluations": 2, "top": 1, "seed": 0}
    fresh, aliased = _new_and_old(lambda **k: place(plan, "scara", **search, **k), "fit_samples", "samples", GRID)
    assert fresh.record() == aliased.record()
    # the keyword reaches the search's fits: a start's score is fit's speed on that grid at that base (exact)
    start = fresh.starts[0]
    assert start.score > 0.0, start.reason
    arm = arm_from_spec(arm_spec("scara"), base_pose(start.xyz, start.yaw))
    assert start.score == fit(plan, arm, fit_samples=GRID, refine=False).v_max


def test_corner_plans_takes_vmax() -> None:
    (fresh, missing), (aliased, missing_old) = _new_and_old(
        lambda **k: corner_plans(list(CORNER), ("loop", "stop"), delta=DELTA, **k),
        "vmax",
        "v_max",
        VMAX,
    )
    assert missing == missing_old and fresh.keys() == aliased.keys() == {"loop", "stop"}
    for name, plan in fresh.items():
        assert plan.v_max == aliased[name].v_max == VMAX
        t = np.linspace(0.0, plan.duration, 7)
        np.testing.assert_array_equal(plan.sample(t).position, aliased[name].sample(t).position)  # exact: one code


def test_api_compare_takes_fit_samples() -> None:
    """loopkin.api.compare's old ``samples=`` goes through the same alias as the library's (inputs.renamed_keyword)."""
    from loopkin import api

    request = api.SolveRequest(arm="scara")  # the paper's corner, Δ and speed
    fresh, aliased = _new_and_old(
        lambda **k: api.compare(request, strategies=["loop"], **k), "fit_samples", "samples", GRID
    )
    assert fresh.comparison.record() == aliased.comparison.record()
    loop = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    assert [f.samples for f in fresh.comparison.fits.values()] == [len(fit_times(loop, GRID)[0])]


def test_fit_and_compare_refuse_a_bad_jerk_rule_alike(arms: dict[str, Arm]) -> None:
    """One check, one message: compare refuses before any fit (not a row left out)."""
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    expected = r"^jerk_impulses: 'maybe'.*'infeasible' or 'ignore'"
    with pytest.raises(InvalidInput, match=expected):
        fit(plan, arms["scara"], fit_samples=GRID, jerk_impulses="maybe")
    with pytest.raises(InvalidInput, match=expected):
        compare(
            {"loop": plan},
            [arms["scara"]],
            np.array(CORNER),
            common_speed=VMAX,
            fit_samples=GRID,
            jerk_impulses="maybe",
        )
