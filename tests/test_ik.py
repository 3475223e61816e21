"""Inverse kinematics: closed forms against Pinocchio FK, branches, the paper's formulas, numerical DLS, errors."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from loopkin.errors import BranchLost, InvalidInput, SingularConfiguration, UnknownBranch, UnreachablePoint
from loopkin.ik import (
    condition_numbers,
    ik_branches,
    position_jacobian,
    solve_dls,
    solve_dls_path,
    solve_path,
    solve_path_conditioned,
)
from loopkin.inputs import FloatArray
from loopkin.robots import ARM_NAMES, PAPER_LENGTHS, Arm, arm_spec, base_pose, load_arm
from loopkin.trajectory import CartesianSamples

FK = Callable[[Arm, FloatArray], FloatArray]

# FK(IK(x)) = x: closed forms of unit-size lengths, so only round-off (~1e-16 m) separates them.
ROUND_TRIP_ATOL = 1e-12  # [m]
# Angles from two closed forms of the same branch: round-off through atan2/arccos away from singularities.
ANGLE_ATOL = 1e-12  # [rad]
# Numerical vs analytic IK: DLS stops at |error| ≤ 1e-10 m; with the smallest singular value of J ≳ 0.2 m/rad on
# the path that is ≤ 5e-10 rad or m in q.
DLS_Q_ATOL = 1e-9


def wrap(angle: FloatArray) -> FloatArray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def q_distance(arm: Arm, a: FloatArray, b: FloatArray) -> FloatArray:
    """Largest joint difference per row, revolute angles compared modulo 2π."""
    diff = np.asarray(a - b, dtype=float)
    revolute = np.array(arm.spec.revolute)
    diff[..., revolute] = wrap(diff[..., revolute])
    return np.asarray(np.abs(diff).max(axis=-1), dtype=float)


def regular_q(arm: Arm, n: int, seed: int) -> FloatArray:
    """n random configurations (n, nq) within the joint limits, kept away from singularities."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(arm.lower, arm.upper, size=(4 * n, arm.nq))
    cond = condition_numbers(position_jacobian(arm, q))
    q = q[cond < 1e3][:n]  # condition ≤ 1e3: the branches are at least ~1e-3 apart
    assert len(q) == n
    return q


# ----------------------------------------------------------------------------------------------- analytic, path


def test_paper_path_round_trip(arm: Arm, paper_samples: CartesianSamples, tool_positions: FK) -> None:
    q = solve_path(arm, paper_samples.position, paper_samples.t)
    assert q.shape == (len(paper_samples), 3)
    error = np.abs(arm.to_world(tool_positions(arm, q)) - paper_samples.position).max()
    print(f"{arm.name}: max |FK(IK(x)) - x| on the paper path = {error:.3g} m")
    assert error <= ROUND_TRIP_ATOL


def test_default_base_keeps_the_path_well_inside(arm: Arm, paper_samples: CartesianSamples) -> None:
    q = solve_path(arm, paper_samples.position, paper_samples.t)
    margin_low, margin_high = q.min(axis=0) - arm.lower, arm.upper - q.max(axis=0)
    revolute = np.array(arm.spec.revolute)
    # "well inside": ≥ 0.5 rad from every revolute limit, ≥ 0.1 m from every prismatic one
    needed = np.where(revolute, 0.5, 0.1)
    assert np.all(margin_low >= needed) and np.all(margin_high >= needed), (margin_low, margin_high)
    cond = condition_numbers(position_jacobian(arm, q))
    assert cond.max() <= 4.0  # well conditioned everywhere (1 is a perfect conditioning)
    margin = ik_branches(arm, arm.to_base(paper_samples.position)).margin
    assert margin.min() >= 0.05  # ≥ 5 cm inside the workspace


def test_solve_path_unwraps_across_pi(tool_positions: FK) -> None:
    arm = load_arm("anthropomorphic", base_pose([0.3, -0.2, 0.1], 0.7))
    phi = np.linspace(2.5, 4.0, 301)  # base-frame azimuth sweeping through ±π
    points_base = np.stack([0.5 * np.cos(phi), 0.5 * np.sin(phi), np.full_like(phi, 0.5)], axis=1)
    t = np.linspace(0.0, 1.0, len(phi))
    q = solve_path(arm, arm.to_world(points_base), t)
    np.testing.assert_allclose(q[:, 0], phi, rtol=0, atol=ANGLE_ATOL)  # continuous, past π
    np.testing.assert_allclose(tool_positions(arm, q), points_base, rtol=0, atol=ROUND_TRIP_ATOL)
    back = solve_path(arm, arm.to_world(points_base), t, branch="back_elbow_up")
    assert np.abs(np.diff(back, axis=0)).max() < 0.1
    np.testing.assert_allclose(tool_positions(arm, back), points_base, rtol=0, atol=ROUND_TRIP_ATOL)


# ------------------------------------------------------------------------------------------ analytic, branches


def test_every_branch_reaches_random_points(arm: Arm, tool_positions: FK) -> None:
    q_true = regular_q(arm, 100, seed=4)
    points = tool_positions(arm, q_true)
    solution = ik_branches(arm, points)
    assert tuple(solution.q) == arm.spec.branches
    assert np.all(solution.margin > 0.0)
    for name, q in solution.q.items():
        np.testing.assert_allclose(tool_positions(arm, q), points, rtol=0, atol=ROUND_TRIP_ATOL, err_msg=name)
    # completeness: the configuration the points came from is one of the branches
    distances = np.stack([q_distance(arm, q, q_true) for q in solution.q.values()])
    assert np.all(distances.min(axis=0) < 1e-9)
    # the branches are distinct solutions
    if len(solution.q) > 1:
        assert np.all(np.sort(distances, axis=0)[1] > 1e-6)


def test_anthropomorphic_branch_names_match_the_geometry(arms: dict[str, Arm], tool_positions: FK) -> None:
    arm = arms["anthropomorphic"]
    L = PAPER_LENGTHS["anthropomorphic"]
    q_true = regular_q(arm, 100, seed=5)
    wrist = tool_positions(arm, q_true)
    shoulder = np.array([0.0, 0.0, L["lambda1"]])
    for name, q in ik_branches(arm, wrist).q.items():
        elbow = shoulder + L["l2"] * np.stack(
            [np.cos(q[:, 0]) * np.cos(q[:, 1]), np.sin(q[:, 0]) * np.cos(q[:, 1]), np.sin(q[:, 1])], axis=1
        )
        line = (wrist - shoulder) / np.linalg.norm(wrist - shoulder, axis=1, keepdims=True)
        offset = (elbow - shoulder) - np.sum((elbow - shoulder) * line, axis=1, keepdims=True) * line
        heading = np.stack([np.cos(q[:, 0]), np.sin(q[:, 0])], axis=1)
        front = np.sum(wrist[:, :2] * heading, axis=1)
        assert np.all((front > 0.0) == name.startswith("front")), name
        assert np.all((offset[:, 2] > 0.0) == name.endswith("elbow_up")), name


def test_scara_branch_names_match_the_geometry(arms: dict[str, Arm], tool_positions: FK) -> None:
    arm = arms["scara"]
    l1 = PAPER_LENGTHS["scara"]["l1"]
    q_true = regular_q(arm, 100, seed=6)
    tool = tool_positions(arm, q_true)
    for name, q in ik_branches(arm, tool).q.items():
        elbow = l1 * np.stack([np.cos(q[:, 0]), np.sin(q[:, 0])], axis=1)
        left = tool[:, 0] * elbow[:, 1] - tool[:, 1] * elbow[:, 0] > 0.0  # elbow left of the ray to the tool
        assert np.all(left == (name == "elbow_left")), name


def test_default_branch_is_the_papers_formulas(arms: dict[str, Arm], paper_samples: CartesianSamples) -> None:
    """The paper's Eqs. (18)-(20), (25)-(26) and (30)-(32) as printed give the default branch."""
    # anthropomorphic, Eqs. (18)-(20); plain arctan is valid here since s_x > 0 in the default base frame
    arm = arms["anthropomorphic"]
    L = PAPER_LENGTHS["anthropomorphic"]
    sx, sy, sz = arm.to_base(paper_samples.position).T
    A, B, C, D, E = sz - L["lambda1"], sx**2 + sy**2, 2 * L["l2"] * L["l3"], L["l2"] ** 2 + L["l3"] ** 2, 2 * L["l2"]
    paper = np.stack(
        [
            np.arctan(sy / sx),
            np.arctan(A / np.sqrt(B)) - np.arcsin(np.sqrt((C**2 - (B + A**2 - D) ** 2) / (E**2 * (B + A**2)))),
            np.arccos((B + A**2 - D) / C),
        ],
        axis=1,
    )
    q = solve_path(arm, paper_samples.position, paper_samples.t)
    np.testing.assert_allclose(q, paper, rtol=0, atol=ANGLE_ATOL)

    # SCARA, Eqs. (24)-(26): θ2 and λ3 as printed; θ1 needs "+ arcsin": Eq. (24) as printed misses the target
    arm = arms["scara"]
    L = PAPER_LENGTHS["scara"]
    sx, sy, sz = arm.to_base(paper_samples.position).T
    B, C, D, E = sx**2 + sy**2, 2 * L["l1"] * L["l2"], L["l1"] ** 2 + L["l2"] ** 2, 2 * L["l1"]
    asin = np.arcsin(np.sqrt((C**2 - (B - D) ** 2) / (E**2 * B)))
    theta2 = -np.arccos((B - D) / C)
    lam3 = L["lambda1"] + L["lambda2"] - sz
    q = solve_path(arm, paper_samples.position, paper_samples.t)
    np.testing.assert_allclose(q, np.stack([np.arctan(sy / sx) + asin, theta2, lam3], axis=1), rtol=0, atol=ANGLE_ATOL)
    printed_theta1 = np.arctan(sy / sx) - asin
    miss = np.hypot(
        L["l1"] * np.cos(printed_theta1) + L["l2"] * np.cos(printed_theta1 + theta2) - sx,
        L["l1"] * np.sin(printed_theta1) + L["l2"] * np.sin(printed_theta1 + theta2) - sy,
    )
    assert miss.min() > 0.1  # [m]: the printed sign is not a round-off matter

    # Cartesian, Eqs. (30)-(32)
    arm = arms["cartesian"]
    sx, sy, sz = arm.to_base(paper_samples.position).T
    q = solve_path(arm, paper_samples.position, paper_samples.t)
    np.testing.assert_allclose(q, np.stack([sz - 0.24, sy, -sx], axis=1), rtol=0, atol=1e-15)


def test_analytic_jacobian_equals_pinocchio(arm: Arm) -> None:
    rng = np.random.default_rng(7)
    q = rng.uniform(arm.lower, arm.upper, size=(50, arm.nq))
    data = arm.model.createData()
    expected = np.array(
        [pin.computeFrameJacobian(arm.model, data, qk, arm.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)[:3] for qk in q]
    )
    np.testing.assert_allclose(position_jacobian(arm, q), expected, rtol=0, atol=1e-14)  # round-off only


def test_ik_branches_accepts_spec_or_arm(arms: dict[str, Arm]) -> None:
    point = np.array([[0.4, 0.1, 0.5]])
    by_spec = ik_branches(arm_spec("anthropomorphic"), point)
    other = ik_branches(arms["anthropomorphic"], point)
    for name in by_spec.q:
        np.testing.assert_array_equal(other.q[name], by_spec.q[name])
    assert arm_spec("scara").spec == arm_spec("scara")  # a registry entry is its own spec


# --------------------------------------------------------------------------------------------------- numerical


def test_dls_path_matches_the_default_branch(arm: Arm, paper_samples: CartesianSamples) -> None:
    q_analytic = solve_path(arm, paper_samples.position, paper_samples.t)
    points = arm.to_base(paper_samples.position)
    # from the neutral pose, and from a start near, not on, the analytic solution
    for start, predict in ((np.array(arm.spec.neutral), False), (q_analytic[0] + 0.05, False), (q_analytic[0], True)):
        result = solve_dls_path(arm, points, start, predict=predict)
        assert result.all_converged
        assert result.error.max() <= 1e-10
        deviation = np.abs(result.q - q_analytic).max()
        print(f"{arm.name}: max |q_DLS - q_analytic| = {deviation:.3g} (predict={predict})")
        assert deviation <= DLS_Q_ATOL
        assert result.iterations[1:].max() <= 5  # warm-started: a few Newton steps per sample


def test_dls_cold_start_lands_on_some_branch(arm: Arm, paper_samples: CartesianSamples) -> None:
    points = arm.to_base(paper_samples.position)[:: len(paper_samples) // 20][:20]
    branches = ik_branches(arm, points).q
    data = arm.model.createData()
    for k, target in enumerate(points):
        q, ok, iterations, error = solve_dls(arm.model, data, arm.tool_frame_id, target, np.array(arm.spec.neutral))
        assert ok and error <= 1e-10 and iterations >= 1
        assert min(float(q_distance(arm, q, b[k])) for b in branches.values()) <= DLS_Q_ATOL


def test_dls_flags_an_unreachable_target(arms: dict[str, Arm]) -> None:
    arm = arms["anthropomorphic"]
    target = np.array([0.9, 0.0, 0.33])  # 0.12 m beyond the 0.78 m reach, level with the shoulder
    data = arm.model.createData()
    _, ok, iterations, error = solve_dls(arm.model, data, arm.tool_frame_id, target, np.array(arm.spec.neutral))
    assert not ok
    assert iterations <= 50
    assert error >= 0.12 - 1e-12  # no configuration is closer than the reach gap
    assert error <= 0.12 + 1e-3  # and DLS gets (nearly) to the closest point, the stretched arm


def test_dls_general_path_agrees_with_the_fast_one(arms: dict[str, Arm]) -> None:

    arm = arms["scara"]
    data = arm.model.createData()
    target, q0 = np.array([0.5, 0.3, 0.2]), np.array(arm.spec.neutral)
    fast = solve_dls(arm.model, data, arm.tool_frame_id, target, q0)
    general = solve_dls(arm.model, data, arm.tool_frame_id, target, q0, general=True)
    assert fast[1] and general[1]
    np.testing.assert_allclose(fast[0], general[0], rtol=0, atol=DLS_Q_ATOL)


def test_dls_one_iteration_for_both_kinematics(arm: Arm, paper_samples: CartesianSamples) -> None:
    """The float 3-DoF kinematics and the general numpy one run the same iteration: same steps, same q (to 1e-12,
    rounding of two arithmetic orders), along the whole path, with and without the predictor, and on a failure."""
    points = arm.to_base(paper_samples.position)[::10]
    for predict in (False, True):
        fast = solve_dls_path(arm, points, arm.spec.neutral, predict=predict)
        general = solve_dls_path(arm, points, arm.spec.neutral, predict=predict, general=True)
        np.testing.assert_array_equal(fast.iterations, general.iterations)
        np.testing.assert_array_equal(fast.success, general.success)
        np.testing.assert_allclose(fast.q, general.q, rtol=0, atol=1e-12)
    if arm.name == "cartesian":  # DLS ignores strokes: every point is reachable, no failure to compare
        return
    far = np.array([5.0, 0.0, 0.3])  # out of the revolute arms' reach: both give up at the same step, same error
    data = arm.model.createData()
    a = solve_dls(arm.model, data, arm.tool_frame_id, far, arm.spec.neutral)
    b = solve_dls(arm.model, data, arm.tool_frame_id, far, arm.spec.neutral, general=True)
    assert not a[1] and not b[1] and a[2] == b[2]
    assert a[3] == pytest.approx(b[3], rel=1e-12)


def test_wrap_angle_is_the_one_wrapping() -> None:
    from loopkin.ik import wrap_angle

    angles = np.linspace(-20.0, 20.0, 4001)
    wrapped = wrap_angle(angles)
    assert np.all(wrapped >= -np.pi) and np.all(wrapped < np.pi)
    turns = (angles - wrapped) / (2 * np.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)  # only whole turns removed


# ------------------------------------------------------------------------------------------------------ errors


def test_unknown_branch_lists_the_available_ones(arms: dict[str, Arm], paper_samples: CartesianSamples) -> None:
    arm = arms["scara"]
    with pytest.raises(UnknownBranch) as info:
        solve_path(arm, paper_samples.position, paper_samples.t, branch="lefty")
    assert info.value.available == ("elbow_left", "elbow_right")
    assert "elbow_left" in str(info.value)


def test_unreachable_sample_reports_index_time_and_distance(
    arms: dict[str, Arm], paper_samples: CartesianSamples
) -> None:
    arm = arms["anthropomorphic"]
    points = paper_samples.position.copy()
    shoulder_world = arm.to_world([[0.0, 0.0, 0.33]])[0]
    direction = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0])
    points[300] = shoulder_world + (0.78 + 0.05) * direction  # 5 cm beyond the reach
    points[500] = shoulder_world + (0.78 + 0.20) * direction  # a later, worse one
    with pytest.raises(UnreachablePoint) as info:
        solve_path(arm, points, paper_samples.t)
    err = info.value
    assert err.sample == 300 and err.t == paper_samples.t[300] and err.arm == "anthropomorphic"
    assert err.distance == pytest.approx(0.05, abs=1e-12)
    np.testing.assert_allclose(err.point, points[300], rtol=0, atol=0)


def test_unreachable_distance_combines_reach_and_stroke(arms: dict[str, Arm]) -> None:
    # SCARA: 3 cm beyond the 0.96 m reach and 4 cm below the quill stroke: 5 cm from the workspace
    L = PAPER_LENGTHS["scara"]
    z = L["lambda1"] + L["lambda2"] - 0.3 - 0.04  # λ3 = 0.34 m, stroke 0-0.3 m
    point = np.array([[0.99, 0.0, z]])
    margin = ik_branches(arm_spec("scara"), point).margin
    assert margin[0] == pytest.approx(-0.05, abs=1e-12)
    arm = arms["scara"]
    with pytest.raises(UnreachablePoint) as info:
        solve_path(arm, arm.to_world(point), [0.25])
    assert info.value.distance == pytest.approx(0.05, abs=1e-12) and info.value.sample == 0
    # Cartesian: λ2 1 cm and λ3 2 cm beyond their ±0.25 m strokes
    margin = ik_branches(arm_spec("cartesian"), [[-0.27, 0.26, 0.5]]).margin
    assert margin[0] == pytest.approx(-math.hypot(0.01, 0.02), abs=1e-12)
    # inside: the distance to the nearest face (λ1 = 0.26 m, 0.24 from its upper limit 0.5 m)
    assert ik_branches(arm_spec("cartesian"), [[0.0, 0.0, 0.5]]).margin[0] == pytest.approx(0.24, abs=1e-12)


def test_wrist_on_the_shoulder_axis_loses_the_branch(arms: dict[str, Arm]) -> None:
    arm = arms["anthropomorphic"]
    points = arm.to_world([[0.3, 0.2, 0.6], [0.0, 0.0, 0.8], [0.3, 0.2, 0.6]])
    points[1, :2] = arm.base_translation[:2]  # exactly on the vertical shoulder axis
    with pytest.raises(BranchLost) as info:
        solve_path(arm, points, [0.0, 0.1, 0.2])
    assert info.value.sample == 1 and info.value.t == 0.1 and "shoulder axis" in str(info.value)


def test_stretched_elbow_is_singular_or_loses_the_branch(arms: dict[str, Arm]) -> None:
    for name, reach, height in (("anthropomorphic", 0.78, 0.33), ("scara", 0.96, 0.2)):
        arm = arms[name]
        points = arm.to_world([[0.5, 0.1, height], [reach, 0.0, height]])  # the second: elbow straight
        with pytest.raises((BranchLost, SingularConfiguration)) as info:
            solve_path(arm, points, [0.0, 0.1])
        assert info.value.sample == 1


def test_near_singular_sample_reports_its_condition_number(arms: dict[str, Arm]) -> None:
    arm = arms["scara"]
    L = PAPER_LENGTHS["scara"]
    theta2 = 1e-6  # nearly straight elbow: condition number ∝ 1/θ2
    q_near = np.array([[0.3, theta2, 0.1]])
    near = L["l1"] * np.array([math.cos(0.3), math.sin(0.3)]) + L["l2"] * np.array(
        [math.cos(0.3 + theta2), math.sin(0.3 + theta2)]
    )
    points = arm.to_world([[0.5, 0.2, 0.2], [near[0], near[1], L["lambda1"] + L["lambda2"] - 0.1]])
    with pytest.raises(SingularConfiguration) as info:
        solve_path(arm, points, [0.0, 0.5])
    expected = np.linalg.cond(position_jacobian(arm_spec("scara"), q_near)[0])
    assert info.value.sample == 1 and info.value.t == 0.5
    # arccos near 1 recovers θ2 = 1e-6 from the point with relative error ~1e-16 / θ2² = 1e-4
    assert info.value.condition == pytest.approx(expected, rel=1e-3)
    assert info.value.condition > 1e6
    # the same path passes with a looser bound
    solve_path(arm, points, [0.0, 0.5], cond_limit=1e9)


def test_first_failing_sample_wins(arms: dict[str, Arm], paper_samples: CartesianSamples) -> None:
    arm = arms["anthropomorphic"]
    on_axis = arm.to_world([[0.0, 0.0, 0.8]])[0]  # reachable, but on the shoulder axis
    out = arm.to_world([[2.0, 0.0, 0.33]])[0]  # out of reach
    points = paper_samples.position.copy()
    points[100], points[200] = out, on_axis
    with pytest.raises(UnreachablePoint) as unreachable:
        solve_path(arm, points, paper_samples.t)
    assert unreachable.value.sample == 100
    points[100], points[200] = on_axis, out
    with pytest.raises(BranchLost) as lost:
        solve_path(arm, points, paper_samples.t)
    assert lost.value.sample == 100


def test_bad_inputs_are_rejected(arms: dict[str, Arm], paper_samples: CartesianSamples) -> None:
    arm = arms["cartesian"]
    with pytest.raises(InvalidInput):
        solve_path(arm, paper_samples.position[:, :2], paper_samples.t)
    with pytest.raises(InvalidInput):
        solve_path(arm, paper_samples.position, paper_samples.t[:-1])
    bad = paper_samples.position.copy()
    bad[3, 1] = math.nan
    with pytest.raises(InvalidInput):
        solve_path(arm, bad, paper_samples.t)
    with pytest.raises(InvalidInput):
        solve_dls_path(arm, paper_samples.position, np.zeros(2))
    data = arm.model.createData()
    with pytest.raises(InvalidInput):
        solve_dls(arm.model, data, arm.tool_frame_id, [0.0, 0.0, 0.5], np.zeros(3), tol=0.0)


@pytest.mark.parametrize("name", ARM_NAMES)
def test_ik_tolerance_clips_only_round_off(name: str) -> None:
    """A point 1e-13 m outside the reach is solved (clipped); 1e-6 m outside is reported."""
    spec = arm_spec(name)
    if name == "cartesian":
        inside, far = [[-0.25 - 1e-13, 0.0, 0.5]], [[-0.25 - 1e-6, 0.0, 0.5]]
    elif name == "scara":
        inside, far = [[0.96 + 1e-13, 0.0, 0.2]], [[0.96 + 1e-6, 0.0, 0.2]]
    else:
        inside, far = [[0.78 + 1e-13, 0.0, 0.33]], [[0.78 + 1e-6, 0.0, 0.33]]
    assert np.all(np.isfinite(ik_branches(spec, inside).q[spec.default_branch]))
    solution = ik_branches(spec, far)
    assert np.all(np.isnan(solution.q[spec.default_branch]))
    assert solution.margin[0] == pytest.approx(-1e-6, abs=1e-12)


def test_solve_path_condition_numbers_are_the_per_sample_ones_bit_for_bit(
    arm: Arm, paper_samples: CartesianSamples
) -> None:
    # solve_path_conditioned computes the Cartesian arm's (q-independent) condition number once: it must be the
    # very number the per-sample computation gives at every sample (exact equality, no tolerance).
    q, cond = solve_path_conditioned(arm, paper_samples.position, paper_samples.t)
    expected = condition_numbers(position_jacobian(arm, q))
    assert cond.tobytes() == expected.tobytes()
