"""One spelling per parameter: the Python keyword is ``vmax`` (as the CLI's ``--vmax`` and the HTTP ``vmax``); the
old ``v_max=`` still works for one release, with a DeprecationWarning naming the new spelling."""

import inspect
import warnings

import numpy as np
import pytest

import loopkin
from loopkin import InvalidInput, plan_loop
from loopkin.paths.polyline import plan_polyline

B, M, E = (0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1)
W = [(0, 0, 0), (0.4, 0, 0.1), (0.4, 0.4, 0), (0.8, 0.5, 0.2)]
DT = 0.001  # [s] sampling step of the comparisons


def _same_samples(a, b):
    """Both plans sample to the same bits (the alias must not change a single number)."""
    sa, sb = a.sample_uniform(DT), b.sample_uniform(DT)
    for name in ("t", "position", "velocity", "acceleration", "jerk"):
        np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name), err_msg=name)


@pytest.mark.parametrize(
    ("planner", "args", "keywords"),
    [(plan_loop, (B, M, E), {"delta": 0.02}), (plan_polyline, (W, ["loop", "blend"]), {"tolerance": 0.004})],
)
def test_vmax_is_the_keyword_and_v_max_a_deprecated_alias(planner, args, keywords):
    assert "vmax" in inspect.signature(planner).parameters
    assert "v_max" not in inspect.signature(planner).parameters  # the docs show the new spelling only
    new = planner(*args, vmax=0.3, **keywords)
    with pytest.warns(DeprecationWarning, match=r"v_max= is now vmax=") as caught:
        old = planner(*args, v_max=0.3, **keywords)
    assert caught[0].filename == __file__  # the warning points at the caller's line, not at loopkin
    assert old.v_max == new.v_max == 0.3  # the output attribute keeps its name
    _same_samples(old, new)


def test_both_spellings_at_once_are_refused_naming_vmax():
    with pytest.raises(InvalidInput) as info:
        plan_loop(B, M, E, vmax=0.25, v_max=0.3, delta=0.02)
    assert info.value.parameter == "vmax"
    assert "v_max" in str(info.value)


def test_with_vmax_and_its_deprecated_alias():
    plan = loopkin.plan_loop(B, M, E, vmax=0.25, delta=0.02)
    faster = plan.with_vmax(0.5)
    assert faster.v_max == 0.5
    # every segment time scales as 1/v_max (Eqs. 7-14): the duration halves, to rounding
    assert faster.duration == pytest.approx(plan.duration / 2, rel=1e-14)
    with pytest.warns(DeprecationWarning, match="with_v_max is now with_vmax"):
        old = plan.with_v_max(0.5)
    _same_samples(old, faster)


def test_new_spelling_warns_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan_polyline(W, "stop", vmax=0.2).with_vmax(0.1)


def test_the_sweeps_batch_knob_is_batch_seconds_and_task_seconds_an_alias():
    """'task' is the IK's tool task; the sweep's unit of work is a batch (one Dask task)."""
    from loopkin.study import sweep

    assert sweep.TASK_SECONDS is sweep.BATCH_SECONDS
    assert "batch_seconds" in inspect.signature(sweep.run_sweep).parameters
    # 1 s of work at 0.12 s a point is 8 points; an even share of 100 over 4 slots (25) does not cut it
    assert sweep.batch_size(0.12, 100, 4, batch_seconds=1.0) == 8
    with pytest.warns(DeprecationWarning, match="task_seconds= is now batch_seconds="):
        assert sweep.batch_size(0.12, 100, 4, task_seconds=1.0) == 8
