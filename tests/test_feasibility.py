"""Fastest feasible speed: the scaling law it rests on, the closed-form bounds against bisections on ``solve``,
pass at the fitted speed and fail just above it on the named limit, gravity and jerk impulses."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from loopkin.errors import JerkImpulse, JointLimitExceeded
from loopkin.feasibility import PLACE_SAMPLES, fit, fit_times, place, polyline_distance
from loopkin.limits import LimitsTable
from loopkin.output.feasibility import place_text
from loopkin.pipeline import joint_jerk, solve_arm
from loopkin.robots import Arm, load_arm
from loopkin.trajectory import LoopTrajectory, plan_loop
from paper_corner import DELTA, VMAX, B, E, M


def _paper(v: float) -> LoopTrajectory:
    return plan_loop(B, M, E, vmax=v, delta=DELTA)


def _passes(arm: Arm, plan: LoopTrajectory, t: np.ndarray) -> bool:
    try:
        solve_arm(plan, plan.sample(t), arm, validate=False)
    except JointLimitExceeded:
        return False
    return True


def _bisect(passes: Callable[[float], bool], lo: float, hi: float, rel: float) -> float:
    """Largest passing speed in [lo, hi] (lo passes, hi fails) to ``rel`` relative."""
    assert passes(lo) and not passes(hi)
    while hi - lo > rel * lo:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if passes(mid) else (lo, mid)
    return lo


@pytest.mark.parametrize("factor", [2.0, 1.37])
def test_scaling_law(arm: Arm, factor: float) -> None:
    """q at speed kv sampled at t/k equals q at v at t; q̇ scales by k, q̈ by k², jerk by k³. Tolerance 1e-12
    relative to each array's largest entry (measured: 0 for k = 2, exact in binary; ≤ 2e-14 for k = 1.37)."""
    slow, fast = _paper(0.3), _paper(0.3 * factor)
    t = slow.times(0.002)
    s1, s2 = slow.sample(t), fast.sample(t / factor)
    assert fast.timing.t_e == pytest.approx(slow.timing.t_e / factor, rel=1e-15)
    np.testing.assert_array_equal(s1.segment, s2.segment)
    for name, k in (("position", 0), ("velocity", 1), ("acceleration", 2), ("jerk", 3)):
        a, b = factor**k * getattr(s1, name), getattr(s2, name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())
    m1 = solve_arm(slow, s1, arm, validate=False).motion
    m2 = solve_arm(fast, s2, arm, validate=False).motion
    for a, b in ((m1.q, m2.q), (factor * m1.qd, m2.qd), (factor**2 * m1.qdd, m2.qdd)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())


def test_fit_passes_at_the_fitted_speed_and_fails_just_above_on_the_named_limit(arm: Arm) -> None:
    """solve (dt 0.1 ms: the sampled peak is within ~1e-5 of the true one, well inside the 1e-3 step) passes at
    the fitted speed and fails at 1.001× on the joint and quantity the fit names."""
    result = fit(_paper(VMAX), arm)
    assert result.feasible and result.v_max > 0.0
    at = _paper(result.v_max)
    solve_arm(at, at.sample_uniform(1e-4), arm, validate=False)
    above = _paper(1.001 * result.v_max)
    with pytest.raises(JointLimitExceeded) as error:
        solve_arm(above, above.sample_uniform(1e-4), arm, validate=False)
    assert (error.value.joint, error.value.quantity) == (result.binding.joint, result.binding.quantity)
    assert result.cycle_time == pytest.approx(at.timing.t_e, rel=1e-12)
    ratio = result.utilisation[result.binding.joint][result.binding.quantity]
    assert ratio == pytest.approx(1.0, abs=1e-9)  # the binding limit is used to its full (rounded down 1e-10)
    assert all(r is None or r <= 1.0 + 1e-9 for u in result.utilisation.values() for r in u.values())


def test_fit_agrees_with_a_plain_bisection_on_solve(arm: Arm) -> None:
    """Refined fit vs bisection over v of solve on a uniform dt = 30 µs grid: agree to 1e-6 relative. The bracket
    comes from a bisection at dt = 1 ms over [0.01, 10] m/s to 1e-3, widened by ±2% (checked: passes at its low
    end, fails at its high end, at 30 µs); then bisection at 30 µs to 1e-7. The grid can only miss peaks, so the
    bisection's speed is not below the fit's (less its 1e-7). Measured: +1.6e-7 (anthropomorphic), +3.2e-7 (SCARA),
    -4e-9 (Cartesian); at dt = 50 µs the anthropomorphic arm's grid misses its θ3 velocity peak by 1.5e-6."""
    result = fit(_paper(VMAX), arm)

    def passes_at(dt: float) -> Callable[[float], bool]:
        return lambda v: _passes(arm, _paper(v), _paper(v).times(dt))

    coarse = _bisect(passes_at(1e-3), 0.01, 10.0, 1e-3)
    bisected = _bisect(passes_at(3e-5), 0.98 * coarse, 1.02 * coarse, 1e-7)
    assert bisected >= result.v_max * (1 - 1e-7)
    assert bisected == pytest.approx(result.v_max, rel=1e-6)
    assert result.sampled_v_max >= result.v_max  # refining can only find a lower minimum between samples


@settings(max_examples=4)
@example(dB=[0.0, 0.0, 0.0], dE=[-0.015625, 0.0, 0.0], delta=0.015625)  # once failed with times scaled by 0.25 / v
@given(
    dB=st.lists(st.floats(-0.02, 0.02), min_size=3, max_size=3),
    dE=st.lists(st.floats(-0.02, 0.02), min_size=3, max_size=3),
    delta=st.floats(0.01, 0.03),
)
def test_closed_form_bound_equals_bisection_on_the_same_samples(
    arms: dict[str, Arm], dB: list[float], dE: list[float], delta: float
) -> None:
    """On random corners near the paper's and every arm: the closed-form minimum over samples (no refinement)
    equals a bisection on solve at the same u-grid to 1e-9 relative (bisection to 1e-11). The grid at speed v is
    fit_times of the plan at v (u / v, each join's two one-sided samples on their own sides: scaling the times by
    0.25 / v instead lets round-off move a sample at a join to the other side of an acceleration jump)."""
    b, e = np.add(B, dB), np.add(E, dE)
    plan = plan_loop(b, M, e, vmax=VMAX, delta=delta)
    t_ref, _ = fit_times(plan, 200)
    for arm in arms.values():
        result = fit(plan, arm, fit_samples=200, refine=False)

        def passes(v: float, arm: Arm = arm) -> bool:
            at = plan_loop(b, M, e, vmax=v, delta=delta)
            t, _ = fit_times(at, 200)
            np.testing.assert_allclose(t * v, t_ref * VMAX, rtol=1e-12)  # the same u-grid
            return _passes(arm, at, t)

        bisected = _bisect(passes, 0.01, 20.0, 1e-11)
        assert bisected == pytest.approx(result.v_max, rel=1e-9), arm.name


def _table(joints: dict[str, dict[str, float]]) -> LimitsTable:
    return LimitsTable(joints=joints, sources={}, origin="test")


def test_gravity_alone_makes_every_speed_infeasible(arms: dict[str, Arm]) -> None:
    """θ2 of the anthropomorphic arm holds the arm against gravity; below that torque no speed is feasible."""
    arm = arms["anthropomorphic"]
    plan = _paper(VMAX)
    gravity = np.abs(solve_arm(_paper(1e-3), _paper(1e-3).sample_uniform(0.5), arm, validate=False).tau).max(0)
    limits = arm.limits.merged(_table({"theta2": {"effort": 0.5 * float(gravity[1])}}))
    result = fit(plan, arm, limits=limits)
    assert not result.feasible and result.v_max == 0.0 and math.isinf(result.cycle_time)
    assert (result.binding.joint, result.binding.quantity) == ("theta2", "effort")
    assert "gravity" in result.binding.reason


def test_jerk_impulse_is_infeasible_at_any_speed_and_ignorable_on_request(arms: dict[str, Arm], tmp_path: Path) -> None:
    """With a jerk limit, the loop's acceleration jumps at T1/T2 are impulses: infeasible at any speed, in fit and
    in solve. Ignoring them, fit's jerk bound between the jumps agrees with a bisection on the sampled joint
    jerk (same u-grid) to 1e-8 relative (the difference scheme's error, ~1e-8 in jerk, is the same in both)."""
    arm = arms["scara"]
    limits = arm.limits.merged(_table({"theta1": {"jerk": 200.0}, "theta2": {"jerk": 200.0}}))
    plan = _paper(VMAX)
    result = fit(plan, arm, limits=limits)
    assert not result.feasible and result.binding.impulse and result.binding.quantity == "jerk"
    assert result.binding.u == pytest.approx(VMAX * plan.timing.boundaries[2], rel=1e-12)  # at T1, the first jump
    assert math.isinf(result.binding.t)  # at no speed
    ignoring = fit(plan, arm, limits=limits, fit_samples=300, refine=False, jerk_impulses="ignore")
    assert result.v_max_ignoring_impulses is not None and ignoring.feasible
    assert ignoring.binding.quantity == "jerk"

    def passes(v: float) -> bool:
        at = _paper(v)
        samples = at.sample(fit_times(at, 300)[0])  # the same u-grid (see the closed-form test)
        jerk = joint_jerk(at, samples, arm)
        return limits.first_violation(samples.t, {"jerk": jerk.jerk}) is None

    assert _bisect(passes, 0.01, 5.0, 1e-10) == pytest.approx(ignoring.v_max, rel=1e-8)
    path = tmp_path / "jerk.toml"
    path.write_text("[joints.theta1]\njerk = 200.0\n[joints.theta2]\njerk = 200.0\n")
    with pytest.raises(JerkImpulse) as error:
        solve_arm(plan, plan.sample_uniform(1e-3), load_arm("scara", limits=path), validate=False)
    assert error.value.joint in ("theta1", "theta2") and "impulse" in str(error.value)


def test_fit_record_has_the_keys_other_tools_read(arms: dict[str, Arm]) -> None:
    record = fit(_paper(VMAX), arms["cartesian"]).record()
    assert {"v_max", "cycle_time", "binding", "utilisation", "arm", "base"} <= set(record)
    assert {"joint", "quantity", "t", "value", "limit"} <= set(record["binding"])
    assert set(record["utilisation"]) == {"lambda1", "lambda2", "lambda3"}


QUICK = {"maxiter": 3, "popsize": 3, "starts": 2, "local_evaluations": 20}  # a small search: seconds, not minutes


def test_place_improves_on_the_default_base_or_says_the_default_is_best() -> None:
    """SCARA: the best placement's v_max, fitted again independently on load_arm(base=…), is what place reports and
    at least the default base's; solve passes there at v_max and fails at 1.001× on the named limit."""
    from loopkin.robots import base_pose

    plan = _paper(VMAX)
    result = place(plan, "scara", **QUICK)
    best, default = result.best[0], result.default
    assert best.score >= default.score and default.fit is not None
    assert default.score == pytest.approx(fit(plan, load_arm("scara")).v_max, rel=1e-12)
    arm = load_arm("scara", base_pose(best.xyz, best.yaw))
    again = fit(plan, arm)
    assert best.fit is not None and again.v_max == pytest.approx(best.score, rel=1e-12)
    assert result.improved == (best.score > default.score * (1 + 1e-6))
    at, above = _paper(again.v_max), _paper(1.001 * again.v_max)
    solve_arm(at, at.sample_uniform(1e-4), arm, validate=False)
    with pytest.raises(JointLimitExceeded) as error:
        solve_arm(above, above.sample_uniform(1e-4), arm, validate=False)
    assert (error.value.joint, error.value.quantity) == (again.binding.joint, again.binding.quantity)
    assert f"--base {best.option}" in place_text([result])
    nowhere = place(plan, "scara", reach=0.0, yaw_range=0.0)
    assert not nowhere.improved and "already the best" in place_text([nowhere])


def test_place_by_manipulability_against_the_closed_form_jacobian() -> None:
    """The smallest manipulability place reports equals |det J| from the paper's closed-form Jacobian (ik.analytic)
    on the IK of the path at that base, to 1e-9 relative; it is at least the default base's."""
    from loopkin.ik.analytic import position_jacobian
    from loopkin.robots import base_pose

    plan = _paper(VMAX)
    result = place(plan, "anthropomorphic", objective="manipulability", **QUICK)
    best = result.best[0]
    assert best.score >= result.default.score > 0
    arm = load_arm("anthropomorphic", base_pose(best.xyz, best.yaw))
    t, _ = fit_times(plan, PLACE_SAMPLES)
    q = solve_arm(plan, plan.sample(t), arm, validate=False, enforce_limits=False).motion.q
    det = np.abs(np.linalg.det(position_jacobian(arm, q)))
    assert best.score == pytest.approx(det.min(), rel=1e-9)


def test_compare_rows_agree_with_plan_and_solve_run_separately(arms: dict[str, Arm]) -> None:
    """Each compare row (every strategy, SCARA and Cartesian arm) against the strategy planned again here at the
    row's speed and solve_arm on the same samples (peaks and energy to 1e-12 relative: the same numbers), and
    against closed forms: the loop and the stop pass through M (|x − M| ≤ 1e-12 m), the blend misses it by its
    tolerance (1e-9 relative); the loop's acceleration jumps by v²/R at T1 and T2 (1e-9 relative), the clothoid
    loop's and the stop's never; the largest deviation from the polyline B–M–E is never below a 200 000-point dense
    sampling and within 1e-4 of it (the distance to a polyline has a kink where two legs are equidistant, so
    sampling converges only linearly there: 1.5e-5 measured on the blend), and for the blend equals the closed form
    ε sin(∠BME/2) to 1e-7."""
    from loopkin.feasibility import (
        COMPARE_PER_SEGMENT,
        COMPARE_SAMPLES,
        STRATEGIES,
        compare,
        corner_plans,
    )

    points = [B, M, E]
    plans, missing = corner_plans(points, STRATEGIES, vmax=VMAX, delta=DELTA, tolerance=0.004)
    assert missing == {} and set(plans) == set(STRATEGIES)
    chosen = [arms["scara"], arms["cartesian"]]
    result = compare(plans, chosen, np.asarray(points, dtype=float), common_speed=VMAX, fit_samples=300)
    assert len(result.fastest) == len(result.common) == 2 * len(STRATEGIES)
    for row in result.rows:
        arm = arms[row.arm]
        again, _ = corner_plans(points, [row.strategy], vmax=row.v, delta=DELTA, tolerance=0.004)
        at = again[row.strategy]
        if row.speed == "fastest":
            assert row.v == fit(plans[row.strategy], arm, fit_samples=300).v_max
        dt = min(at.shortest_segment / COMPARE_PER_SEGMENT, at.duration / COMPARE_SAMPLES)
        samples = at.sample_uniform(dt)
        solution = solve_arm(at, samples, arm, validate=False, enforce_limits=False)
        tau, qd = solution.tau, solution.motion.qd
        np.testing.assert_allclose(list(row.torque.values()), np.abs(tau).max(axis=0), rtol=1e-12)
        np.testing.assert_allclose(
            list(row.joint_acceleration.values()), np.abs(solution.motion.qdd).max(0), rtol=1e-12
        )
        power = np.maximum((tau * qd).sum(axis=1), 0.0)
        assert row.energy == pytest.approx(np.trapezoid(power, samples.t), rel=1e-12)
        assert row.cycle_time == at.duration and row.feasible
        if row.strategy == "blend":
            assert not row.passes_corner and row.corner_distance == pytest.approx(0.004, rel=1e-9)
        else:
            assert row.passes_corner and row.corner_distance <= 1e-12
        if row.strategy == "loop":
            R = at.corners[0].geometry["R"]
            assert row.jumps == 2 and row.acceleration_jumps == pytest.approx(row.v**2 / R, rel=1e-9)
        if row.strategy in ("clothoid_loop", "stop"):
            assert row.jumps == 0 and row.acceleration_jumps == 0.0
        dense = polyline_distance(at.sample(np.linspace(0.0, at.duration, 200_001)).position, at.waypoints)
        assert row.max_deviation == pytest.approx(dense.max(), rel=1e-4, abs=1e-15)
        assert row.max_deviation >= dense.max() - 1e-15
        if row.strategy == "blend":  # the fillet's midpoint, ε from M on the bisector: ε sin(∠BME / 2) from each leg
            a, b = np.subtract(B, M), np.subtract(E, M)
            half = 0.5 * np.arccos(a @ b / np.linalg.norm(a) / np.linalg.norm(b))
            assert row.max_deviation == pytest.approx(0.004 * np.sin(half), rel=1e-7)


def test_fit_of_every_strategy_on_the_ur5_passes_at_the_fitted_speed_and_fails_just_above() -> None:
    """Any path, not only the paper's loop: for each strategy solve (dt 0.1 ms) passes at the fitted speed and
    fails at 1.001× on the named joint and quantity."""
    from loopkin.feasibility import STRATEGIES, corner_plans

    arm = load_arm("ur5")
    plans, _ = corner_plans([B, M, E], STRATEGIES, vmax=VMAX, delta=DELTA)
    for name, plan in plans.items():
        result = fit(plan, arm, fit_samples=600)
        at, above = plan.with_vmax(result.v_max), plan.with_vmax(1.001 * result.v_max)
        solve_arm(at, at.sample_uniform(1e-4), arm, validate=False)
        with pytest.raises(JointLimitExceeded) as error:
            solve_arm(above, above.sample_uniform(1e-4), arm, validate=False)
        assert (error.value.joint, error.value.quantity) == (result.binding.joint, result.binding.quantity), name


def test_the_panda_takes_the_clothoid_loop_but_not_the_loop() -> None:
    """The clothoid transitions make the acceleration continuous: the Panda's jerk limits then allow a speed."""
    from loopkin.feasibility import corner_plans

    plans, _ = corner_plans([B, M, E], ("loop", "clothoid_loop"), vmax=VMAX, delta=DELTA)
    arm = load_arm("panda")
    assert plans["clothoid_loop"].acceleration_jumps.size == 0
    assert fit(plans["clothoid_loop"], arm, fit_samples=300).feasible
    assert not fit(plans["loop"], arm, fit_samples=300).feasible


def test_the_panda_refuses_the_loop_at_any_speed() -> None:
    """Franka's jerk limits against the loop's acceleration jumps: fit finds no speed; between the jumps the
    limits would allow some; solve at 90 % of that still refuses, naming the impulse."""
    arm = load_arm("panda")
    result = fit(_paper(VMAX), arm, fit_samples=300)
    assert not result.feasible and result.binding.impulse and result.v_max_ignoring_impulses is not None
    slow = _paper(0.9 * result.v_max_ignoring_impulses)
    with pytest.raises(JerkImpulse, match="an impulse in jerk"):
        solve_arm(slow, slow.sample_uniform(5e-3), arm, validate=False)


def test_dry_run_refuses_a_task_the_arm_cannot_take_and_leaves_a_failing_motion_to_the_fit() -> None:
    """The Panda has no closed form: the dry run raises the solver's InvalidInput naming ``ik``; a SCARA 10 m away
    cannot reach the path (solve_arm raises a TrajectoryError there), which the dry run leaves to the fit; the old
    name ``check_task`` is the same function."""
    import loopkin.feasibility as feasibility
    from loopkin.errors import InvalidInput, TrajectoryError
    from loopkin.feasibility import dry_run
    from loopkin.robots import base_pose

    plan = _paper(VMAX)
    assert feasibility.check_task is dry_run
    with pytest.raises(InvalidInput) as error:
        dry_run(plan, load_arm("panda"), ik="analytic")
    assert error.value.parameter == "ik"
    far = load_arm("scara", base_pose(np.array([10.0, 0.0, 0.0]), 0.0))
    with pytest.raises(TrajectoryError):
        solve_arm(plan, plan.sample(np.array([0.0])), far, validate=False, enforce_limits=False)
    assert dry_run(plan, far) is None
    assert dry_run(plan, load_arm("scara")) is None


def test_feasibility_rooms_are_small_share_no_private_names_and_re_export_the_public_api() -> None:
    """Each module of the feasibility package is at most 400 lines, imports no ``_name`` from another loopkin
    module, and every name of ``__all__`` resolves to the object its room defines (the README's
    ``from loopkin.feasibility import fit`` keeps working)."""
    import ast
    import importlib

    import loopkin.feasibility as feasibility

    folder = Path(feasibility.__file__).parent
    modules = sorted(folder.glob("*.py"))
    assert {p.stem for p in modules} >= {"__init__", "motion", "fit", "place", "compare", "sweep"}
    for path in modules:
        source = path.read_text()
        assert source.count("\n") <= 400, path.name
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("loopkin"):
                private = [a.name for a in node.names if a.name.startswith("_") and a.name != "__future__"]
                assert not private, (path.name, node.module, private)
    for name in feasibility.__all__:
        value = getattr(feasibility, name)
        home = getattr(value, "__module__", None)
        if home is not None and home.startswith("loopkin.feasibility."):
            assert getattr(importlib.import_module(home), value.__name__) is value, name  # check_task: dry_run
    assert feasibility.fit.__module__ == "loopkin.feasibility.fit"
    assert feasibility.place.__module__ == "loopkin.feasibility.place"
    assert feasibility.compare.__module__ == "loopkin.feasibility.compare"
    assert feasibility.radius_sweep.__module__ == "loopkin.feasibility.sweep"
    assert feasibility.STRATEGIES == ("loop", "clothoid_loop", "blend", "stop")
